/* blobfit.h - least-squares fit of marker image models to a pixel window.
 *
 * Model of one marker: a disc of radius R seen through a blur, on a flat
 * background,
 *     m(x, y) = B + A * E(|p - c|),  E(d) = erfc((d - R) / (sqrt(2) s)) / 2
 * where s is the blur including the pixel's own area (s^2 = psf^2 + 1/12
 * for a box pixel). The edge profile E is tabulated. Three model families:
 *   - one disc: c, A, R, s, B (5 + 1 parameters);
 *   - a cut disc: one disc times a blurred half-plane (an occluder's
 *     straight edge), E(|p - c|) * E_line(l), l the signed distance of p to
 *     the line at angle theta, offset rho from c: c, A, R, s, B, theta, rho;
 *   - two discs sharing R, s and B: c1, A1, c2, A2, R, s, B and the
 *     overlap law k in [0, 1]: m = B + A1 E1 + A2 E2 - k H E1 E2, H the
 *     harmonic mean 2 A1 A2 / (A1 + A2): k = 0 adds the light of the two
 *     (a simulator's sum), k = 1 shows the nearer marker where they
 *     overlap (a sphere hides what is behind it).
 * Levenberg-Marquardt from a seed, a few iterations, on the pixels the
 * caller passes (cut pixels, pixels outside the frame, hidden or saturated
 * pixels are simply left out: that is what makes the fit edge-aware).
 *
 * Pure, no allocation: the caller owns struct blobfit_pixels.
 */
#ifndef DOPPEL_VISION_BLOBFIT_H
#define DOPPEL_VISION_BLOBFIT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define BLOBFIT_MAX_PIXELS 1024
#define BLOBFIT_TABLE 1024 /* edge profile intervals over u in [-6, 6] */

/* The pixels a fit uses (centre coordinates and values, DN) and the
 * tabulated edge profile: the caller's workspace, set up once by
 * blobfit_pixels_init() (tables) and refilled per blob (n, x, y, v). */
struct blobfit_pixels {
	int n;
	float x[BLOBFIT_MAX_PIXELS], y[BLOBFIT_MAX_PIXELS], v[BLOBFIT_MAX_PIXELS];
	float edge[BLOBFIT_TABLE + 2], phi[BLOBFIT_TABLE + 2];
};

/* Fills the tables and sets n = 0. */
void blobfit_pixels_init(struct blobfit_pixels *px);

enum blobfit_model {
	BLOBFIT_DISC = 1,
	BLOBFIT_CUT = 2,  /* disc behind a straight occluder edge */
	BLOBFIT_PAIR = 3, /* two discs */
};

/* Parameters, seed in and result out. Unused fields of a model are
 * ignored (cut: theta/rho; pair: x2, y2, amp2, overlap). */
struct blobfit_state {
	double x, y, amp;     /* disc centre (px) and amplitude (DN above bg) */
	double radius, blur;  /* px */
	double bg;            /* DN */
	double theta, rho;    /* cut: the visible side is where
	                       * rho - ((px-x) cos theta + (py-y) sin theta) > 0 */
	double x2, y2, amp2;  /* pair: the second disc */
	double overlap;       /* pair: the overlap law k (seed 0.5) */
};

struct blobfit_result {
	struct blobfit_state s;
	double rss;        /* residual sum of squares, DN^2 */
	double rms;        /* sqrt(rss / (n - parameters)), DN */
	double cov[3];     /* centre covariance xx, xy, yy (px^2), rms^2 (J^T J)^-1 */
	double cov2[3];    /* pair: the second centre's */
	int n, params, iters;
};

/* Fits model to px from seed: max_iter (1..30) Levenberg-Marquardt
 * iterations, or, with max_iter -1..-30, that many plain Gauss-Newton steps
 * without cost checks (for close seeds; rss and rms are then those before
 * the last step, the covariance is taken there too). Returns 0,
 * -EINVAL (bad model, too few pixels for the parameters) or -EDOM (the fit
 * failed: singular, non-finite, radius/blur/amplitude out of range, or not
 * converged). out is written only on success. */
int blobfit_run(const struct blobfit_pixels *px, enum blobfit_model model,
		const struct blobfit_state *seed, int max_iter, struct blobfit_result *out);

/* The model's value at (x, y) for state s (for tests and residual maps);
 * px supplies the tables. */
double blobfit_eval(const struct blobfit_pixels *px, enum blobfit_model model,
		    const struct blobfit_state *s, double x, double y);

#ifdef __cplusplus
}
#endif
#endif
