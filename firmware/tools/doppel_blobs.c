/* doppel-blobs: prints the blobs of PGM/PNG images as JSON, one object per
 * image per line. See firmware/tools/README.md. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "image_io.h"
#include "out_file.h"
#include "vision/blob.h"

static const char *prog = "doppel-blobs";

static void usage(FILE *f)
{
	fprintf(f,
		"usage: doppel-blobs [options] IMAGE...\n"
		"  --threshold N       lit means pixel > N (0..254, default 32)\n"
		"  --min-area N        reject smaller blobs (pixels, default 1)\n"
		"  --max-area N        reject larger blobs (pixels, default 4000)\n"
		"  --min-roundness F   reject less round blobs (0..1, default 0.3)\n"
		"  --max-blobs N       keep the N heaviest (1..4096, default 256)\n"
		"  --background IMAGE  an empty frame to learn the stray-light mask from\n"
		"                      (repeat for several frames)\n"
		"  --mask-margin N     hide pixels brighter than threshold - N (default 8)\n"
		"  --mask-grow N       grow the hidden area by N pixels (default 2)\n"
		"  --refine N          recompute centroids over the blob box grown by N px\n"
		"                      with (pixel - background) weights (0..16, default 1;\n"
		"                      0 keeps the (pixel - threshold) centroid)\n"
		"  --fit 0|1           model-fit centroids, cut and merged blobs (default 1)\n"
		"Prints one JSON object per image: {\"image\",\"width\",\"height\",\"blobs\":[...]}.\n");
}

int main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "threshold", required_argument, 0, 't' },   { "min-area", required_argument, 0, 'a' },
		{ "max-area", required_argument, 0, 'A' },    { "min-roundness", required_argument, 0, 'r' },
		{ "max-blobs", required_argument, 0, 'n' },   { "background", required_argument, 0, 'b' },
		{ "mask-margin", required_argument, 0, 'm' }, { "mask-grow", required_argument, 0, 'g' },
		{ "refine", required_argument, 0, 'R' },      { "help", no_argument, 0, 'h' },
		{ "fit", required_argument, 0, 'F' },
		{ 0, 0, 0, 0 }
	};
	struct blob_params bp;
	const char **bg = calloc((size_t)argc, sizeof(*bg));
	int nbg = 0, c, status = 0;
	long v, margin = 8, grow = 2;
	double d;
	struct blob_mask *mask = NULL;
	struct blob *out = NULL;
	int mask_w = 0, mask_h = 0;
	char err[4608];

	if (!bg)
		return 1;
	blob_params_default(&bp);
	while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (c) {
		case 't':
			if (cli_long(prog, "--threshold", optarg, 0, 254, &v))
				return 2;
			bp.threshold = (uint8_t)v;
			break;
		case 'a':
			if (cli_long(prog, "--min-area", optarg, 1, 1L << 30, &v))
				return 2;
			bp.min_area = (uint32_t)v;
			break;
		case 'A':
			if (cli_long(prog, "--max-area", optarg, 1, 1L << 30, &v))
				return 2;
			bp.max_area = (uint32_t)v;
			break;
		case 'r':
			if (cli_double(prog, "--min-roundness", optarg, 0, 1, &d))
				return 2;
			bp.min_roundness = (float)d;
			break;
		case 'n':
			if (cli_long(prog, "--max-blobs", optarg, 1, 4096, &v))
				return 2;
			bp.max_blobs = (uint32_t)v;
			break;
		case 'b':
			bg[nbg++] = optarg;
			break;
		case 'm':
			if (cli_long(prog, "--mask-margin", optarg, 0, 254, &margin))
				return 2;
			break;
		case 'g':
			if (cli_long(prog, "--mask-grow", optarg, 0, 64, &grow))
				return 2;
			break;
		case 'R':
			if (cli_long(prog, "--refine", optarg, 0, 16, &v))
				return 2;
			bp.refine_grow = (int)v;
			break;
		case 'F':
			if (cli_long(prog, "--fit", optarg, 0, 1, &v))
				return 2;
			bp.fit = (int)v;
			break;
		case 'h':
			usage(stdout);
			return 0;
		default:
			usage(stderr);
			return 2;
		}
	}
	if (bp.min_area > bp.max_area) {
		fprintf(stderr, "%s: --min-area must not exceed --max-area\n", prog);
		return 2;
	}
	if (optind >= argc) {
		usage(stderr);
		return 2;
	}
	for (int i = 0; i < nbg; i++) {
		struct image im;
		if (image_io_read(bg[i], &im, err, sizeof(err))) {
			fprintf(stderr, "%s: %s\n", prog, err);
			return 1;
		}
		if (!mask) {
			if (blob_mask_create(&mask, im.width, im.height)) {
				fprintf(stderr, "%s: out of memory\n", prog);
				return 1;
			}
			mask_w = im.width;
			mask_h = im.height;
		} else if (im.width != mask_w || im.height != mask_h) {
			fprintf(stderr, "%s: %s: background is %dx%d, the first one %dx%d\n", prog, bg[i],
				im.width, im.height, mask_w, mask_h);
			return 1;
		}
		blob_mask_learn(mask, im.px, (size_t)im.width, bp.threshold, (uint8_t)margin);
		free(im.px);
	}
	if (mask && blob_mask_finish(mask, (int)grow)) {
		fprintf(stderr, "%s: out of memory\n", prog);
		return 1;
	}
	out = malloc(sizeof(*out) * bp.max_blobs);
	if (!out)
		return 1;
	for (int i = optind; i < argc; i++) {
		struct image im;
		struct blob_extractor *ex = NULL;
		int n;

		if (image_io_read(argv[i], &im, err, sizeof(err))) {
			fprintf(stderr, "%s: %s\n", prog, err);
			status = 1;
			continue;
		}
		if (mask && (im.width != mask_w || im.height != mask_h)) {
			fprintf(stderr, "%s: %s: image is %dx%d but the background is %dx%d\n", prog, argv[i],
				im.width, im.height, mask_w, mask_h);
			free(im.px);
			status = 1;
			continue;
		}
		bp.max_runs = (uint32_t)((size_t)im.width * im.height / 2 + 1);
		if (blob_extractor_create(&ex, &bp, im.width, im.height)) {
			fprintf(stderr, "%s: %s: cannot set up extraction\n", prog, argv[i]);
			free(im.px);
			status = 1;
			continue;
		}
		n = blob_extract(ex, im.px, (size_t)im.width, mask, out, bp.max_blobs);
		if (n < 0) {
			fprintf(stderr, "%s: %s: extraction failed: %s\n", prog, argv[i], strerror(-n));
			status = 1;
		} else {
			printf("{\"image\":\"");
			for (const char *p = argv[i]; *p; p++) {
				if (*p == '"' || *p == '\\')
					printf("\\%c", *p);
				else if ((unsigned char)*p < 0x20)
					printf("\\u%04x", (unsigned char)*p); /* a newline in a name stays one line */
				else
					putchar(*p);
			}
			printf("\",\"width\":%d,\"height\":%d,\"blobs\":[", im.width, im.height);
			for (int k = 0; k < n; k++) {
				const struct blob *b = &out[k];
				printf("%s{\"x\":%.4f,\"y\":%.4f,\"area\":%u,\"weight\":%.0f,\"bbox\":[%u,%u,%u,%u],"
				       "\"roundness\":%.3f,\"aspect\":%.3f,\"peak\":%u,\"merged\":%s,\"edge\":%s,"
				       "\"saturated\":%s,\"fit\":%s,\"partial\":%s,\"split\":%s,\"radius\":%.3f,"
				       "\"fit_rms\":%.3f,\"cov\":[%.3g,%.3g,%.3g]}",
				       k ? "," : "", b->x, b->y, b->area, b->weight, b->x0, b->y0, b->x1, b->y1,
				       b->roundness, b->aspect, b->peak, b->flags & BLOB_MERGED ? "true" : "false",
				       b->flags & BLOB_EDGE ? "true" : "false",
				       b->flags & BLOB_SATURATED ? "true" : "false",
				       b->flags & BLOB_FIT ? "true" : "false",
				       b->flags & BLOB_PARTIAL ? "true" : "false",
				       b->flags & BLOB_SPLIT ? "true" : "false", b->radius, b->fit_rms, b->cov[0],
				       b->cov[1], b->cov[2]);
			}
			printf("]}\n");
		}
		blob_extractor_destroy(ex);
		free(im.px);
	}
	free(out);
	free(bg);
	blob_mask_destroy(mask);
	if (out_file_close_stdout(prog))
		status = 1;
	return status;
}
