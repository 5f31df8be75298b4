/* sim.h - synthetic IR camera: renders markers into 8-bit frames and stripes.
 *
 * Used by the tests, the benchmarks and (later) the daemon's `sim` camera
 * backend. Rendering is area sampled: each pixel gets the mean of the
 * marker's (optionally blurred) disc profile over the pixel's square, so
 * sub-pixel positions are honest. Deterministic: all randomness comes from
 * struct sim_rng, seeded by the caller.
 *
 * Flow: sim_project() turns 3D markers into image discs for one camera
 * (camera model, occluders); sim_render() draws discs and stray reflections
 * with blur and noise; sim_stripes() turns a frame into the stripe records a
 * TrackIR-family camera would send.
 */
#ifndef DOPPEL_SIM_SIM_H
#define DOPPEL_SIM_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "vision/blob.h"
#include "vision/camera.h"

#ifdef __cplusplus
extern "C" {
#endif

/* splitmix64 / xoshiro256** generator. */
struct sim_rng {
	uint64_t s[4];
};
void sim_rng_seed(struct sim_rng *r, uint64_t seed);
uint64_t sim_rng_next(struct sim_rng *r);
double sim_rng_uniform(struct sim_rng *r);   /* [0, 1) */
double sim_rng_gauss(struct sim_rng *r);     /* N(0, 1) */

/* A bright disc in the image: a marker or a stray reflection. */
struct sim_disc {
	double x, y;    /* centre, pixels */
	double radius;  /* pixels */
	double peak;    /* DN above background at the centre */
	int id;         /* caller's tag (marker index), -1 for strays */
};

struct sim_render_params {
	double background; /* DN everywhere */
	double noise_sigma; /* Gaussian DN noise on every pixel */
	double blur_sigma;  /* px: disc edges get a Gaussian (erf) profile; 0 = hard */
	int samples;        /* sub-samples per pixel axis for edge pixels (default 8) */
};
void sim_render_params_default(struct sim_render_params *p);

struct sim_renderer;

/* Creates a renderer for width x height frames; the noise table is filled
 * from seed. 0, -EINVAL or -ENOMEM. */
int sim_renderer_create(struct sim_renderer **out, int width, int height,
			const struct sim_render_params *p, uint64_t seed);
void sim_renderer_destroy(struct sim_renderer *r);

/* Renders discs into img (row stride in bytes). Overlapping discs add up;
 * values are rounded and clamped to 0..255. Noise is drawn from a
 * precomputed Gaussian table at per-row random offsets, so a 640x480 frame
 * costs well under a millisecond. 0 or -EINVAL. */
int sim_render(struct sim_renderer *r, const struct sim_disc *d, size_t n,
	       uint8_t *img, size_t stride);

/* Mean of the disc profile over pixel (px, py): the area-sampled value of
 * one disc, 0..1. Exposed for tests. */
double sim_disc_coverage(const struct sim_disc *d, const struct sim_render_params *p,
			 int px, int py);

/* A 3D occluder: a sphere (a == b) or a capsule of radius r around segment ab. */
struct sim_occluder {
	double a[3], b[3];
	double radius;
};

struct sim_marker {
	double p[3];    /* world, metres */
	double radius;  /* metres */
	double peak;    /* DN */
	int id;
};

/* Projects markers through one camera. A marker is dropped if it is behind
 * the camera, outside the frame (by more than its radius), or if the line
 * from the camera centre to it passes through an occluder. Visible markers
 * become discs (tag = marker id); visible[i] is set to 1 or 0 when visible
 * is not NULL. Returns the number of discs written (at most cap). */
size_t sim_project(const struct camera *cam, const struct sim_marker *m, size_t n,
		   const struct sim_occluder *occ, size_t nocc, struct sim_disc *out, size_t cap,
		   uint8_t *visible);

/* Segment-capsule test used by sim_project (exposed for tests): 1 if the
 * segment from p to q passes within r of segment ab. */
int sim_segment_hits(const double p[3], const double q[3], const struct sim_occluder *o);

/* Like sim_render, but over a pre-rendered background (base: width x
 * height, stride width, e.g. a sim_render of no discs): only the discs'
 * boxes are computed, so a frame costs a copy plus the discs. The noise is
 * that of base (frozen), not drawn per frame. 0 or -EINVAL. */
int sim_render_over(struct sim_renderer *r, const struct sim_disc *d, size_t n, const uint8_t *base,
		    uint8_t *img, size_t stride);

/* Stripes of a frame as a camera's on-board thresholding reports them:
 * runs of pixels > threshold with weight sums of (pixel - threshold), in
 * row order. Returns the stripe count, or -ENOBUFS if more than cap. */
int sim_stripes(const uint8_t *img, int width, int height, size_t stride, uint8_t threshold,
		struct blob_stripe *out, size_t cap);

#ifdef __cplusplus
}
#endif
#endif
