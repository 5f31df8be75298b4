/* frame_folder.c - checked frame-folder layout (see frame_folder.h). */
#define _POSIX_C_SOURCE 200809L
#include "frame_folder.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* "cam<digits>" -> the id, else -1. */
static long cam_id(const char *name)
{
	char *end;
	long v;
	if (strncmp(name, "cam", 3) != 0 || name[3] < '0' || name[3] > '9')
		return -1;
	v = strtol(name + 3, &end, 10);
	return *end || v > 255 ? -1 : v;
}

/* "NNNNNN.pgm" / "NNNNNN.png" (six digits) -> the number and its kind
 * (0 pgm, 1 png), else -1. */
static long frame_number(const char *name, int *kind)
{
	if (strlen(name) != 10 || name[6] != '.')
		return -1;
	for (int i = 0; i < 6; i++)
		if (name[i] < '0' || name[i] > '9')
			return -1;
	if (strcmp(name + 7, "pgm") == 0)
		*kind = 0;
	else if (strcmp(name + 7, "png") == 0)
		*kind = 1;
	else
		return -1;
	return strtol(name, NULL, 10);
}

/* Marks the frames of one camera folder in have (bit 0 pgm, bit 1 png). */
static int scan_camera(const char *path, unsigned char *have, long *last, char *err, size_t errlen)
{
	DIR *d = opendir(path);
	struct dirent *e;
	if (!d) {
		int rc = -errno;
		snprintf(err, errlen, "%s: cannot open folder: %s", path, strerror(errno));
		return rc;
	}
	while ((e = readdir(d))) {
		int kind;
		long n = frame_number(e->d_name, &kind);
		if (n < 0)
			continue;
		if (n >= FRAME_FOLDER_MAX_FRAMES)
			continue;
		have[n] |= (unsigned char)(1u << kind);
		if (have[n] == 3) {
			snprintf(err, errlen, "%s/%06ld: both .pgm and .png; keep one", path, n);
			closedir(d);
			return -EINVAL;
		}
		if (n > *last)
			*last = n;
	}
	closedir(d);
	return 0;
}

int frame_folder_scan(const char *dir, const int *ids, int ncams, struct frame_folder *out, char *err,
		      size_t errlen)
{
	struct stat st;
	DIR *d;
	struct dirent *e;
	unsigned char *have[FRAME_FOLDER_MAX_CAMERAS] = { 0 };
	long last = -1;
	int rc = 0;

	memset(out, 0, sizeof(*out));
	if (ncams < 1 || ncams > FRAME_FOLDER_MAX_CAMERAS || strlen(dir) >= sizeof(out->dir)) {
		snprintf(err, errlen, "%s: bad frame folder request", dir);
		return -EINVAL;
	}
	if (stat(dir, &st) != 0) {
		rc = -errno;
		snprintf(err, errlen, "%s: %s", dir, strerror(errno));
		return rc;
	}
	if (!S_ISDIR(st.st_mode)) {
		snprintf(err, errlen, "%s: not a folder (expected %s/cam<id>/000000.pgm)", dir, dir);
		return -ENOTDIR;
	}
	strcpy(out->dir, dir);
	out->ncams = ncams;
	memcpy(out->ids, ids, sizeof(int) * (size_t)ncams);
	d = opendir(dir);
	if (!d) {
		rc = -errno;
		snprintf(err, errlen, "%s: cannot open folder: %s", dir, strerror(errno));
		return rc;
	}
	while ((e = readdir(d))) {
		long id = cam_id(e->d_name);
		int c, known = 0;
		if (id < 0)
			continue;
		for (c = 0; c < ncams; c++) {
			if (ids[c] != id)
				continue;
			known = 1;
			if (out->cam_dir[c][0]) {
				snprintf(err, errlen, "%s: %s and %s both name camera %ld", dir, out->cam_dir[c],
					 e->d_name, id);
				closedir(d);
				return -EINVAL;
			}
			snprintf(out->cam_dir[c], sizeof(out->cam_dir[c]), "%s", e->d_name);
		}
		if (!known && out->nextra < FRAME_FOLDER_MAX_CAMERAS)
			out->extra_ids[out->nextra++] = (int)id;
	}
	closedir(d);
	for (int c = 0; c < ncams; c++)
		if (!out->cam_dir[c][0]) {
			snprintf(err, errlen, "%s/cam%d: missing (the calibration has camera %d)", dir, ids[c], ids[c]);
			return -ENOENT;
		}
	for (int c = 0; c < ncams && !rc; c++) {
		char path[4200];
		have[c] = calloc(FRAME_FOLDER_MAX_FRAMES, 1);
		if (!have[c]) {
			rc = -ENOMEM;
			snprintf(err, errlen, "%s: out of memory", dir);
			break;
		}
		snprintf(path, sizeof(path), "%s/%s", dir, out->cam_dir[c]);
		rc = scan_camera(path, have[c], &last, err, errlen);
	}
	if (!rc) {
		out->nframes = last + 1;
		for (long n = 0; n < out->nframes && !rc; n++) {
			int any = 0;
			for (int c = 0; c < ncams; c++)
				any |= have[c][n] != 0;
			if (!any) {
				snprintf(err, errlen, "%s: frame %06ld is missing from every camera (frames run to %06ld)", dir,
					 n, last);
				rc = -ENOENT;
			}
			for (int c = 0; c < ncams; c++)
				out->missing[c] += have[c][n] == 0;
		}
	}
	for (int c = 0; c < ncams; c++)
		free(have[c]);
	return rc;
}

const char *frame_folder_path(const struct frame_folder *ff, int c, long n, char *buf, size_t len)
{
	snprintf(buf, len, "%s/%s/%06ld.pgm", ff->dir, ff->cam_dir[c], n);
	if (access(buf, F_OK) == 0)
		return buf;
	snprintf(buf, len, "%s/%s/%06ld.png", ff->dir, ff->cam_dir[c], n);
	if (access(buf, F_OK) == 0)
		return buf;
	return NULL;
}
