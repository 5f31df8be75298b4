/* out_file.c - atomic tool outputs (see out_file.h). */
#include "out_file.h"

#include <errno.h>
#include <string.h>

#define OUT_ERR_MAX 4608 /* a path and a sentence */

int out_file_open(struct out_file *o, const char *prog, const char *path)
{
	char err[OUT_ERR_MAX];
	int rc = atomic_file_open(&o->a, path, ATOMIC_FILE_STDOUT, err, sizeof(err));

	o->f = o->a.f;
	if (rc)
		fprintf(stderr, "%s: %s\n", prog, err);
	return rc;
}

int out_file_commit(struct out_file *o, const char *prog)
{
	char err[OUT_ERR_MAX];
	int in_place = o->a.tmp == NULL;

	o->f = NULL;
	if (atomic_file_commit(&o->a, err, sizeof(err))) {
		fprintf(stderr, "%s: %s%s\n", prog, err, in_place ? "" : "; the old file is left as it was");
		return -EIO;
	}
	return 0;
}

void out_file_abort(struct out_file *o)
{
	o->f = NULL;
	atomic_file_abort(&o->a);
}

int out_file_close_stdout(const char *prog)
{
	if (fflush(stdout) != 0 || ferror(stdout)) {
		fprintf(stderr, "%s: standard output: write error (%s)\n", prog, strerror(errno ? errno : EIO));
		return -EIO;
	}
	return 0;
}
