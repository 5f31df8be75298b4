/* sim_booth.h - the synthetic booth: the scripted performer filmed by the
 * three-camera rig, rendered to 8-bit frames. What tests, benchmarks, the
 * doppel-recon fixtures and (later) the daemon's `sim` camera backend use. */
#ifndef DOPPEL_SIM_SIM_BOOTH_H
#define DOPPEL_SIM_SIM_BOOTH_H

#include <stdint.h>

#include "sim/performer.h"
#include "sim/sim.h"

#ifdef __cplusplus
extern "C" {
#endif

#define BOOTH_CAMERAS 3
#define BOOTH_WIDTH 640
#define BOOTH_HEIGHT 480
#define BOOTH_MAX_STRAYS 32

struct sim_booth;

struct sim_booth_params {
	struct sim_render_params render; /* defaults: noise 1.5 DN, blur 0.5 px */
	double peak;                     /* marker brightness, DN (220) */
	int events;                      /* apply the scripted occlusion events */
	int strays;                      /* static stray reflections per camera (0) */
	int noise_frames;                /* 0: fresh noise per frame (exact); N > 0: each
	                                    frame is drawn over one of N noise frames
	                                    rendered at create (cheap; the daemon's sim) */
};
void sim_booth_params_default(struct sim_booth_params *p);

/* ms is copied. 0, -EINVAL or -ENOMEM. */
int sim_booth_create(struct sim_booth **out, const struct markerset *ms,
		     const struct sim_booth_params *p, uint64_t seed);
void sim_booth_destroy(struct sim_booth *b);
const struct camera *sim_booth_cameras(const struct sim_booth *b);

/* Renders time t into frames[c] (BOOTH_WIDTH x BOOTH_HEIGHT, stride
 * BOOTH_WIDTH). truth gets the performer; views[m] (if not NULL) the
 * number of cameras that see marker m. A blocked camera renders black. */
int sim_booth_render(struct sim_booth *b, double t, uint8_t *const *frames,
		     struct performer_frame *truth, int *views);

/* The same for a named script (enum performer_script) at cadence_hz (the
 * walk script's steps per second). The scripted events apply only if the
 * params ask for them. 0 or -EINVAL. */
int sim_booth_render_script(struct sim_booth *b, int script, double cadence_hz, double t,
			    uint8_t *const *frames, struct performer_frame *truth, int *views);

/* Changes the marker brightness (DN, 0..255) of later renders: the
 * illuminator level. 0 or -EINVAL. */
int sim_booth_set_peak(struct sim_booth *b, double peak);

/* Renders an empty booth (no performer; stray reflections and noise only),
 * as a camera sees it before the session: the frames to learn background
 * masks from. 0 or -EINVAL. */
int sim_booth_render_empty(struct sim_booth *b, uint8_t *const *frames);

/* Stray reflections of camera cam (NULL if cam is out of range); *n gets
 * their number. */
const struct sim_disc *sim_booth_strays(const struct sim_booth *b, int cam, int *n);

#ifdef __cplusplus
}
#endif
#endif
