/* image_io.h - 8-bit grayscale PGM (P5) and PNG files for the tools.
 * The vision library itself does no I/O. */
#ifndef DOPPEL_TOOLS_IMAGE_IO_H
#define DOPPEL_TOOLS_IMAGE_IO_H

#include <stddef.h>
#include <stdint.h>

struct image {
	int width, height;
	uint8_t *px; /* width * height, row stride = width; owned, free() it */
};

/* Largest image side read: the largest camera a calibration may describe
 * (DOPPEL_CALIB_MAX_SIDE), so no file makes a tool allocate more than
 * 16 MB per image. */
#define IMAGE_IO_MAX_SIDE 4096

/* Reads a PGM (P5, maxval <= 255) or PNG (any type; converted to 8-bit
 * gray) chosen by content. The size is checked before anything is
 * allocated. 0, or -errno / -EINVAL / -EISDIR with a one-line message
 * naming the file in err. */
int image_io_read(const char *path, struct image *img, char *err, size_t errlen);

/* Writes a P5 PGM. 0 or -errno. */
int image_io_write_pgm(const char *path, const uint8_t *px, int width, int height);

#endif
