/* recon.h - multi-view reconstruction of 3D markers from 2D blobs.
 *
 * Per frame: blobs are undistorted; every camera pair proposes candidates
 * whose blobs lie within epipolar_gate_px of each other's epipolar line; each
 * candidate is triangulated and extended with the nearest blob of every
 * other camera within join_gate_px of its projection. Candidates are
 * refined (linear DLT, then Gauss-Newton on the reprojection error), the
 * worst view is dropped while its residual exceeds view_gate_px and >= 3
 * views remain (subset check), and then a global greedy pass, best first, accepts candidates so that each 2D blob is used at most once.
 * A candidate that lost views to better ones is re-refined on the views left.
 * A blob flagged BLOB_MERGED (two markers on one line of sight) is never
 * triangulated, since its centroid lies between the markers, nor is a blob
 * flagged BLOB_PARTIAL without BLOB_FIT (cut, centroid biased); a candidate
 * projecting into one counts it as support when candidates are ranked
 * (views + support, then views, then residual).
 *
 * 2..RECON_MAX_CAMERAS cameras. No allocation after recon_create().
 */
#ifndef DOPPEL_VISION_RECON_H
#define DOPPEL_VISION_RECON_H

#include <stddef.h>
#include <stdint.h>

#include "vision/blob.h"
#include "vision/camera.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RECON_MAX_CAMERAS 8

enum recon_flag {
	RECON_TWO_VIEW = 1u << 0, /* seen by only two cameras: less certain */
	RECON_SUBSET = 1u << 1,   /* some views were dropped as outliers or taken */
};

struct recon_params {
	double epipolar_gate_px; /* pair gate, pixels (default 1.0) */
	double join_gate_px;     /* extra-view gate, and 2-view residual limit (1.0) */
	double view_gate_px;     /* 3+ views: drop the worst view while its residual exceeds this (0.4) */
	double max_rms_px;       /* accepted RMS residual, 3+ views (0.6) */
	double max_rms2_px;      /* accepted RMS residual, 2 views (0.15): 2-view ghosts are the
	                          * commonest error, so the 2-view bar is tight */
	double volume_min[3], volume_max[3]; /* world box points must lie in */
	int max_blobs;           /* blobs per camera considered (64) */
	int max_candidates;      /* candidate capacity per frame (2048) */
};

/* Defaults above; volume x, z in [-2.5, 2.5] m, y in [0.02, 2.6] m (no
 * marker centre is within 2 cm of the floor: foot markers sit on top of
 * the foot, and this removes the floor ghosts between foot markers). */
void recon_params_default(struct recon_params *p);

struct recon_point {
	double p[3];          /* world, metres */
	float rms_px;         /* RMS reprojection residual over the used views */
	uint8_t ncams;        /* views used */
	uint8_t flags;        /* enum recon_flag */
	int16_t blob[RECON_MAX_CAMERAS]; /* blob index per camera, -1 if unused */
};

struct recon;

/* Copies ncams (2..RECON_MAX_CAMERAS) cameras. 0, -EINVAL, -ENOMEM. */
int recon_create(struct recon **out, const struct camera *cams, int ncams,
		 const struct recon_params *p);
void recon_destroy(struct recon *r);

/* Reconstructs one synchronised frame group. blobs[c] holds nblobs[c] blobs
 * of camera c (nblobs[c] = 0 for a missing or blocked camera; only the first
 * max_blobs are used). Writes at most cap points and returns the count. */
int recon_run(struct recon *r, const struct blob *const *blobs, const int *nblobs,
	      struct recon_point *out, size_t cap);

/* Triangulates from normalized undistorted views: DLT, then iters
 * Gauss-Newton steps on the pixel reprojection error. cams[k] and xn[k]
 * are view k. Returns the RMS residual in pixels, or -1 if degenerate.
 * Exposed for tests. */
double recon_triangulate(const struct camera *const *cams, const double (*xn)[2], int n,
			 int iters, double X[3]);

#ifdef __cplusplus
}
#endif
#endif
