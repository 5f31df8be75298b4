/* blob.h - bright-spot (marker) extraction from 8-bit IR frames.
 *
 * Single-pass run-length connected components with 8-connectivity. Each lit
 * pixel (value > threshold, not hidden by the background mask) joins a run;
 * runs touching runs of the previous row are merged with union-find, and
 * their moment sums are merged at the same time, so the frame is read once.
 * Stripe input from TrackIR-family cameras (line, x start, x end, intensity
 * sums) enters the same merge code, without the pixel scan.
 *
 * Pure: no I/O, no allocation after blob_extractor_create().
 */
#ifndef DOPPEL_VISION_BLOB_H
#define DOPPEL_VISION_BLOB_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum blob_flag {
	BLOB_MERGED = 1u << 0, /* a fork, a join or roundness < 0.65: probably two touching markers */
	BLOB_EDGE = 1u << 1,   /* touches the frame border: centroid may be cut */
	BLOB_SATURATED = 1u << 2, /* has a 255 pixel */
	BLOB_FIT = 1u << 3,     /* x, y come from a model fit (fit_rms, cov, radius valid) */
	BLOB_PARTIAL = 1u << 4, /* cut by the frame edge or an occluder: x, y are the
	                         * fitted centre of the whole disc from its visible
	                         * part (BLOB_FIT) or, without a fit, a biased centroid */
	BLOB_SPLIT = 1u << 5,   /* one of two markers found in one merged blob */
	BLOB_CONCAVE = 1u << 6, /* a fork or a join: the outline is not convex (two
	                         * markers, not one cut marker) */
};

struct blob {
	double x, y;       /* centroid weighted by (pixel - threshold), pixels */
	double weight;     /* sum of (pixel - threshold) */
	uint32_t area;     /* lit pixels */
	uint16_t x0, y0, x1, y1; /* bounding box, inclusive */
	float roundness;   /* sqrt(minor/major) of the second moments; 1 = disc */
	float aspect;      /* bounding box width / height */
	uint8_t peak;      /* brightest pixel */
	uint8_t flags;     /* enum blob_flag */
	/* Model fit (BLOB_FIT; zero otherwise): disc radius (px), residual RMS
	 * (DN) and the centre's covariance xx, xy, yy (px^2). */
	float radius;
	float fit_rms;
	float cov[3];
};

struct blob_params {
	uint8_t threshold;    /* lit means value > threshold */
	uint32_t min_area;    /* pixels; smaller blobs are rejected */
	uint32_t max_area;    /* pixels; larger blobs are rejected */
	float min_roundness;  /* 0..1; less round blobs are rejected */
	uint32_t max_blobs;   /* keep at most this many (the heaviest) */
	uint32_t max_runs;    /* working capacity: runs per frame */
	/* Window refinement of the centroids (pixel input only; on by
	 * default, grow 1): 0 keeps the (pixel - threshold) centroid; N > 0
	 * recomputes x, y over
	 * the blob's box grown by N pixels with weights (pixel - background),
	 * which removes the bias the threshold causes at the disc edge of
	 * small, dim, sharp markers. Merged and edge blobs keep their
	 * threshold centroid. */
	int refine_grow;
	int background;       /* DN for the refinement; -1 = estimate per frame */
	/* Model-fit centroids (pixel input only; default 1): each blob's window
	 * (box grown by fit_grow, clipped to the frame, hidden, saturated and
	 * other blobs' pixels left out) is fitted with the disc model of
	 * blobfit.h, seeded by the window centroid. Blobs that are not round
	 * (roundness < 0.85), flagged merged, or badly fitted by one disc are
	 * also fitted as a disc cut by a straight occluder edge and as two
	 * discs; the model with the best BIC wins: a cut disc gives the whole
	 * disc's centre (BLOB_PARTIAL), two discs give two blobs (BLOB_SPLIT).
	 * A fit that fails or moves the centre implausibly far keeps the
	 * window centroid (the fast path). Blobs cut by the frame edge are
	 * fitted on their visible pixels and flagged BLOB_PARTIAL. */
	int fit;
	int fit_grow;         /* px (default 1) */
	/* Significance filter (default 10; 0 = off): a blob whose summed
	 * (pixel - background) is below min_snr * noise * sqrt(area), the
	 * noise estimated per frame, is noise and dropped (counted rejected). */
	float min_snr;
};

/* Defaults: threshold 32, area 1..4000, roundness >= 0.3, 256 blobs,
 * 32768 runs, refinement over the box grown by 1 pixel with the background
 * estimated per frame (background -1), model fit on (fit 1, fit_grow 1),
 * min_snr 10. */
void blob_params_default(struct blob_params *p);

/* A stripe: one run of lit pixels on one line, as a camera reports it.
 * x1 is exclusive. weight is the sum of (pixel - threshold) over the run and
 * weight_x the sum of (pixel - threshold) * x; if weight is 0 the run counts
 * as uniform (weight 1 per pixel); if only weight_x is 0 the run's weight
 * sits at its middle. */
struct blob_stripe {
	uint16_t y, x0, x1;
	uint8_t peak;
	uint32_t weight;
	uint64_t weight_x;
};

/* Per-frame counters of the last extraction. */
struct blob_stats {
	uint32_t runs;       /* runs (or stripes) merged */
	uint32_t components; /* connected components found */
	uint32_t rejected;   /* dropped by the area/roundness filters */
	uint32_t dropped;    /* dropped by max_blobs or the output capacity */
};

/* Background mask: pixels that showed light in empty frames (stray IR,
 * reflections, lamps) are hidden from extraction. */
struct blob_mask;

/* Creates an all-visible mask for width x height frames. 0, -EINVAL (bad
 * size) or -ENOMEM. *out is owned by the caller: blob_mask_destroy(). */
int blob_mask_create(struct blob_mask **out, int width, int height);
void blob_mask_destroy(struct blob_mask *m);
/* Adds one empty frame: hides every pixel with value + margin > threshold. */
int blob_mask_learn(struct blob_mask *m, const uint8_t *img, size_t stride,
		    uint8_t threshold, uint8_t margin);
/* Grows the hidden area by grow pixels (square neighbourhood). Call once
 * after the last blob_mask_learn(). 0 or -ENOMEM. */
int blob_mask_finish(struct blob_mask *m, int grow);
/* Hidden pixel count (for logs and tests). */
uint32_t blob_mask_hidden(const struct blob_mask *m);
/* 1 if pixel (x, y) is hidden. */
int blob_mask_is_hidden(const struct blob_mask *m, int x, int y);

struct blob_extractor;

/* Creates an extractor for frames up to width x height. The parameters are
 * copied. 0, -EINVAL (bad size/params) or -ENOMEM. */
int blob_extractor_create(struct blob_extractor **out, const struct blob_params *p,
			  int width, int height);
void blob_extractor_destroy(struct blob_extractor *ex);

/* Extracts blobs from img (width x height as created, row stride in
 * bytes). mask may be NULL; otherwise it must be of the same size. Writes at
 * most cap blobs to out, ordered by first row. Returns the number written,
 * -EINVAL for a size mismatch, or -ENOBUFS if the frame had more than
 * max_runs runs (a flooded frame; nothing is written). */
int blob_extract(struct blob_extractor *ex, const uint8_t *img, size_t stride,
		 const struct blob_mask *mask, struct blob *out, size_t cap);

/* Changes the threshold of later extractions (1..254). 0 or -EINVAL. */
int blob_extractor_set_threshold(struct blob_extractor *ex, int threshold);

/* Same, from stripes sorted by y then x0 (as cameras send them). Returns the
 * blob count, -EINVAL if a stripe is outside the frame, empty, overlapping or
 * out of order, or -ENOBUFS if there are more than max_runs stripes. */
int blob_extract_stripes(struct blob_extractor *ex, const struct blob_stripe *s, size_t n,
			 struct blob *out, size_t cap);

/* Background level of a frame: the median of a sparse sample of its
 * pixels (most of an IR frame is background). */
int blob_background_level(const uint8_t *img, int width, int height, size_t stride);
/* The same sample's median (*level, DN) and noise (*sigma, DN: 1.4826 x the
 * median absolute deviation, at least 0.29: the quantisation). */
void blob_background_stats(const uint8_t *img, int width, int height, size_t stride, int *level,
			   double *sigma);

/* Counters of the last call. */
const struct blob_stats *blob_extractor_stats(const struct blob_extractor *ex);

#ifdef __cplusplus
}
#endif
#endif
