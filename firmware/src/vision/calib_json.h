/* calib_json.h - read and write calibration.json (schema in DESIGN.md).
 *
 * The only file I/O of the vision library, kept at the edge. Everything in
 * the file is validated; an error message names the file, the key and the
 * problem in one line, e.g.
 *   "rig.json: cameras[1].K: expected 9 numbers, got 8".
 * Keys the reader does not know are ignored.
 */
#ifndef DOPPEL_VISION_CALIB_JSON_H
#define DOPPEL_VISION_CALIB_JSON_H

#include <stddef.h>
#include <stdio.h>

#include "vision/camera.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CALIB_MAX_CAMERAS 8

struct calib {
	int ncams;
	struct camera cams[CALIB_MAX_CAMERAS];
};

/* Parses calibration JSON text; name is used in messages. 0, or -EINVAL
 * (message in err, at most errlen bytes, always terminated). */
int calib_json_parse(const char *text, size_t len, const char *name, struct calib *out, char *err,
		size_t errlen);

/* Reads and parses a file. 0, -errno of the failed open/read (message in
 * err) or -EINVAL. */
int calib_json_load(const char *path, struct calib *out, char *err, size_t errlen);

/* Writes calibration JSON for the cameras to f (doubles to 17 digits, so
 * they read back exactly). 0 or -EIO. */
int calib_json_write(FILE *f, const struct calib *c);

/* Writes a calibration.json for the cameras, atomically (a temporary file
 * in the same folder, renamed into place). 0 or -errno. */
int calib_json_save(const char *path, const struct calib *c);

#ifdef __cplusplus
}
#endif
#endif
