/* doppel-recon: a frame folder -> blobs -> reconstruction -> labels ->
 * marker JSONL. See firmware/tools/README.md. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "image_io.h"
#include "frame_folder.h"
#include "out_file.h"
#include "jsonl.h"
#include "vision/calib_json.h"
#include "vision/markerset.h"
#include "vision/pipeline.h"

static const char *prog = "doppel-recon";

static void usage(FILE *f)
{
	fprintf(f, "usage: doppel-recon --calib calibration.json --markerset FILE --frames DIR --out FILE\n"
		   "  --frames DIR       DIR/cam<id>/000000.pgm (or .png), one folder per camera id\n"
		   "  --out FILE         marker JSONL, one line per frame ('-' = stdout)\n"
		   "  --fps F            frame rate for timestamps (1..1000, default 100)\n"
		   "  --background DIR   a frame folder of empty frames: learns each camera's\n"
		   "                     stray-light mask before processing\n"
		   "  --threshold N      blob threshold (0..254, default 32)\n");
}

/* Scans a frame folder for the calibrated cameras; prints the error. */
static int scan(const char *dir, const struct calib *cal, struct frame_folder *ff)
{
	int ids[CALIB_MAX_CAMERAS];
	char err[4608];
	for (int c = 0; c < cal->ncams; c++)
		ids[c] = cal->cams[c].id;
	if (frame_folder_scan(dir, ids, cal->ncams, ff, err, sizeof(err))) {
		fprintf(stderr, "%s: %s\n", prog, err);
		return -1;
	}
	for (int i = 0; i < ff->nextra; i++)
		fprintf(stderr, "%s: %s/cam%d: not in the calibration, ignored\n", prog, dir, ff->extra_ids[i]);
	return 0;
}

/* Reads frame n of every camera; img[c].px = NULL where missing. Returns the
 * number read, or -1 on a bad file (message printed). */
static int read_group(const struct frame_folder *ff, const struct calib *cal, long n, struct image *img)
{
	char path[4200];
	int got = 0;
	for (int c = 0; c < cal->ncams; c++) {
		char err[4608];
		const char *p = frame_folder_path(ff, c, n, path, sizeof(path));
		img[c].px = NULL;
		if (!p)
			continue;
		if (image_io_read(p, &img[c], err, sizeof(err))) {
			fprintf(stderr, "%s: %s\n", prog, err);
			for (int k = 0; k < c; k++)
				free(img[k].px);
			return -1;
		}
		if (img[c].width != cal->cams[c].width || img[c].height != cal->cams[c].height) {
			fprintf(stderr, "%s: %s: image is %dx%d but the calibration of camera %d says %dx%d\n", prog, p,
				img[c].width, img[c].height, cal->cams[c].id, cal->cams[c].width, cal->cams[c].height);
			for (int k = 0; k <= c; k++)
				free(img[k].px);
			img[c].px = NULL;
			return -1;
		}
		got++;
	}
	return got;
}

int main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "calib", required_argument, 0, 'c' },     { "markerset", required_argument, 0, 'm' },
		{ "frames", required_argument, 0, 'f' },    { "out", required_argument, 0, 'o' },
		{ "fps", required_argument, 0, 'r' },       { "background", required_argument, 0, 'b' },
		{ "threshold", required_argument, 0, 't' }, { "help", no_argument, 0, 'h' },
		{ 0, 0, 0, 0 }
	};
	const char *calib_path = NULL, *ms_path = NULL, *dir = NULL, *out_path = NULL, *bg_dir = NULL;
	double fps = 100;
	long thr = -1;
	struct calib cal;
	static struct markerset ms;
	struct pipeline_params pp;
	struct pipeline *pl = NULL;
	static struct pipeline_result res;
	struct blob_mask *masks[CALIB_MAX_CAMERAS] = { 0 };
	char err[4608];
	struct out_file outf;
	static struct frame_folder ff;
	FILE *out;
	long n;
	int c, status = 0;

	opterr = 0;
	while ((c = getopt_long(argc, argv, ":h", opts, NULL)) != -1) {
		switch (c) {
		case 'c': calib_path = optarg; break;
		case 'm': ms_path = optarg; break;
		case 'f': dir = optarg; break;
		case 'o': out_path = optarg; break;
		case 'b': bg_dir = optarg; break;
		case 'r':
			if (cli_double(prog, "--fps", optarg, 1, 1000, &fps))
				return 2;
			break;
		case 't':
			if (cli_long(prog, "--threshold", optarg, 0, 254, &thr))
				return 2;
			break;
		case 'h':
			usage(stdout);
			return 0;
		default:
			cli_bad_option(prog, c, argv[optind - 1]);
			return 2;
		}
	}
	if (!calib_path || !ms_path || !dir || !out_path || optind != argc) {
		usage(stderr);
		return 2;
	}
	if (calib_json_load(calib_path, &cal, err, sizeof(err)) || markerset_load(ms_path, &ms, err, sizeof(err))) {
		fprintf(stderr, "%s: %s\n", prog, err);
		return 1;
	}
	if (cal.ncams < 2) {
		fprintf(stderr, "%s: %s: cameras: reconstruction needs at least 2 cameras, got %d\n", prog,
			calib_path, cal.ncams);
		return 1;
	}
	pipeline_params_default(&pp);
	if (thr >= 0)
		pp.blob.threshold = (uint8_t)thr;
	if (pipeline_create(&pl, cal.cams, cal.ncams, &ms, &pp)) {
		fprintf(stderr, "%s: cannot set up the pipeline\n", prog);
		return 1;
	}
	if (bg_dir) {
		long learned = 0;
		for (int k = 0; k < cal.ncams; k++)
			if (blob_mask_create(&masks[k], cal.cams[k].width, cal.cams[k].height)) {
				fprintf(stderr, "%s: out of memory\n", prog);
				return 1;
			}
		struct frame_folder bgf;
		if (scan(bg_dir, &cal, &bgf))
			return 1;
		for (n = 0; n < bgf.nframes; n++) {
			struct image img[CALIB_MAX_CAMERAS];
			int got = read_group(&bgf, &cal, n, img);
			if (got < 0)
				return 1;
			if (got == 0)
				break;
			for (int k = 0; k < cal.ncams; k++)
				if (img[k].px) {
					blob_mask_learn(masks[k], img[k].px, (size_t)img[k].width, pp.blob.threshold, 8);
					free(img[k].px);
				}
			learned++;
		}
		if (learned == 0) {
			fprintf(stderr, "%s: %s: no background frames (expected cam<id>/000000.pgm)\n", prog, bg_dir);
			return 1;
		}
		for (int k = 0; k < cal.ncams; k++) {
			blob_mask_finish(masks[k], 2);
			pipeline_set_mask(pl, k, masks[k]);
		}
	}
	if (scan(dir, &cal, &ff))
		return 1;
	if (ff.nframes == 0) {
		fprintf(stderr, "%s: %s: no frames (expected cam<id>/000000.pgm)\n", prog, dir);
		return 1;
	}
	for (int k = 0; k < cal.ncams; k++)
		if (ff.missing[k])
			fprintf(stderr, "%s: %s/%s: %ld of %ld frames missing, their groups go without camera %d\n", prog,
				dir, ff.cam_dir[k], ff.missing[k], ff.nframes, cal.cams[k].id);
	/* Written atomically: a failed run leaves an existing output as it was. */
	if (out_file_open(&outf, prog, out_path))
		return 1;
	out = outf.f;
	for (n = 0; n < ff.nframes; n++) {
		struct image img[CALIB_MAX_CAMERAS];
		const uint8_t *frames[CALIB_MAX_CAMERAS];
		size_t strides[CALIB_MAX_CAMERAS];
		int got = read_group(&ff, &cal, n, img);
		if (got < 0) {
			status = 1;
			break;
		}
		for (int k = 0; k < cal.ncams; k++) {
			frames[k] = img[k].px;
			strides[k] = (size_t)cal.cams[k].width;
		}
		pipeline_process(pl, frames, strides, 1.0 / fps, &res);
		jsonl_write_frame(out, n, n / fps, &ms, &cal, &res.track);
		for (int k = 0; k < cal.ncams; k++)
			free(img[k].px);
	}
	if (status)
		out_file_abort(&outf);
	else if (out_file_commit(&outf, prog))
		status = 1;
	pipeline_destroy(pl);
	for (int k = 0; k < cal.ncams; k++)
		blob_mask_destroy(masks[k]);
	return status;
}
