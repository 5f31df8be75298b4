/* markerset.h - marker-set geometry (data/markersets/NAME.json).
 *
 * Rigid clusters (>= 3 markers, coordinates in the cluster frame) and
 * single markers whose role (left/right hand/foot) comes from the label.
 * The human-model fields of the file are for the host and are ignored.
 */
#ifndef DOPPEL_VISION_MARKERSET_H
#define DOPPEL_VISION_MARKERSET_H

#include "doppel/markerset_check.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The limits shared with the host's reader (common/). */
#define MARKERSET_MAX_MARKERS DOPPEL_MARKERSET_MAX_MARKERS
#define MARKERSET_MAX_CLUSTERS DOPPEL_MARKERSET_MAX_CLUSTERS
#define MARKERSET_MAX_CLUSTER_MARKERS DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS
#define MARKERSET_LABEL_MAX (DOPPEL_MARKERSET_LABEL_MAX + 1) /* with the NUL */

enum markerset_role {
	MARKERSET_ROLE_CLUSTER = 0,
	MARKERSET_ROLE_LHAND,
	MARKERSET_ROLE_RHAND,
	MARKERSET_ROLE_LFOOT,
	MARKERSET_ROLE_RFOOT,
	MARKERSET_ROLE_OTHER, /* a single marker with no known role: never labelled */
};

struct markerset_marker {
	char label[MARKERSET_LABEL_MAX];
	int wire_id;   /* 0..254 */
	int cluster;   /* index into clusters, -1 for a single marker */
	int role;      /* enum markerset_role */
	double p[3];   /* cluster frame, metres (clusters only) */
};

struct markerset_cluster {
	char segment[MARKERSET_LABEL_MAX];
	int nmarkers;
	int marker[MARKERSET_MAX_CLUSTER_MARKERS]; /* indices into markers */
};

struct markerset {
	char name[MARKERSET_LABEL_MAX];
	double marker_diameter; /* metres */
	int nmarkers;
	struct markerset_marker markers[MARKERSET_MAX_MARKERS];
	int nclusters; /* cluster index = segment id on the wire */
	struct markerset_cluster clusters[MARKERSET_MAX_CLUSTERS];
};

/* Parses marker-set JSON; name is used in messages. Checks the format,
 * unique labels and wire ids, cluster membership, and that the listed
 * side_lengths_m agree with the marker coordinates within 1 mm. 0 or
 * -EINVAL with a one-line message in err. */
int markerset_parse(const char *text, size_t len, const char *name, struct markerset *out,
		    char *err, size_t errlen);
int markerset_load(const char *path, struct markerset *out, char *err, size_t errlen);

/* Index of the marker with this wire id, or -1. */
int markerset_find_wire(const struct markerset *ms, int wire_id);

#ifdef __cplusplus
}
#endif
#endif
