/* blobfit.c - Levenberg-Marquardt fits of marker image models (see blobfit.h). */
#include "vision/blobfit.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__ARM_NEON) && defined(__aarch64__)
#include <arm_neon.h>
#endif

#define NP_MAX 10

/* Parameter vector layout. */
enum { P_X, P_Y, P_A, P_R, P_S, P_B, P_7, P_8, P_9, P_10 };

static int model_params(enum blobfit_model m)
{
	switch (m) {
	case BLOBFIT_DISC: return 6;
	case BLOBFIT_CUT: return 8;
	case BLOBFIT_PAIR: return 10;
	}
	return 0;
}

static void pack(enum blobfit_model m, const struct blobfit_state *s, double *q)
{
	q[P_X] = s->x;
	q[P_Y] = s->y;
	q[P_A] = s->amp;
	q[P_R] = s->radius;
	q[P_S] = s->blur;
	q[P_B] = s->bg;
	if (m == BLOBFIT_CUT) {
		q[P_7] = s->theta;
		q[P_8] = s->rho;
	} else if (m == BLOBFIT_PAIR) {
		q[P_7] = s->x2;
		q[P_8] = s->y2;
		q[P_9] = s->amp2;
		q[P_10] = s->overlap;
	}
}

static void unpack(enum blobfit_model m, const double *q, struct blobfit_state *s)
{
	memset(s, 0, sizeof(*s));
	s->x = q[P_X];
	s->y = q[P_Y];
	s->amp = q[P_A];
	s->radius = q[P_R];
	s->blur = q[P_S];
	s->bg = q[P_B];
	if (m == BLOBFIT_CUT) {
		s->theta = q[P_7];
		s->rho = q[P_8];
	} else if (m == BLOBFIT_PAIR) {
		s->x2 = q[P_7];
		s->y2 = q[P_8];
		s->amp2 = q[P_9];
		s->overlap = q[P_10];
	}
}

void blobfit_pixels_init(struct blobfit_pixels *px)
{
	px->n = 0;
	for (int i = 0; i <= BLOBFIT_TABLE + 1; i++) {
		double u = -6.0 + 12.0 * i / BLOBFIT_TABLE;
		px->edge[i] = (float)(0.5 * erfc(u * 0.7071067811865476));
		px->phi[i] = (float)(0.3989422804014327 * exp(-0.5 * u * u));
	}
}

/* Blurred step at u = (d - R) / s: e = erfc(u / sqrt 2) / 2 and the normal
 * density phi(u) = -de/du, linearly interpolated from the tables. */
static inline void edge(const struct blobfit_pixels *px, double u, double *e, double *phi)
{
	double f;
	int i;

	if (u >= 6.0) {
		*e = 0.0;
		*phi = 0.0;
		return;
	}
	if (u <= -6.0) {
		*e = 1.0;
		*phi = 0.0;
		return;
	}
	f = (u + 6.0) * (BLOBFIT_TABLE / 12.0);
	i = (int)f;
	f -= i;
	*e = px->edge[i] + (px->edge[i + 1] - px->edge[i]) * f;
	*phi = px->phi[i] + (px->phi[i + 1] - px->phi[i]) * f;
}

/* Per-evaluation constants. */
struct evalc {
	double is, c, sn; /* 1 / blur; cut: cos, sin theta */
};

static inline void evalc_init(enum blobfit_model m, const double *q, struct evalc *k)
{
	k->is = 1.0 / q[P_S];
	k->c = m == BLOBFIT_CUT ? cos(q[P_7]) : 0.0;
	k->sn = m == BLOBFIT_CUT ? sin(q[P_7]) : 0.0;
}

/* Model value and (if J) its gradient at one pixel. */
static inline double model_at(const struct blobfit_pixels *px, enum blobfit_model m, const double *q,
			      const struct evalc *k, double x, double y, double *J)
{
	double dx = x - q[P_X], dy = y - q[P_Y];
	double d = sqrt(dx * dx + dy * dy);
	double A = q[P_A], R = q[P_R], is = k->is;
	double u = (d - R) * is, e, phi, id = d > 1e-9 ? 1.0 / d : 0.0;

	edge(px, u, &e, &phi);
	if (m == BLOBFIT_DISC) {
		if (J) {
			double g = A * phi * is;
			J[P_X] = g * dx * id;
			J[P_Y] = g * dy * id;
			J[P_A] = e;
			J[P_R] = g;
			J[P_S] = g * u;
			J[P_B] = 1.0;
		}
		return q[P_B] + A * e;
	}
	if (m == BLOBFIT_CUT) {
		double c = k->c, sn = k->sn;
		double l = q[P_8] - (dx * c + dy * sn), h, phil;
		edge(px, -l * is, &h, &phil);
		if (J) {
			double g = A * phi * is * h;   /* disc edge term */
			double gl = A * e * phil * is; /* line edge term: dm/dl */
			J[P_X] = g * dx * id + gl * c;
			J[P_Y] = g * dy * id + gl * sn;
			J[P_A] = e * h;
			J[P_R] = g;
			J[P_S] = g * u - gl * l * is;
			J[P_B] = 1.0;
			J[P_7] = gl * (dx * sn - dy * c);
			J[P_8] = gl;
		}
		return q[P_B] + A * e * h;
	} else {
		double dx2 = x - q[P_7], dy2 = y - q[P_8];
		double d2 = sqrt(dx2 * dx2 + dy2 * dy2), A2 = q[P_9], kap = q[P_10];
		double u2 = (d2 - R) * is, e2, phi2, id2 = d2 > 1e-9 ? 1.0 / d2 : 0.0;
		double hm = 2.0 * A * A2 / (A + A2);
		edge(px, u2, &e2, &phi2);
		if (J) {
			double g = (A - kap * hm * e2) * phi * is, g2 = (A2 - kap * hm * e) * phi2 * is;
			double sa = (A + A2) * (A + A2);
			J[P_X] = g * dx * id;
			J[P_Y] = g * dy * id;
			J[P_A] = e - kap * e * e2 * 2.0 * A2 * A2 / sa;
			J[P_R] = g + g2;
			J[P_S] = g * u + g2 * u2;
			J[P_B] = 1.0;
			J[P_7] = g2 * dx2 * id2;
			J[P_8] = g2 * dy2 * id2;
			J[P_9] = e2 - kap * e * e2 * 2.0 * A * A / sa;
			J[P_10] = -hm * e * e2;
		}
		return q[P_B] + A * e + A2 * e2 - kap * hm * e * e2;
	}
}

double blobfit_eval(const struct blobfit_pixels *px, enum blobfit_model model,
		    const struct blobfit_state *s, double x, double y)
{
	double q[NP_MAX] = { 0 };
	struct evalc k;
	if (!model_params(model) || !(s->blur > 0))
		return 0.0;
	pack(model, s, q);
	evalc_init(model, q, &k);
	return model_at(px, model, q, &k, x, y, NULL);
}

/* One disc, the hot path, four pixels at a time in float (GCC/Clang vector
 * extensions: SSE on x86, NEON on ARM). The edge uses Abramowitz & Stegun
 * 7.1.26 for erfc (|error| < 1.5e-7) sharing exp(-u^2/2) with phi; exp is
 * 2^n times a degree-5 polynomial of 2^f, |f| <= 1/2 (error < 3e-6). */
typedef float vf4 __attribute__((vector_size(16)));
typedef int32_t vi4 __attribute__((vector_size(16)));

static inline vf4 vsplat(float a) { return (vf4){ a, a, a, a }; }

/* 1 / sqrt(a) for a > 0 and 1 / a, to about 1e-7: the hardware estimate
 * and one Newton step (x86, ARM), exact elsewhere. */
static inline vf4 vrsqrt4(vf4 a)
{
#if defined(__SSE2__)
	vf4 r = (vf4)_mm_rsqrt_ps((__m128)a);
	return r * (vsplat(1.5f) - vsplat(0.5f) * a * r * r);
#elif defined(__ARM_NEON) && defined(__aarch64__)
	float32x4_t r = vrsqrteq_f32((float32x4_t)a);
	r = vmulq_f32(r, vrsqrtsq_f32(vmulq_f32((float32x4_t)a, r), r));
	r = vmulq_f32(r, vrsqrtsq_f32(vmulq_f32((float32x4_t)a, r), r));
	return (vf4)r;
#else
	return vsplat(1.0f) / (vf4){ sqrtf(a[0]), sqrtf(a[1]), sqrtf(a[2]), sqrtf(a[3]) };
#endif
}

static inline vf4 vrcp4(vf4 a)
{
#if defined(__SSE2__)
	vf4 r = (vf4)_mm_rcp_ps((__m128)a);
	return r * (vsplat(2.0f) - a * r);
#elif defined(__ARM_NEON) && defined(__aarch64__)
	float32x4_t r = vrecpeq_f32((float32x4_t)a);
	r = vmulq_f32(r, vrecpsq_f32((float32x4_t)a, r));
	r = vmulq_f32(r, vrecpsq_f32((float32x4_t)a, r));
	return (vf4)r;
#else
	return vsplat(1.0f) / a;
#endif
}

static inline vf4 vsel(vi4 m, vf4 a, vf4 b) { return (vf4)(((vi4)a & m) | ((vi4)b & ~m)); }

/* exp(x) for x in [-20, 0]. */
static inline vf4 vexp4(vf4 x)
{
	vf4 z = x * vsplat(1.4426950408889634f), f, p;
	vi4 n = __builtin_convertvector(z - vsplat(0.5f), vi4); /* truncation */
	vf4 nf = __builtin_convertvector(n, vf4);
	/* round to nearest: n = trunc(z - 0.5) is floor(z + 0.5) - 1 for
	 * negative non-integers; fix the cases where it is one low. */
	vi4 low = (z - nf) > vsplat(0.5f);
	n -= low;
	nf = __builtin_convertvector(n, vf4);
	f = (z - nf) * vsplat(0.6931471805599453f);
	p = vsplat(1.0f) +
	    f * (vsplat(1.0f) +
		 f * (vsplat(0.5f) + f * (vsplat(1.0f / 6) + f * (vsplat(1.0f / 24) + f * vsplat(1.0f / 120)))));
	return (vf4)((vi4)p + (n << 23));
}

/* Blurred step and density for four u at once (see edge()). */
static inline void vedge4(vf4 u, vf4 *e, vf4 *phi)
{
	const vf4 one = vsplat(1.0f);
	vf4 neg, a, t, ex, half;

	u = vsel(u > vsplat(6.0f), vsplat(6.0f), u);
	u = vsel(u < vsplat(-6.0f), vsplat(-6.0f), u);
	neg = (vf4)((vi4)u & (vi4)vsplat(-0.0f));
	a = (vf4)((vi4)u ^ (vi4)neg) * vsplat(0.7071067811865476f); /* |u| / sqrt 2 */
	t = vrcp4(one + vsplat(0.3275911f) * a);
	ex = vexp4(vsplat(-0.5f) * u * u);
	half = vsplat(0.5f) * ex * t *
	       (vsplat(0.254829592f) +
		t * (vsplat(-0.284496736f) +
		     t * (vsplat(1.421413741f) + t * (vsplat(-1.453152027f) + t * vsplat(1.061405429f)))));
	*e = vsel(u < vsplat(0.0f), one - half, half);
	*phi = vsplat(0.3989422804014327f) * ex;
}

/* Distance and its inverse (0 at the centre itself). */
static inline void vdist4(vf4 dx, vf4 dy, vf4 *d, vf4 *id)
{
	vf4 d2 = dx * dx + dy * dy + vsplat(1e-20f);
	*id = vrsqrt4(d2);
	*d = d2 * *id;
}

/* Loads pixels i..i+3 (the lanes past n get mask 0). */
static inline void vload4(const struct blobfit_pixels *px, int i, vf4 *x, vf4 *y, vf4 *v, vf4 *m)
{
	int left = px->n - i;
	if (left >= 4) {
		memcpy(x, px->x + i, sizeof(*x));
		memcpy(y, px->y + i, sizeof(*y));
		memcpy(v, px->v + i, sizeof(*v));
		*m = vsplat(1.0f);
		return;
	}
	*x = *y = *v = *m = vsplat(0.0f);
	for (int l = 0; l < left; l++) {
		(*x)[l] = px->x[i + l];
		(*y)[l] = px->y[i + l];
		(*v)[l] = px->v[i + l];
		(*m)[l] = 1.0f;
	}
}

/* The model and its Jacobian for four pixels (lanes masked by m: J and the
 * residual are 0 in unused lanes). Returns the masked residual. */
static inline vf4 vmodel4(enum blobfit_model mdl, const double *q, vf4 x, vf4 y, vf4 v, vf4 m,
			  vf4 *J)
{
	const vf4 A = vsplat((float)q[P_A]), R = vsplat((float)q[P_R]), B = vsplat((float)q[P_B]);
	const vf4 is = vsplat((float)(1.0 / q[P_S]));
	vf4 dx = x - vsplat((float)q[P_X]), dy = y - vsplat((float)q[P_Y]);
	vf4 d, id, u, e, phi, g, r;

	vdist4(dx, dy, &d, &id);
	u = (d - R) * is;

	vedge4(u, &e, &phi);
	g = A * phi * is * m;
	if (mdl == BLOBFIT_DISC) {
		r = (v - B - A * e) * m;
		J[P_X] = g * dx * id;
		J[P_Y] = g * dy * id;
		J[P_A] = e * m;
		J[P_R] = g;
		J[P_S] = g * u;
		J[P_B] = m;
	} else if (mdl == BLOBFIT_CUT) {
		const float c = (float)cos(q[P_7]), sn = (float)sin(q[P_7]);
		vf4 l = vsplat((float)q[P_8]) - (dx * vsplat(c) + dy * vsplat(sn)), h, phil, gl;
		vedge4(-l * is, &h, &phil);
		r = (v - B - A * e * h) * m;
		gl = A * e * phil * is * m;
		g *= h;
		J[P_X] = g * dx * id + gl * vsplat(c);
		J[P_Y] = g * dy * id + gl * vsplat(sn);
		J[P_A] = e * h * m;
		J[P_R] = g;
		J[P_S] = g * u - gl * l * is;
		J[P_B] = m;
		J[P_7] = gl * (dx * vsplat(sn) - dy * vsplat(c));
		J[P_8] = gl;
	} else {
		const float a1 = (float)q[P_A], a2 = (float)q[P_9], kap = (float)q[P_10];
		const float hm = 2.0f * a1 * a2 / (a1 + a2), sa = (a1 + a2) * (a1 + a2);
		const vf4 A2 = vsplat(a2), K = vsplat(kap * hm);
		vf4 dx2 = x - vsplat((float)q[P_7]), dy2 = y - vsplat((float)q[P_8]);
		vf4 d2, id2, u2, e2, phi2, g2, ee;
		vdist4(dx2, dy2, &d2, &id2);
		u2 = (d2 - R) * is;
		vedge4(u2, &e2, &phi2);
		ee = e * e2 * m;
		g = (A - K * e2) * phi * is * m;
		g2 = (A2 - K * e) * phi2 * is * m;
		r = (v - B - A * e - A2 * e2 + K * e * e2) * m;
		J[P_X] = g * dx * id;
		J[P_Y] = g * dy * id;
		J[P_A] = e * m - vsplat(kap * 2.0f * a2 * a2 / sa) * ee;
		J[P_R] = g + g2;
		J[P_S] = g * u + g2 * u2;
		J[P_B] = m;
		J[P_7] = g2 * dx2 * id2;
		J[P_8] = g2 * dy2 * id2;
		J[P_9] = e2 * m - vsplat(kap * 2.0f * a1 * a1 / sa) * ee;
		J[P_10] = -vsplat(hm) * ee;
	}
	return r;
}

static inline float vsum4(vf4 a) { return (a[0] + a[1]) + (a[2] + a[3]); }

/* Cost, J^T J (upper triangle, row-major np x np) and J^T r at q, four
 * pixels at a time (np a constant after inlining, so the loops unroll). */
static inline __attribute__((always_inline)) double
accumulate_np(const struct blobfit_pixels *px, enum blobfit_model mdl, const int np, const double *q,
	      double *H, double *g)
{
	vf4 h[NP_MAX * (NP_MAX + 1) / 2], gg[NP_MAX], cost = vsplat(0.0f), J[NP_MAX];

	for (int k = 0; k < np * (np + 1) / 2; k++)
		h[k] = vsplat(0.0f);
	for (int k = 0; k < np; k++)
		gg[k] = vsplat(0.0f);
	for (int i = 0; i < px->n; i += 4) {
		vf4 x, y, v, m, r;
		vload4(px, i, &x, &y, &v, &m);
		r = vmodel4(mdl, q, x, y, v, m, J);
		cost += r * r;
		for (int a = 0, k = 0; a < np; a++) {
			gg[a] += J[a] * r;
			for (int b = a; b < np; b++, k++)
				h[k] += J[a] * J[b];
		}
	}
	for (int a = 0, k = 0; a < np; a++) {
		g[a] = vsum4(gg[a]);
		for (int b = 0; b < np; b++)
			H[a * np + b] = b >= a ? vsum4(h[k++]) : 0.0;
	}
	return vsum4(cost);
}

/* The one-disc hot path, written out: 28 sums instead of a generic loop. */
static double accumulate_disc(const struct blobfit_pixels *px, const double *q, double *H, double *g)
{
	const vf4 cx = vsplat((float)q[P_X]), cy = vsplat((float)q[P_Y]);
	const vf4 A = vsplat((float)q[P_A]), R = vsplat((float)q[P_R]), B = vsplat((float)q[P_B]);
	const vf4 is = vsplat((float)(1.0 / q[P_S])), zero = vsplat(0.0f);
	vf4 h[21], gg[6], cost = zero;

	for (int k = 0; k < 21; k++)
		h[k] = zero;
	for (int k = 0; k < 6; k++)
		gg[k] = zero;
	for (int i = 0; i < px->n; i += 4) {
		vf4 x, y, v, m, dx, dy, d, id, u, e, phi, r, gr, jx, jy, js;
		vload4(px, i, &x, &y, &v, &m);
		dx = x - cx;
		dy = y - cy;
		vdist4(dx, dy, &d, &id);
		u = (d - R) * is;
		vedge4(u, &e, &phi);
		r = (v - B - A * e) * m;
		cost += r * r;
		gr = A * phi * is * m;
		jx = gr * dx * id;
		jy = gr * dy * id;
		js = gr * u;
		e *= m;
		/* Order x, y, A, R, S, B; upper triangle row by row. */
		h[0] += jx * jx; h[1] += jx * jy; h[2] += jx * e; h[3] += jx * gr; h[4] += jx * js; h[5] += jx;
		h[6] += jy * jy; h[7] += jy * e; h[8] += jy * gr; h[9] += jy * js; h[10] += jy;
		h[11] += e * e; h[12] += e * gr; h[13] += e * js; h[14] += e;
		h[15] += gr * gr; h[16] += gr * js; h[17] += gr;
		h[18] += js * js; h[19] += js;
		h[20] += m;
		gg[0] += jx * r; gg[1] += jy * r; gg[2] += e * r; gg[3] += gr * r; gg[4] += js * r;
		gg[5] += r;
	}
	for (int a = 0, k = 0; a < 6; a++) {
		g[a] = vsum4(gg[a]);
		for (int b = 0; b < 6; b++)
			H[a * 6 + b] = b >= a ? vsum4(h[k++]) : 0.0;
	}
	return vsum4(cost);
}

static double accumulate_cut(const struct blobfit_pixels *px, const double *q, double *H, double *g)
{
	return accumulate_np(px, BLOBFIT_CUT, 8, q, H, g);
}

static double accumulate_pair(const struct blobfit_pixels *px, const double *q, double *H, double *g)
{
	return accumulate_np(px, BLOBFIT_PAIR, 10, q, H, g);
}

static double accumulate(const struct blobfit_pixels *px, enum blobfit_model m, int np,
			 const double *q, double *H, double *g)
{
	(void)np;
	if (m == BLOBFIT_DISC)
		return accumulate_disc(px, q, H, g);
	if (m == BLOBFIT_CUT)
		return accumulate_cut(px, q, H, g);
	return accumulate_pair(px, q, H, g);
}

/* Solves (H + lambda diag H) x = g by Cholesky; H symmetric (upper
 * triangle used). 0 or -1 if not positive definite. inv, if not NULL, gets
 * the inverse's top-left 2x2 block (xx, xy, yy) and, at offset 3, the 2x2
 * block at rows/cols k2, k2+1 (for pairs; k2 < 0: skipped). */
static inline __attribute__((always_inline)) int solve(const double *H, const double *g, int np, double lambda, double *x, double *inv,
		 int k2)
{
	double L[NP_MAX * NP_MAX];

	for (int i = 0; i < np; i++)
		for (int j = 0; j <= i; j++) {
			double s = H[j * np + i];
			if (i == j)
				s += lambda * H[i * np + i] + 1e-12 * (1.0 + H[i * np + i]);
			for (int k = 0; k < j; k++)
				s -= L[i * np + k] * L[j * np + k];
			if (i == j) {
				if (!(s > 0.0))
					return -1;
				L[i * np + i] = sqrt(s);
			} else {
				L[i * np + j] = s / L[j * np + j];
			}
		}
	if (x) {
		double y[NP_MAX];
		for (int i = 0; i < np; i++) {
			double s = g[i];
			for (int k = 0; k < i; k++)
				s -= L[i * np + k] * y[k];
			y[i] = s / L[i * np + i];
		}
		for (int i = np; i-- > 0;) {
			double s = y[i];
			for (int k = i + 1; k < np; k++)
				s -= L[k * np + i] * x[k];
			x[i] = s / L[i * np + i];
		}
	}
	if (inv) {
		/* Columns of the inverse for the wanted unit vectors. */
		int cols[4] = { 0, 1, k2, k2 + 1 }, nc = k2 >= 0 ? 4 : 2;
		double col[4][NP_MAX] = { { 0 } };
		for (int c = 0; c < nc; c++) {
			double y[NP_MAX];
			for (int i = 0; i < np; i++) {
				double s = i == cols[c] ? 1.0 : 0.0;
				for (int k = 0; k < i; k++)
					s -= L[i * np + k] * y[k];
				y[i] = s / L[i * np + i];
			}
			for (int i = np; i-- > 0;) {
				double s = y[i];
				for (int k = i + 1; k < np; k++)
					s -= L[k * np + i] * col[c][k];
				col[c][i] = s / L[i * np + i];
			}
		}
		inv[0] = col[0][0];
		inv[1] = col[1][0];
		inv[2] = col[1][1];
		if (nc == 4) {
			inv[3] = col[2][k2];
			inv[4] = col[3][k2];
			inv[5] = col[3][k2 + 1];
		}
	}
	return 0;
}

static int state_ok(enum blobfit_model m, const double *q, int np)
{
	for (int i = 0; i < np; i++)
		if (!isfinite(q[i]))
			return 0;
	if (!(q[P_A] > 0.0) || q[P_R] < 0.2 || q[P_R] > 64.0 || q[P_S] < 0.1 || q[P_S] > 8.0)
		return 0;
	if (m == BLOBFIT_PAIR && !(q[P_9] > 0.0))
		return 0;
	return 1;
}

/* blobfit_run for one model; np is a constant after inlining. */
static inline __attribute__((always_inline)) int
run_np(const struct blobfit_pixels *px, enum blobfit_model model, const int np,
       const struct blobfit_state *seed, int max_iter, struct blobfit_result *out)
{
	int it, converged = 0;
	double q[NP_MAX], qn[NP_MAX], H[NP_MAX * NP_MAX], Hn[NP_MAX * NP_MAX], g[NP_MAX], gn[NP_MAX];
	double step[NP_MAX], cost, lambda = 1e-4, inv[6] = { 0 };

	pack(model, seed, q);
	if (!state_ok(model, q, np))
		return -EDOM;
	cost = accumulate(px, model, np, q, H, g);
	if (max_iter < 0) {
		/* Plain Gauss-Newton, -max_iter steps, no cost checks: for
		 * seeds already close (a window centroid); the caller checks
		 * the result's plausibility. */
		for (it = 0; it < -max_iter; it++) {
			if (solve(H, g, np, 0.0, step, NULL, -1))
				return -EDOM;
			for (int i = 0; i < np; i++)
				q[i] += step[i];
			if (!state_ok(model, q, np))
				return -EDOM;
			if (it + 1 < -max_iter)
				cost = accumulate(px, model, np, q, H, g);
		}
		converged = 1;
	}
	for (it = 0; it < max_iter && !converged; it++) {
		double moved;
		if (solve(H, g, np, lambda, step, NULL, -1))
			return -EDOM;
		for (int i = 0; i < np; i++)
			qn[i] = q[i] + step[i];
		/* The pair's overlap law stays between adding (0) and hiding (1). */
		if (model == BLOBFIT_PAIR)
			qn[P_10] = fmin(fmax(qn[P_10], 0.0), 1.0);
		/* Keep radius and blur positive by halving steps that cross 0. */
		if (qn[P_R] < 0.2)
			qn[P_R] = 0.5 * (q[P_R] + 0.2);
		if (qn[P_S] < 0.1)
			qn[P_S] = 0.5 * (q[P_S] + 0.1);
		moved = fabs(step[P_X]) + fabs(step[P_Y]);
		if (model == BLOBFIT_PAIR)
			moved += fabs(step[P_7]) + fabs(step[P_8]);
		/* A Gauss-Newton step this small (centres < 2e-3 px, radius and
		 * blur < 0.01 px, amplitude < 0.5 %) is taken without checking
		 * its cost: the remaining error is far below the noise. */
		if (lambda < 1e-3 && moved < 2e-3 && fabs(step[P_R]) < 0.01 && fabs(step[P_S]) < 0.01 &&
		    fabs(step[P_A]) < 5e-3 * q[P_A] && state_ok(model, qn, np)) {
			memcpy(q, qn, sizeof(q));
			converged = 1;
			it++;
			break;
		}
		if (state_ok(model, qn, np)) {
			double cn = accumulate(px, model, np, qn, Hn, gn);
			if (cn <= cost) {
				converged = moved < 3e-3 && cost - cn <= 2e-3 * cost;
				memcpy(q, qn, sizeof(q));
				memcpy(H, Hn, sizeof(H));
				memcpy(g, gn, sizeof(g));
				cost = cn;
				lambda = fmax(lambda * 0.3, 1e-7);
				continue;
			}
		}
		lambda *= 8.0;
		/* A tiny rejected step: at the minimum already. */
		if (moved < 1e-4)
			converged = 1;
		if (lambda > 1e6)
			break;
	}
	if (!converged && it >= max_iter) {
		/* Out of iterations: accept if the last step was small. */
		if (solve(H, g, np, lambda, step, NULL, -1) ||
		    fabs(step[P_X]) + fabs(step[P_Y]) > 5e-3)
			return -EDOM;
	} else if (!converged) {
		return -EDOM;
	}
	if (solve(H, g, np, 0.0, NULL, inv, model == BLOBFIT_PAIR ? P_7 : -1))
		return -EDOM;
	memset(out, 0, sizeof(*out));
	unpack(model, q, &out->s);
	out->rss = cost;
	out->n = px->n;
	out->params = np;
	out->iters = it;
	out->rms = sqrt(cost / (px->n - np));
	for (int i = 0; i < 3; i++)
		out->cov[i] = out->rms * out->rms * inv[i];
	if (model == BLOBFIT_PAIR)
		for (int i = 0; i < 3; i++)
			out->cov2[i] = out->rms * out->rms * inv[3 + i];
	return 0;
}

static int run_disc(const struct blobfit_pixels *px, const struct blobfit_state *seed, int max_iter,
		    struct blobfit_result *out)
{
	return run_np(px, BLOBFIT_DISC, 6, seed, max_iter, out);
}

static int run_cut(const struct blobfit_pixels *px, const struct blobfit_state *seed, int max_iter,
		   struct blobfit_result *out)
{
	return run_np(px, BLOBFIT_CUT, 8, seed, max_iter, out);
}

static int run_pair(const struct blobfit_pixels *px, const struct blobfit_state *seed, int max_iter,
		    struct blobfit_result *out)
{
	return run_np(px, BLOBFIT_PAIR, 10, seed, max_iter, out);
}

int blobfit_run(const struct blobfit_pixels *px, enum blobfit_model model,
		const struct blobfit_state *seed, int max_iter, struct blobfit_result *out)
{
	int np = model_params(model);

	if (!np || !px || px->n < np + 3 || px->n > BLOBFIT_MAX_PIXELS || max_iter == 0 ||
	    max_iter > 30 || max_iter < -30)
		return -EINVAL;
	if (model == BLOBFIT_DISC)
		return run_disc(px, seed, max_iter, out);
	if (model == BLOBFIT_CUT)
		return run_cut(px, seed, max_iter, out);
	return run_pair(px, seed, max_iter, out);
}
