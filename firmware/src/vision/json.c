/* json.c - checked JSON field access (see json.h). */
#define _POSIX_C_SOURCE 200809L
#include "vision/json.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int read_whole_file(const char *path, char **text, size_t *len)
{
	FILE *f = fopen(path, "rb");
	char *buf = NULL;
	size_t cap = 0, n = 0;
	int rc = 0;

	struct stat st;
	if (!f)
		return -errno;
	if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
		fclose(f);
		return -EISDIR;
	}
	for (;;) {
		size_t got;
		if (n + 4096 + 1 > cap) {
			char *nb;
			cap = cap ? cap * 2 : 65536;
			if (cap > (64u << 20)) { /* a calibration file is small */
				rc = -EFBIG;
				break;
			}
			nb = realloc(buf, cap);
			if (!nb) {
				rc = -ENOMEM;
				break;
			}
			buf = nb;
		}
		got = fread(buf + n, 1, cap - n - 1, f);
		n += got;
		if (got == 0) {
			if (ferror(f))
				rc = -EIO;
			break;
		}
	}
	fclose(f);
	if (rc) {
		free(buf);
		return rc;
	}
	buf[n] = '\0';
	*text = buf;
	*len = n;
	return 0;
}

int json_read_file(const char *path, char **text, size_t *len, char *err, size_t errlen)
{
	int rc = read_whole_file(path, text, len);

	if (rc && err && errlen)
		snprintf(err, errlen, "%s: cannot read: %s", path, strerror(-rc));
	return rc;
}

/* The path of the first key used twice in an object at or below node, or
 * 0 when there is none. */
#define JSON_MAX_MEMBERS 1024 /* per object or array: far above any real file */

static int find_duplicate(const cJSON *node, char *path, size_t pathlen, size_t used, int *too_many)
{
	int idx = 0;

	for (const cJSON *c = node->child; c; c = c->next, idx++) {
		size_t n;
		if (idx >= JSON_MAX_MEMBERS) {
			*too_many = 1;
			return 1;
		}
		if (cJSON_IsObject(node)) {
			for (const cJSON *d = node->child; d != c; d = d->next)
				if (c->string && d->string && strcmp(c->string, d->string) == 0) {
					snprintf(path + used, pathlen - used, "%s%s", used ? "." : "",
						 c->string);
					return 1;
				}
			n = (size_t)snprintf(path + used, pathlen - used, "%s%s", used ? "." : "",
					     c->string ? c->string : "");
		} else {
			n = (size_t)snprintf(path + used, pathlen - used, "[%d]", idx);
		}
		if (used + n >= pathlen)
			n = pathlen - 1 - used;
		if ((cJSON_IsObject(c) || cJSON_IsArray(c)) &&
		    find_duplicate(c, path, pathlen, used + n, too_many))
			return 1;
		path[used] = '\0';
	}
	return 0;
}

int json_parse_document(const char *text, size_t len, const char *name, cJSON **root, char *err,
			size_t errlen)
{
	const char *end = NULL;
	char path[128] = "";
	int too_many = 0;

	size_t lead = 0;
	*root = NULL;
	/* text need not end in a NUL: never read past len. */
	while (lead < len && (text[lead] == ' ' || text[lead] == '\t' || text[lead] == '\r' || text[lead] == '\n'))
		lead++;
	if (lead == len)
		return json_fail(err, errlen, name, "(document)", "empty file");
	*root = cJSON_ParseWithLengthOpts(text, len, &end, 0);
	if (!*root)
		return json_fail(err, errlen, name, "(document)", "not valid JSON");
	for (const char *p = end; p < text + len; p++) {
		if (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
			continue;
		cJSON_Delete(*root);
		*root = NULL;
		return json_fail(err, errlen, name, "(document)", "%s at byte %zu after the JSON",
				 *p ? "trailing bytes" : "NUL byte", (size_t)(p - text));
	}
	if (find_duplicate(*root, path, sizeof(path), 0, &too_many)) {
		cJSON_Delete(*root);
		*root = NULL;
		if (too_many)
			return json_fail(err, errlen, name, path[0] ? path : "(document)",
					 "more than %d members", JSON_MAX_MEMBERS);
		return json_fail(err, errlen, name, path, "duplicate key");
	}
	return 0;
}

int json_fail(char *err, size_t errlen, const char *name, const char *key, const char *fmt, ...)
{
	va_list ap;
	int k;

	if (!err || errlen == 0)
		return -EINVAL;
	k = snprintf(err, errlen, "%s: %s: ", name, key);
	if (k >= 0 && (size_t)k < errlen) {
		va_start(ap, fmt);
		vsnprintf(err + k, errlen - (size_t)k, fmt, ap);
		va_end(ap);
	}
	return -EINVAL;
}

int json_numbers(const cJSON *item, double *out, int n, const char *name, const char *key,
		 char *err, size_t errlen)
{
	int got, i = 0;
	const cJSON *e;

	if (!item)
		return json_fail(err, errlen, name, key, "missing");
	if (!cJSON_IsArray(item))
		return json_fail(err, errlen, name, key, "expected an array of %d numbers", n);
	got = cJSON_GetArraySize(item);
	if (got != n)
		return json_fail(err, errlen, name, key, "expected %d numbers, got %d", n, got);
	cJSON_ArrayForEach(e, item) {
		if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble))
			return json_fail(err, errlen, name, key, "element %d is not a finite number", i);
		out[i++] = e->valuedouble;
	}
	return 0;
}

int json_int(const cJSON *obj, const char *field, long lo, long hi, long *out, const char *name,
	     const char *key, char *err, size_t errlen)
{
	const cJSON *e = cJSON_GetObjectItemCaseSensitive(obj, field);
	double v;

	if (!e)
		return json_fail(err, errlen, name, key, "missing");
	if (!cJSON_IsNumber(e))
		return json_fail(err, errlen, name, key, "expected an integer in %ld..%ld", lo, hi);
	v = e->valuedouble;
	if (!(v >= (double)lo && v <= (double)hi) || v != floor(v))
		return json_fail(err, errlen, name, key, "%g is not an integer in %ld..%ld", v, lo, hi);
	*out = (long)v;
	return 0;
}
