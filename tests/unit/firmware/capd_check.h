/* capd_check.h - the few assertion helpers of the doppel-capd C tests: a
 * failed check prints file:line and the expression and counts a failure;
 * the test's exit code is the failure count (0 = pass). */
#ifndef DOPPEL_TEST_CAPD_CHECK_H
#define DOPPEL_TEST_CAPD_CHECK_H

#include <errno.h>
#include <stdio.h>
#include <string.h>

static int check_failures;

#define CHECK(cond, ...)                                                                  \
	do {                                                                              \
		if (!(cond)) {                                                            \
			fprintf(stderr, "%s:%d: CHECK(%s) failed: ", __FILE__, __LINE__, #cond); \
			fprintf(stderr, __VA_ARGS__);                                     \
			fputc('\n', stderr);                                              \
			check_failures++;                                                 \
		}                                                                         \
	} while (0)

#define CHECK_EQ(a, b, what) CHECK((a) == (b), "%s: got %lld, want %lld", what, (long long)(a), (long long)(b))
#define CHECK_HAS(text, part, what) CHECK(strstr((text), (part)) != NULL, "%s: '%s' lacks '%s'", what, text, part)

#define CHECK_DONE()                                                                      \
	do {                                                                              \
		if (check_failures)                                                       \
			fprintf(stderr, "%d check(s) failed\n", check_failures);          \
		return check_failures ? 1 : 0;                                            \
	} while (0)

#endif
