/* libFuzzer target: the tools' PGM/PNG reader (doppel-recon, doppel-blobs,
 * the daemon's images camera) must reject any byte string with an error,
 * never crash, and never allocate more than the largest image it accepts. */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "image_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct image img;
	char err[256];
	FILE *f;

	if (size == 0)
		return 0;
	f = fmemopen((void *)data, size, "rb");
	if (!f)
		return 0;
	if (image_io_read_stream(f, "fuzz", &img, err, sizeof(err)) == 0) {
		if (img.width < 1 || img.height < 1 || img.width > IMAGE_IO_MAX_SIDE || img.height > IMAGE_IO_MAX_SIDE)
			abort();
		free(img.px);
	}
	fclose(f);
	return 0;
}
