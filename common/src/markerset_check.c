/* markerset_check.c - the shared marker-set rules (see markerset_check.h). */
#include "doppel/markerset_check.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>

static double distance(const double *a, const double *b)
{
	double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
	return sqrt(dx * dx + dy * dy + dz * dz);
}

int doppel_cluster_check(const double (*p)[3], int n, const double *sides, const char **field, char *err,
			 size_t errlen)
{
	double d[DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS * DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS / 2];
	int nd = 0;

	if (field)
		*field = "markers";
	if (err && errlen)
		err[0] = '\0';
	if (n < 3 || n > DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS) {
		snprintf(err, errlen, "%d markers, a cluster needs 3..%d", n, DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS);
		return -EINVAL;
	}
	for (int a = 0; a < n; a++)
		for (int b = a + 1; b < n; b++) {
			d[nd] = distance(p[a], p[b]);
			for (int k = 0; k < nd; k++)
				if (!(fabs(d[k] - d[nd]) >= DOPPEL_MARKERSET_MIN_DISTANCE_GAP_M)) {
					snprintf(err, errlen,
						 "two marker distances (%.4f and %.4f m) differ by less than %.0f mm: the "
						 "markers cannot be told apart",
						 d[k], d[nd], 1000 * DOPPEL_MARKERSET_MIN_DISTANCE_GAP_M);
					return -EINVAL;
				}
			nd++;
		}
	if (sides && n == 3) {
		static const char *names[3] = { "side_lengths_m.ab", "side_lengths_m.bc", "side_lengths_m.ca" };
		static const int pair[3][2] = { { 0, 1 }, { 1, 2 }, { 2, 0 } };
		for (int s = 0; s < 3; s++) {
			double len = distance(p[pair[s][0]], p[pair[s][1]]);
			if (!(fabs(sides[s] - len) <= DOPPEL_MARKERSET_SIDE_TOLERANCE_M)) {
				if (field)
					*field = names[s];
				snprintf(err, errlen, "%.4f m, but the marker coordinates give %.4f m", sides[s], len);
				return -EINVAL;
			}
		}
	}
	return 0;
}
