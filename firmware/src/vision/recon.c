/* recon.c - epipolar matching, triangulation, conflict resolution. */
#include "vision/recon.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

struct cand {
	int8_t blob[RECON_MAX_CAMERAS]; /* -1 = no view; < 128 blobs per camera */
	double X[3];
	double rms;
	int nviews;
	int support; /* other cameras with a merged blob where the point projects */
	uint8_t flags;
};

struct recon {
	struct recon_params p;
	int ncams;
	struct camera cams[RECON_MAX_CAMERAS];
	double E[RECON_MAX_CAMERAS][RECON_MAX_CAMERAS][9]; /* x_j^T E x_i = 0 */
	double (*xn)[2];     /* undistorted blobs, ncams * max_blobs */
	uint8_t *ok;         /* undistortion converged */
	uint8_t *used;       /* blob taken by an accepted point */
	uint8_t *merged;     /* blob flagged BLOB_MERGED: support only */
	struct cand *cand;
	int *order;
	int ncand;
};

void recon_params_default(struct recon_params *p)
{
	p->epipolar_gate_px = 1.0;
	p->join_gate_px = 1.0;
	p->view_gate_px = 0.4;
	p->max_rms_px = 0.6;
	p->max_rms2_px = 0.15;
	p->volume_min[0] = -2.5;
	p->volume_min[1] = 0.02;
	p->volume_min[2] = -2.5;
	p->volume_max[0] = 2.5;
	p->volume_max[1] = 2.6;
	p->volume_max[2] = 2.5;
	p->max_blobs = 64;
	p->max_candidates = 2048;
}

/* Relative pose j <- i and E = [t]x R. */
static void essential(const struct camera *ci, const struct camera *cj, double E[9])
{
	double R[9], t[3];
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++) {
			double s = 0;
			for (int k = 0; k < 3; k++)
				s += cj->R[3 * a + k] * ci->R[3 * b + k]; /* Rj Ri^T */
			R[3 * a + b] = s;
		}
	for (int a = 0; a < 3; a++)
		t[a] = cj->t[a] - (R[3 * a] * ci->t[0] + R[3 * a + 1] * ci->t[1] + R[3 * a + 2] * ci->t[2]);
	for (int b = 0; b < 3; b++) {
		E[b] = -t[2] * R[3 + b] + t[1] * R[6 + b];
		E[3 + b] = t[2] * R[b] - t[0] * R[6 + b];
		E[6 + b] = -t[1] * R[b] + t[0] * R[3 + b];
	}
}

int recon_create(struct recon **out, const struct camera *cams, int ncams,
		 const struct recon_params *p)
{
	struct recon *r;
	size_t nb;

	if (ncams < 2 || ncams > RECON_MAX_CAMERAS || p->max_blobs < 1 || p->max_blobs > 127 ||
	    p->max_candidates < 1 || !(p->epipolar_gate_px > 0) || !(p->join_gate_px > 0))
		return -EINVAL;
	r = calloc(1, sizeof(*r));
	if (!r)
		return -ENOMEM;
	r->p = *p;
	r->ncams = ncams;
	memcpy(r->cams, cams, sizeof(*cams) * ncams);
	for (int i = 0; i < ncams; i++)
		for (int j = 0; j < ncams; j++)
			if (i != j)
				essential(&cams[i], &cams[j], r->E[i][j]);
	nb = (size_t)ncams * p->max_blobs;
	r->xn = malloc(sizeof(*r->xn) * nb);
	r->ok = malloc(nb);
	r->used = malloc(nb);
	r->merged = malloc(nb);
	r->cand = malloc(sizeof(*r->cand) * p->max_candidates);
	r->order = malloc(sizeof(*r->order) * p->max_candidates);
	if (!r->xn || !r->ok || !r->used || !r->merged || !r->cand || !r->order) {
		recon_destroy(r);
		return -ENOMEM;
	}
	*out = r;
	return 0;
}

void recon_destroy(struct recon *r)
{
	if (!r)
		return;
	free(r->xn);
	free(r->ok);
	free(r->used);
	free(r->merged);
	free(r->cand);
	free(r->order);
	free(r);
}

static int solve3(const double A[9], const double b[3], double x[3])
{
	double det = A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6]) +
		     A[2] * (A[3] * A[7] - A[4] * A[6]);
	double inv[9];
	if (!(fabs(det) > 1e-30))
		return -1;
	inv[0] = (A[4] * A[8] - A[5] * A[7]) / det;
	inv[1] = (A[2] * A[7] - A[1] * A[8]) / det;
	inv[2] = (A[1] * A[5] - A[2] * A[4]) / det;
	inv[3] = (A[5] * A[6] - A[3] * A[8]) / det;
	inv[4] = (A[0] * A[8] - A[2] * A[6]) / det;
	inv[5] = (A[2] * A[3] - A[0] * A[5]) / det;
	inv[6] = (A[3] * A[7] - A[4] * A[6]) / det;
	inv[7] = (A[1] * A[6] - A[0] * A[7]) / det;
	inv[8] = (A[0] * A[4] - A[1] * A[3]) / det;
	for (int i = 0; i < 3; i++)
		x[i] = inv[3 * i] * b[0] + inv[3 * i + 1] * b[1] + inv[3 * i + 2] * b[2];
	return 0;
}

/* Pixel residual of one view at X (undistorted pixels: normalized * f). */
static int view_residual(const struct camera *c, const double xn[2], const double X[3],
			 double res[2], double J[6])
{
	double Xc[3], iz, u, v;
	camera_to_cam(c, X, Xc);
	if (Xc[2] <= 1e-3)
		return -1;
	iz = 1.0 / Xc[2];
	u = Xc[0] * iz;
	v = Xc[1] * iz;
	res[0] = c->K[0] * (u - xn[0]);
	res[1] = c->K[4] * (v - xn[1]);
	if (J) {
		for (int k = 0; k < 3; k++) {
			J[k] = c->K[0] * iz * (c->R[k] - u * c->R[6 + k]);
			J[3 + k] = c->K[4] * iz * (c->R[3 + k] - v * c->R[6 + k]);
		}
	}
	return 0;
}

double recon_triangulate(const struct camera *const *cams, const double (*xn)[2], int n,
			 int iters, double X[3])
{
	double A[9] = { 0 }, b[3] = { 0 }, se = 0;

	if (n < 2)
		return -1;
	/* DLT with X = (x, y, z, 1): rows u*P3 - P1 and v*P3 - P2. */
	for (int k = 0; k < n; k++) {
		const struct camera *c = cams[k];
		for (int r = 0; r < 2; r++) {
			double row[4], m = xn[k][r];
			for (int j = 0; j < 3; j++)
				row[j] = m * c->R[6 + j] - c->R[3 * r + j];
			row[3] = m * c->t[2] - c->t[r];
			for (int i = 0; i < 3; i++) {
				for (int j = 0; j < 3; j++)
					A[3 * i + j] += row[i] * row[j];
				b[i] -= row[i] * row[3];
			}
		}
	}
	if (solve3(A, b, X))
		return -1;
	for (int it = 0; it < iters; it++) {
		double H[9] = { 0 }, g[3] = { 0 }, dx[3];
		for (int k = 0; k < n; k++) {
			double res[2], J[6];
			if (view_residual(cams[k], xn[k], X, res, J))
				return -1;
			for (int r = 0; r < 2; r++)
				for (int i = 0; i < 3; i++) {
					g[i] += J[3 * r + i] * res[r];
					for (int j = 0; j < 3; j++)
						H[3 * i + j] += J[3 * r + i] * J[3 * r + j];
				}
		}
		if (solve3(H, g, dx))
			return -1;
		for (int i = 0; i < 3; i++)
			X[i] -= dx[i];
		if (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2] < 1e-14)
			break;
	}
	for (int k = 0; k < n; k++) {
		double res[2];
		if (view_residual(cams[k], xn[k], X, res, NULL))
			return -1;
		se += res[0] * res[0] + res[1] * res[1];
	}
	return sqrt(se / n);
}

/* Refines a candidate on its views, dropping the worst view while one is
 * beyond the join gate and >= 2 stay. 0 if acceptable. */
static int cand_refine(struct recon *r, struct cand *c)
{
	for (;;) {
		const struct camera *cams[RECON_MAX_CAMERAS];
		double xn[RECON_MAX_CAMERAS][2], worst = -1;
		int cam_of[RECON_MAX_CAMERAS], n = 0, wk = -1;

		for (int k = 0; k < r->ncams; k++)
			if (c->blob[k] >= 0) {
				cams[n] = &r->cams[k];
				xn[n][0] = r->xn[k * r->p.max_blobs + c->blob[k]][0];
				xn[n][1] = r->xn[k * r->p.max_blobs + c->blob[k]][1];
				cam_of[n++] = k;
			}
		c->nviews = n;
		if (n < 2)
			return -1;
		c->rms = recon_triangulate(cams, (const double(*)[2])xn, n, 5, c->X);
		if (c->rms < 0)
			return -1;
		for (int v = 0; v < n; v++) {
			double res[2] = { 0, 0 }, e;
			view_residual(cams[v], xn[v], c->X, res, NULL);
			e = res[0] * res[0] + res[1] * res[1];
			if (e > worst) {
				worst = e;
				wk = cam_of[v];
			}
		}
		if (n == 2 && worst > r->p.join_gate_px * r->p.join_gate_px)
			return -1;
		if (n == 2 || worst <= r->p.view_gate_px * r->p.view_gate_px)
			break;
		c->blob[wk] = -1;
		c->flags |= RECON_SUBSET;
	}
	for (int i = 0; i < 3; i++)
		if (!(c->X[i] >= r->p.volume_min[i] && c->X[i] <= r->p.volume_max[i]))
			return -1;
	if (c->rms > (c->nviews == 2 ? r->p.max_rms2_px : r->p.max_rms_px))
		return -1;
	return 0;
}

/* Counts cameras without a view whose merged blob covers the projection. */
static void cand_support(struct recon *r, struct cand *c, const struct blob *const *blobs,
			 const int *nb)
{
	const int mb = r->p.max_blobs;
	c->support = 0;
	for (int k = 0; k < r->ncams; k++) {
		double uv[2];
		if (c->blob[k] >= 0 || camera_project(&r->cams[k], c->X, uv))
			continue;
		for (int m = 0; m < nb[k]; m++) {
			const struct blob *b = &blobs[k][m];
			if (r->merged[k * mb + m] && uv[0] > b->x0 - 1.0 && uv[0] < b->x1 + 1.0 &&
			    uv[1] > b->y0 - 1.0 && uv[1] < b->y1 + 1.0) {
				c->support++;
				break;
			}
		}
	}
}

static int cand_same(const struct cand *a, const struct cand *b, int ncams)
{
	for (int k = 0; k < ncams; k++)
		if (a->blob[k] != b->blob[k])
			return 0;
	return 1;
}

/* 1 if candidate ia ranks before ib: more views, then lower residual. */
static int cand_before(const struct recon *r, int ia, int ib)
{
	const struct cand *a = &r->cand[ia], *b = &r->cand[ib];
	if (a->nviews + a->support != b->nviews + b->support)
		return a->nviews + a->support > b->nviews + b->support;
	if (a->nviews != b->nviews)
		return a->nviews > b->nviews;
	if (a->rms != b->rms)
		return a->rms < b->rms;
	return ia < ib;
}

/* Insertion sort: candidates number tens, and C11 qsort has no context. */
static void cand_sort(struct recon *r)
{
	for (int i = 1; i < r->ncand; i++) {
		int v = r->order[i], j = i - 1;
		while (j >= 0 && cand_before(r, v, r->order[j])) {
			r->order[j + 1] = r->order[j];
			j--;
		}
		r->order[j + 1] = v;
	}
}

int recon_run(struct recon *r, const struct blob *const *blobs, const int *nblobs,
	      struct recon_point *out, size_t cap)
{
	const int mb = r->p.max_blobs;
	int nb[RECON_MAX_CAMERAS];
	size_t nout = 0;

	r->ncand = 0;
	for (int k = 0; k < r->ncams; k++) {
		nb[k] = nblobs[k] < mb ? nblobs[k] : mb;
		if (nb[k] < 0)
			nb[k] = 0;
		for (int i = 0; i < nb[k]; i++) {
			double uv[2] = { blobs[k][i].x, blobs[k][i].y };
			r->ok[k * mb + i] = camera_undistort(&r->cams[k], uv, r->xn[k * mb + i]) == 0;
			r->used[k * mb + i] = 0;
			/* Two markers on one line of sight make one blob whose
			 * centroid lies between them: it is not triangulated,
			 * but a point projecting into it is supported by it. */
			/* Merged blobs and cut blobs without a fitted centre have
			 * centroids off the marker: support only. */
			r->merged[k * mb + i] = (blobs[k][i].flags & BLOB_MERGED) != 0 ||
						(blobs[k][i].flags & (BLOB_PARTIAL | BLOB_FIT)) == BLOB_PARTIAL;
		}
	}
	/* Candidates from every camera pair. */
	for (int ci = 0; ci < r->ncams; ci++)
		for (int cj = ci + 1; cj < r->ncams; cj++) {
			const double *E = r->E[ci][cj];
			const double fj = r->cams[cj].K[0];
			for (int a = 0; a < nb[ci]; a++) {
				const double *xa = r->xn[ci * mb + a];
				double l[3];
				if (!r->ok[ci * mb + a] || r->merged[ci * mb + a])
					continue;
				for (int i = 0; i < 3; i++)
					l[i] = E[3 * i] * xa[0] + E[3 * i + 1] * xa[1] + E[3 * i + 2];
				double ln = sqrt(l[0] * l[0] + l[1] * l[1]);
				if (!(ln > 0))
					continue;
				for (int b = 0; b < nb[cj]; b++) {
					const double *xb = r->xn[cj * mb + b];
					struct cand c;
					int dup = 0;
					if (!r->ok[cj * mb + b] || r->merged[cj * mb + b])
						continue;
					if (fabs(xb[0] * l[0] + xb[1] * l[1] + l[2]) / ln * fj > r->p.epipolar_gate_px)
						continue;
					memset(c.blob, -1, sizeof(c.blob));
					c.flags = 0;
					c.blob[ci] = (int8_t)a;
					c.blob[cj] = (int8_t)b;
					if (cand_refine(r, &c))
						continue;
					/* Join the nearest blob of every other camera. */
					int added = 0;
					for (int ck = 0; ck < r->ncams; ck++) {
						double uv[2], best = r->p.join_gate_px * r->p.join_gate_px;
						int bi = -1;
						if (ck == ci || ck == cj || camera_project(&r->cams[ck], c.X, uv))
							continue;
						for (int m = 0; m < nb[ck]; m++) {
							double dx = blobs[ck][m].x - uv[0], dy = blobs[ck][m].y - uv[1];
							double d2 = dx * dx + dy * dy;
							if (d2 < best && r->ok[ck * mb + m] && !r->merged[ck * mb + m]) {
								best = d2;
								bi = m;
							}
						}
						if (bi >= 0) {
							c.blob[ck] = (int8_t)bi;
							added = 1;
						}
					}
					if (added && cand_refine(r, &c))
						continue;
					cand_support(r, &c, blobs, nb);
					for (int k = 0; k < r->ncand && !dup; k++)
						dup = cand_same(&r->cand[k], &c, r->ncams);
					if (dup || r->ncand >= r->p.max_candidates)
						continue;
					r->order[r->ncand] = r->ncand;
					r->cand[r->ncand++] = c;
				}
			}
		}
	/* Global resolution: best candidates first, each blob used once. */
	cand_sort(r);
	for (int o = 0; o < r->ncand && nout < cap; o++) {
		struct cand c = r->cand[r->order[o]];
		int taken = 0;
		for (int k = 0; k < r->ncams; k++)
			if (c.blob[k] >= 0 && r->used[k * mb + c.blob[k]]) {
				c.blob[k] = -1;
				taken = 1;
			}
		if (taken) {
			/* Lost views to better points: what is left must stand
			 * on its own. */
			c.flags |= RECON_SUBSET;
			if (cand_refine(r, &c))
				continue;
		}
		struct recon_point *pt = &out[nout++];
		for (int i = 0; i < 3; i++)
			pt->p[i] = c.X[i];
		pt->rms_px = (float)c.rms;
		pt->ncams = (uint8_t)c.nviews;
		pt->flags = c.flags | (c.nviews == 2 ? RECON_TWO_VIEW : 0);
		for (int k = 0; k < RECON_MAX_CAMERAS; k++)
			pt->blob[k] = k < r->ncams ? c.blob[k] : -1;
		for (int k = 0; k < r->ncams; k++)
			if (c.blob[k] >= 0)
				r->used[k * mb + c.blob[k]] = 1;
	}
	return (int)nout;
}
