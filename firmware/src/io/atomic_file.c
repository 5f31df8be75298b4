/* atomic_file.c - outputs written atomically (see atomic_file.h). */
#define _POSIX_C_SOURCE 200809L
#include "io/atomic_file.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void release(struct atomic_file *a)
{
	free(a->path);
	free(a->tmp);
	a->path = a->tmp = NULL;
	a->f = NULL;
}

int atomic_file_open(struct atomic_file *a, const char *path, int flags, char *err, size_t errlen)
{
	struct stat st;
	size_t len = strlen(path);
	int fd, e;

	memset(a, 0, sizeof(*a));
	a->flags = flags;
	if (!len) {
		snprintf(err, errlen, "'': not a usable output file name");
		return -EINVAL;
	}
	if ((flags & ATOMIC_FILE_STDOUT) && strcmp(path, "-") == 0) {
		a->f = stdout;
		return 0;
	}
	if (!(a->path = strdup(path)))
		goto nomem;
	if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
		snprintf(err, errlen, "%s: cannot create: is a directory", path);
		release(a);
		return -EISDIR;
	}
	if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
		if (!(a->f = fopen(path, "w"))) {
			e = errno;
			snprintf(err, errlen, "%s: cannot open: %s", path, strerror(e));
			release(a);
			return -e;
		}
		return 0;
	}
	if (!(a->tmp = malloc(len + 12)))
		goto nomem;
	snprintf(a->tmp, len + 12, "%s.tmp-XXXXXX", path);
	fd = mkstemp(a->tmp);
	if (fd < 0) {
		e = errno;
		snprintf(err, errlen, "%s: cannot create: %s", path, strerror(e));
		release(a);
		return -e;
	}
	{
		/* mkstemp makes 0600; outputs are ordinary files (0666 & ~umask). */
		mode_t mask = umask(0);
		umask(mask);
		(void)fchmod(fd, 0666 & ~mask);
	}
	if (!(a->f = fdopen(fd, "w"))) {
		e = errno;
		close(fd);
		unlink(a->tmp);
		snprintf(err, errlen, "%s: cannot create: %s", path, strerror(e));
		release(a);
		return -e;
	}
	return 0;
nomem:
	snprintf(err, errlen, "%s: cannot create: %s", path, strerror(ENOMEM));
	release(a);
	return -ENOMEM;
}

int atomic_file_commit(struct atomic_file *a, char *err, size_t errlen)
{
	int e = 0;

	if (a->f == stdout) {
		if (fflush(stdout) != 0)
			e = errno ? errno : EIO;
		else if (ferror(stdout))
			e = EIO;
		if (e)
			snprintf(err, errlen, "standard output: write error (%s)", strerror(e));
		a->f = NULL;
		return -e;
	}
	if (fflush(a->f) != 0)
		e = errno ? errno : EIO;
	else if (ferror(a->f))
		e = EIO;
	if (!e && (a->flags & ATOMIC_FILE_FSYNC) && a->tmp && fsync(fileno(a->f)) != 0)
		e = errno;
	if (fclose(a->f) != 0 && !e)
		e = errno ? errno : EIO;
	a->f = NULL;
	if (!e && a->tmp && rename(a->tmp, a->path) != 0)
		e = errno;
	if (e) {
		snprintf(err, errlen, "%s: write error (%s)", a->path, strerror(e));
		if (a->tmp)
			unlink(a->tmp);
	}
	release(a);
	return -e;
}

void atomic_file_abort(struct atomic_file *a)
{
	if (a->f && a->f != stdout)
		fclose(a->f);
	if (a->tmp)
		unlink(a->tmp);
	release(a);
}
