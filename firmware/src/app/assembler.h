/* assembler.h - frame-group assembly: the frames of the cameras that belong
 * to one sync pulse, grouped by sync id. Pure: it takes sync events, frames
 * and the current time, and hands back complete or deadline-expired groups.
 * It never waits past a group's deadline (the sync edge + deadline_ns): a
 * group that is still missing cameras then is published partial, the missing
 * cameras flagged DOPPEL_CAM_DROPPED, and frames that come after it are
 * counted late and dropped. Groups are published in sync-id order.
 *
 * All buffers are allocated at create; no allocation per frame. Not
 * thread-safe (the daemon's main loop owns it).
 */
#ifndef DOPPEL_APP_ASSEMBLER_H
#define DOPPEL_APP_ASSEMBLER_H

#include <stddef.h>
#include <stdint.h>

#include "hal/cam.h"
#include "hal/sync.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ASSEMBLER_SLOTS 16         /* groups open at once (50 ms at 250 fps fits) */
#define ASSEMBLER_MAX_STRIPES 8192 /* per camera frame */

struct assembler_params {
	int ncams;            /* 1..CAM_MAX_CAMERAS */
	int width[CAM_MAX_CAMERAS], height[CAM_MAX_CAMERAS];
	uint64_t deadline_ns; /* from the sync edge */
};

/* One camera's part of a published group; pointers are valid until
 * assembler_release(). */
struct assembler_cam {
	uint8_t status;          /* enum doppel_cam_status */
	enum cam_payload payload;
	const uint8_t *pixels;   /* CAM_PAYLOAD_IMAGE, stride = width */
	const struct blob_stripe *stripes;
	size_t nstripes;
	uint64_t t_exposure_ns;
	uint64_t t_available_ns;
};

struct assembler_group {
	uint32_t sync_id;
	uint64_t t_sync_ns;   /* sync edge; the arrival of its first frame if no edge was seen */
	int partial;          /* 1 if a camera is missing */
	uint64_t t_ready_ns;  /* when it could be published: the latest used frame's
	                         t_available, or the deadline of a partial group */
	int ncams;
	struct assembler_cam cams[CAM_MAX_CAMERAS];
};

/* Per-camera counters since create. */
struct assembler_cam_stats {
	uint32_t frames;     /* frames that made their group */
	uint32_t late;       /* frames after their group's deadline or publication */
	uint32_t dropped;    /* groups published without this camera */
	uint32_t rejected;   /* frames with a bad size, payload or camera index */
	uint64_t latency_ns_last; /* t_available - sync edge of the latest used frame */
};

struct assembler_stats {
	uint32_t groups, partial, forced; /* forced: published early, too many groups open */
	struct assembler_cam_stats cam[CAM_MAX_CAMERAS];
};

struct assembler;

/* 0, -EINVAL (bad params) or -ENOMEM. */
int assembler_create(struct assembler **out, const struct assembler_params *p);
void assembler_destroy(struct assembler *a);

/* Changes the deadline for groups opened from now on. */
void assembler_set_deadline(struct assembler *a, uint64_t deadline_ns);

/* A sync pulse: opens its group. Ids older than the newest group seen are
 * ignored (-EALREADY). If every slot is busy, the oldest open group is
 * published early (counted forced). 0 or -EALREADY. */
int assembler_sync(struct assembler *a, const struct sync_event *ev);

/* A camera frame (data copied). t_now is the time it reached the core.
 * 0 if it joined its group, 1 if it was late (its group already published,
 * or t_available_ns past the group's deadline: flagged DOPPEL_CAM_LATE), -EINVAL if it does not fit the camera (size, payload, index,
 * too many stripes). */
int assembler_frame(struct assembler *a, const struct cam_frame *f, uint64_t t_now);

/* Closes every open group whose deadline is <= t_now. */
void assembler_expire(struct assembler *a, uint64_t t_now);

/* The earliest deadline of an open group, or UINT64_MAX if none. */
uint64_t assembler_next_deadline(const struct assembler *a);

/* The next group ready for processing (in sync-id order), or NULL. The
 * group stays valid until assembler_release(). */
const struct assembler_group *assembler_peek(struct assembler *a);
void assembler_release(struct assembler *a);

const struct assembler_stats *assembler_stats(const struct assembler *a);

#ifdef __cplusplus
}
#endif
#endif
