/* log.c - levelled, rate-limited logging (see log.h). */
#include "app/log.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int log_threshold = LOG_INFO;

static const char *const names[] = { "error", "warn", "info", "debug" };

int log_level_parse(const char *name)
{
	for (int i = 0; i < 4; i++)
		if (!strcmp(name, names[i]))
			return i;
	return -1;
}

void log_emit(int level, const char *module, const char *fmt, ...)
{
	char line[LOG_MSG_MAX + 64];
	va_list ap;
	int n = snprintf(line, sizeof(line), "doppel-capd: %s: %s: ", names[level < 0 ? 0 : level > 3 ? 3 : level],
			 module);
	va_start(ap, fmt);
	if (n > 0 && (size_t)n < sizeof(line))
		vsnprintf(line + n, sizeof(line) - (size_t)n, fmt, ap);
	va_end(ap);
	/* One write per line, so lines from threads do not interleave. */
	fprintf(stderr, "%s\n", line);
}

int log_limit_allow(struct log_limit *l, uint64_t t_ns, int per_second, uint32_t *suppressed)
{
	if (l->t_last_ns == 0) {
		l->tokens = per_second;
	} else {
		double dt = (double)(t_ns - l->t_last_ns) * 1e-9;
		l->tokens += dt * per_second;
		if (l->tokens > per_second)
			l->tokens = per_second;
	}
	l->t_last_ns = t_ns;
	if (l->tokens >= 1.0) {
		l->tokens -= 1.0;
		*suppressed = l->suppressed;
		l->suppressed = 0;
		return 1;
	}
	l->suppressed++;
	return 0;
}
