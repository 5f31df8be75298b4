/* calib_check.h - is a calibrated camera physically plausible?
 *
 * calibration.json is read by the box (firmware/, doppel-recon, doppel-capd)
 * and by doppel-calib (calibration-rig/). Both readers run this one check
 * after parsing, so a file one side accepts the other accepts too, and an
 * absurd file (fx = 1e308, distortion of 1e12, a camera a kilometre away,
 * a 30000 x 30000 image) is refused before anything is allocated for it.
 *
 * Rules (limits below):
 *  - image size within 16 .. DOPPEL_CALIB_MAX_SIDE pixels per side;
 *  - K = [fx,s,cx, 0,fy,cy, 0,0,1], all finite; a field of view between 5 and
 *    170 degrees along each axis; fx/fy within 0.5 .. 2; |s| <= 0.05 fx; the
 *    principal point inside the image;
 *  - distortion (k1, k2, p1, p2, k3) finite, |p1|, |p2| <= 0.1, the radial
 *    mapping r -> r (1 + k1 r^2 + k2 r^4 + k3 r^6) strictly increasing out to
 *    the image corner farthest from the principal point, and scaling that
 *    corner by 0.2 .. 5;
 *  - R a rotation (orthonormal within 1e-6, det +1), t finite, and the
 *    camera centre -R^T t within DOPPEL_CALIB_MAX_DISTANCE_M of the origin.
 */
#ifndef DOPPEL_CALIB_CHECK_H
#define DOPPEL_CALIB_CHECK_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define DOPPEL_CALIB_MAX_SIDE 4096
#define DOPPEL_CALIB_MAX_DISTANCE_M 20.0

struct doppel_camera_params {
	int width, height;
	double K[9];    /* row-major */
	double dist[5]; /* k1, k2, p1, p2, k3 */
	double R[9];    /* world -> camera rotation, row-major */
	double t[3];    /* x_cam = R x_world + t, metres */
};

/* 0 when the camera is plausible. Otherwise -EINVAL; *field (if not NULL)
 * gets the key at fault ("width", "height", "K", "dist", "R" or "t") and err
 * (at most errlen bytes, always terminated) the problem in a few words. */
int doppel_camera_check(const struct doppel_camera_params *c, const char **field, char *err,
			size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
