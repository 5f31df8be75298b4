/* atomic_file.h - every file the box and its tools write goes through here:
 * into a temporary file beside the target, renamed over it only when every
 * write, the flush (and the fsync, when asked) and the close succeeded. A
 * failing run (bad input, a full disk, a crash) never leaves a good file
 * truncated or replaced by half a file.
 *
 * The target "-" is standard output (when allowed). An existing target that
 * is not a regular file (/dev/null, /dev/full, a FIFO) is written in place:
 * renaming over a device node would replace it. A directory is refused at
 * open, before any work is done. Errors are "PATH: what: reason" in err. */
#ifndef DOPPEL_IO_ATOMIC_FILE_H
#define DOPPEL_IO_ATOMIC_FILE_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

enum atomic_file_flags {
	ATOMIC_FILE_STDOUT = 1, /* "-" means standard output */
	ATOMIC_FILE_FSYNC = 2,  /* fsync before the rename (recordings, logs) */
};

struct atomic_file {
	FILE *f;    /* write here */
	char *path; /* the target (owned) */
	char *tmp;  /* the temporary, NULL when written in place or to stdout */
	int flags;
};

/* Opens the output. 0, or -errno with err = "PATH: cannot create: reason". */
int atomic_file_open(struct atomic_file *a, const char *path, int flags, char *err, size_t errlen);

/* Flushes, (fsyncs,) closes and renames into place; frees a. 0, or -errno
 * with err = "PATH: write error (reason)"; the target is then left as it
 * was. */
int atomic_file_commit(struct atomic_file *a, char *err, size_t errlen);

/* Closes and removes the temporary; the target is left as it was. */
void atomic_file_abort(struct atomic_file *a);

#ifdef __cplusplus
}
#endif
#endif
