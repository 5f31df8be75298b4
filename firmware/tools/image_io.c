/* image_io.c - PGM and PNG reading for the tools (see image_io.h). */
#define _POSIX_C_SOURCE 200809L
#include "image_io.h"

#include <errno.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int fail(char *err, size_t errlen, const char *path, const char *msg)
{
	snprintf(err, errlen, "%s: %s", path, msg);
	return -EINVAL;
}

/* Skips whitespace and # comments in a PGM header. */
static int pgm_skip(FILE *f)
{
	int c;
	for (;;) {
		c = fgetc(f);
		if (c == '#') {
			while (c != '\n' && c != EOF)
				c = fgetc(f);
		} else if (c != ' ' && c != '\t' && c != '\n' && c != '\r') {
			return c;
		}
	}
}

static int pgm_int(FILE *f, long *v)
{
	int c = pgm_skip(f);
	long n = 0;
	if (c < '0' || c > '9')
		return -1;
	while (c >= '0' && c <= '9') {
		n = n * 10 + (c - '0');
		if (n > 1000000)
			return -1;
		c = fgetc(f);
	}
	*v = n;
	return 0; /* the single whitespace after maxval has been consumed */
}

static int read_pgm(FILE *f, const char *path, struct image *img, char *err, size_t errlen)
{
	long w, h, maxval;
	size_t n;

	if (fgetc(f) != 'P' || fgetc(f) != '5')
		return fail(err, errlen, path, "not a binary PGM (P5)");
	if (pgm_int(f, &w) || pgm_int(f, &h) || pgm_int(f, &maxval))
		return fail(err, errlen, path, "bad PGM header");
	if (w < 1 || h < 1 || w > IMAGE_IO_MAX_SIDE || h > IMAGE_IO_MAX_SIDE) {
		snprintf(err, errlen, "%s: PGM size %ldx%ld out of range 1..%d per side", path, w, h,
			 IMAGE_IO_MAX_SIDE);
		return -EINVAL;
	}
	if (maxval < 1 || maxval > 255)
		return fail(err, errlen, path, "PGM maxval must be 1..255 (8-bit)");
	n = (size_t)w * (size_t)h;
	img->px = malloc(n);
	if (!img->px)
		return -ENOMEM;
	if (fread(img->px, 1, n, f) != n) {
		free(img->px);
		img->px = NULL;
		return fail(err, errlen, path, "PGM pixel data truncated");
	}
	img->width = (int)w;
	img->height = (int)h;
	return 0;
}

static int read_png(FILE *f, const char *path, struct image *img, char *err, size_t errlen)
{
	png_image pi;
	memset(&pi, 0, sizeof(pi));
	pi.version = PNG_IMAGE_VERSION;
	if (!png_image_begin_read_from_stdio(&pi, f)) {
		snprintf(err, errlen, "%s: %s", path, pi.message);
		return -EINVAL;
	}
	if (pi.width < 1 || pi.height < 1 || pi.width > IMAGE_IO_MAX_SIDE || pi.height > IMAGE_IO_MAX_SIDE) {
		snprintf(err, errlen, "%s: PNG size %ux%u out of range 1..%d per side", path,
			 (unsigned)pi.width, (unsigned)pi.height, IMAGE_IO_MAX_SIDE);
		png_image_free(&pi);
		return -EINVAL;
	}
	pi.format = PNG_FORMAT_GRAY;
	img->px = malloc(PNG_IMAGE_SIZE(pi));
	if (!img->px) {
		png_image_free(&pi);
		return -ENOMEM;
	}
	if (!png_image_finish_read(&pi, NULL, img->px, 0, NULL)) {
		snprintf(err, errlen, "%s: %s", path, pi.message);
		free(img->px);
		img->px = NULL;
		png_image_free(&pi);
		return -EINVAL;
	}
	img->width = (int)pi.width;
	img->height = (int)pi.height;
	png_image_free(&pi);
	return 0;
}

int image_io_read(const char *path, struct image *img, char *err, size_t errlen)
{
	unsigned char sig[8];
	FILE *f = fopen(path, "rb");
	int rc;

	struct stat st;

	memset(img, 0, sizeof(*img));
	if (!f) {
		rc = -errno;
		snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
		return rc;
	}
	if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
		fclose(f);
		snprintf(err, errlen, "%s: is a directory, not an image", path);
		return -EISDIR;
	}
	if (fread(sig, 1, 8, f) != 8) {
		fclose(f);
		return fail(err, errlen, path, "too short to be an image");
	}
	rewind(f);
	if (sig[0] == 'P' && sig[1] == '5')
		rc = read_pgm(f, path, img, err, errlen);
	else if (png_sig_cmp(sig, 0, 8) == 0)
		rc = read_png(f, path, img, err, errlen);
	else
		rc = fail(err, errlen, path, "neither a PGM (P5) nor a PNG file");
	fclose(f);
	return rc;
}

int image_io_write_pgm(const char *path, const uint8_t *px, int width, int height)
{
	FILE *f = fopen(path, "wb");
	int rc = 0;
	if (!f)
		return -errno;
	fprintf(f, "P5\n%d %d\n255\n", width, height);
	if (fwrite(px, 1, (size_t)width * height, f) != (size_t)width * height)
		rc = -EIO;
	if (fclose(f) != 0 && !rc)
		rc = -errno;
	return rc;
}
