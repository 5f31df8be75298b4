/* libFuzzer: doppel-capd recordings (--replay FILE: an untrusted file). The
 * reader must open or refuse the header and metadata with a reason, then
 * read records until the clean end or a reason naming the record; never
 * crash, read out of bounds or allocate without bound. Every record it
 * hands out must be self-consistent (a frame's pixel count fits its size). */
#define _GNU_SOURCE
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "app/recording.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int memfd = -1;
static char path[64];
static volatile unsigned sink;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct rec_reader *r = NULL;
	struct rec_record rec;
	char err[512] = "";
	if (size > (4u << 20))
		return 0;
	if (memfd < 0) {
		memfd = memfd_create("fuzz.rec", 0);
		if (memfd < 0)
			abort();
		snprintf(path, sizeof(path), "/proc/self/fd/%d", memfd);
	}
	if (ftruncate(memfd, 0) || pwrite(memfd, data, size, 0) != (ssize_t)size)
		abort();
	if (rec_reader_open(&r, path, err, sizeof(err))) {
		if (!err[0])
			abort();
		return 0;
	}
	const char *meta = rec_reader_metadata(r);
	if (!meta)
		abort();
	(void)strlen(meta);
	int rc = 0;
	unsigned sum = 0;
	for (int i = 0; i < 100000 && (rc = rec_reader_next(r, &rec, err, sizeof(err))) == 1; i++) {
		if (rec.type == REC_FRAME && rec.frame.payload == CAM_PAYLOAD_IMAGE) {
			const struct cam_frame *f = &rec.frame;
			if (f->width < 0 || f->height < 0 || (size_t)f->width * (size_t)f->height > size ||
			    (f->height && f->stride < (size_t)f->width))
				abort(); /* pixels the file cannot hold */
			for (int y = 0; f->width > 0 && y < f->height; y++) /* rows readable (ASan) */
				sum += f->pixels[(size_t)y * f->stride] + f->pixels[(size_t)y * f->stride + (size_t)f->width - 1];
		} else if (rec.type == REC_FRAME) {
			if (rec.frame.nstripes > REC_MAX_STRIPES)
				abort();
			for (size_t k = 0; k < rec.frame.nstripes; k++)
				sum += rec.frame.stripes[k].x1;
		}
		if (rec.type == REC_PARAM && rec.text && strlen(rec.text) != rec.text_len)
			abort();
	}
	if (rc < 0 && !err[0])
		abort();
	rec_reader_close(r);
	sink = sum; /* keeps the reads */
	return 0;
}
