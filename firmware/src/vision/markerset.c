/* markerset.c - marker-set JSON reader (see markerset.h). */
#include "vision/markerset.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vision/json.h"

static int role_of(const char *label)
{
	static const struct { const char *name; int role; } roles[] = {
		{ "lhand", MARKERSET_ROLE_LHAND }, { "rhand", MARKERSET_ROLE_RHAND },
		{ "lfoot", MARKERSET_ROLE_LFOOT }, { "rfoot", MARKERSET_ROLE_RFOOT },
	};
	for (size_t i = 0; i < sizeof(roles) / sizeof(roles[0]); i++)
		if (strcmp(label, roles[i].name) == 0)
			return roles[i].role;
	return MARKERSET_ROLE_OTHER;
}

static int get_string(const cJSON *obj, const char *field, char *dst, const char *name,
		      const char *key, char *err, size_t errlen)
{
	const cJSON *e = cJSON_GetObjectItemCaseSensitive(obj, field);
	if (!e)
		return json_fail(err, errlen, name, key, "missing");
	if (!cJSON_IsString(e) || e->valuestring[0] == '\0' ||
	    strlen(e->valuestring) >= MARKERSET_LABEL_MAX)
		return json_fail(err, errlen, name, key, "expected a string of 1..%d characters",
				 MARKERSET_LABEL_MAX - 1);
	strcpy(dst, e->valuestring);
	return 0;
}

static int parse_doc(const cJSON *root, const char *name, struct markerset *ms, char *err,
		     size_t errlen)
{
	const cJSON *e, *arr, *it;
	char key[80];
	int rc, i;

	if (!cJSON_IsObject(root))
		return json_fail(err, errlen, name, "(document)", "expected an object");
	e = cJSON_GetObjectItemCaseSensitive(root, "format");
	if (!cJSON_IsString(e) || strcmp(e->valuestring, "doppel-markerset") != 0)
		return json_fail(err, errlen, name, "format", "expected \"doppel-markerset\"");
	{
		long v;
		if ((rc = json_int(root, "version", 1, 1, &v, name, "version", err, errlen)))
			return rc;
	}
	if ((rc = get_string(root, "name", ms->name, name, "name", err, errlen)))
		return rc;
	e = cJSON_GetObjectItemCaseSensitive(root, "marker_diameter_m");
	if (!cJSON_IsNumber(e) || !(e->valuedouble >= DOPPEL_MARKERSET_MIN_DIAMETER_M &&
				    e->valuedouble <= DOPPEL_MARKERSET_MAX_DIAMETER_M))
		return json_fail(err, errlen, name, "marker_diameter_m", "expected a number in %g..%g",
				 DOPPEL_MARKERSET_MIN_DIAMETER_M, DOPPEL_MARKERSET_MAX_DIAMETER_M);
	ms->marker_diameter = e->valuedouble;

	/* Clusters first: markers refer to them by segment name. */
	arr = cJSON_GetObjectItemCaseSensitive(root, "clusters");
	if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) > MARKERSET_MAX_CLUSTERS)
		return json_fail(err, errlen, name, "clusters", "expected an array of at most %d clusters",
				 MARKERSET_MAX_CLUSTERS);
	i = 0;
	cJSON_ArrayForEach(it, arr) {
		snprintf(key, sizeof(key), "clusters[%d].segment", i);
		if (!cJSON_IsObject(it))
			return json_fail(err, errlen, name, key, "cluster is not an object");
		if ((rc = get_string(it, "segment", ms->clusters[i].segment, name, key, err, errlen)))
			return rc;
		for (int k = 0; k < i; k++)
			if (!strcmp(ms->clusters[k].segment, ms->clusters[i].segment))
				return json_fail(err, errlen, name, key, "segment \"%s\" is used twice",
						 ms->clusters[i].segment);
		i++;
	}
	ms->nclusters = i;

	arr = cJSON_GetObjectItemCaseSensitive(root, "markers");
	if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) < 1 ||
	    cJSON_GetArraySize(arr) > MARKERSET_MAX_MARKERS)
		return json_fail(err, errlen, name, "markers", "expected an array of 1..%d markers",
				 MARKERSET_MAX_MARKERS);
	i = 0;
	cJSON_ArrayForEach(it, arr) {
		struct markerset_marker *m = &ms->markers[i];
		long v;

		snprintf(key, sizeof(key), "markers[%d]", i);
		if (!cJSON_IsObject(it))
			return json_fail(err, errlen, name, key, "marker is not an object");
		snprintf(key, sizeof(key), "markers[%d].label", i);
		if ((rc = get_string(it, "label", m->label, name, key, err, errlen)))
			return rc;
		snprintf(key, sizeof(key), "markers[%d].wire_id", i);
		if ((rc = json_int(it, "wire_id", 0, 254, &v, name, key, err, errlen)))
			return rc;
		m->wire_id = (int)v;
		for (int k = 0; k < i; k++) {
			if (!strcmp(ms->markers[k].label, m->label))
				return json_fail(err, errlen, name, key, "label \"%s\" is used twice", m->label);
			if (ms->markers[k].wire_id == m->wire_id)
				return json_fail(err, errlen, name, key, "wire id %d is used twice", m->wire_id);
		}
		e = cJSON_GetObjectItemCaseSensitive(it, "cluster");
		if (e) {
			int c;
			struct markerset_cluster *cl;
			snprintf(key, sizeof(key), "markers[%d].cluster", i);
			if (!cJSON_IsString(e))
				return json_fail(err, errlen, name, key, "expected a segment name");
			for (c = 0; c < ms->nclusters; c++)
				if (!strcmp(ms->clusters[c].segment, e->valuestring))
					break;
			if (c == ms->nclusters)
				return json_fail(err, errlen, name, key, "no cluster \"%s\"", e->valuestring);
			cl = &ms->clusters[c];
			if (cl->nmarkers >= MARKERSET_MAX_CLUSTER_MARKERS)
				return json_fail(err, errlen, name, key, "cluster \"%s\" has more than %d markers",
						 cl->segment, MARKERSET_MAX_CLUSTER_MARKERS);
			cl->marker[cl->nmarkers++] = i;
			m->cluster = c;
			m->role = MARKERSET_ROLE_CLUSTER;
			snprintf(key, sizeof(key), "markers[%d].p", i);
			if ((rc = json_numbers(cJSON_GetObjectItemCaseSensitive(it, "p"), m->p, 3, name, key,
					       err, errlen)))
				return rc;
			for (int k = 0; k < 3; k++)
				if (fabs(m->p[k]) > DOPPEL_MARKERSET_MAX_COORDINATE_M)
					return json_fail(err, errlen, name, key, "coordinates must be within %g m",
							 DOPPEL_MARKERSET_MAX_COORDINATE_M);
		} else {
			m->cluster = -1;
			m->role = role_of(m->label);
		}
		i++;
	}
	ms->nmarkers = i;

	/* Each cluster: the geometry rules shared with the host (common/). */
	arr = cJSON_GetObjectItemCaseSensitive(root, "clusters");
	i = 0;
	cJSON_ArrayForEach(it, arr) {
		const struct markerset_cluster *cl = &ms->clusters[i];
		const cJSON *sides = cJSON_GetObjectItemCaseSensitive(it, "side_lengths_m");
		double p[MARKERSET_MAX_CLUSTER_MARKERS][3], side[3];
		const char *field = "markers";
		char why[200];

		for (int a = 0; a < cl->nmarkers; a++)
			memcpy(p[a], ms->markers[cl->marker[a]].p, sizeof(p[a]));
		if (cJSON_IsObject(sides)) {
			static const char *names[3] = { "ab", "bc", "ca" };
			for (int k = 0; k < 3; k++) {
				const cJSON *v = cJSON_GetObjectItemCaseSensitive(sides, names[k]);
				snprintf(key, sizeof(key), "clusters[%d].side_lengths_m.%s", i, names[k]);
				if (!cJSON_IsNumber(v))
					return json_fail(err, errlen, name, key, "expected a number");
				side[k] = v->valuedouble;
			}
		}
		if (doppel_cluster_check((const double(*)[3])p, cl->nmarkers, cJSON_IsObject(sides) ? side : NULL,
					 &field, why, sizeof(why))) {
			snprintf(key, sizeof(key), "clusters[%d].%s", i, field);
			return json_fail(err, errlen, name, key, "cluster \"%s\": %s", cl->segment, why);
		}
		i++;
	}
	return 0;
}

int markerset_parse(const char *text, size_t len, const char *name, struct markerset *out,
		    char *err, size_t errlen)
{
	cJSON *root;
	int rc;

	if (err && errlen)
		err[0] = '\0';
	memset(out, 0, sizeof(*out));
	if ((rc = json_parse_document(text, len, name, &root, err, errlen)))
		return rc;
	rc = parse_doc(root, name, out, err, errlen);
	cJSON_Delete(root);
	if (rc)
		memset(out, 0, sizeof(*out));
	return rc;
}

int markerset_load(const char *path, struct markerset *out, char *err, size_t errlen)
{
	char *text;
	size_t len;
	int rc = json_read_file(path, &text, &len, err, errlen);

	if (rc)
		return rc;
	rc = markerset_parse(text, len, path, out, err, errlen);
	free(text);
	return rc;
}

int markerset_find_wire(const struct markerset *ms, int wire_id)
{
	for (int i = 0; i < ms->nmarkers; i++)
		if (ms->markers[i].wire_id == wire_id)
			return i;
	return -1;
}
