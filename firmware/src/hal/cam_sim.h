/* cam_sim.h - what the sim camera backend offers beyond cam_ops: the rig it
 * renders (so the daemon can use, and write out, its calibration) and the
 * parser of its fault-injection string (so config checks report it). */
#ifndef DOPPEL_HAL_CAM_SIM_H
#define DOPPEL_HAL_CAM_SIM_H

#include <stddef.h>

#include "hal/cam.h"
#include "vision/camera.h"

#ifdef __cplusplus
extern "C" {
#endif

enum cam_sim_fault_kind { CAM_SIM_FAULT_STOP = 0, CAM_SIM_FAULT_LATE = 1 };

struct cam_sim_fault {
	enum cam_sim_fault_kind kind;
	int cam;
	double start_s, len_s; /* performer time */
	double delay_ms;       /* late only */
};

/* Parses "stop:CAM:START_S:LEN_S;late:CAM:START_S:LEN_S:DELAY_MS". Returns
 * the count (0 for an empty string) or -EINVAL with a one-line reason. */
int cam_sim_parse_faults(const char *text, int ncams, struct cam_sim_fault *out, int cap, char *err,
			 size_t errlen);

/* The rig's cameras (BOOTH_CAMERAS of them) of a dev made by cam_sim_ops. */
const struct camera *cam_sim_rig(struct cam_dev *dev);

#ifdef __cplusplus
}
#endif
#endif
