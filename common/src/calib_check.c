/* calib_check.c - physical plausibility of a calibrated camera (see calib_check.h). */
#include "doppel/calib_check.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#define MIN_SIDE 16
#define MIN_FOV_DEG 5.0
#define MAX_FOV_DEG 170.0
#define MAX_TANGENTIAL 0.1
#define MIN_CORNER_SCALE 0.2
#define MAX_CORNER_SCALE 5.0
#define MONOTONIC_SAMPLES 256

static int fail(const char **field, const char *key, char *err, size_t errlen, const char *fmt, ...)
{
	va_list ap;

	if (field)
		*field = key;
	if (err && errlen) {
		va_start(ap, fmt);
		vsnprintf(err, errlen, fmt, ap);
		va_end(ap);
	}
	return -EINVAL;
}

static int all_finite(const double *v, int n)
{
	for (int i = 0; i < n; i++)
		if (!isfinite(v[i]))
			return 0;
	return 1;
}

/* The focal length (pixels) that gives field of view fov_deg over side pixels. */
static double focal_for_fov(int side, double fov_deg)
{
	const double pi = 3.14159265358979323846;
	return 0.5 * side / tan(0.5 * fov_deg * pi / 180.0);
}

static int check_focal(double f, int side, const char **field, char *err, size_t errlen)
{
	double lo = focal_for_fov(side, MAX_FOV_DEG), hi = focal_for_fov(side, MIN_FOV_DEG);

	if (!(f >= lo && f <= hi))
		return fail(field, "K", err, errlen,
			    "focal length %.6g px outside %.4g .. %.4g px (a %g .. %g degree view over %d px)",
			    f, lo, hi, MIN_FOV_DEG, MAX_FOV_DEG, side);
	return 0;
}

int doppel_camera_check(const struct doppel_camera_params *c, const char **field, char *err,
			size_t errlen)
{
	const double *K = c->K, *d = c->dist, *R = c->R;
	int rc;

	if (err && errlen)
		err[0] = '\0';
	if (c->width < MIN_SIDE || c->width > DOPPEL_CALIB_MAX_SIDE)
		return fail(field, "width", err, errlen, "%d outside %d .. %d pixels", c->width, MIN_SIDE,
			    DOPPEL_CALIB_MAX_SIDE);
	if (c->height < MIN_SIDE || c->height > DOPPEL_CALIB_MAX_SIDE)
		return fail(field, "height", err, errlen, "%d outside %d .. %d pixels", c->height, MIN_SIDE,
			    DOPPEL_CALIB_MAX_SIDE);

	if (!all_finite(K, 9))
		return fail(field, "K", err, errlen, "not finite");
	if (K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1)
		return fail(field, "K", err, errlen, "expected [fx,s,cx, 0,fy,cy, 0,0,1]");
	if ((rc = check_focal(K[0], c->width, field, err, errlen)) ||
	    (rc = check_focal(K[4], c->height, field, err, errlen)))
		return rc;
	if (!(K[0] / K[4] >= 0.5 && K[0] / K[4] <= 2.0))
		return fail(field, "K", err, errlen, "fx/fy = %.4g outside 0.5 .. 2", K[0] / K[4]);
	if (fabs(K[1]) > 0.05 * K[0])
		return fail(field, "K", err, errlen, "skew %.4g beyond 0.05 fx", K[1]);
	if (!(K[2] >= -0.5 && K[2] <= c->width - 0.5 && K[5] >= -0.5 && K[5] <= c->height - 0.5))
		return fail(field, "K", err, errlen, "principal point (%.6g, %.6g) outside the %dx%d image",
			    K[2], K[5], c->width, c->height);

	if (!all_finite(d, 5))
		return fail(field, "dist", err, errlen, "not finite");
	if (fabs(d[2]) > MAX_TANGENTIAL || fabs(d[3]) > MAX_TANGENTIAL)
		return fail(field, "dist", err, errlen, "tangential p1 %.4g, p2 %.4g beyond +-%g", d[2], d[3],
			    MAX_TANGENTIAL);
	{
		/* The image corner farthest from the principal point, normalised. */
		double rmax = 0.0;
		for (int i = 0; i < 4; i++) {
			double x = ((i & 1) ? c->width - 0.5 : -0.5) - K[2];
			double y = ((i & 2) ? c->height - 0.5 : -0.5) - K[5];
			double r = hypot(x / K[0], y / K[4]);
			rmax = r > rmax ? r : rmax;
		}
		for (int i = 1; i <= MONOTONIC_SAMPLES; i++) {
			double r = rmax * i / MONOTONIC_SAMPLES, r2 = r * r;
			double slope = 1 + r2 * (3 * d[0] + r2 * (5 * d[1] + r2 * 7 * d[4]));
			if (!(slope > 0))
				return fail(field, "dist", err, errlen,
					    "radial distortion folds back at r = %.3g (the image reaches r = %.3g)", r,
					    rmax);
		}
		double r2 = rmax * rmax;
		double scale = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
		if (!(scale >= MIN_CORNER_SCALE && scale <= MAX_CORNER_SCALE))
			return fail(field, "dist", err, errlen, "radial distortion scales the image corner by %.4g (allowed %g .. %g)",
				    scale, MIN_CORNER_SCALE, MAX_CORNER_SCALE);
	}

	if (!all_finite(R, 9))
		return fail(field, "R", err, errlen, "not finite");
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			double dot = 0;
			for (int k = 0; k < 3; k++)
				dot += R[3 * k + i] * R[3 * k + j];
			if (fabs(dot - (i == j)) > 1e-6)
				return fail(field, "R", err, errlen, "not a rotation (R^T R differs from I by %.2g)",
					    fabs(dot - (i == j)));
		}
	if (R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
		    R[2] * (R[3] * R[7] - R[4] * R[6]) < 0)
		return fail(field, "R", err, errlen, "a reflection (det -1), not a rotation");

	if (!all_finite(c->t, 3))
		return fail(field, "t", err, errlen, "not finite");
	{
		double centre[3], dist2 = 0;
		for (int i = 0; i < 3; i++) {
			centre[i] = -(R[i] * c->t[0] + R[3 + i] * c->t[1] + R[6 + i] * c->t[2]);
			dist2 += centre[i] * centre[i];
		}
		if (!(sqrt(dist2) <= DOPPEL_CALIB_MAX_DISTANCE_M))
			return fail(field, "t", err, errlen,
				    "camera centre (%.4g, %.4g, %.4g) m is %.4g m from the origin (at most %g)",
				    centre[0], centre[1], centre[2], sqrt(dist2), DOPPEL_CALIB_MAX_DISTANCE_M);
	}
	return 0;
}
