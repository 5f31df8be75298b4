/* test_capd_recording.c - the recording format: every record kind round
 * trips exactly; truncated, bit-flipped, foreign and future-major files
 * give one-line errors naming the file. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/recording.h"
#include "capd_check.h"

static char path[256];

static long file_size(const char *p)
{
	FILE *f = fopen(p, "rb");
	long n;
	fseek(f, 0, SEEK_END);
	n = ftell(f);
	fclose(f);
	return n;
}

static void rewrite(const char *p, long offset, uint8_t xor_mask, long truncate_to)
{
	FILE *f = fopen(p, "r+b");
	if (offset >= 0) {
		int ch;
		fseek(f, offset, SEEK_SET);
		ch = fgetc(f);
		fseek(f, offset, SEEK_SET);
		fputc(ch ^ xor_mask, f);
	}
	fclose(f);
	if (truncate_to >= 0 && truncate(p, truncate_to))
		abort();
}

/* Reads the whole file; returns the record count or the first error. */
static int read_all(const char *p, char *err, size_t errlen)
{
	struct rec_reader *r;
	struct rec_record rec;
	int rc, n = 0;
	if ((rc = rec_reader_open(&r, p, err, errlen)))
		return rc;
	while ((rc = rec_reader_next(r, &rec, err, errlen)) == 1)
		n++;
	rec_reader_close(r);
	return rc < 0 ? rc : n;
}

int main(void)
{
	struct rec_writer *w;
	struct rec_reader *r;
	struct rec_record rec;
	char err[512];
	uint8_t px[6 * 4];
	struct blob_stripe st[3] = { { 1, 2, 5, 200, 300, 1000 }, { 2, 0, 6, 99, 7, 8 }, { 3, 1, 2, 33, 0, 0 } };

	snprintf(path, sizeof(path), "/tmp/capd_rec_test_%ld.rec", (long)getpid());
	for (int i = 0; i < 24; i++)
		px[i] = (uint8_t)(i * 11);
	CHECK_EQ(rec_writer_create(&w, path, "{\"format\":\"doppel-capd-recording\",\"notes\":\"t\"}", err, sizeof(err)), 0,
		 "create");
	struct sync_event ev = { 42, 123456789012345ull };
	struct cam_frame fi = { .cam = 2, .sync_id = 42, .t_exposure_ns = 5, .t_available_ns = 6, .flags = 1,
				.payload = CAM_PAYLOAD_IMAGE, .width = 6, .height = 4, .pixels = px, .stride = 6 };
	struct cam_frame fs = { .cam = 1, .sync_id = 43, .t_exposure_ns = 7, .t_available_ns = 8,
				.payload = CAM_PAYLOAD_STRIPES, .width = 640, .height = 480, .stripes = st, .nstripes = 3 };
	struct bus_frame cf = { .id = 0x123, .flags = BUS_FRAME_EXTENDED, .dlc = 3, .data = { 1, 2, 3 }, .t_ns = 99 };
	rec_write_sync(w, 10, &ev);
	rec_write_frame(w, 11, &fi);
	rec_write_frame(w, 12, &fs);
	rec_write_expire(w, 13);
	rec_write_param(w, 14, REC_PARAM_THRESHOLD, 40, NULL);
	rec_write_param(w, 15, REC_PARAM_CALIBRATION, 0, "{\"x\":1}");
	rec_write_can(w, 16, &cf);
	CHECK(access(path, F_OK) != 0, "nothing at the final path before close (atomic)");
	CHECK_EQ(rec_writer_close(w, err, sizeof(err)), 0, "close");

	CHECK_EQ(rec_reader_open(&r, path, err, sizeof(err)), 0, "open");
	CHECK_HAS(rec_reader_metadata(r), "\"notes\":\"t\"", "metadata kept");
	CHECK(rec_reader_next(r, &rec, err, sizeof(err)) == 1 && rec.type == REC_SYNC && rec.t_ns == 10 &&
		      rec.sync.sync_id == 42 && rec.sync.t_ns == ev.t_ns, "sync round trip");
	CHECK(rec_reader_next(r, &rec, err, sizeof(err)) == 1 && rec.type == REC_FRAME && rec.frame.cam == 2 &&
		      rec.frame.width == 6 && rec.frame.flags == 1 && !memcmp(rec.frame.pixels, px, 24),
	      "image frame round trip");
	CHECK(rec_reader_next(r, &rec, err, sizeof(err)) == 1 && rec.frame.payload == CAM_PAYLOAD_STRIPES &&
		      rec.frame.nstripes == 3 && rec.frame.stripes[0].weight_x == 1000 && rec.frame.stripes[1].peak == 99 &&
		      rec.frame.stripes[2].x1 == 2, "stripes round trip");
	CHECK(rec_reader_next(r, &rec, err, sizeof(err)) == 1 && rec.type == REC_EXPIRE && rec.t_ns == 13, "expire");
	CHECK(rec_reader_next(r, &rec, err, sizeof(err)) == 1 && rec.param == REC_PARAM_THRESHOLD && rec.value == 40, "param");
	CHECK(rec_reader_next(r, &rec, err, sizeof(err)) == 1 && rec.text && !strcmp(rec.text, "{\"x\":1}"), "param text");
	CHECK(rec_reader_next(r, &rec, err, sizeof(err)) == 1 && rec.type == REC_CAN && rec.can.id == 0x123 &&
		      rec.can.dlc == 3 && rec.can.data[2] == 3 && rec.can.t_ns == 99, "can");
	CHECK_EQ(rec_reader_next(r, &rec, err, sizeof(err)), 0, "clean end");
	rec_reader_close(r);

	long size = file_size(path);
	char good[300];
	snprintf(good, sizeof(good), "%s.good", path);
	{
		char cmd[700];
		snprintf(cmd, sizeof(cmd), "cp %s %s", path, good);
		if (system(cmd))
			return 1;
	}
	/* Legend, offset to flip (-1 none), truncate to (-1 none), message part. */
	struct { const char *legend; long off; uint8_t mask; long trunc; const char *want; } bad[] = {
		{ "bad magic", 0, 0x20, -1, "bad magic" },
		{ "future major version", 8, 0x02, -1, "format 3.0" },
		{ "metadata byte flipped", 40, 0x01, -1, "metadata CRC" },
		{ "record payload flipped", size - 5, 0x10, -1, "CRC mismatch" },
		{ "truncated mid-record", -1, 0, size - 3, "truncated" },
		{ "truncated mid-header", -1, 0, size - 24 - 24 - 10, "truncated" },
		{ "shorter than the header", -1, 0, 10, "shorter than" },
	};
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		char cmd[700];
		snprintf(cmd, sizeof(cmd), "cp %s %s", good, path);
		if (system(cmd))
			return 1;
		rewrite(path, bad[i].off, bad[i].mask, bad[i].trunc);
		err[0] = '\0';
		int rc = read_all(path, err, sizeof(err));
		CHECK(rc < 0, "%s: accepted (%d records)", bad[i].legend, rc);
		CHECK_HAS(err, path, bad[i].legend);
		CHECK_HAS(err, bad[i].want, bad[i].legend);
		CHECK(!strchr(err, '\n'), "%s: one line", bad[i].legend);
	}
	CHECK(read_all("/nonexistent.rec", err, sizeof(err)) < 0, "missing file");
	unlink(path);
	unlink(good);
	CHECK_DONE();
}
