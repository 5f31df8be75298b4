/* core.h - the daemon's pure core: sync events and camera frames in,
 * marker frames and status out. It owns the frame-group assembler, the
 * vision pipeline, the health state machine, the per-camera rates and the
 * background-mask learning. No sockets, files, clocks or threads: every
 * call is given the time, so a recording of the calls replays to the same
 * marker frames (app/recording.h).
 *
 * Call order per loop turn: core_sync() for each sync event, core_frame()
 * for each frame, core_expire() when the next deadline has passed, then
 * core_next() until it returns 0.
 */
#ifndef DOPPEL_APP_CORE_H
#define DOPPEL_APP_CORE_H

#include <stdint.h>

#include "app/assembler.h"
#include "doppel/wire.h"
#include "hal/cam.h"
#include "hal/sync.h"
#include "vision/camera.h"
#include "vision/markerset.h"
#include "vision/pipeline.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Health states (STATUS health and the booth bus): */
enum core_state {
	CORE_STARTING = 0, /* no group yet */
	CORE_STREAMING,    /* every camera in the latest groups */
	CORE_DEGRADED,     /* groups partial (a camera missing or late) */
	CORE_FAULT,        /* fewer than two cameras: nothing can be triangulated */
};
const char *core_state_name(enum core_state s);

/* The state machine alone (pure): the state after a group in which
 * `contributing` of `ncams` cameras took part. A partial group degrades at
 * once; the state recovers to STREAMING after `recover` full groups in a
 * row. */
struct core_health {
	enum core_state state;
	int full_run;
};
enum core_state core_health_step(struct core_health *h, int contributing, int ncams, int recover);

struct core_params {
	uint64_t deadline_ns;
	int threshold;
	int recover_groups; /* full groups to leave DEGRADED (default 5) */
	int exposure_us;
};

struct core_cam_status {
	uint8_t status;    /* enum doppel_cam_status of the latest group */
	float fps;         /* contributed frames per second over the last second */
	uint32_t dropped;  /* groups without this camera */
	uint32_t late;
	uint32_t frames;
	uint64_t latency_ns; /* latest used frame: t_available - sync edge */
};

struct core_status {
	enum core_state state;
	uint32_t groups, partial;
	float fps;          /* groups per second over the last second */
	int ncams;
	struct core_cam_status cam[CAM_MAX_CAMERAS];
	int learning_mask;  /* groups still to learn */
	int masked;         /* background masks in use */
};

struct core;

/* cams and ms are copied. 0, -EINVAL or -ENOMEM. */
/* The cameras the core uses now. */
const struct camera *core_cameras(const struct core *c, int *ncams);
int core_threshold(const struct core *c);

int core_create(struct core **out, const struct camera *cams, int ncams, const struct markerset *ms,
		const struct core_params *p);
void core_destroy(struct core *c);

void core_sync(struct core *c, const struct sync_event *ev);
/* 0, 1 (late) or -EINVAL (see assembler_frame). */
int core_frame(struct core *c, const struct cam_frame *f, uint64_t t_now);
void core_expire(struct core *c, uint64_t t_now);
uint64_t core_next_deadline(const struct core *c);

/* When a published group's inputs were there: its sync edge, and when it
 * could be processed (the latest used frame's t_available, or the deadline
 * of a partial group). */
struct core_times {
	uint64_t t_sync_ns, t_ready_ns;
};

/* Processes the next ready group into *out (t_processed_ns and t_sent_ns
 * left 0: the caller stamps them). Returns 1 if a frame was made, 0 if no
 * group is ready. *times (if not NULL) gets the group's input times. */
int core_next(struct core *c, struct doppel_marker_frame *out, struct core_times *times);

/* Parameter changes (control channel, reload); 0 or -EINVAL. */
int core_set_threshold(struct core *c, int threshold);
void core_set_deadline(struct core *c, uint64_t deadline_ns);
/* The exposure (for t_exposure_ns of groups without a camera). 0 or -EINVAL. */
int core_set_exposure(struct core *c, int exposure_us);
/* Replaces the cameras (a new calibration); tracking starts over. */
int core_set_cameras(struct core *c, const struct camera *cams, int ncams);

/* Learns the background masks from the next n image groups (all cameras
 * present), then uses them. 0, or -EINVAL for n outside 1..1000. */
int core_learn_mask(struct core *c, int n);

void core_status(const struct core *c, struct core_status *out);

/* Drops the open groups and the tracking state and starts the time base
 * over (a recording made from here replays to the same frames). Background
 * masks stay. 0 or -ENOMEM. */
int core_reset(struct core *c);

/* Asks for a snapshot: the images of the next group in which every camera
 * sent an image (for calibration). core_snapshot() returns NULL until it
 * is taken, then camera cam's pixels (width x height, row-major); *frame
 * gets the group's sync id. core_snapshot_clear() drops it. */
int core_snapshot_request(struct core *c);
const uint8_t *core_snapshot(const struct core *c, int cam, uint32_t *frame);
void core_snapshot_clear(struct core *c);

#ifdef __cplusplus
}
#endif
#endif
