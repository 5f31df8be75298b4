/* doppel-sim-booth: renders the synthetic booth performance to a frame
 * folder (DIR/cam<id>/NNNNNN.pgm), with DIR/calibration.json of the rig and
 * DIR/truth.jsonl, the true marker positions in marker JSONL. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "image_io.h"
#include "out_file.h"
#include "sim/sim_booth.h"
#include "vision/calib_json.h"

static const char *prog = "doppel-sim-booth";

static int mkdir_p(const char *path)
{
	if (mkdir(path, 0777) == 0 || errno == EEXIST)
		return 0;
	fprintf(stderr, "%s: %s: cannot create: %s\n", prog, path, strerror(errno));
	return -1;
}

int main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "out", required_argument, 0, 'o' },   { "markerset", required_argument, 0, 'm' },
		{ "start", required_argument, 0, 's' }, { "seconds", required_argument, 0, 'd' },
		{ "fps", required_argument, 0, 'r' },   { "seed", required_argument, 0, 'S' },
		{ "noise", required_argument, 0, 'n' }, { "no-events", no_argument, 0, 'E' },
		{ "strays", required_argument, 0, 'x' },
		{ "help", no_argument, 0, 'h' },        { 0, 0, 0, 0 }
	};
	/* The default marker set: ./data/... inside the source tree, else the
	 * source tree's copy (DOPPEL_DATA_DIR, set by CMake). */
	const char *dir = NULL, *ms_path = "data/markersets/booth13.json";
	struct stat st;
	if (stat(ms_path, &st) != 0)
		ms_path = DOPPEL_DATA_DIR "/markersets/booth13.json";
	double start = 0, seconds = 1, fps = 100, noise = 1.5;
	long seed = 1, strays = 0;
	int events = 1, c;
	static struct markerset ms;
	struct sim_booth_params bp;
	struct sim_booth *booth;
	struct calib cal;
	char path[4096], err[4608];
	static uint8_t px[BOOTH_CAMERAS][BOOTH_WIDTH * BOOTH_HEIGHT];
	uint8_t *frames[BOOTH_CAMERAS] = { px[0], px[1], px[2] };
	struct out_file truth_file;
	FILE *truth;

	opterr = 0;
	while ((c = getopt_long(argc, argv, ":h", opts, NULL)) != -1) {
		switch (c) {
		case 'o': dir = optarg; break;
		case 'm': ms_path = optarg; break;
		case 's': if (cli_double(prog, "--start", optarg, 0, 3600, &start)) return 2; break;
		case 'd': if (cli_double(prog, "--seconds", optarg, 0.001, 600, &seconds)) return 2; break;
		case 'r': if (cli_double(prog, "--fps", optarg, 1, 1000, &fps)) return 2; break;
		case 'S': if (cli_long(prog, "--seed", optarg, 0, 1L << 40, &seed)) return 2; break;
		case 'n': if (cli_double(prog, "--noise", optarg, 0, 50, &noise)) return 2; break;
		case 'E': events = 0; break;
		case 'x': if (cli_long(prog, "--strays", optarg, 0, BOOTH_MAX_STRAYS, &strays)) return 2; break;
		case 'h':
			printf("usage: doppel-sim-booth --out DIR [--markerset FILE] [--start S] [--seconds S]\n"
			       "                        [--fps F] [--seed N] [--noise DN] [--no-events]\n"
			       "                        [--strays N]  (also writes DIR/empty/: 5 empty frames)\n");
			return 0;
		default:
			cli_bad_option(prog, c, argv[optind - 1]);
			return 2;
		}
	}
	if (!dir || optind != argc) {
		fprintf(stderr, "usage: doppel-sim-booth --out DIR [options] (--help)\n");
		return 2;
	}
	if (markerset_load(ms_path, &ms, err, sizeof(err))) {
		fprintf(stderr, "%s: %s\n", prog, err);
		return 1;
	}
	sim_booth_params_default(&bp);
	bp.render.noise_sigma = noise;
	bp.events = events;
	bp.strays = (int)strays;
	if (sim_booth_create(&booth, &ms, &bp, (uint64_t)seed)) {
		fprintf(stderr, "%s: cannot set up the simulator\n", prog);
		return 1;
	}
	if (mkdir_p(dir))
		return 1;
	for (int k = 0; k < BOOTH_CAMERAS; k++) {
		snprintf(path, sizeof(path), "%s/cam%d", dir, k);
		if (mkdir_p(path))
			return 1;
	}
	if (strays > 0) {
		/* Empty frames of the booth, to learn the stray-light masks. */
		snprintf(path, sizeof(path), "%s/empty", dir);
		if (mkdir_p(path))
			return 1;
		for (int k = 0; k < BOOTH_CAMERAS; k++) {
			snprintf(path, sizeof(path), "%s/empty/cam%d", dir, k);
			if (mkdir_p(path))
				return 1;
		}
		for (long n = 0; n < 5; n++) {
			if (sim_booth_render_empty(booth, frames)) {
				fprintf(stderr, "%s: rendering failed\n", prog);
				return 1;
			}
			for (int k = 0; k < BOOTH_CAMERAS; k++) {
				snprintf(path, sizeof(path), "%s/empty/cam%d/%06ld.pgm", dir, k, n);
				if (image_io_write_pgm(path, px[k], BOOTH_WIDTH, BOOTH_HEIGHT)) {
					fprintf(stderr, "%s: %s: cannot write\n", prog, path);
					return 1;
				}
			}
		}
	}
	cal.ncams = BOOTH_CAMERAS;
	memcpy(cal.cams, sim_booth_cameras(booth), sizeof(struct camera) * BOOTH_CAMERAS);
	snprintf(path, sizeof(path), "%s/calibration.json", dir);
	if (calib_json_save(path, &cal)) {
		fprintf(stderr, "%s: %s: cannot write\n", prog, path);
		return 1;
	}
	snprintf(path, sizeof(path), "%s/truth.jsonl", dir);
	if (out_file_open(&truth_file, prog, path))
		return 1;
	truth = truth_file.f;
	for (long n = 0; n < (long)(seconds * fps + 0.5); n++) {
		struct performer_frame pf;
		int views[MARKERSET_MAX_MARKERS];
		double t = start + n / fps;
		if (sim_booth_render(booth, t, frames, &pf, views)) {
			fprintf(stderr, "%s: rendering failed\n", prog);
			out_file_abort(&truth_file);
			return 1;
		}
		for (int k = 0; k < BOOTH_CAMERAS; k++) {
			snprintf(path, sizeof(path), "%s/cam%d/%06ld.pgm", dir, k, n);
			if (image_io_write_pgm(path, px[k], BOOTH_WIDTH, BOOTH_HEIGHT)) {
				fprintf(stderr, "%s: %s: cannot write\n", prog, path);
				out_file_abort(&truth_file);
				return 1;
			}
		}
		fprintf(truth, "{\"frame\":%ld,\"t\":%.6f,\"markers\":[", n, n / fps);
		for (int m = 0; m < pf.nmarkers; m++)
			fprintf(truth, "%s{\"id\":%d,\"label\":\"%s\",\"p\":[%.6f,%.6f,%.6f],\"cams\":%d}", m ? "," : "",
				ms.markers[m].wire_id, ms.markers[m].label, pf.markers[m].p[0], pf.markers[m].p[1],
				pf.markers[m].p[2], views[m]);
		fprintf(truth, "],\"segments\":[]}\n");
	}
	sim_booth_destroy(booth);
	return out_file_commit(&truth_file, prog) ? 1 : 0;
}
