/* pipeline.h - one synchronised frame group through the whole box vision
 * pipeline: blobs per camera -> multi-view reconstruction -> tracking and
 * labelling. Owns one blob extractor per camera, the reconstructor and the
 * tracker. No allocation per frame. */
#ifndef DOPPEL_VISION_PIPELINE_H
#define DOPPEL_VISION_PIPELINE_H

#include <stddef.h>
#include <stdint.h>

#include "vision/blob.h"
#include "vision/camera.h"
#include "vision/markerset.h"
#include "vision/recon.h"
#include "vision/track.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PIPELINE_MAX_BLOBS 64  /* per camera */
#define PIPELINE_MAX_POINTS 64

struct pipeline_params {
	struct blob_params blob;
	struct recon_params recon;
	struct track_params track;
};
void pipeline_params_default(struct pipeline_params *p);

struct pipeline_result {
	int ncams;
	int nblobs[RECON_MAX_CAMERAS];   /* -errno of blob_extract if it failed */
	struct blob blobs[RECON_MAX_CAMERAS][PIPELINE_MAX_BLOBS];
	int npoints;
	struct recon_point points[PIPELINE_MAX_POINTS];
	struct track_frame track;
};

struct pipeline;

/* Cameras and the marker set are copied. 0, -EINVAL or -ENOMEM. */
int pipeline_create(struct pipeline **out, const struct camera *cams, int ncams,
		    const struct markerset *ms, const struct pipeline_params *p);
void pipeline_destroy(struct pipeline *pl);

/* Sets (or clears, with NULL) camera cam's background mask. The mask is
 * borrowed and must outlive its use; its size must match the camera. */
int pipeline_set_mask(struct pipeline *pl, int cam, const struct blob_mask *mask);

/* Processes one frame group. frames[c] is camera c's 8-bit frame with row
 * stride strides[c], or NULL if the camera has no frame (missing, blocked).
 * dt is the time since the previous group (> 0). 0 or -EINVAL. A camera whose
 * extraction fails (flooded frame) counts as missing; its nblobs holds the
 * error. */
int pipeline_process(struct pipeline *pl, const uint8_t *const *frames, const size_t *strides,
		     double dt, struct pipeline_result *out);

/* One camera's input to pipeline_process_input: an image (pixels, stride)
 * or a stripe list (stripes, nstripes; sorted by y then x0), or nothing
 * (both pointers NULL and nstripes 0: camera missing). */
struct pipeline_input {
	const uint8_t *pixels;
	size_t stride;
	const struct blob_stripe *stripes;
	size_t nstripes;
};

/* pipeline_process with images or stripes per camera (in[c] for camera c).
 * A camera whose stripes are invalid counts as missing; its nblobs holds
 * the error. 0 or -EINVAL. */
int pipeline_process_input(struct pipeline *pl, const struct pipeline_input *in, double dt,
			   struct pipeline_result *out);

/* Changes the blob threshold of every camera (1..254). 0 or -EINVAL. */
int pipeline_set_threshold(struct pipeline *pl, int threshold);

#ifdef __cplusplus
}
#endif
#endif
