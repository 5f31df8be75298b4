/* json.h - shared helpers of the JSON readers (calib_json.c,
 * markerset.c): file slurping and checked field access with one-line
 * errors. Internal to the vision library. */
#ifndef DOPPEL_VISION_JSON_H
#define DOPPEL_VISION_JSON_H

#include <stddef.h>

#include <cjson/cJSON.h>

/* Reads a whole file into a NUL-terminated malloc'd buffer (the caller
 * frees it). 0, or -errno with "path: cannot read: reason" in err. */
int json_read_file(const char *path, char **text, size_t *len, char *err, size_t errlen);

/* Parses a whole JSON document of len bytes. Strict, so that every reader
 * of a file reads it the same way: bytes after the JSON other than
 * whitespace (a NUL included) and an object key that appears twice are
 * errors, e.g. "rig.json: cameras[0].width: duplicate key". 0 with *root
 * set (the caller cJSON_Delete()s it), or -EINVAL. */
int json_parse_document(const char *text, size_t len, const char *name, cJSON **root, char *err,
			size_t errlen);

/* Formats "name: key: msg" into err. Always returns -EINVAL. */
int json_fail(char *err, size_t errlen, const char *name, const char *key, const char *fmt, ...)
	__attribute__((format(printf, 5, 6)));

/* Reads n finite numbers from array item into out. 0 or -EINVAL. */
int json_numbers(const cJSON *item, double *out, int n, const char *name, const char *key,
		 char *err, size_t errlen);

/* Reads an integer in [lo, hi]. 0 or -EINVAL. */
int json_int(const cJSON *obj, const char *field, long lo, long hi, long *out, const char *name,
	     const char *key, char *err, size_t errlen);

#endif
