/* calib_json.c - calibration.json reader and writer (see calib_json.h). */
#include "vision/calib_json.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "doppel/calib_check.h"
#include "io/atomic_file.h"
#include "vision/json.h"

static int parse_camera(const cJSON *jc, int idx, const char *name, struct camera *c, char *err,
			size_t errlen)
{
	char key[64];
	long v;
	const cJSON *e;
	int rc;

	memset(c, 0, sizeof(*c));
	if (!cJSON_IsObject(jc)) {
		snprintf(key, sizeof(key), "cameras[%d]", idx);
		return json_fail(err, errlen, name, key, "expected an object");
	}
#define KEY(field) (snprintf(key, sizeof(key), "cameras[%d].%s", idx, field), key)
	if ((rc = json_int(jc, "id", 0, 255, &v, name, KEY("id"), err, errlen)))
		return rc;
	c->id = (int)v;
	if ((rc = json_int(jc, "width", 1, 65535, &v, name, KEY("width"), err, errlen)))
		return rc;
	c->width = (int)v;
	if ((rc = json_int(jc, "height", 1, 65535, &v, name, KEY("height"), err, errlen)))
		return rc;
	c->height = (int)v;
	e = cJSON_GetObjectItemCaseSensitive(jc, "serial");
	if (e) {
		if (!cJSON_IsString(e) || strlen(e->valuestring) >= CAMERA_SERIAL_MAX)
			return json_fail(err, errlen, name, KEY("serial"),
					 "expected a string of at most %d characters",
					 CAMERA_SERIAL_MAX - 1);
		strcpy(c->serial, e->valuestring);
	}
	if ((rc = json_numbers(cJSON_GetObjectItemCaseSensitive(jc, "K"), c->K, 9, name, KEY("K"),
			       err, errlen)))
		return rc;
	if (!(c->K[0] > 0) || !(c->K[4] > 0) || c->K[3] != 0 || c->K[6] != 0 || c->K[7] != 0 ||
	    c->K[8] != 1)
		return json_fail(err, errlen, name, KEY("K"),
				 "expected [fx,s,cx, 0,fy,cy, 0,0,1] with fx, fy > 0");
	if ((rc = json_numbers(cJSON_GetObjectItemCaseSensitive(jc, "dist"), c->dist, 5, name,
			       KEY("dist"), err, errlen)))
		return rc;
	if ((rc = json_numbers(cJSON_GetObjectItemCaseSensitive(jc, "R"), c->R, 9, name, KEY("R"),
			       err, errlen)))
		return rc;
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			double d = 0;
			for (int k = 0; k < 3; k++)
				d += c->R[3 * k + i] * c->R[3 * k + j];
			if (fabs(d - (i == j)) > 1e-6)
				return json_fail(err, errlen, name, KEY("R"),
						 "not a rotation (R^T R differs from I by %.2g)",
						 fabs(d - (i == j)));
		}
	{
		const double *R = c->R;
		double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
			     R[2] * (R[3] * R[7] - R[4] * R[6]);
		if (det < 0)
			return json_fail(err, errlen, name, KEY("R"), "a reflection (det -1), not a rotation");
	}
	if ((rc = json_numbers(cJSON_GetObjectItemCaseSensitive(jc, "t"), c->t, 3, name, KEY("t"),
			       err, errlen)))
		return rc;
	e = cJSON_GetObjectItemCaseSensitive(jc, "rms_px");
	if (e) {
		if (!cJSON_IsNumber(e) || !(e->valuedouble >= 0))
			return json_fail(err, errlen, name, KEY("rms_px"), "expected a number >= 0");
		c->rms_px = e->valuedouble;
	}
	{
		/* The plausibility check shared with doppel-calib (common/). */
		struct doppel_camera_params p;
		const char *field = "";
		char why[200];
		p.width = c->width;
		p.height = c->height;
		memcpy(p.K, c->K, sizeof(p.K));
		memcpy(p.dist, c->dist, sizeof(p.dist));
		memcpy(p.R, c->R, sizeof(p.R));
		memcpy(p.t, c->t, sizeof(p.t));
		if (doppel_camera_check(&p, &field, why, sizeof(why)))
			return json_fail(err, errlen, name, KEY(field), "%s", why);
	}
#undef KEY
	return 0;
}

int calib_json_parse(const char *text, size_t len, const char *name, struct calib *out, char *err,
		size_t errlen)
{
	cJSON *root;
	const cJSON *e, *cams, *jc;
	int rc = 0, i = 0;

	if (err && errlen)
		err[0] = '\0';
	memset(out, 0, sizeof(*out));
	if ((rc = json_parse_document(text, len, name, &root, err, errlen)))
		return rc;
	if (!cJSON_IsObject(root)) {
		rc = json_fail(err, errlen, name, "(document)", "expected an object");
		goto out;
	}
	e = cJSON_GetObjectItemCaseSensitive(root, "format");
	if (!cJSON_IsString(e) || strcmp(e->valuestring, "doppel-calibration") != 0) {
		rc = json_fail(err, errlen, name, "format", "expected \"doppel-calibration\"");
		goto out;
	}
	{
		long v;
		if ((rc = json_int(root, "version", 1, 1, &v, name, "version", err, errlen)))
			goto out;
	}
	cams = cJSON_GetObjectItemCaseSensitive(root, "cameras");
	if (!cJSON_IsArray(cams) || cJSON_GetArraySize(cams) < 1 ||
	    cJSON_GetArraySize(cams) > CALIB_MAX_CAMERAS) {
		rc = json_fail(err, errlen, name, "cameras", "expected an array of 1..%d cameras",
			       CALIB_MAX_CAMERAS);
		goto out;
	}
	cJSON_ArrayForEach(jc, cams) {
		if ((rc = parse_camera(jc, i, name, &out->cams[i], err, errlen)))
			goto out;
		for (int k = 0; k < i; k++)
			if (out->cams[k].id == out->cams[i].id) {
				char key[32];
				snprintf(key, sizeof(key), "cameras[%d].id", i);
				rc = json_fail(err, errlen, name, key, "id %d is used twice", out->cams[i].id);
				goto out;
			}
		i++;
	}
	out->ncams = i;
out:
	cJSON_Delete(root);
	if (rc)
		memset(out, 0, sizeof(*out));
	return rc;
}

int calib_json_load(const char *path, struct calib *out, char *err, size_t errlen)
{
	char *text;
	size_t len;
	int rc = json_read_file(path, &text, &len, err, errlen);

	if (rc)
		return rc;
	rc = calib_json_parse(text, len, path, out, err, errlen);
	free(text);
	return rc;
}

int calib_json_write(FILE *f, const struct calib *c)
{
	fprintf(f, "{ \"format\": \"doppel-calibration\", \"version\": 1,\n  \"cameras\": [\n");
	for (int i = 0; i < c->ncams; i++) {
		const struct camera *k = &c->cams[i];
		char serial[CAMERA_SERIAL_MAX];
		/* Serials are plain ids; anything JSON would need escaped becomes '_'. */
		for (size_t j = 0; j < sizeof(serial); j++) {
			char ch = k->serial[j];
			serial[j] = (ch == '"' || ch == '\\' || (ch > 0 && ch < 0x20)) ? '_' : ch;
			if (!ch)
				break;
		}
		serial[sizeof(serial) - 1] = '\0';
		fprintf(f, "    { \"id\": %d, \"serial\": \"%s\", \"width\": %d, \"height\": %d,\n", k->id,
			serial, k->width, k->height);
		fprintf(f, "      \"K\": [");
		for (int j = 0; j < 9; j++)
			fprintf(f, "%s%.17g", j ? ", " : "", k->K[j]);
		fprintf(f, "],\n      \"dist\": [");
		for (int j = 0; j < 5; j++)
			fprintf(f, "%s%.17g", j ? ", " : "", k->dist[j]);
		fprintf(f, "],\n      \"R\": [");
		for (int j = 0; j < 9; j++)
			fprintf(f, "%s%.17g", j ? ", " : "", k->R[j]);
		fprintf(f, "],\n      \"t\": [");
		for (int j = 0; j < 3; j++)
			fprintf(f, "%s%.17g", j ? ", " : "", k->t[j]);
		fprintf(f, "], \"rms_px\": %.17g }%s\n", k->rms_px, i + 1 < c->ncams ? "," : "");
	}
	fprintf(f, "  ] }\n");
	return ferror(f) ? -EIO : 0;
}

int calib_json_save(const char *path, const struct calib *c)
{
	/* Atomic and synced: the calibration the daemon starts from must never
	 * be half a file. */
	struct atomic_file out;
	char err[64];
	int rc = atomic_file_open(&out, path, ATOMIC_FILE_FSYNC, err, sizeof(err));

	if (rc)
		return rc;
	if ((rc = calib_json_write(out.f, c))) {
		atomic_file_abort(&out);
		return rc;
	}
	return atomic_file_commit(&out, err, sizeof(err));
}
