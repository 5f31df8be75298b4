/* out_file.c - atomic tool outputs (see out_file.h). */
#define _POSIX_C_SOURCE 200809L
#include "out_file.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int out_file_open(struct out_file *o, const char *prog, const char *path)
{
	struct stat st;
	int fd;

	memset(o, 0, sizeof(*o));
	if (strlen(path) >= sizeof(o->path) || !path[0]) {
		fprintf(stderr, "%s: '%s': not a usable output file name\n", prog, path);
		return -EINVAL;
	}
	strcpy(o->path, path);
	if (strcmp(path, "-") == 0) {
		o->f = stdout;
		return 0;
	}
	if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
		fprintf(stderr, "%s: %s: cannot create: is a directory\n", prog, path);
		return -EISDIR;
	}
	if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
		o->f = fopen(path, "w");
		if (!o->f) {
			int e = errno;
			fprintf(stderr, "%s: %s: cannot open: %s\n", prog, path, strerror(e));
			return -e;
		}
		return 0;
	}
	snprintf(o->tmp, sizeof(o->tmp), "%s.tmp-XXXXXX", path);
	fd = mkstemp(o->tmp);
	if (fd < 0) {
		int e = errno;
		fprintf(stderr, "%s: %s: cannot create: %s\n", prog, path, strerror(e));
		o->tmp[0] = '\0';
		return -e;
	}
	{
		/* mkstemp makes 0600; outputs are ordinary files (0666 & ~umask). */
		mode_t mask = umask(0);
		umask(mask);
		(void)fchmod(fd, 0666 & ~mask);
	}
	o->f = fdopen(fd, "w");
	if (!o->f) {
		int e = errno;
		close(fd);
		unlink(o->tmp);
		fprintf(stderr, "%s: %s: cannot create: %s\n", prog, path, strerror(e));
		return -e;
	}
	return 0;
}

int out_file_commit(struct out_file *o, const char *prog)
{
	int bad, e = 0;

	if (o->f == stdout)
		return out_file_close_stdout(prog);
	bad = fflush(o->f) != 0 || ferror(o->f);
	if (bad)
		e = errno;
	if (fclose(o->f) != 0 && !bad) {
		bad = 1;
		e = errno;
	}
	o->f = NULL;
	if (!bad && o->tmp[0] && rename(o->tmp, o->path) != 0) {
		bad = 1;
		e = errno;
	}
	if (bad) {
		if (o->tmp[0])
			unlink(o->tmp);
		fprintf(stderr, "%s: %s: write error (%s)%s\n", prog, o->path, e ? strerror(e) : "unknown",
			o->tmp[0] ? "; the old file is left as it was" : "");
		return -EIO;
	}
	return 0;
}

void out_file_abort(struct out_file *o)
{
	if (o->f && o->f != stdout)
		fclose(o->f);
	o->f = NULL;
	if (o->tmp[0])
		unlink(o->tmp);
	o->tmp[0] = '\0';
}

int out_file_close_stdout(const char *prog)
{
	if (fflush(stdout) != 0 || ferror(stdout)) {
		fprintf(stderr, "%s: standard output: write error (%s)\n", prog, strerror(errno));
		return -EIO;
	}
	return 0;
}
