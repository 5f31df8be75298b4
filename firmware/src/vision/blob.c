/* blob.c - single-pass run-length connected components (see blob.h). */
#include "vision/blob.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__SSE2__) && !defined(BLOB_PORTABLE)
#include <emmintrin.h>
#endif

#include "vision/blobfit.h"

/* Below this roundness a blob is flagged BLOB_MERGED. */
#define BLOB_MERGED_ROUNDNESS 0.65

struct blob_mask {
	int width, height;
	uint8_t *allow; /* 0xFF visible, 0x00 hidden: ANDed into the pixels */
};

/* Moment sums of one component. Integer sums are exact, so the stripe path
 * and the pixel path give bit-identical centroids. */
struct comp {
	int64_t w, wx, wy;       /* intensity weights */
	int64_t n, sx, sy, sxx, syy, sxy; /* binary moments (shape) */
	uint16_t x0, y0, x1, y1;
	uint16_t last_y;         /* last row that added a run */
	uint8_t peak, flags;
};

struct run {
	uint16_t x0, x1; /* x1 exclusive */
	uint32_t label;
};

struct blob_extractor {
	struct blob_params p;
	int width, height;
	uint32_t *parent;  /* union-find over component labels */
	struct comp *comp;
	struct run *rows[2]; /* runs of the previous and the current row */
	struct blob *tmp;    /* blobs passing the filters, before the cap */
	struct blobfit_pixels fitpx; /* one blob's fit window */
	double blur_seed;            /* running mean of the fitted blur (px) */
	uint32_t ncomp;
	struct blob_stats stats;
};

void blob_params_default(struct blob_params *p)
{
	p->threshold = 32;
	p->min_area = 1;
	p->max_area = 4000;
	p->min_roundness = 0.3f;
	p->max_blobs = 256;
	p->max_runs = 32768;
	p->refine_grow = 1;
	p->background = -1;
	p->fit = 1;
	p->fit_grow = 1;
	p->min_snr = 10.0f;
}

int blob_mask_create(struct blob_mask **out, int width, int height)
{
	struct blob_mask *m;

	if (width <= 0 || height <= 0 || width > 65535 || height > 65535)
		return -EINVAL;
	m = calloc(1, sizeof(*m));
	if (!m)
		return -ENOMEM;
	m->allow = malloc((size_t)width * height);
	if (!m->allow) {
		free(m);
		return -ENOMEM;
	}
	memset(m->allow, 0xFF, (size_t)width * height);
	m->width = width;
	m->height = height;
	*out = m;
	return 0;
}

void blob_mask_destroy(struct blob_mask *m)
{
	if (!m)
		return;
	free(m->allow);
	free(m);
}

int blob_mask_learn(struct blob_mask *m, const uint8_t *img, size_t stride,
		    uint8_t threshold, uint8_t margin)
{
	int lim = (int)threshold - (int)margin;

	for (int y = 0; y < m->height; y++) {
		const uint8_t *row = img + (size_t)y * stride;
		uint8_t *a = m->allow + (size_t)y * m->width;
		for (int x = 0; x < m->width; x++)
			if ((int)row[x] > lim)
				a[x] = 0;
	}
	return 0;
}

int blob_mask_finish(struct blob_mask *m, int grow)
{
	size_t n = (size_t)m->width * m->height;
	uint8_t *tmp;

	if (grow <= 0)
		return 0;
	tmp = malloc(n);
	if (!tmp)
		return -ENOMEM;
	/* Separable min filter (hidden = 0 spreads): rows, then columns. */
	for (int y = 0; y < m->height; y++) {
		const uint8_t *a = m->allow + (size_t)y * m->width;
		uint8_t *t = tmp + (size_t)y * m->width;
		for (int x = 0; x < m->width; x++) {
			uint8_t v = 0xFF;
			int lo = x - grow < 0 ? 0 : x - grow;
			int hi = x + grow >= m->width ? m->width - 1 : x + grow;
			for (int k = lo; k <= hi; k++)
				v &= a[k];
			t[x] = v;
		}
	}
	for (int y = 0; y < m->height; y++) {
		int lo = y - grow < 0 ? 0 : y - grow;
		int hi = y + grow >= m->height ? m->height - 1 : y + grow;
		uint8_t *a = m->allow + (size_t)y * m->width;
		for (int x = 0; x < m->width; x++) {
			uint8_t v = 0xFF;
			for (int k = lo; k <= hi; k++)
				v &= tmp[(size_t)k * m->width + x];
			a[x] = v;
		}
	}
	free(tmp);
	return 0;
}

uint32_t blob_mask_hidden(const struct blob_mask *m)
{
	uint32_t c = 0;
	for (size_t i = 0; i < (size_t)m->width * m->height; i++)
		c += m->allow[i] == 0;
	return c;
}

int blob_mask_is_hidden(const struct blob_mask *m, int x, int y)
{
	if (x < 0 || y < 0 || x >= m->width || y >= m->height)
		return 0;
	return m->allow[(size_t)y * m->width + x] == 0;
}

int blob_extractor_create(struct blob_extractor **out, const struct blob_params *p,
			  int width, int height)
{
	struct blob_extractor *ex;
	size_t row_cap;

	if (width <= 0 || height <= 0 || width > 65535 || height > 65535)
		return -EINVAL;
	if (p->max_runs == 0 || p->min_area > p->max_area || p->min_roundness > 1.0f ||
	    p->refine_grow < 0 || p->refine_grow > 16 || p->background > 255 || p->fit < 0 ||
	    p->fit > 1 || p->fit_grow < 0 || p->fit_grow > 8 || !(p->min_snr >= 0.0f) ||
	    p->min_snr > 1000.0f)
		return -EINVAL;
	ex = calloc(1, sizeof(*ex));
	if (!ex)
		return -ENOMEM;
	ex->p = *p;
	blobfit_pixels_init(&ex->fitpx);
	ex->blur_seed = 0.6;
	ex->width = width;
	ex->height = height;
	row_cap = (size_t)width / 2 + 1; /* at most every other pixel starts a run */
	ex->parent = malloc(sizeof(*ex->parent) * p->max_runs);
	ex->comp = malloc(sizeof(*ex->comp) * p->max_runs);
	ex->rows[0] = malloc(sizeof(struct run) * row_cap);
	ex->rows[1] = malloc(sizeof(struct run) * row_cap);
	ex->tmp = malloc(sizeof(*ex->tmp) * p->max_runs);
	if (!ex->parent || !ex->comp || !ex->rows[0] || !ex->rows[1] || !ex->tmp) {
		blob_extractor_destroy(ex);
		return -ENOMEM;
	}
	*out = ex;
	return 0;
}

int blob_extractor_set_threshold(struct blob_extractor *ex, int threshold)
{
	if (threshold < 1 || threshold > 254)
		return -EINVAL;
	ex->p.threshold = (uint8_t)threshold;
	return 0;
}

void blob_extractor_destroy(struct blob_extractor *ex)
{
	if (!ex)
		return;
	free(ex->parent);
	free(ex->comp);
	free(ex->rows[0]);
	free(ex->rows[1]);
	free(ex->tmp);
	free(ex);
}

const struct blob_stats *blob_extractor_stats(const struct blob_extractor *ex)
{
	return &ex->stats;
}

static uint32_t uf_find(uint32_t *parent, uint32_t a)
{
	while (parent[a] != a) {
		parent[a] = parent[parent[a]]; /* path halving */
		a = parent[a];
	}
	return a;
}

/* Sum of k for k in [0, n]: exact in int64 for n < 65536. */
static int64_t s1(int64_t n) { return n * (n + 1) / 2; }
static int64_t s2(int64_t n) { return n * (n + 1) * (2 * n + 1) / 6; }

/* Fills c with one run's sums; x1 exclusive. */
static void comp_from_run(struct comp *c, int y, int x0, int x1, int64_t w, int64_t wx,
			  uint8_t peak)
{
	int64_t len = x1 - x0;

	c->w = w;
	c->wx = wx;
	c->wy = w * y;
	c->n = len;
	c->sx = s1(x1 - 1) - (x0 > 0 ? s1(x0 - 1) : 0);
	c->sxx = s2(x1 - 1) - (x0 > 0 ? s2(x0 - 1) : 0);
	c->sy = len * y;
	c->syy = len * y * y;
	c->sxy = c->sx * y;
	c->x0 = (uint16_t)x0;
	c->x1 = (uint16_t)(x1 - 1);
	c->y0 = c->y1 = (uint16_t)y;
	c->last_y = (uint16_t)y;
	c->peak = peak;
	c->flags = peak == 255 ? BLOB_SATURATED : 0;
}

/* Adds component b's sums into a. */
static void comp_add(struct comp *a, const struct comp *b)
{
	a->w += b->w;
	a->wx += b->wx;
	a->wy += b->wy;
	a->n += b->n;
	a->sx += b->sx;
	a->sy += b->sy;
	a->sxx += b->sxx;
	a->syy += b->syy;
	a->sxy += b->sxy;
	if (b->x0 < a->x0) a->x0 = b->x0;
	if (b->x1 > a->x1) a->x1 = b->x1;
	if (b->y0 < a->y0) a->y0 = b->y0;
	if (b->y1 > a->y1) a->y1 = b->y1;
	if (b->peak > a->peak) a->peak = b->peak;
	if (b->last_y > a->last_y) a->last_y = b->last_y;
	a->flags |= b->flags;
}

/* Per-frame state shared by the pixel and the stripe paths. */
struct merge {
	struct blob_extractor *ex;
	struct run *prev, *cur;
	size_t nprev, ncur;
	size_t j;      /* first previous-row run that may touch the next run */
	int y;
	int overflow;
};

static void merge_begin(struct merge *m, struct blob_extractor *ex)
{
	m->ex = ex;
	m->prev = ex->rows[0];
	m->cur = ex->rows[1];
	m->nprev = m->ncur = 0;
	m->j = 0;
	m->y = -2;
	m->overflow = 0;
	ex->ncomp = 0;
	memset(&ex->stats, 0, sizeof(ex->stats));
}

/* Moves to row y (y increases). Runs of a row more than one row back do not
 * touch row y. */
static void merge_row(struct merge *m, int y)
{
	if (y == m->y)
		return;
	if (y == m->y + 1) {
		struct run *t = m->prev;
		m->prev = m->cur;
		m->cur = t;
		m->nprev = m->ncur;
	} else {
		m->nprev = 0;
	}
	m->ncur = 0;
	m->j = 0;
	m->y = y;
}

/* Adds run [x0, x1) of the current row with its weight sums. Runs of one row
 * arrive left to right. */
static void merge_run(struct merge *m, int x0, int x1, int64_t w, int64_t wx, uint8_t peak)
{
	struct blob_extractor *ex = m->ex;
	uint32_t label, root = UINT32_MAX;
	struct comp run;

	if (m->overflow)
		return;
	if (ex->ncomp >= ex->p.max_runs) {
		m->overflow = 1;
		return;
	}
	ex->stats.runs++;
	comp_from_run(&run, m->y, x0, x1, w, wx, peak);
	/* Skip previous runs that end left of x0 - 1 (8-connectivity). */
	while (m->j < m->nprev && m->prev[m->j].x1 < x0)
		m->j++;
	for (size_t k = m->j; k < m->nprev && m->prev[k].x0 <= x1; k++) {
		uint32_t r = uf_find(ex->parent, m->prev[k].label);
		if (root == UINT32_MAX) {
			root = r;
			/* A second run of one component on one row: a fork. */
			if (ex->comp[r].last_y == m->y)
				ex->comp[r].flags |= BLOB_MERGED | BLOB_CONCAVE;
			comp_add(&ex->comp[r], &run);
		} else if (r != root) {
			/* Two components joined by this run: a U shape or two
			 * touching markers. Keep the older label as root. */
			uint32_t keep = r < root ? r : root, gone = r < root ? root : r;
			comp_add(&ex->comp[keep], &ex->comp[gone]);
			ex->comp[keep].flags |= BLOB_MERGED | BLOB_CONCAVE;
			ex->parent[gone] = keep;
			root = keep;
		}
	}
	if (root == UINT32_MAX) {
		label = ex->ncomp++;
		ex->parent[label] = label;
		ex->comp[label] = run;
		root = label;
	}
	m->cur[m->ncur].x0 = (uint16_t)x0;
	m->cur[m->ncur].x1 = (uint16_t)x1;
	m->cur[m->ncur].label = root;
	m->ncur++;
}

/* 1 if a ranks before b when capping: heavier first, then row order. */
static int blob_heavier(const struct blob *a, const struct blob *b)
{
	if (a->weight != b->weight)
		return a->weight > b->weight;
	if (a->y0 != b->y0)
		return a->y0 < b->y0;
	return a->x0 < b->x0;
}

static int blob_row_before(const struct blob *a, const struct blob *b)
{
	if (a->y0 != b->y0)
		return a->y0 < b->y0;
	return a->x0 < b->x0;
}

/* In-place heapsort (no allocation, unlike some qsort implementations):
 * afterwards b[0..n) is ordered so that before(b[i], b[i+1]). */
static void blob_sort(struct blob *b, size_t n, int (*before)(const struct blob *, const struct blob *))
{
	struct blob t;
	if (n < 2)
		return;
	/* Max-heap of "last in order" elements. */
	for (size_t start = n / 2; start-- > 0;) {
		size_t root = start;
		for (size_t child; (child = 2 * root + 1) < n; root = child) {
			if (child + 1 < n && before(&b[child], &b[child + 1]))
				child++;
			if (!before(&b[root], &b[child]))
				break;
			t = b[root];
			b[root] = b[child];
			b[child] = t;
		}
	}
	for (size_t end = n - 1; end > 0; end--) {
		size_t root = 0;
		t = b[0];
		b[0] = b[end];
		b[end] = t;
		for (size_t child; (child = 2 * root + 1) < end; root = child) {
			if (child + 1 < end && before(&b[child], &b[child + 1]))
				child++;
			if (!before(&b[root], &b[child]))
				break;
			t = b[root];
			b[root] = b[child];
			b[child] = t;
		}
	}
}

/* Turns the root components into blobs, filters and caps them. */
static int merge_end(struct merge *m, struct blob *out, size_t cap)
{
	struct blob_extractor *ex = m->ex;
	const struct blob_params *p = &ex->p;
	size_t n = 0, keep;

	if (m->overflow)
		return -ENOBUFS;
	for (uint32_t i = 0; i < ex->ncomp; i++) {
		const struct comp *c = &ex->comp[i];
		struct blob *b;
		double inv, mx, my, cxx, cyy, cxy, tr, det, disc, lmax, lmin;

		if (ex->parent[i] != i)
			continue;
		ex->stats.components++;
		inv = 1.0 / (double)c->n;
		mx = (double)c->sx * inv;
		my = (double)c->sy * inv;
		/* Each pixel is a unit square, not a point: +1/12 keeps a
		 * single pixel round. */
		cxx = (double)c->sxx * inv - mx * mx + 1.0 / 12.0;
		cyy = (double)c->syy * inv - my * my + 1.0 / 12.0;
		cxy = (double)c->sxy * inv - mx * my;
		tr = cxx + cyy;
		det = cxx * cyy - cxy * cxy;
		disc = sqrt(fmax(tr * tr / 4.0 - det, 0.0));
		lmax = tr / 2.0 + disc;
		lmin = tr / 2.0 - disc;
		if ((uint64_t)c->n < p->min_area || (uint64_t)c->n > p->max_area ||
		    sqrt(fmax(lmin, 0.0) / lmax) < p->min_roundness) {
			ex->stats.rejected++;
			continue;
		}
		b = &ex->tmp[n++];
		b->weight = (double)c->w;
		b->x = (double)c->wx / (double)c->w;
		b->y = (double)c->wy / (double)c->w;
		b->area = (uint32_t)c->n;
		b->x0 = c->x0;
		b->x1 = c->x1;
		b->y0 = c->y0;
		b->y1 = c->y1;
		b->roundness = (float)sqrt(fmax(lmin, 0.0) / lmax);
		b->aspect = (float)(c->x1 - c->x0 + 1) / (float)(c->y1 - c->y0 + 1);
		b->peak = c->peak;
		b->flags = c->flags;
		/* An elongated blob is two markers on one line of sight far
		 * more often than an oblique single marker. */
		if (b->roundness < BLOB_MERGED_ROUNDNESS)
			b->flags |= BLOB_MERGED;
		if (c->x0 == 0 || c->y0 == 0 || c->x1 == ex->width - 1 || c->y1 == ex->height - 1)
			b->flags |= BLOB_EDGE;
	}
	keep = n;
	if (keep > p->max_blobs)
		keep = p->max_blobs;
	if (keep > cap)
		keep = cap;
	if (keep < n) {
		/* Rare (a flooded frame): keep the heaviest, then restore row order. */
		blob_sort(ex->tmp, n, blob_heavier);
		blob_sort(ex->tmp, keep, blob_row_before);
		ex->stats.dropped = (uint32_t)(n - keep);
	}
	memcpy(out, ex->tmp, keep * sizeof(*out));
	return (int)keep;
}

/* Scans pixels [x, end) of one row for runs; in_run/run state carries over
 * between calls on the same row. */
struct scan {
	int in_run, x0;
	int64_t w, wx;
	uint8_t peak;
};

static inline void scan_pixels(struct merge *m, struct scan *s, const uint8_t *row,
			       const uint8_t *mrow, int x, int end, int thr)
{
	for (; x < end; x++) {
		int v = mrow ? (row[x] & mrow[x]) : row[x];
		if (v > thr) {
			int wv = v - thr;
			if (!s->in_run) {
				s->in_run = 1;
				s->x0 = x;
				s->w = 0;
				s->wx = 0;
				s->peak = 0;
			}
			s->w += wv;
			s->wx += (int64_t)wv * x;
			if (v > s->peak)
				s->peak = (uint8_t)v;
		} else if (s->in_run) {
			s->in_run = 0;
			merge_run(m, s->x0, x, s->w, s->wx, s->peak);
		}
	}
}

static int blob_extract_raw(struct blob_extractor *ex, const uint8_t *img, size_t stride,
			    const struct blob_mask *mask, struct blob *out, size_t cap);

int blob_background_level(const uint8_t *img, int width, int height, size_t stride)
{
	uint32_t hist[256] = { 0 }, n = 0, acc = 0;

	/* A coprime step spreads the sample over rows and columns. */
	for (int y = 0; y < height; y += 7)
		for (int x = (y * 13) % 11; x < width; x += 11) {
			hist[img[(size_t)y * stride + x]]++;
			n++;
		}
	for (int v = 0; v < 256; v++) {
		acc += hist[v];
		if (2 * acc >= n)
			return v;
	}
	return 0;
}

/* Window centroid with (pixel - background) weights; see blob_params.
 * Also its noise variance per axis (noise sigma on every window pixel)
 * in b->cov[0] and b->cov[2], which the model fit uses to weigh it. */
static void refine(const struct blob_extractor *ex, const uint8_t *img, size_t stride,
		   const struct blob_mask *mask, int bg, double sigma, struct blob *b)
{
	int g = ex->p.refine_grow;
	int x0 = b->x0 - g, y0 = b->y0 - g, x1 = b->x1 + g, y1 = b->y1 + g;
	int64_t w = 0, wx = 0, wy = 0;

	if (x0 < 0 || y0 < 0 || x1 >= ex->width || y1 >= ex->height)
		return;
	for (int y = y0; y <= y1; y++) {
		const uint8_t *row = img + (size_t)y * stride;
		const uint8_t *mrow = mask ? mask->allow + (size_t)y * ex->width : NULL;
		for (int x = x0; x <= x1; x++) {
			int v = (mrow ? (row[x] & mrow[x]) : row[x]) - bg;
			if (v > 0) {
				w += v;
				wx += (int64_t)v * x;
				wy += (int64_t)v * y;
			}
		}
	}
	if (w > 0) {
		double nx = x1 - x0 + 1, ny = y1 - y0 + 1, W = (double)w;
		double mx = 0.5 * (x0 + x1), my = 0.5 * (y0 + y1);
		b->x = (double)wx / W;
		b->y = (double)wy / W;
		/* Sum over the window of (x - cx)^2: a rectangle's spread
		 * plus its offset from the centroid. */
		b->cov[0] = (float)(sigma * sigma * nx * ny *
				    ((nx * nx - 1) / 12.0 + (mx - b->x) * (mx - b->x)) / (W * W));
		b->cov[2] = (float)(sigma * sigma * nx * ny *
				    ((ny * ny - 1) / 12.0 + (my - b->y) * (my - b->y)) / (W * W));
	}
}

void blob_background_stats(const uint8_t *img, int width, int height, size_t stride, int *level,
			   double *sigma)
{
	uint32_t hist[256] = { 0 }, n = 0, acc = 0;
	int med = 0, mad = 0;
	double lim, ss = 0.0, cnt = 0.0;

	for (int y = 0; y < height; y += 7)
		for (int x = (y * 13) % 11; x < width; x += 11) {
			hist[img[(size_t)y * stride + x]]++;
			n++;
		}
	for (med = 0; med < 256; med++) {
		acc += hist[med];
		if (2 * acc >= n)
			break;
	}
	if (med > 255)
		med = 255;
	acc = hist[med];
	for (mad = 0; 2 * acc < n && mad < 255;) {
		mad++;
		if (med - mad >= 0)
			acc += hist[med - mad];
		if (med + mad <= 255)
			acc += hist[med + mad];
	}
	/* Standard deviation of the sample within 4 robust sigmas. */
	lim = 4.0 * fmax(1.4826 * mad, 1.0);
	for (int v = 0; v < 256; v++)
		if (fabs((double)(v - med)) <= lim) {
			ss += (double)hist[v] * (v - med) * (v - med);
			cnt += hist[v];
		}
	*level = med;
	*sigma = fmax(cnt > 0 ? sqrt(ss / cnt) : 0.0, 0.29);
}

/* Per-frame context of the model fits. */
struct fitctx {
	const uint8_t *img;
	size_t stride;
	const struct blob_mask *mask;
	int bg;
	double sigma;
};

/* Gathers blob i's fit window into ex->fitpx: the box grown by fit_grow and
 * clipped to the frame, without hidden or saturated pixels and without the
 * boxes (grown by 1) of the other blobs. Also the window's weighted
 * moments (for the seeds of the cut and pair models). 0 or -1 (too big). */
static int fit_gather(struct blob_extractor *ex, const struct fitctx *c, const struct blob *bl,
		      int n, int i, double mom[5])
{
	const struct blob *b = &bl[i];
	struct blobfit_pixels *px = &ex->fitpx;
	int g = ex->p.fit_grow;
	int x0 = b->x0 - g, y0 = b->y0 - g, x1 = b->x1 + g, y1 = b->y1 + g;
	int near[16], nnear = 0;
	double w = 0, wx = 0, wy = 0, wxx = 0, wyy = 0, wxy = 0;

	if (x0 < 0) x0 = 0;
	if (y0 < 0) y0 = 0;
	if (x1 > ex->width - 1) x1 = ex->width - 1;
	if (y1 > ex->height - 1) y1 = ex->height - 1;
	if ((x1 - x0 + 1) * (y1 - y0 + 1) > BLOBFIT_MAX_PIXELS)
		return -1;
	for (int k = 0; k < n && nnear < 16; k++)
		if (k != i && bl[k].x1 + 1 >= x0 && bl[k].x0 - 1 <= x1 && bl[k].y1 + 1 >= y0 &&
		    bl[k].y0 - 1 <= y1)
			near[nnear++] = k;
	px->n = 0;
	for (int y = y0; y <= y1; y++) {
		const uint8_t *row = c->img + (size_t)y * c->stride;
		for (int x = x0; x <= x1; x++) {
			int v = row[x], skip = v == 255;
			if (c->mask && !c->mask->allow[(size_t)y * ex->width + x])
				skip = 1;
			for (int k = 0; k < nnear && !skip; k++) {
				const struct blob *o = &bl[near[k]];
				skip = x >= o->x0 - 1 && x <= o->x1 + 1 && y >= o->y0 - 1 && y <= o->y1 + 1;
			}
			if (skip)
				continue;
			px->x[px->n] = (float)x;
			px->y[px->n] = (float)y;
			px->v[px->n] = (float)v;
			px->n++;
			if (v > c->bg) {
				double q = v - c->bg;
				w += q;
				wx += q * x;
				wy += q * y;
				wxx += q * x * x;
				wyy += q * y * y;
				wxy += q * x * y;
			}
		}
	}
	if (w <= 0)
		return -1;
	mom[0] = wx / w;
	mom[1] = wy / w;
	mom[2] = wxx / w - mom[0] * mom[0];
	mom[3] = wxy / w - mom[0] * mom[1];
	mom[4] = wyy / w - mom[1] * mom[1];
	return 0;
}

static double bic(const struct blobfit_result *r)
{
	return r->n * log(fmax(r->rss, 1e-9) / r->n) + r->params * log((double)r->n);
}

/* 1 if (x, y) lies within the blob's box grown by g. */
static int in_box(const struct blob *b, double x, double y, double g)
{
	return x >= b->x0 - g && x <= b->x1 + g && y >= b->y0 - g && y <= b->y1 + g;
}

static void take_fit(struct blob *b, const struct blobfit_result *r, const double *cov, double x,
		     double y, uint8_t flags)
{
	b->x = x;
	b->y = y;
	b->radius = (float)r->s.radius;
	b->fit_rms = (float)r->rms;
	for (int k = 0; k < 3; k++)
		b->cov[k] = (float)cov[k];
	b->flags = (uint8_t)((b->flags & ~BLOB_MERGED) | BLOB_FIT | flags);
}

/* Fits blob i (see blob_params.fit). May append one blob (a split pair) at
 * out[*n] if *n < cap. */
static void fit_blob(struct blob_extractor *ex, const struct fitctx *c, struct blob *out, int *n,
		     size_t cap, int i)
{
	struct blob *b = &out[i];
	struct blobfit_state seed;
	struct blobfit_result r1, best;
	enum blobfit_model bm = 0;
	double mom[5], lim, best_bic = DBL_MAX;
	int edge = (b->flags & BLOB_EDGE) != 0, ok1, suspicious;

	if (fit_gather(ex, c, out, *n, i, mom))
		return;
	memset(&r1, 0, sizeof(r1));
	memset(&best, 0, sizeof(best));
	memset(&seed, 0, sizeof(seed));
	seed.x = b->x;
	seed.y = b->y;
	seed.amp = fmax((double)b->peak - c->bg, 4.0);
	seed.blur = ex->blur_seed;
	seed.bg = c->bg;
	{
		/* The lit area ends where the edge falls to the threshold:
		 * at R + blur * u_t with E(u_t) = (threshold - bg) / amp. */
		double level = ((int)ex->p.threshold - c->bg) / seed.amp;
		int lo = 0, hi = BLOBFIT_TABLE + 1;
		while (hi - lo > 1) {
			int mid = (lo + hi) / 2;
			if (ex->fitpx.edge[mid] > level)
				lo = mid;
			else
				hi = mid;
		}
		seed.radius = fmax(sqrt(b->area / 3.14159265358979) -
					   seed.blur * (-6.0 + 12.0 * lo / BLOBFIT_TABLE),
				   0.6);
	}
	/* A full blob's window centroid is close: two Gauss-Newton steps;
	 * a cut one's is not: Levenberg-Marquardt. */
	ok1 = blobfit_run(&ex->fitpx, BLOBFIT_DISC, &seed, edge ? 10 : -2, &r1) == 0;
	if (ok1) {
		lim = edge ? fmax(1.0, 1.5 * r1.s.radius) : 1.0;
		ok1 = hypot(r1.s.x - seed.x, r1.s.y - seed.y) <= lim && in_box(b, r1.s.x, r1.s.y, 2.0) &&
		      r1.s.radius <= (double)(b->x1 - b->x0 + b->y1 - b->y0 + 4);
	}
	if (ok1) {
		best = r1;
		bm = BLOBFIT_DISC;
		best_bic = bic(&r1);
		ex->blur_seed = fmin(fmax(0.8 * ex->blur_seed + 0.2 * r1.s.blur, 0.3), 2.0);
	}
	/* Only a blob that one disc does not explain may be cut or two: not
	 * round (small single discs measure 0.8-0.9 from their pixels
	 * alone), or fitted badly (residual well above the noise). */
	suspicious = (b->flags & BLOB_MERGED) || b->roundness < 0.75f || !ok1 ||
		     r1.rms > 2.0 * c->sigma + 0.04 * r1.s.amp;
	if (suspicious && b->area >= 4) {
		double tr = mom[2] + mom[4], det = mom[2] * mom[4] - mom[3] * mom[3];
		double disc = sqrt(fmax(tr * tr / 4 - det, 0)), lmax = tr / 2 + disc,
		       lmin = tr / 2 - disc;
		double ang = 0.5 * atan2(2 * mom[3], mom[2] - mom[4]); /* major axis */
		double ux = cos(ang), uy = sin(ang);
		struct blobfit_result r;
		const struct blobfit_pixels *px = &ex->fitpx;
		double m3 = 0, w = 0, skew;
		int cut_side;
		/* Skewness across the major axis: about 0 for two discs side by
		 * side, clearly negative towards the occluded side of a cut
		 * disc (its arc tapers, its cut is abrupt). */
		for (int k = 0; k < px->n; k++) {
			double q = px->v[k] - c->bg, t;
			if (q <= 0)
				continue;
			t = -(px->x[k] - mom[0]) * uy + (px->y[k] - mom[1]) * ux;
			m3 += q * t * t * t;
			w += q;
		}
		skew = w > 0 && lmin > 0 ? m3 / w / (lmin * sqrt(lmin)) : 0.0;
		cut_side = skew < 0 ? 1 : -1;
		/* The pair first; then, unless the pair fits to the noise or
		 * the outline is concave, the cut seeded on the side the skew
		 * points to, and on the other if that fails. */
		for (int pass = 0; pass < 3; pass++) {
			/* A pair that fits to the noise needs no cut model. */
			if (pass == 1 && bm == BLOBFIT_PAIR &&
			    best.rms <= 1.3 * c->sigma + 0.01 * fmax(best.s.amp, best.s.amp2))
				break;
			if (pass > 0 && !(b->flags & BLOB_CONCAVE)) {
				/* A disc cut by a straight edge, the occluded side
				 * along the minor axis. */
				struct blobfit_state s = seed;
				int side = pass == 2 ? -cut_side : cut_side;
				double nx = -uy * side, ny = ux * side;
				double R0 = fmax(2.0 * sqrt(fmax(lmax - 0.3, 0.1)), 0.8);
				if (pass == 2 && bm == BLOBFIT_CUT)
					continue;
				s.x = mom[0] + 0.2 * R0 * nx;
				s.y = mom[1] + 0.2 * R0 * ny;
				s.radius = R0;
				s.theta = atan2(ny, nx);
				s.rho = 0.25 * R0;
				if (blobfit_run(px, BLOBFIT_CUT, &s, 12, &r) == 0 &&
				    r.s.rho > -r.s.radius && r.s.rho < r.s.radius - 0.2 &&
				    in_box(b, r.s.x, r.s.y, r.s.radius) &&
				    hypot(r.s.x - mom[0], r.s.y - mom[1]) <= r.s.radius &&
				    r.rms <= 2.0 * c->sigma + 0.03 * r.s.amp && bic(&r) < best_bic) {
					best = r;
					bm = BLOBFIT_CUT;
					best_bic = bic(&r);
				}
			} else if (pass == 0 && (size_t)*n < cap) {
				/* Two discs along the major axis. Two discs much
				 * closer than their radius are one disc whose
				 * pixels the single-disc model fits imperfectly; a
				 * real pair also explains most of the single
				 * disc's residual. */
				struct blobfit_state s = seed;
				double a = sqrt(fmax(lmax - lmin, 0.05));
				s.x = mom[0] + a * ux;
				s.y = mom[1] + a * uy;
				s.x2 = mom[0] - a * ux;
				s.y2 = mom[1] - a * uy;
				s.amp2 = s.amp;
				s.overlap = 0.5;
				s.radius = fmax(2.0 * sqrt(fmax(lmin - 0.3, 0.1)), 0.7);
				if (blobfit_run(px, BLOBFIT_PAIR, &s, 12, &r) == 0 &&
				    hypot(r.s.x - r.s.x2, r.s.y - r.s.y2) >= fmax(1.0, 0.75 * r.s.radius) &&
				    in_box(b, r.s.x, r.s.y, 1.0) && in_box(b, r.s.x2, r.s.y2, 1.0) &&
				    r.s.amp2 > 0.25 * r.s.amp && r.s.amp > 0.25 * r.s.amp2 &&
				    (!ok1 || r.rss < 0.5 * r1.rss) && bic(&r) < best_bic - 10.0 &&
				    r.rms <= 2.0 * c->sigma + 0.03 * fmax(r.s.amp, r.s.amp2)) {
					best = r;
					bm = BLOBFIT_PAIR;
					best_bic = bic(&r);
				}
			}
		}
	}
	/* One disc fits badly and nothing else fits better: a shape the
	 * models do not know (cut twice, a bar narrower than the disc, three
	 * markers). Keep the centroid, flagged as unreliable. */
	if (bm == BLOBFIT_DISC && best.rms > 2.0 * c->sigma + 0.06 * best.s.amp)
		bm = 0, edge = 1;
	switch (bm) {
	case BLOBFIT_DISC:
		if (b->cov[0] > 0 && b->cov[2] > 0) {
			/* A full window centroid too: inverse-variance mean of
			 * the two, the fit's variance inflated by its misfit
			 * (rms above the noise), so sharp clean discs, which
			 * the edge model fits less well than their centroid
			 * does, lean on the centroid. */
			double infl = fmax(best.rms * best.rms / (c->sigma * c->sigma), 1.0);
			double vf = (best.cov[0] + best.cov[2]) * infl, vc = b->cov[0] + b->cov[2];
			double wf = vc / (vf + vc), cov[3];
			for (int k = 0; k < 3; k++)
				cov[k] = best.cov[k] * infl * wf;
			take_fit(b, &best, cov, wf * best.s.x + (1 - wf) * b->x,
				 wf * best.s.y + (1 - wf) * b->y, 0);
		} else {
			take_fit(b, &best, best.cov, best.s.x, best.s.y, edge ? BLOB_PARTIAL : 0);
		}
		break;
	case BLOBFIT_CUT:
		take_fit(b, &best, best.cov, best.s.x, best.s.y, BLOB_PARTIAL);
		break;
	case BLOBFIT_PAIR:
		out[*n] = *b;
		take_fit(b, &best, best.cov, best.s.x, best.s.y, BLOB_SPLIT);
		take_fit(&out[*n], &best, best.cov2, best.s.x2, best.s.y2, BLOB_SPLIT);
		out[*n].weight = b->weight * best.s.amp2 / (best.s.amp + best.s.amp2);
		b->weight -= out[*n].weight;
		(*n)++;
		break;
	default:
		if (edge)
			b->flags |= BLOB_PARTIAL;
		b->cov[0] = b->cov[1] = b->cov[2] = 0.0f;
		break;
	}
}

int blob_extract(struct blob_extractor *ex, const uint8_t *img, size_t stride,
		 const struct blob_mask *mask, struct blob *out, size_t cap)
{
	int n, bg = 0, k = 0;
	double sigma = 1.0;

	n = blob_extract_raw(ex, img, stride, mask, out, cap);
	if (n <= 0 || (ex->p.refine_grow == 0 && !ex->p.fit && ex->p.min_snr <= 0))
		return n;
	blob_background_stats(img, ex->width, ex->height, stride, &bg, &sigma);
	if (ex->p.background >= 0)
		bg = ex->p.background;
	if (ex->p.min_snr > 0) {
		/* Sum of (pixel - background) = weight + area * (thr - bg). */
		for (int i = 0; i < n; i++) {
			double sum = out[i].weight + (double)out[i].area * ((int)ex->p.threshold - bg);
			if (sum < ex->p.min_snr * sigma * sqrt((double)out[i].area)) {
				ex->stats.rejected++;
				continue;
			}
			out[k++] = out[i];
		}
		n = k;
	}
	for (int i = 0; i < n; i++) {
		out[i].radius = 0.0f;
		out[i].fit_rms = 0.0f;
		out[i].cov[0] = out[i].cov[1] = out[i].cov[2] = 0.0f;
		if (ex->p.refine_grow > 0 && !(out[i].flags & (BLOB_MERGED | BLOB_EDGE)))
			refine(ex, img, stride, mask, bg, sigma, &out[i]);
	}
	if (ex->p.fit) {
		struct fitctx c = { img, stride, mask, bg, sigma };
		int n0 = n;
		for (int i = 0; i < n0; i++)
			fit_blob(ex, &c, out, &n, cap, i);
		if (n > n0)
			blob_sort(out, (size_t)n, blob_row_before);
	}
	return n;
}

static int blob_extract_raw(struct blob_extractor *ex, const uint8_t *img, size_t stride,
			    const struct blob_mask *mask, struct blob *out, size_t cap)
{
	struct merge m;
	int thr = ex->p.threshold;
	int w = ex->width;

	if (mask && (mask->width != ex->width || mask->height != ex->height))
		return -EINVAL;
	if (stride < (size_t)ex->width)
		return -EINVAL;
	merge_begin(&m, ex);
	for (int y = 0; y < ex->height; y++) {
		const uint8_t *row = img + (size_t)y * stride;
		const uint8_t *mrow = mask ? mask->allow + (size_t)y * w : NULL;
		struct scan s = { 0 };
		int x = 0;

		merge_row(&m, y);
#if defined(__SSE2__) && !defined(BLOB_PORTABLE)
		if (thr < 255) {
			/* v > thr  <=>  max(v, thr+1) == v. Skip dark 16-pixel
			 * blocks; most of an IR frame is dark. */
			const __m128i tv = _mm_set1_epi8((char)(thr + 1));
			/* Without a mask, 64 pixels per test where possible:
			 * one movemask for four loads keeps the dark path near
			 * the memory-bandwidth floor. */
			while (x + 16 <= w) {
				__m128i v;
				if (!mrow && x + 64 <= w) {
					const uint8_t *q = row + x;
					__m128i mx = _mm_max_epu8(
						_mm_max_epu8(_mm_loadu_si128((const __m128i *)q),
							     _mm_loadu_si128((const __m128i *)(q + 16))),
						_mm_max_epu8(_mm_loadu_si128((const __m128i *)(q + 32)),
							     _mm_loadu_si128((const __m128i *)(q + 48))));
					if (_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(mx, tv), mx)) == 0) {
						if (s.in_run) {
							s.in_run = 0;
							merge_run(&m, s.x0, x, s.w, s.wx, s.peak);
						}
						x += 64;
						continue;
					}
				}
				v = _mm_loadu_si128((const __m128i *)(row + x));
				if (mrow)
					v = _mm_and_si128(v, _mm_loadu_si128((const __m128i *)(mrow + x)));
				if (_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(v, tv), v)) == 0) {
					if (s.in_run) {
						s.in_run = 0;
						merge_run(&m, s.x0, x, s.w, s.wx, s.peak);
					}
				} else {
					scan_pixels(&m, &s, row, mrow, x, x + 16, thr);
				}
				x += 16;
			}
		}
#else
		/* Portable: skip dark 8-pixel words. A byte is > thr iff its
		 * top bits survive adding (127 - thr) for thr < 128. */
		if (thr < 128 && !mrow) {
			const uint64_t ones = 0x0101010101010101ull;
			const uint64_t add = ones * (uint64_t)(127 - thr), hi = ones * 0x80;
			for (; x + 8 <= w; x += 8) {
				uint64_t v;
				memcpy(&v, row + x, 8);
				if ((((v & ~hi) + add) | v) & hi) {
					scan_pixels(&m, &s, row, mrow, x, x + 8, thr);
					continue;
				}
				if (s.in_run) {
					s.in_run = 0;
					merge_run(&m, s.x0, x, s.w, s.wx, s.peak);
				}
			}
		}
#endif
		scan_pixels(&m, &s, row, mrow, x, w, thr);
		if (s.in_run)
			merge_run(&m, s.x0, w, s.w, s.wx, s.peak);
		if (m.overflow)
			break;
	}
	return merge_end(&m, out, cap);
}

int blob_extract_stripes(struct blob_extractor *ex, const struct blob_stripe *s, size_t n,
			 struct blob *out, size_t cap)
{
	struct merge m;
	int last_y = -1, last_x1 = 0;

	if (n > ex->p.max_runs)
		return -ENOBUFS;
	merge_begin(&m, ex);
	for (size_t i = 0; i < n; i++) {
		const struct blob_stripe *st = &s[i];
		int64_t w, wx;

		if (st->y >= ex->height || st->x0 >= st->x1 || st->x1 > ex->width)
			return -EINVAL;
		if ((int)st->y < last_y || ((int)st->y == last_y && st->x0 <= last_x1))
			return -EINVAL; /* out of order, overlapping or touching */
		last_y = st->y;
		last_x1 = st->x1;
		merge_row(&m, st->y);
		if (st->weight == 0) {
			w = st->x1 - st->x0;
			wx = s1(st->x1 - 1) - (st->x0 > 0 ? s1(st->x0 - 1) : 0);
		} else {
			w = st->weight;
			wx = st->weight_x ? (int64_t)st->weight_x
					  : (int64_t)st->weight * (st->x0 + st->x1 - 1) / 2;
		}
		merge_run(&m, st->x0, st->x1, w, wx, st->peak);
	}
	return merge_end(&m, out, cap);
}
