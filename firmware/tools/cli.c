/* cli.c - checked option values (see cli.h). */
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

int cli_long(const char *prog, const char *opt, const char *s, long lo, long hi, long *out)
{
	char *end;
	long v;
	errno = 0;
	v = strtol(s, &end, 10);
	if (errno || end == s || *end || v < lo || v > hi) {
		fprintf(stderr, "%s: %s: \"%s\" is not an integer in %ld..%ld\n", prog, opt, s, lo, hi);
		return -1;
	}
	*out = v;
	return 0;
}

int cli_double(const char *prog, const char *opt, const char *s, double lo, double hi, double *out)
{
	char *end;
	double v;
	errno = 0;
	v = strtod(s, &end);
	if (errno || end == s || *end || !isfinite(v) || v < lo || v > hi) {
		fprintf(stderr, "%s: %s: \"%s\" is not a number in %g..%g\n", prog, opt, s, lo, hi);
		return -1;
	}
	*out = v;
	return 0;
}

void cli_bad_option(const char *prog, int c, const char *arg)
{
	fprintf(stderr, "%s: %s: %s (see --help)\n", prog, arg, c == ':' ? "needs a value" : "unknown option");
}
