/* session.h - the core plus its recorder: every input goes through here,
 * is written to the recording (if one is open) and then given to the core,
 * so that a live run and the replay of its recording make the same calls in
 * the same order. The replay side feeds records back with
 * session_apply_record().
 */
#ifndef DOPPEL_APP_SESSION_H
#define DOPPEL_APP_SESSION_H

#include "app/core.h"
#include "app/recording.h"

#ifdef __cplusplus
extern "C" {
#endif

struct session {
	struct core *core;
	struct rec_writer *rec; /* NULL when not recording */
	int rec_error;          /* first write error of the open recording */
};

void session_sync(struct session *s, uint64_t t_ns, const struct sync_event *ev);
int session_frame(struct session *s, uint64_t t_ns, const struct cam_frame *f);
void session_expire(struct session *s, uint64_t t_ns);
/* A parameter change (enum rec_param). Returns the core's 0 / -errno;
 * it is recorded only if the core took it. err gets a reason. */
int session_param(struct session *s, uint64_t t_ns, int param, int64_t value, const char *text, char *err,
		  size_t errlen);

/* Applies one record read from a recording (REC_CAN records are ignored
 * by the core). Returns 0 or -errno with a reason in err. */
int session_apply_record(struct session *s, const struct rec_record *r, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
