/* markerset_check.h - the rules a marker-set file must meet, shared by the
 * box's reader (firmware/src/vision/markerset.c) and the host's
 * (host/src/io/marker_set_file.cpp), so that a file one side accepts the
 * other accepts too. Each reader parses its own fields; both apply these
 * limits and this cluster check. */
#ifndef DOPPEL_MARKERSET_CHECK_H
#define DOPPEL_MARKERSET_CHECK_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define DOPPEL_MARKERSET_MAX_MARKERS 32
#define DOPPEL_MARKERSET_MAX_CLUSTERS 8
#define DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS 6
#define DOPPEL_MARKERSET_LABEL_MAX 23          /* characters of a label or name */
#define DOPPEL_MARKERSET_MAX_COORDINATE_M 1.0  /* |p| per axis of a cluster marker */
#define DOPPEL_MARKERSET_MIN_DIAMETER_M 0.001
#define DOPPEL_MARKERSET_MAX_DIAMETER_M 0.1
#define DOPPEL_MARKERSET_MIN_DISTANCE_GAP_M 0.010 /* between any two marker distances */
#define DOPPEL_MARKERSET_SIDE_TOLERANCE_M 0.001   /* side_lengths_m against the coordinates */

/* Checks one rigid cluster: p[0..n-1] its marker coordinates (cluster frame,
 * metres) and, if sides is not NULL (3-marker clusters), its stated side
 * lengths ab, bc, ca. A cluster needs 3 .. DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS
 * markers whose pairwise distances all differ by at least
 * DOPPEL_MARKERSET_MIN_DISTANCE_GAP_M (else they cannot be told apart),
 * and stated sides must match the coordinates.
 * 0, or -EINVAL with *field (if not NULL) set to "markers" or
 * "side_lengths_m.ab" / ".bc" / ".ca" and the problem in err. */
int doppel_cluster_check(const double (*p)[3], int n, const double *sides, const char **field, char *err,
			 size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
