/* out_file.h - the tools' outputs, written atomically through
 * io/atomic_file.h ("-" is standard output), with errors printed as
 * "prog: path: problem" on stderr. */
#ifndef DOPPEL_TOOLS_OUT_FILE_H
#define DOPPEL_TOOLS_OUT_FILE_H

#include <stdio.h>

#include "io/atomic_file.h"

struct out_file {
	FILE *f; /* write here */
	struct atomic_file a;
};

/* Opens the output. 0, or -errno with "path: cannot create: reason" printed
 * after "prog: " on stderr. */
int out_file_open(struct out_file *o, const char *prog, const char *path);

/* Flushes, closes and renames into place. 0, or -EIO with
 * "prog: path: write error (reason)" printed; the target is then left as it
 * was. */
int out_file_commit(struct out_file *o, const char *prog);

/* Closes and removes the temporary (the target is left as it was). */
void out_file_abort(struct out_file *o);

/* At the end of a tool that wrote to stdout: flushes it and reports a write
 * error ("prog: standard output: write error"). 0 or -EIO. */
int out_file_close_stdout(const char *prog);

#endif
