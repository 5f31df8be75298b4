/* session.c - recorded inputs of the core (see session.h). */
#include "app/session.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "vision/calib_json.h"

static void rec_check(struct session *s, int rc)
{
	if (rc && !s->rec_error)
		s->rec_error = rc;
}

void session_sync(struct session *s, uint64_t t_ns, const struct sync_event *ev)
{
	if (s->rec)
		rec_check(s, rec_write_sync(s->rec, t_ns, ev));
	core_sync(s->core, ev);
}

int session_frame(struct session *s, uint64_t t_ns, const struct cam_frame *f)
{
	if (s->rec)
		rec_check(s, rec_write_frame(s->rec, t_ns, f));
	return core_frame(s->core, f, t_ns);
}

void session_expire(struct session *s, uint64_t t_ns)
{
	if (s->rec)
		rec_check(s, rec_write_expire(s->rec, t_ns));
	core_expire(s->core, t_ns);
}

static int apply(struct session *s, int param, int64_t value, const char *text, char *err, size_t errlen)
{
	switch (param) {
	case REC_PARAM_THRESHOLD:
		if (core_set_threshold(s->core, (int)value)) {
			snprintf(err, errlen, "threshold %lld is outside 1..254", (long long)value);
			return -EINVAL;
		}
		return 0;
	case REC_PARAM_DEADLINE_NS:
		if (value < 0) {
			snprintf(err, errlen, "negative deadline");
			return -EINVAL;
		}
		core_set_deadline(s->core, (uint64_t)value);
		return 0;
	case REC_PARAM_EXPOSURE_US:
		if (core_set_exposure(s->core, (int)value)) {
			snprintf(err, errlen, "exposure %lld us is out of range", (long long)value);
			return -EINVAL;
		}
		return 0;
	case REC_PARAM_LEARN_MASK:
		if (core_learn_mask(s->core, (int)value)) {
			snprintf(err, errlen, "learn-mask over %lld groups is outside 1..1000", (long long)value);
			return -EINVAL;
		}
		return 0;
	case REC_PARAM_RESET:
		return core_reset(s->core);
	case REC_PARAM_CALIBRATION: {
		struct calib cal;
		int rc;
		if (!text || calib_json_parse(text, strlen(text), "calibration", &cal, err, errlen))
			return -EINVAL;
		if ((rc = core_set_cameras(s->core, cal.cams, cal.ncams))) {
			int n;
			core_cameras(s->core, &n);
			snprintf(err, errlen, "calibration: %d cameras or their image sizes do not match the %d running",
				 cal.ncams, n);
			return rc;
		}
		return 0;
	}
	}
	snprintf(err, errlen, "unknown parameter %d", param);
	return -EINVAL;
}

int session_param(struct session *s, uint64_t t_ns, int param, int64_t value, const char *text, char *err,
		  size_t errlen)
{
	int rc = apply(s, param, value, text, err, errlen);
	if (!rc && s->rec)
		rec_check(s, rec_write_param(s->rec, t_ns, param, value, text));
	return rc;
}

int session_apply_record(struct session *s, const struct rec_record *r, char *err, size_t errlen)
{
	switch (r->type) {
	case REC_SYNC:
		core_sync(s->core, &r->sync);
		return 0;
	case REC_FRAME:
		core_frame(s->core, &r->frame, r->t_ns);
		return 0;
	case REC_EXPIRE:
		core_expire(s->core, r->t_ns);
		return 0;
	case REC_PARAM:
		return apply(s, r->param, r->value, r->text, err, errlen);
	case REC_CAN:
		return 0;
	}
	return 0;
}
