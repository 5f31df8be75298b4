/* log.h - levelled logging to stderr (journald picks it up), with a
 * rate limiter for the per-frame path. Messages are "doppel-capd: LEVEL:
 * module: text". The level is checked before anything is formatted. */
#ifndef DOPPEL_APP_LOG_H
#define DOPPEL_APP_LOG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Room for a message: a path (PATH_MAX) and a sentence. */
#define LOG_MSG_MAX 4608

enum log_level { LOG_ERROR = 0, LOG_WARN = 1, LOG_INFO = 2, LOG_DEBUG = 3 };

extern int log_threshold; /* messages with level > this are dropped */

/* "error", "warn", "info", "debug" -> level, or -1. */
int log_level_parse(const char *name);

#define log_at(level, module, ...)                                  \
	do {                                                        \
		if ((level) <= log_threshold)                       \
			log_emit((level), (module), __VA_ARGS__);   \
	} while (0)

#ifdef __GNUC__
__attribute__((format(printf, 3, 4)))
#endif
void log_emit(int level, const char *module, const char *fmt, ...);

/* A token bucket: at most `per_second` messages a second, the rest counted
 * and reported ("... (N more suppressed)") with the next one let through. */
struct log_limit {
	double tokens;
	uint64_t t_last_ns;
	uint32_t suppressed;
};

/* 1 if a message may go out now (t_ns: CLOCK_MONOTONIC); *suppressed gets
 * the number dropped since the last one that went out. */
int log_limit_allow(struct log_limit *l, uint64_t t_ns, int per_second, uint32_t *suppressed);

#ifdef __cplusplus
}
#endif
#endif
