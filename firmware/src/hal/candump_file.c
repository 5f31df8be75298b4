/* candump_file.c - candump log reader and atomic writer (the file I/O edge
 * of candump.h). */
#define _POSIX_C_SOURCE 200809L
#include "hal/candump.h"
#include "io/atomic_file.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct candump_reader {
	FILE *f;
	char *path;
	unsigned long line;
};

struct candump_writer {
	struct atomic_file out;
	FILE *f;
};

int candump_reader_open(struct candump_reader **out, const char *path, char *err, size_t errlen)
{
	struct candump_reader *r = calloc(1, sizeof(*r));
	int rc;

	if (!r)
		return -ENOMEM;
	r->path = strdup(path);
	if (!r->path) {
		free(r);
		return -ENOMEM;
	}
	r->f = fopen(path, "r");
	if (!r->f) {
		rc = -errno;
		if (err && errlen)
			snprintf(err, errlen, "%s: %s", path, strerror(-rc));
		free(r->path);
		free(r);
		return rc;
	}
	*out = r;
	return 0;
}

int candump_reader_next(struct candump_reader *r, struct candump_record *out, char *err,
			size_t errlen)
{
	char buf[CANDUMP_LINE_MAX + 1];
	char why[96];

	for (;;) {
		size_t len = 0;
		int c, rc, nul = 0;

		/* getc, not fgets: a NUL byte must not hide the rest of a line. */
		while ((c = getc(r->f)) != EOF && c != '\n') {
			if (c == '\0')
				nul = 1;
			if (len == CANDUMP_LINE_MAX) {
				if (err && errlen)
					snprintf(err, errlen, "%s:%lu: line longer than %d characters",
						 r->path, r->line + 1, CANDUMP_LINE_MAX);
				return -EINVAL;
			}
			buf[len++] = (char)c;
		}
		if (ferror(r->f)) {
			if (err && errlen)
				snprintf(err, errlen, "%s:%lu: read error", r->path, r->line + 1);
			return -EIO;
		}
		if (c == EOF && len == 0)
			return 0;
		buf[len] = '\0';
		r->line++;
		if (nul) {
			if (err && errlen)
				snprintf(err, errlen, "%s:%lu: NUL byte in the line", r->path,
					 r->line);
			return -EINVAL;
		}
		rc = candump_parse(buf, out, why, sizeof(why));
		if (rc < 0) {
			if (err && errlen)
				snprintf(err, errlen, "%s:%lu: %s", r->path, r->line, why);
			return rc;
		}
		if (rc == 1)
			return 1;
	}
}

void candump_reader_close(struct candump_reader *r)
{
	if (!r)
		return;
	fclose(r->f);
	free(r->path);
	free(r);
}

int candump_writer_open(struct candump_writer **out, const char *path, char *err, size_t errlen)
{
	struct candump_writer *w = calloc(1, sizeof(*w));
	int rc;

	if (!w)
		return -ENOMEM;
	if ((rc = atomic_file_open(&w->out, path, ATOMIC_FILE_FSYNC, err, errlen))) {
		free(w);
		return rc;
	}
	w->f = w->out.f;
	*out = w;
	return 0;
}

int candump_writer_write(struct candump_writer *w, const struct candump_record *r)
{
	char line[CANDUMP_LINE_MAX];
	int n = candump_format(r, line, sizeof(line));

	if (n < 0)
		return n;
	if (fwrite(line, 1, (size_t)n, w->f) != (size_t)n)
		return -EIO;
	return 0;
}

int candump_writer_close(struct candump_writer *w, char *err, size_t errlen)
{
	char why[4608];
	int rc = atomic_file_commit(&w->out, why, sizeof(why));

	if (rc && err && errlen)
		snprintf(err, errlen, "%s", why);
	free(w);
	return rc;
}

void candump_writer_abort(struct candump_writer *w)
{
	if (!w)
		return;
	atomic_file_abort(&w->out);
	free(w);
}
