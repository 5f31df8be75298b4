/* sim.c - synthetic IR camera frames (see sim.h). */
#include "sim/sim.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NOISE_TABLE 262144
#define PROFILE_TABLE 4096
#define PROFILE_RANGE 5.0 /* profile table covers (d - R) / sigma in [-5, 5] */

static uint64_t splitmix64(uint64_t *x)
{
	uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
	z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
	z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
	return z ^ (z >> 31);
}

void sim_rng_seed(struct sim_rng *r, uint64_t seed)
{
	for (int i = 0; i < 4; i++)
		r->s[i] = splitmix64(&seed);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t sim_rng_next(struct sim_rng *r)
{
	uint64_t *s = r->s;
	uint64_t res = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
	s[2] ^= s[0];
	s[3] ^= s[1];
	s[1] ^= s[2];
	s[0] ^= s[3];
	s[2] ^= t;
	s[3] = rotl(s[3], 45);
	return res;
}

double sim_rng_uniform(struct sim_rng *r)
{
	return (double)(sim_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

double sim_rng_gauss(struct sim_rng *r)
{
	/* Box-Muller; u1 in (0, 1]. */
	double u1 = 1.0 - sim_rng_uniform(r), u2 = sim_rng_uniform(r);
	return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

struct sim_renderer {
	int width, height;
	struct sim_render_params p;
	struct sim_rng rng;
	float *acc;     /* disc light per pixel; only touched boxes are non-zero */
	float *noise;   /* NOISE_TABLE Gaussian samples * sigma */
	float profile[PROFILE_TABLE + 1]; /* blurred edge: 0.5 erfc(u / sqrt 2) */
};

void sim_render_params_default(struct sim_render_params *p)
{
	p->background = 4.0;
	p->noise_sigma = 1.5;
	p->blur_sigma = 0.5;
	p->samples = 8;
}

int sim_renderer_create(struct sim_renderer **out, int width, int height,
			const struct sim_render_params *p, uint64_t seed)
{
	struct sim_renderer *r;

	if (width <= 0 || height <= 0 || width > 8192 || height > 8192 || p->samples < 1 ||
	    p->samples > 64 || p->noise_sigma < 0 || p->blur_sigma < 0)
		return -EINVAL;
	r = calloc(1, sizeof(*r));
	if (!r)
		return -ENOMEM;
	r->width = width;
	r->height = height;
	r->p = *p;
	sim_rng_seed(&r->rng, seed);
	r->acc = calloc((size_t)width * height, sizeof(float));
	r->noise = malloc(sizeof(float) * NOISE_TABLE);
	if (!r->acc || !r->noise) {
		sim_renderer_destroy(r);
		return -ENOMEM;
	}
	for (int i = 0; i < NOISE_TABLE; i++)
		r->noise[i] = (float)(sim_rng_gauss(&r->rng) * p->noise_sigma);
	for (int i = 0; i <= PROFILE_TABLE; i++) {
		double u = -PROFILE_RANGE + 2.0 * PROFILE_RANGE * i / PROFILE_TABLE;
		r->profile[i] = (float)(0.5 * erfc(u / sqrt(2.0)));
	}
	*out = r;
	return 0;
}

void sim_renderer_destroy(struct sim_renderer *r)
{
	if (!r)
		return;
	free(r->acc);
	free(r->noise);
	free(r);
}

/* Disc profile at distance dist from the centre: 1 inside, 0 outside, with
 * an erf edge when blurred. */
static double profile_at(const float *table, double radius, double sigma, double dist)
{
	double u, f;
	int i;

	if (sigma <= 0)
		return dist < radius ? 1.0 : 0.0;
	u = (dist - radius) / sigma;
	if (u <= -PROFILE_RANGE)
		return 1.0;
	if (u >= PROFILE_RANGE)
		return 0.0;
	f = (u + PROFILE_RANGE) * (PROFILE_TABLE / (2.0 * PROFILE_RANGE));
	i = (int)f;
	f -= i;
	return table[i] + (table[i + 1] - table[i]) * f;
}

static double coverage(const float *table, const struct sim_disc *d,
		       const struct sim_render_params *p, int px, int py)
{
	double dx = fabs(px - d->x), dy = fabs(py - d->y);
	double nx = dx > 0.5 ? dx - 0.5 : 0, ny = dy > 0.5 ? dy - 0.5 : 0; /* nearest */
	double fx = dx + 0.5, fy = dy + 0.5;                                /* farthest */
	double reach = p->blur_sigma * PROFILE_RANGE;
	double sum = 0;
	int s = p->samples;

	if (sqrt(nx * nx + ny * ny) >= d->radius + reach)
		return 0.0;
	if (sqrt(fx * fx + fy * fy) <= d->radius - reach)
		return 1.0;
	for (int j = 0; j < s; j++) {
		double sy = py - 0.5 + (j + 0.5) / s - d->y;
		for (int i = 0; i < s; i++) {
			double sx = px - 0.5 + (i + 0.5) / s - d->x;
			sum += profile_at(table, d->radius, p->blur_sigma, sqrt(sx * sx + sy * sy));
		}
	}
	return sum / (s * s);
}

double sim_disc_coverage(const struct sim_disc *d, const struct sim_render_params *p,
			 int px, int py)
{
	float table[PROFILE_TABLE + 1];
	for (int i = 0; i <= PROFILE_TABLE; i++) {
		double u = -PROFILE_RANGE + 2.0 * PROFILE_RANGE * i / PROFILE_TABLE;
		table[i] = (float)(0.5 * erfc(u / sqrt(2.0)));
	}
	return coverage(table, d, p, px, py);
}

/* Pixel box a disc can light, clipped to the frame; 0 if empty. */
static int disc_box(const struct sim_renderer *r, const struct sim_disc *d, int box[4])
{
	double reach = d->radius + r->p.blur_sigma * PROFILE_RANGE + 1.0;
	if (!(d->radius > 0) || !isfinite(d->x) || !isfinite(d->y))
		return 0;
	box[0] = (int)floor(d->x - reach);
	box[1] = (int)floor(d->y - reach);
	box[2] = (int)ceil(d->x + reach);
	box[3] = (int)ceil(d->y + reach);
	if (box[0] < 0) box[0] = 0;
	if (box[1] < 0) box[1] = 0;
	if (box[2] > r->width - 1) box[2] = r->width - 1;
	if (box[3] > r->height - 1) box[3] = r->height - 1;
	return box[0] <= box[2] && box[1] <= box[3];
}

static inline uint8_t to_dn(float v)
{
	if (v <= 0.0f)
		return 0;
	if (v >= 254.5f)
		return 255;
	return (uint8_t)(v + 0.5f);
}

/* Adds each disc's light to the accumulator over its bounding box. */
static void accumulate_discs(struct sim_renderer *r, const struct sim_disc *d, size_t n)
{
	const int w = r->width;
	for (size_t k = 0; k < n; k++) {
		int box[4];
		if (!disc_box(r, &d[k], box))
			continue;
		for (int y = box[1]; y <= box[3]; y++)
			for (int x = box[0]; x <= box[2]; x++)
				r->acc[(size_t)y * w + x] +=
					(float)(d[k].peak * coverage(r->profile, &d[k], &r->p, x, y));
	}
}

/* Clears only what the discs touched, for the next frame. */
static void clear_discs(struct sim_renderer *r, const struct sim_disc *d, size_t n)
{
	const int w = r->width;
	for (size_t k = 0; k < n; k++) {
		int box[4];
		if (!disc_box(r, &d[k], box))
			continue;
		for (int y = box[1]; y <= box[3]; y++)
			memset(r->acc + (size_t)y * w + box[0], 0,
			       sizeof(float) * (size_t)(box[2] - box[0] + 1));
	}
}

int sim_render(struct sim_renderer *r, const struct sim_disc *d, size_t n,
	       uint8_t *img, size_t stride)
{
	const int w = r->width;
	const float bg = (float)r->p.background;

	if (stride < (size_t)w)
		return -EINVAL;
	accumulate_discs(r, d, n);
	for (int y = 0; y < r->height; y++) {
		uint8_t *row = img + (size_t)y * stride;
		const float *a = r->acc + (size_t)y * w;
		if (r->p.noise_sigma > 0) {
			const float *nz = r->noise + sim_rng_next(&r->rng) % (NOISE_TABLE - w);
			for (int x = 0; x < w; x++)
				row[x] = to_dn(bg + a[x] + nz[x]);
		} else {
			for (int x = 0; x < w; x++)
				row[x] = to_dn(bg + a[x]);
		}
	}
	clear_discs(r, d, n);
	return 0;
}

int sim_render_over(struct sim_renderer *r, const struct sim_disc *d, size_t n, const uint8_t *base,
		    uint8_t *img, size_t stride)
{
	const int w = r->width;

	if (stride < (size_t)w)
		return -EINVAL;
	for (int y = 0; y < r->height; y++)
		memcpy(img + (size_t)y * stride, base + (size_t)y * w, (size_t)w);
	accumulate_discs(r, d, n);
	/* Overlapping boxes write the same value twice: it comes from base and
	 * acc, never from img. */
	for (size_t k = 0; k < n; k++) {
		int box[4];
		if (!disc_box(r, &d[k], box))
			continue;
		for (int y = box[1]; y <= box[3]; y++)
			for (int x = box[0]; x <= box[2]; x++)
				img[(size_t)y * stride + x] =
					to_dn((float)base[(size_t)y * w + x] + r->acc[(size_t)y * w + x]);
	}
	clear_discs(r, d, n);
	return 0;
}

static double dot3(const double a[3], const double b[3])
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Squared distance between segments p1q1 and p2q2 (Ericson, RTCD 5.1.9). */
static double seg_seg_dist2(const double p1[3], const double q1[3], const double p2[3],
			    const double q2[3])
{
	double d1[3], d2[3], rr[3], a, e, f, s, t, c, b, den, c1[3], c2[3], dd[3];

	for (int i = 0; i < 3; i++) {
		d1[i] = q1[i] - p1[i];
		d2[i] = q2[i] - p2[i];
		rr[i] = p1[i] - p2[i];
	}
	a = dot3(d1, d1);
	e = dot3(d2, d2);
	f = dot3(d2, rr);
	if (a <= 1e-18 && e <= 1e-18) {
		s = t = 0;
	} else if (a <= 1e-18) {
		s = 0;
		t = fmin(fmax(f / e, 0), 1);
	} else {
		c = dot3(d1, rr);
		if (e <= 1e-18) {
			t = 0;
			s = fmin(fmax(-c / a, 0), 1);
		} else {
			b = dot3(d1, d2);
			den = a * e - b * b;
			s = den > 1e-18 ? fmin(fmax((b * f - c * e) / den, 0), 1) : 0;
			t = (b * s + f) / e;
			if (t < 0) {
				t = 0;
				s = fmin(fmax(-c / a, 0), 1);
			} else if (t > 1) {
				t = 1;
				s = fmin(fmax((b - c) / a, 0), 1);
			}
		}
	}
	for (int i = 0; i < 3; i++) {
		c1[i] = p1[i] + d1[i] * s;
		c2[i] = p2[i] + d2[i] * t;
		dd[i] = c1[i] - c2[i];
	}
	return dot3(dd, dd);
}

int sim_segment_hits(const double p[3], const double q[3], const struct sim_occluder *o)
{
	return seg_seg_dist2(p, q, o->a, o->b) < o->radius * o->radius;
}

size_t sim_project(const struct camera *cam, const struct sim_marker *m, size_t n,
		   const struct sim_occluder *occ, size_t nocc, struct sim_disc *out, size_t cap,
		   uint8_t *visible)
{
	double C[3];
	size_t k = 0;

	camera_centre(cam, C);
	for (size_t i = 0; i < n; i++) {
		double Xc[3], uv[2], r, q[3], dir[3], len;
		int vis = 1;

		if (visible)
			visible[i] = 0;
		camera_to_cam(cam, m[i].p, Xc);
		if (camera_project(cam, m[i].p, uv) != 0)
			continue;
		r = cam->K[0] * m[i].radius / Xc[2];
		if (uv[0] < -r || uv[1] < -r || uv[0] > cam->width - 1 + r ||
		    uv[1] > cam->height - 1 + r)
			continue;
		/* Stop the sight line at the marker's near surface, so the body
		 * a marker sits on does not hide it from a camera facing it. */
		for (int j = 0; j < 3; j++)
			dir[j] = m[i].p[j] - C[j];
		len = sqrt(dot3(dir, dir));
		for (int j = 0; j < 3; j++)
			q[j] = m[i].p[j] - dir[j] / len * m[i].radius;
		for (size_t o = 0; o < nocc && vis; o++)
			if (sim_segment_hits(C, q, &occ[o]))
				vis = 0;
		if (!vis)
			continue;
		if (visible)
			visible[i] = 1;
		if (k < cap) {
			out[k].x = uv[0];
			out[k].y = uv[1];
			out[k].radius = r;
			out[k].peak = m[i].peak;
			out[k].id = m[i].id;
			k++;
		}
	}
	return k;
}

int sim_stripes(const uint8_t *img, int width, int height, size_t stride, uint8_t threshold,
		struct blob_stripe *out, size_t cap)
{
	size_t n = 0;

	for (int y = 0; y < height; y++) {
		const uint8_t *row = img + (size_t)y * stride;
		int x = 0;
		while (x < width) {
			struct blob_stripe s;
			if (row[x] <= threshold) {
				x++;
				continue;
			}
			memset(&s, 0, sizeof(s));
			s.y = (uint16_t)y;
			s.x0 = (uint16_t)x;
			for (; x < width && row[x] > threshold; x++) {
				uint32_t wv = row[x] - threshold;
				s.weight += wv;
				s.weight_x += (uint64_t)wv * x;
				if (row[x] > s.peak)
					s.peak = row[x];
			}
			s.x1 = (uint16_t)x;
			if (n >= cap)
				return -ENOBUFS;
			out[n++] = s;
		}
	}
	return (int)n;
}
