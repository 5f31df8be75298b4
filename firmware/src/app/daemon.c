/* daemon.c - doppel-capd: setup, the live main loop and the replay loop
 * (see daemon.h). All I/O of the daemon is here and in the backends; the
 * decisions are in the pure core (core.c, assembler.c, control.c). */
#include "app/daemon.h"

#include <arpa/inet.h>
#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "app/booth.h"
#include "app/config.h"
#include "app/control.h"
#include "app/core.h"
#include "app/log.h"
#include "app/recording.h"
#include "app/session.h"
#include "doppel/wire.h"
#include "hal/booth_bus.h"
#include "hal/bus_record.h"
#include "hal/cam_sim.h"
#include "hal/linux/notify.h"
#include "hal/registry.h"
#include "io/atomic_file.h"
#include "cli.h"
#include "sim/performer.h"
#include "vision/calib_json.h"
#include "vision/markerset.h"

#ifndef DOPPEL_DATA_DIR
#define DOPPEL_DATA_DIR "/usr/share/doppel"
#endif
#define DEFAULT_CONFIG "/etc/doppel/capd.conf"
#define MAX_OVERRIDES 64
#define MAX_CLIENTS 16
#define CLIENT_BUF (DOPPEL_WIRE_HEADER_SIZE + 72 + DOPPEL_WIRE_MAX_CONTROL_BODY)
#define LAT_BINS 20000 /* 1 us bins up to 20 ms */
#define CHUNK 32768

struct client {
	int fd;
	uint8_t *buf;
	size_t len;
	int snap_pending;
	uint32_t snap_request;
	char addr[64];
};

struct daemon {
	/* configuration */
	struct capd_config cfg;
	char cfg_path[CONFIG_STR_MAX];
	int cfg_explicit;
	int noverrides;
	char *ov_key[MAX_OVERRIDES], *ov_val[MAX_OVERRIDES];
	int replay, realtime, latency_report;
	double seconds;
	char write_calib[CONFIG_STR_MAX], dump_path[CONFIG_STR_MAX], jsonl_path[CONFIG_STR_MAX];
	struct atomic_file jsonl_out, dump_out;
	FILE *jsonl;
	/* devices */
	const struct cam_ops *camops;
	struct cam_dev *cam;
	const struct sync_ops *syncops;
	struct sync_dev *sync;
	struct rec_reader *reader;
	const struct bus_ops *busops;
	struct bus_dev *bus;
	struct booth_link booth;
	int busfd; /* 5 Hz heartbeat timer */
	uint32_t bus_ticks;
	uint64_t watchdog_ns, t_watchdog;
	/* vision */
	struct markerset ms;
	char *ms_text;
	struct calib cal;
	struct session sess;
	/* network */
	int udp;
	struct sockaddr_in dest, status_dest;
	int sigfd, statusfd, listenfd;
	struct client clients[MAX_CLIENTS];
	struct control_key key;
	struct control_guard guard;
	uint32_t seq_marker, seq_status, seq_control;
	uint16_t box_id;
	uint8_t hdr_flags;
	/* run state */
	uint64_t t_start;
	int quit, exit_code;
	FILE *dump;
	struct lat { uint32_t hist[LAT_BINS + 1]; uint64_t n; double max_us; } lat_ready, lat_sync;
	/* The stages of the same frames (issue 14): mid-exposure -> frames
	 * available, available -> processing starts, processing (blobs,
	 * reconstruction, labelling), processed -> sent (encode, sendto). */
	struct lat lat_st_exposure, lat_st_wait, lat_st_vision, lat_st_send;
	uint64_t frames_sent, frames_partial, markers_sent, labelled_sent, max_frames;
	uint32_t send_errors;
	struct log_limit lim_partial, lim_send, lim_late, lim_control;
	int recording_from_start;
	char rec_path[CONFIG_STR_MAX];
};

static uint64_t now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

/* ---- options ----------------------------------------------------------- */

static void usage(FILE *f)
{
	char cams[128], syncs[64];
	fprintf(f,
		"usage: doppel-capd [options]\n"
		"The Doppel capture daemon: cameras + sync -> frame groups -> blobs, reconstruction,\n"
		"labelling -> MARKER_FRAME datagrams over UDP, STATUS once a second, an authenticated\n"
		"TCP control channel, recording and bit-exact replay.\n\n"
		"  -c, --config FILE         INI configuration (default " DEFAULT_CONFIG "; built-in\n"
		"                            defaults if that file does not exist)\n"
		"      --check-config        validate the configuration and exit\n"
		"      --print-config        print the documented default configuration and exit\n"
		"      --list-backends       list the camera and sync backends of this build\n"
		"      --camera NAME         camera backend (%s, replay)\n"
		"      --script NAME         sim performer script (%s)\n"
		"      --frames DIR          play a frame folder (the images backend)\n"
		"      --replay FILE         replay a recording (marker frames bit for bit)\n"
		"      --realtime            replay at the recorded pace (default: as fast as possible)\n"
		"      --dest HOST:PORT      marker frames and status go here (unicast or multicast)\n"
		"      --fps N               frame rate\n"
		"      --calibration FILE    calibration.json of the rig\n"
		"      --write-calibration FILE  write the calibration in use (the sim rig's) for the host\n"
		"      --record FILE         record every raw input to FILE\n"
		"      --control HOST:PORT   listen for control commands here\n"
		"      --key FILE            control channel key file (mode 0600)\n"
		"      --seconds S           stop after S seconds of streaming (0 = run until SIGTERM/SIGINT)\n"
		"      --max-frames N        stop after N marker frames\n"
		"      --out-jsonl FILE      also write the marker frames as marker JSONL (DESIGN.md;\n"
		"                            written atomically at exit)\n"
		"      --dump-frames FILE    also write each marker frame as a hex line (the\n"
		"                            processing and send times zeroed) for golden tests\n"
		"      --latency-report      print sync edge -> datagram sent percentiles at exit\n"
		"      --set KEY=VALUE       set any configuration key (e.g. camera.faults=...)\n"
		"      --log-level LEVEL     error, warn, info or debug\n"
		"  -h, --help                this help\n\n"
		"Signals: SIGTERM/SIGINT shut down cleanly; SIGHUP reloads the configuration (a bad\n"
		"one is refused and the running one kept). Exit: 0 clean, 1 runtime error, 2 bad\n"
		"options or configuration.\n",
		registry_names("cam", cams, sizeof(cams)), performer_script_names());
	(void)syncs;
}

static int add_override(struct daemon *d, const char *key, const char *val)
{
	if (d->noverrides == MAX_OVERRIDES) {
		fprintf(stderr, "doppel-capd: more than %d option overrides\n", MAX_OVERRIDES);
		return -1;
	}
	d->ov_key[d->noverrides] = strdup(key);
	d->ov_val[d->noverrides] = strdup(val);
	if (!d->ov_key[d->noverrides] || !d->ov_val[d->noverrides])
		return -1;
	d->noverrides++;
	return 0;
}

/* Copies a path option; a path that does not fit is refused, never cut. */
static int set_path(char *dst, size_t size, const char *option, const char *path)
{
	size_t n = strlen(path);
	if (!n || n >= size) {
		fprintf(stderr, "doppel-capd: %s: '%.40s%s' is not a path of 1..%zu characters\n", option, path,
			n > 40 ? "..." : "", size - 1);
		return -1;
	}
	memcpy(dst, path, n + 1);
	return 0;
}

enum {
	OPT_CHECK = 256, OPT_PRINT, OPT_LIST, OPT_CAMERA, OPT_SCRIPT, OPT_FRAMES, OPT_REPLAY, OPT_REALTIME,
	OPT_DEST, OPT_FPS, OPT_CALIB, OPT_WRITE_CALIB, OPT_RECORD, OPT_CONTROL, OPT_KEY, OPT_SECONDS,
	OPT_DUMP, OPT_LATENCY, OPT_SET, OPT_LOG, OPT_MAX_FRAMES, OPT_JSONL,
};

/* 0 = run, 1 = done (exit 0), -1 = bad options (exit 2). */
static int parse_options(struct daemon *d, int argc, char **argv, int *check_only)
{
	static const struct option opts[] = {
		{ "config", required_argument, NULL, 'c' },
		{ "check-config", no_argument, NULL, OPT_CHECK },
		{ "print-config", no_argument, NULL, OPT_PRINT },
		{ "list-backends", no_argument, NULL, OPT_LIST },
		{ "camera", required_argument, NULL, OPT_CAMERA },
		{ "script", required_argument, NULL, OPT_SCRIPT },
		{ "frames", required_argument, NULL, OPT_FRAMES },
		{ "replay", required_argument, NULL, OPT_REPLAY },
		{ "realtime", no_argument, NULL, OPT_REALTIME },
		{ "dest", required_argument, NULL, OPT_DEST },
		{ "fps", required_argument, NULL, OPT_FPS },
		{ "calibration", required_argument, NULL, OPT_CALIB },
		{ "write-calibration", required_argument, NULL, OPT_WRITE_CALIB },
		{ "record", required_argument, NULL, OPT_RECORD },
		{ "control", required_argument, NULL, OPT_CONTROL },
		{ "key", required_argument, NULL, OPT_KEY },
		{ "seconds", required_argument, NULL, OPT_SECONDS },
		{ "max-frames", required_argument, NULL, OPT_MAX_FRAMES },
		{ "dump-frames", required_argument, NULL, OPT_DUMP },
		{ "out-jsonl", required_argument, NULL, OPT_JSONL },
		{ "latency-report", no_argument, NULL, OPT_LATENCY },
		{ "set", required_argument, NULL, OPT_SET },
		{ "log-level", required_argument, NULL, OPT_LOG },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	int o, rc = 0;
	char *end;

	optind = 1;
	opterr = 0;
	while ((o = getopt_long(argc, argv, ":c:h", opts, NULL)) != -1) {
		switch (o) {
		case 'c':
			rc |= set_path(d->cfg_path, sizeof(d->cfg_path), "--config", optarg);
			d->cfg_explicit = 1;
			break;
		case OPT_CHECK: *check_only = 1; break;
		case OPT_PRINT: config_write_default(stdout); return 1;
		case OPT_LIST: {
			char buf[256];
			printf("camera: %s, replay (a recording: --replay FILE)\n", registry_names("cam", buf, sizeof(buf)));
			printf("sync: %s\n", registry_names("sync", buf, sizeof(buf)));
			printf("bus: %s\n", registry_names("bus", buf, sizeof(buf)));
			return 1;
		}
		case OPT_CAMERA: rc |= add_override(d, "camera.backend", optarg); break;
		case OPT_SCRIPT: rc |= add_override(d, "camera.script", optarg); break;
		case OPT_FRAMES:
			rc |= add_override(d, "camera.backend", "images");
			rc |= add_override(d, "camera.source", optarg);
			break;
		case OPT_REPLAY:
			rc |= add_override(d, "camera.backend", "replay");
			rc |= add_override(d, "camera.source", optarg);
			break;
		case OPT_REALTIME: d->realtime = 1; break;
		case OPT_DEST: rc |= add_override(d, "network.dest", optarg); break;
		case OPT_FPS: rc |= add_override(d, "camera.fps", optarg); break;
		case OPT_CALIB: rc |= add_override(d, "vision.calibration", optarg); break;
		case OPT_WRITE_CALIB:
			rc |= set_path(d->write_calib, sizeof(d->write_calib), "--write-calibration", optarg);
			break;
		case OPT_RECORD: rc |= add_override(d, "record.file", optarg); break;
		case OPT_CONTROL: rc |= add_override(d, "control.listen", optarg); break;
		case OPT_KEY: rc |= add_override(d, "control.key_file", optarg); break;
		case OPT_SECONDS:
			d->seconds = strtod(optarg, &end);
			if (end == optarg || *end || !(d->seconds >= 0 && d->seconds <= 1e7)) {
				fprintf(stderr, "doppel-capd: --seconds: '%s' is not a number of seconds 0..1e7\n", optarg);
				return -1;
			}
			break;
		case OPT_MAX_FRAMES: {
			unsigned long long v = strtoull(optarg, &end, 10);
			if (end == optarg || *end || optarg[0] == '-' || v < 1 || v > 1000000000ull) {
				fprintf(stderr, "doppel-capd: --max-frames: '%s' is not a count 1..1e9\n", optarg);
				return -1;
			}
			d->max_frames = v;
			break;
		}
		case OPT_JSONL: rc |= set_path(d->jsonl_path, sizeof(d->jsonl_path), "--out-jsonl", optarg); break;
		case OPT_DUMP: rc |= set_path(d->dump_path, sizeof(d->dump_path), "--dump-frames", optarg); break;
		case OPT_LATENCY: d->latency_report = 1; break;
		case OPT_SET: {
			char *eq = strchr(optarg, '=');
			if (!eq || eq == optarg) {
				fprintf(stderr, "doppel-capd: --set: '%s' is not KEY=VALUE\n", optarg);
				return -1;
			}
			*eq = '\0';
			rc |= add_override(d, optarg, eq + 1);
			*eq = '=';
			break;
		}
		case OPT_LOG: rc |= add_override(d, "log.level", optarg); break;
		case 'h': usage(stdout); return 1;
		default: cli_bad_option("doppel-capd", o, argv[optind - 1]); return -1;
		}
		if (rc)
			return -1;
	}
	if (optind < argc) {
		fprintf(stderr, "doppel-capd: unexpected argument '%s' (see --help)\n", argv[optind]);
		return -1;
	}
	if (!d->cfg_path[0])
		snprintf(d->cfg_path, sizeof(d->cfg_path), "%s", DEFAULT_CONFIG);
	return 0;
}

/* Defaults, then the file (if explicit or present), then the flags. */
static int build_config(const struct daemon *d, struct capd_config *c, char *err, size_t errlen)
{
	struct stat st;
	int rc;
	config_default(c);
	if (d->cfg_explicit || !stat(d->cfg_path, &st)) {
		if ((rc = config_load(c, d->cfg_path, err, errlen)))
			return rc;
	}
	for (int i = 0; i < d->noverrides; i++) {
		char e[CONFIG_ERR_MAX];
		if ((rc = config_set(c, d->ov_key[i], d->ov_val[i], e, sizeof(e)))) {
			snprintf(err, errlen, "option %.400s", e);
			return rc;
		}
	}
	if (strcmp(c->camera_backend, "replay") && !registry_cam(c->camera_backend)) {
		char names[128];
		snprintf(err, errlen, "camera.backend: '%s' is not one of %s, replay", c->camera_backend,
			 registry_names("cam", names, sizeof(names)));
		return -EINVAL;
	}
	if (!registry_sync(c->sync_backend)) {
		char names[128];
		snprintf(err, errlen, "sync.backend: '%s' is not one of %s", c->sync_backend,
			 registry_names("sync", names, sizeof(names)));
		return -EINVAL;
	}
	if (c->bus_backend[0] && !registry_bus(c->bus_backend)) {
		char names[128];
		snprintf(err, errlen, "bus.backend: '%s' is not one of %s (or empty for none)", c->bus_backend,
			 registry_names("bus", names, sizeof(names)));
		return -EINVAL;
	}
	if (c->camera_faults[0]) {
		struct cam_sim_fault f[8];
		if ((rc = cam_sim_parse_faults(c->camera_faults, CAM_MAX_CAMERAS, f, 8, err, errlen)) < 0)
			return rc;
	}
	return config_validate(c, err, errlen);
}

/* ---- helpers ------------------------------------------------------------ */

static int parse_hostport(const char *s, struct sockaddr_in *out, char *err, size_t errlen, const char *key)
{
	char host[256];
	const char *colon = strrchr(s, ':');
	struct addrinfo hints = { 0 }, *res = NULL;
	char *end;
	long port;

	if (!colon || colon == s || (size_t)(colon - s) >= sizeof(host)) {
		snprintf(err, errlen, "%s: '%s' is not HOST:PORT", key, s);
		return -EINVAL;
	}
	memcpy(host, s, (size_t)(colon - s));
	host[colon - s] = '\0';
	port = strtol(colon + 1, &end, 10);
	if (end == colon + 1 || *end || port < 1 || port > 65535) {
		snprintf(err, errlen, "%s: port '%s' is not 1..65535", key, colon + 1);
		return -EINVAL;
	}
	hints.ai_family = AF_INET;
	hints.ai_socktype = SOCK_DGRAM;
	if (getaddrinfo(host, NULL, &hints, &res) || !res) {
		snprintf(err, errlen, "%s: cannot resolve host '%s'", key, host);
		return -EINVAL;
	}
	memcpy(out, res->ai_addr, sizeof(*out));
	out->sin_port = htons((uint16_t)port);
	freeaddrinfo(res);
	return 0;
}

static char *read_text(const char *path, size_t max, char *err, size_t errlen)
{
	FILE *f = fopen(path, "rb");
	char *buf;
	size_t n;
	if (!f) {
		snprintf(err, errlen, "%s: %s", path, strerror(errno));
		return NULL;
	}
	buf = malloc(max + 1);
	if (!buf) {
		fclose(f);
		return NULL;
	}
	n = fread(buf, 1, max + 1, f);
	fclose(f);
	if (n > max) {
		snprintf(err, errlen, "%s: larger than %zu bytes", path, max);
		free(buf);
		return NULL;
	}
	buf[n] = '\0';
	return buf;
}

static void resolve_markerset(const char *name, char *out, size_t len)
{
	struct stat st;
	if (strchr(name, '/')) {
		snprintf(out, len, "%s", name);
		return;
	}
	snprintf(out, len, "data/markersets/%s", name);
	if (!stat(out, &st))
		return;
	snprintf(out, len, "%s/markersets/%s", DOPPEL_DATA_DIR, name);
}

static char *calib_text(const struct calib *cal)
{
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	if (!f)
		return NULL;
	calib_json_write(f, cal);
	if (fclose(f)) {
		free(buf);
		return NULL;
	}
	return buf;
}

static int open_udp(struct daemon *d, const struct capd_config *c, char *err, size_t errlen)
{
	struct sockaddr_in dest;
	int fd, rc;
	if ((rc = parse_hostport(c->network_dest, &dest, err, errlen, "network.dest")))
		return rc;
	fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	if (fd < 0) {
		snprintf(err, errlen, "network: socket: %s", strerror(errno));
		return -errno;
	}
	if (IN_MULTICAST(ntohl(dest.sin_addr.s_addr))) {
		unsigned char ttl = (unsigned char)c->network_ttl, loop = 1;
		setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof(ttl));
		setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof(loop));
		if (c->network_multicast_if[0]) {
			struct in_addr ifa;
			if (inet_pton(AF_INET, c->network_multicast_if, &ifa) != 1 ||
			    setsockopt(fd, IPPROTO_IP, IP_MULTICAST_IF, &ifa, sizeof(ifa))) {
				snprintf(err, errlen, "network.multicast_if: '%s' is not the IPv4 address of an interface",
					 c->network_multicast_if);
				close(fd);
				return -EINVAL;
			}
		}
	}
	if (c->network_status_dest[0]) {
		if ((rc = parse_hostport(c->network_status_dest, &d->status_dest, err, errlen, "network.status_dest"))) {
			close(fd);
			return rc;
		}
	} else {
		d->status_dest = dest;
	}
	if (d->udp >= 0)
		close(d->udp);
	d->udp = fd;
	d->dest = dest;
	return 0;
}

/* ---- output ------------------------------------------------------------- */

static void lat_add(struct lat *l, uint64_t ns)
{
	double us = (double)ns * 1e-3;
	size_t bin = (size_t)us;
	l->hist[bin < LAT_BINS ? bin : LAT_BINS]++;
	l->n++;
	if (us > l->max_us)
		l->max_us = us;
}

/* The q-quantile, as the upper edge of its 1 us bin. */
static double lat_pct(const struct lat *l, double q)
{
	uint64_t want = (uint64_t)(q * (double)l->n), acc = 0;
	if (!l->n)
		return 0;
	if (want >= l->n)
		want = l->n - 1;
	for (size_t i = 0; i <= LAT_BINS; i++) {
		acc += l->hist[i];
		if (acc > want)
			return i < LAT_BINS ? (double)i + 1.0 : l->max_us;
	}
	return l->max_us;
}

static void send_msg(struct daemon *d, const struct sockaddr_in *to, const uint8_t *buf, int n, uint64_t t)
{
	uint32_t sup;
	if (sendto(d->udp, buf, (size_t)n, 0, (const struct sockaddr *)to, sizeof(*to)) != n) {
		d->send_errors++;
		if (log_limit_allow(&d->lim_send, t, d->cfg.log_frame_rate, &sup))
			log_at(LOG_WARN, "network", "send to %s: %s (%u more suppressed)", d->cfg.network_dest,
			       strerror(errno), sup);
	}
}

/* One marker frame as a marker JSONL line (DESIGN.md): labels by name from
 * the marker set, positions as the wire carries them. */
/* Commits an output of a clean run (code 0), else removes it with a word
 * on stderr. 0, or -1 when the commit failed. */
static int finish_output(struct atomic_file *a, int code, const char *option)
{
	char err[LOG_MSG_MAX];

	if (code) {
		if (a->tmp)
			fprintf(stderr, "doppel-capd: %s: %s: not written (the run failed)\n", option, a->path);
		atomic_file_abort(a);
		return 0;
	}
	if (atomic_file_commit(a, err, sizeof(err))) {
		fprintf(stderr, "doppel-capd: %s: %s\n", option, err);
		return -1;
	}
	return 0;
}

static void write_jsonl(struct daemon *d, const struct doppel_marker_frame *mf)
{
	FILE *f = d->jsonl;
	fprintf(f, "{\"frame\":%u,\"t\":%.6f,\"markers\":[", mf->frame_number, (double)mf->t_exposure_ns * 1e-9);
	for (int i = 0; i < mf->marker_count; i++) {
		const struct doppel_marker *m = &mf->markers[i];
		int k = m->label == DOPPEL_WIRE_LABEL_NONE ? -1 : markerset_find_wire(&d->ms, m->label);
		fprintf(f, "%s{\"id\":%u,\"label\":", i ? "," : "", m->track_id);
		if (k >= 0)
			fprintf(f, "\"%s\"", d->ms.markers[k].label);
		else
			fprintf(f, "null");
		fprintf(f, ",\"p\":[%.5f,%.5f,%.5f],\"cams\":%u,\"res_mm\":%.3f%s}", m->position[0], m->position[1],
			m->position[2], m->camera_count, m->residual_mm,
			(m->flags & DOPPEL_MARKER_PREDICTED) ? ",\"predicted\":true" : "");
	}
	fprintf(f, "],\"segments\":[");
	for (int i = 0; i < mf->segment_count; i++) {
		const struct doppel_segment_pose *sp = &mf->segments[i];
		if (sp->label >= d->ms.nclusters)
			continue;
		fprintf(f, "%s{\"label\":\"%s\",\"p\":[%.5f,%.5f,%.5f],\"q\":[%.6f,%.6f,%.6f,%.6f],\"err_mm\":%.3f}",
			i ? "," : "", d->ms.clusters[sp->label].segment, sp->position[0], sp->position[1], sp->position[2],
			sp->orientation[0], sp->orientation[1], sp->orientation[2], sp->orientation[3], sp->error_mm);
	}
	fprintf(f, "]}\n");
}

static void emit_frames(struct daemon *d)
{
	struct doppel_marker_frame mf;
	uint8_t buf[DOPPEL_WIRE_HEADER_SIZE + 4096];
	struct core_times tm;

	for (;;) {
		struct doppel_header hdr = { 0 };
		uint32_t sup;
		int n, partial = 0;
		if (d->max_frames && d->frames_sent >= d->max_frames)
			break;
		uint64_t t_start = now_ns();
		if (!core_next(d->sess.core, &mf, &tm))
			break;
		hdr.box_id = d->box_id;
		hdr.sequence = d->seq_marker++;
		hdr.flags = d->hdr_flags;
		for (int i = 0; i < mf.camera_count; i++)
			partial |= mf.camera_status[i] != DOPPEL_CAM_CONTRIBUTED;
		mf.t_processed_ns = now_ns();
		if (d->dump) {
			struct doppel_header h0 = hdr;
			struct doppel_marker_frame m0 = mf;
			h0.flags = 0;
			m0.t_processed_ns = m0.t_sent_ns = 0;
			n = doppel_wire_encode_marker_frame(buf, sizeof(buf), &h0, &m0);
			for (int i = 0; i < n; i++)
				fprintf(d->dump, "%02x", buf[i]);
			fputc('\n', d->dump);
		}
		mf.t_sent_ns = now_ns();
		n = doppel_wire_encode_marker_frame(buf, sizeof(buf), &hdr, &mf);
		if (n < 0) {
			log_at(LOG_ERROR, "network", "marker frame %u: %s", mf.frame_number, doppel_wire_strerror(n));
			continue;
		}
		send_msg(d, &d->dest, buf, n, mf.t_sent_ns);
		if (d->jsonl)
			write_jsonl(d, &mf);
		if (!d->replay) {
			uint64_t t = now_ns();
			lat_add(&d->lat_sync, t - tm.t_sync_ns);
			lat_add(&d->lat_ready, t > tm.t_ready_ns ? t - tm.t_ready_ns : 0);
			lat_add(&d->lat_st_exposure, tm.t_ready_ns > mf.t_exposure_ns ? tm.t_ready_ns - mf.t_exposure_ns : 0);
			lat_add(&d->lat_st_wait, t_start > tm.t_ready_ns ? t_start - tm.t_ready_ns : 0);
			lat_add(&d->lat_st_vision, mf.t_processed_ns - t_start);
			lat_add(&d->lat_st_send, t - mf.t_processed_ns);
			booth_link_frame(&d->booth, &mf, t, (double)(t - tm.t_sync_ns) * 1e-6);
		}
		d->frames_sent++;
		d->markers_sent += mf.marker_count;
		for (int i = 0; i < mf.marker_count; i++)
			d->labelled_sent += mf.markers[i].label != DOPPEL_WIRE_LABEL_NONE;
		if (d->max_frames && d->frames_sent >= d->max_frames)
			d->quit = 1;
		if (partial) {
			d->frames_partial++;
			if (log_limit_allow(&d->lim_partial, mf.t_sent_ns, d->cfg.log_frame_rate, &sup)) {
				char which[64] = "";
				size_t u = 0;
				for (int i = 0; i < mf.camera_count && u < sizeof(which) - 8; i++)
					if (mf.camera_status[i] != DOPPEL_CAM_CONTRIBUTED)
						u += (size_t)snprintf(which + u, sizeof(which) - u, "%scam%d %s", u ? ", " : "", i,
								      mf.camera_status[i] == DOPPEL_CAM_LATE ? "late" : "missing");
				log_at(LOG_WARN, "frames", "frame %u partial: %s (%u more suppressed)", mf.frame_number, which,
				       sup);
			}
		}
	}
}

static void send_status(struct daemon *d)
{
	struct core_status cs;
	struct doppel_status st = { 0 };
	struct doppel_header hdr = { 0 };
	uint8_t buf[512];
	uint64_t t = now_ns();
	int n;

	core_status(d->sess.core, &cs);
	st.health = cs.state == CORE_STREAMING ? DOPPEL_HEALTH_OK
		    : cs.state == CORE_FAULT     ? DOPPEL_HEALTH_FAULT
						 : DOPPEL_HEALTH_DEGRADED;
	st.fps = cs.fps;
	st.frames_total = cs.groups;
	st.frames_dropped = cs.partial;
	st.temperature_centi_c = DOPPEL_WIRE_TEMP_UNKNOWN;
	st.uptime_ns = t - d->t_start;
	st.t_box_ns = t;
	st.camera_count = (uint8_t)cs.ncams;
	for (int i = 0; i < cs.ncams; i++) {
		st.cameras[i].camera_id = (uint8_t)i;
		st.cameras[i].status = cs.cam[i].status;
		st.cameras[i].fps = cs.cam[i].fps;
		st.cameras[i].frames_dropped = cs.cam[i].dropped;
	}
	hdr.box_id = d->box_id;
	hdr.sequence = d->seq_status++;
	hdr.flags = d->hdr_flags;
	n = doppel_wire_encode_status(buf, sizeof(buf), &hdr, &st);
	if (n > 0)
		send_msg(d, &d->status_dest, buf, n, t);
	log_at(LOG_DEBUG, "status", "%s, %.1f fps, %u groups, %u partial", core_state_name(cs.state), cs.fps,
	       cs.groups, cs.partial);
}

/* ---- setup -------------------------------------------------------------- */

static int load_vision(struct daemon *d, char *err, size_t errlen)
{
	char path[CONFIG_STR_MAX + 64];
	int rc;
	resolve_markerset(d->cfg.vision_markerset, path, sizeof(path));
	if ((rc = markerset_load(path, &d->ms, err, errlen)))
		return rc;
	if (!(d->ms_text = read_text(path, 1 << 20, err, errlen)))
		return -EIO;
	if (d->cfg.vision_calibration[0]) {
		if ((rc = calib_json_load(d->cfg.vision_calibration, &d->cal, err, errlen)))
			return rc;
	} else if (!strcmp(d->camops->name, "sim")) {
		int n;
		const struct camera *rig = cam_sim_rig(d->cam);
		n = d->camops->count(d->cam);
		d->cal.ncams = n;
		memcpy(d->cal.cams, rig, sizeof(*rig) * (size_t)n);
	} else {
		snprintf(err, errlen, "vision.calibration: the %s backend needs a calibration file", d->camops->name);
		return -EINVAL;
	}
	int n = d->camops->count(d->cam);
	if (d->cal.ncams != n) {
		snprintf(err, errlen, "%s: %d cameras, the %s backend has %d", d->cfg.vision_calibration, d->cal.ncams,
			 d->camops->name, n);
		return -EINVAL;
	}
	for (int i = 0; i < n; i++) {
		struct cam_info info;
		d->camops->info(d->cam, i, &info);
		if (info.width != d->cal.cams[i].width || info.height != d->cal.cams[i].height) {
			snprintf(err, errlen, "%s: camera %d is %dx%d, the camera sends %dx%d", d->cfg.vision_calibration, i,
				 d->cal.cams[i].width, d->cal.cams[i].height, info.width, info.height);
			return -EINVAL;
		}
	}
	return 0;
}

static char *metadata_json(const struct daemon *d)
{
	cJSON *j = cJSON_CreateObject();
	char date[64], *ct = calib_text(&d->cal), *out;
	time_t now = time(NULL);
	struct tm tm;
	gmtime_r(&now, &tm);
	strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", &tm);
	cJSON_AddStringToObject(j, "format", "doppel-capd-recording");
	cJSON_AddStringToObject(j, "rig", !strcmp(d->camops->name, "sim") ? "sim booth (three-camera rig)" : d->camops->name);
	cJSON_AddStringToObject(j, "camera_backend", d->camops->name);
	cJSON_AddStringToObject(j, "script", d->cfg.camera_script);
	cJSON_AddStringToObject(j, "date", date);
	cJSON_AddStringToObject(j, "notes", d->cfg.record_notes);
	cJSON_AddNumberToObject(j, "box_id", d->cfg.network_box_id);
	cJSON_AddNumberToObject(j, "fps", d->cfg.camera_fps);
	cJSON_AddNumberToObject(j, "deadline_us", d->cfg.frames_deadline_us);
	cJSON_AddNumberToObject(j, "threshold", core_threshold(d->sess.core));
	cJSON_AddNumberToObject(j, "exposure_us", d->cfg.camera_exposure_us);
	cJSON_AddStringToObject(j, "calibration", ct ? ct : "");
	cJSON_AddStringToObject(j, "markerset", d->ms_text);
	out = cJSON_PrintUnformatted(j);
	cJSON_Delete(j);
	free(ct);
	return out;
}

static int start_recording(struct daemon *d, const char *path, uint64_t t, char *err, size_t errlen)
{
	char *meta;
	int rc;
	if (d->sess.rec) {
		snprintf(err, errlen, "already recording to %s", d->rec_path);
		return -EBUSY;
	}
	meta = metadata_json(d);
	if (!meta) {
		snprintf(err, errlen, "out of memory");
		return -ENOMEM;
	}
	rc = rec_writer_create(&d->sess.rec, path, meta, err, errlen);
	free(meta);
	if (rc)
		return rc;
	d->sess.rec_error = 0;
	snprintf(d->rec_path, sizeof(d->rec_path), "%s", path);
	/* Mid-stream: start the core over so the replay starts from the same state. */
	if (d->frames_sent)
		session_param(&d->sess, t, REC_PARAM_RESET, 0, NULL, err, errlen);
	log_at(LOG_INFO, "record", "recording to %s", path);
	return 0;
}

static int stop_recording(struct daemon *d, char *err, size_t errlen)
{
	int rc;
	if (!d->sess.rec) {
		snprintf(err, errlen, "not recording");
		return -ENOENT;
	}
	rc = d->sess.rec_error;
	if (rc) {
		char e2[LOG_MSG_MAX];
		rec_writer_close(d->sess.rec, e2, sizeof(e2));
		snprintf(err, errlen, "%s: write error during the recording (%s); file removed", d->rec_path,
			 strerror(-rc));
	} else {
		rc = rec_writer_close(d->sess.rec, err, errlen);
	}
	d->sess.rec = NULL;
	if (!rc)
		log_at(LOG_INFO, "record", "%s written", d->rec_path);
	return rc;
}

static int open_control(struct daemon *d, char *err, size_t errlen)
{
	struct sockaddr_in a;
	int rc, one = 1;
	if (!d->cfg.control_listen[0])
		return 0;
	if ((rc = control_key_load(&d->key, d->cfg.control_key_file, err, errlen)))
		return rc;
	if ((rc = parse_hostport(d->cfg.control_listen, &a, err, errlen, "control.listen")))
		return rc;
	d->listenfd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	if (d->listenfd < 0) {
		snprintf(err, errlen, "control: socket: %s", strerror(errno));
		return -errno;
	}
	setsockopt(d->listenfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
	if (bind(d->listenfd, (struct sockaddr *)&a, sizeof(a)) || listen(d->listenfd, 4)) {
		rc = -errno;
		snprintf(err, errlen, "control.listen: %s: %s", d->cfg.control_listen, strerror(errno));
		return rc;
	}
	log_at(LOG_INFO, "control", "listening on %s", d->cfg.control_listen);
	return 0;
}

/* ---- control channel ------------------------------------------------------ */

static void client_close(struct client *cl)
{
	if (cl->fd >= 0)
		close(cl->fd);
	free(cl->buf);
	memset(cl, 0, sizeof(*cl));
	cl->fd = -1;
}

static int client_send(struct client *cl, const uint8_t *buf, size_t n)
{
	size_t off = 0;
	while (off < n) {
		ssize_t w = send(cl->fd, buf + off, n - off, MSG_NOSIGNAL);
		if (w < 0) {
			if (errno == EINTR)
				continue;
			return -errno;
		}
		off += (size_t)w;
	}
	return 0;
}

static void respond(struct daemon *d, struct client *cl, uint16_t cmd, uint16_t status, uint32_t rid, const char *body)
{
	static uint8_t buf[DOPPEL_WIRE_HEADER_SIZE + 72 + DOPPEL_WIRE_MAX_CONTROL_BODY];
	size_t bl = body ? strlen(body) : 0;
	int n;
	if (bl > DOPPEL_WIRE_MAX_CONTROL_BODY)
		bl = 0;
	n = control_encode(&d->key, buf, sizeof(buf), DOPPEL_MSG_CONTROL_RESPONSE, d->box_id, d->seq_control++, cmd,
			   status, rid, body, (uint32_t)bl);
	if (n < 0 || client_send(cl, buf, (size_t)n))
		client_close(cl);
}

static void respond_error(struct daemon *d, struct client *cl, uint16_t cmd, uint16_t status, uint32_t rid,
			  const char *reason)
{
	cJSON *j = cJSON_CreateObject();
	char *s;
	cJSON_AddStringToObject(j, "error", control_status_name(status));
	cJSON_AddStringToObject(j, "reason", reason);
	s = cJSON_PrintUnformatted(j);
	respond(d, cl, cmd, status, rid, s);
	free(s);
	cJSON_Delete(j);
}

static char *status_json(struct daemon *d)
{
	struct core_status cs;
	cJSON *j = cJSON_CreateObject(), *cams;
	char *s;
	int ncams;
	core_status(d->sess.core, &cs);
	core_cameras(d->sess.core, &ncams);
	cJSON_AddStringToObject(j, "state", core_state_name(cs.state));
	cJSON_AddNumberToObject(j, "fps", cs.fps);
	cJSON_AddNumberToObject(j, "groups", cs.groups);
	cJSON_AddNumberToObject(j, "partial", cs.partial);
	cJSON_AddNumberToObject(j, "frames_sent", (double)d->frames_sent);
	cJSON_AddNumberToObject(j, "threshold", core_threshold(d->sess.core));
	cJSON_AddNumberToObject(j, "exposure_us", d->cfg.camera_exposure_us);
	cJSON_AddNumberToObject(j, "fps_set", d->cfg.camera_fps);
	cJSON_AddStringToObject(j, "camera_backend", d->camops ? d->camops->name : "replay");
	cJSON_AddNumberToObject(j, "calibration_cameras", ncams);
	cJSON_AddNumberToObject(j, "calibration_fx0", core_cameras(d->sess.core, &ncams)[0].K[0]);
	cJSON_AddStringToObject(j, "recording", d->sess.rec ? d->rec_path : "");
	cJSON_AddNumberToObject(j, "masked", cs.masked);
	cJSON_AddNumberToObject(j, "next_counter", control_next_counter(&d->guard));
	cams = cJSON_AddArrayToObject(j, "cameras");
	for (int i = 0; i < cs.ncams; i++) {
		cJSON *c = cJSON_CreateObject();
		cJSON_AddNumberToObject(c, "status", cs.cam[i].status);
		cJSON_AddNumberToObject(c, "fps", cs.cam[i].fps);
		cJSON_AddNumberToObject(c, "frames", cs.cam[i].frames);
		cJSON_AddNumberToObject(c, "dropped", cs.cam[i].dropped);
		cJSON_AddNumberToObject(c, "late", cs.cam[i].late);
		cJSON_AddNumberToObject(c, "latency_us", (double)(cs.cam[i].latency_ns / 1000u));
		cJSON_AddItemToArray(cams, c);
	}
	s = cJSON_PrintUnformatted(j);
	cJSON_Delete(j);
	return s;
}

static int set_cam_param(struct daemon *d, enum cam_param p, int v)
{
	return d->cam && d->camops->set ? d->camops->set(d->cam, -1, p, v) : -EOPNOTSUPP;
}

static int upload_calibration(struct daemon *d, const uint8_t *body, uint32_t len, char *err, size_t errlen)
{
	struct calib cal;
	char *text = malloc(len + 1);
	int rc, n;
	if (!text)
		return -ENOMEM;
	memcpy(text, body, len);
	text[len] = '\0';
	if (strlen(text) != len || calib_json_parse(text, len, "uploaded calibration", &cal, err, errlen)) {
		if (strlen(text) != len)
			snprintf(err, errlen, "uploaded calibration: contains a NUL byte");
		free(text);
		return -EINVAL;
	}
	core_cameras(d->sess.core, &n);
	if (cal.ncams != n) {
		snprintf(err, errlen, "uploaded calibration: %d cameras, the rig has %d", cal.ncams, n);
		free(text);
		return -EINVAL;
	}
	if (!d->cfg.vision_calibration[0]) {
		snprintf(err, errlen, "vision.calibration is not set: no file to keep the upload in");
		free(text);
		return -ENOENT;
	}
	/* Validate against the running core first (sizes), then keep it. */
	char *exact = calib_text(&cal);
	if (!exact) {
		free(text);
		return -ENOMEM;
	}
	rc = session_param(&d->sess, now_ns(), REC_PARAM_CALIBRATION, 0, exact, err, errlen);
	if (!rc && (rc = calib_json_save(d->cfg.vision_calibration, &cal))) {
		/* Not kept, so not used either: back to the calibration on disk,
		 * which the failed (atomic) save left as it was. */
		char *old = calib_text(&d->cal), e2[256];
		if (!old || session_param(&d->sess, now_ns(), REC_PARAM_CALIBRATION, 0, old, e2, sizeof(e2)))
			snprintf(err, errlen, "%.120s: cannot write (%s), and the old calibration could not be restored",
				 d->cfg.vision_calibration, strerror(-rc));
		else
			snprintf(err, errlen, "%.120s: cannot write (%s); upload refused, the old calibration stays in use",
				 d->cfg.vision_calibration, strerror(-rc));
		free(old);
	}
	if (!rc) {
		d->cal = cal;
		log_at(LOG_INFO, "control", "calibration uploaded (%d cameras), saved to %s", cal.ncams,
		       d->cfg.vision_calibration);
	}
	free(exact);
	free(text);
	return rc;
}

static void handle_request(struct daemon *d, struct client *cl, const uint8_t *buf, size_t len)
{
	struct doppel_control msg;
	struct control_args args;
	char reason[LOG_MSG_MAX] = "", *body;
	uint64_t t = now_ns();
	int st, rc;
	uint32_t sup;

	st = control_check(&d->guard, &d->key, buf, len, &msg, reason, sizeof(reason));
	if (st != CONTROL_OK) {
		if (log_limit_allow(&d->lim_control, t, d->cfg.log_frame_rate, &sup))
			log_at(LOG_WARN, "control", "%s: request rejected: %s (%u more suppressed)", cl->addr, reason, sup);
		respond_error(d, cl, st == CONTROL_E_MALFORMED ? 0 : msg.command, (uint16_t)st,
			      st == CONTROL_E_MALFORMED ? 0 : msg.request_id, reason);
		return;
	}
	st = control_parse(msg.command, msg.body, msg.body_length, &args, reason, sizeof(reason));
	if (st != CONTROL_OK) {
		log_at(LOG_WARN, "control", "%s: %s rejected: %s", cl->addr, control_command_name(msg.command), reason);
		respond_error(d, cl, msg.command, (uint16_t)st, msg.request_id, reason);
		return;
	}
	switch (msg.command) {
	case CONTROL_STATUS:
		body = status_json(d);
		respond(d, cl, msg.command, CONTROL_OK, msg.request_id, body);
		free(body);
		return;
	case CONTROL_SET_EXPOSURE:
		rc = set_cam_param(d, CAM_PARAM_EXPOSURE_US, (int)args.value);
		if (!rc && args.value * d->cfg.camera_fps >= 1000000)
			rc = -ERANGE;
		if (!rc)
			rc = session_param(&d->sess, t, REC_PARAM_EXPOSURE_US, args.value, NULL, reason, sizeof(reason));
		if (!rc)
			d->cfg.camera_exposure_us = (int)args.value;
		break;
	case CONTROL_SET_THRESHOLD:
		rc = session_param(&d->sess, t, REC_PARAM_THRESHOLD, args.value, NULL, reason, sizeof(reason));
		if (!rc) {
			set_cam_param(d, CAM_PARAM_THRESHOLD, (int)args.value); /* stripe cameras threshold on board */
			d->cfg.camera_threshold = (int)args.value;
		}
		break;
	case CONTROL_SET_FPS:
		if (args.value * d->cfg.camera_exposure_us >= 1000000) {
			rc = -ERANGE;
			snprintf(reason, sizeof(reason), "%lld Hz does not leave room for the %d us exposure",
				 (long long)args.value, d->cfg.camera_exposure_us);
			break;
		}
		rc = d->sync ? d->syncops->set_fps(d->sync, (int)args.value) : -EOPNOTSUPP;
		if (!rc) {
			set_cam_param(d, CAM_PARAM_FPS, (int)args.value);
			d->cfg.camera_fps = (int)args.value;
		}
		break;
	case CONTROL_SNAPSHOT: {
		struct cam_info info;
		if (!d->cam || d->camops->info(d->cam, 0, &info) || info.payload != CAM_PAYLOAD_IMAGE) {
			respond_error(d, cl, msg.command, CONTROL_E_FAILED, msg.request_id,
				      "snapshots need cameras that send images (camera.payload = image)");
			return;
		}
		if ((rc = core_snapshot_request(d->sess.core)))
			break;
		cl->snap_pending = 1;
		cl->snap_request = msg.request_id;
		return; /* answered when the group comes */
	}
	case CONTROL_UPLOAD_CALIBRATION:
		rc = upload_calibration(d, msg.body, msg.body_length, reason, sizeof(reason));
		if (rc == -EINVAL) {
			respond_error(d, cl, msg.command, CONTROL_E_VALUE, msg.request_id, reason);
			return;
		}
		break;
	case CONTROL_RECORD_START: {
		char path[CONFIG_STR_MAX + 160];
		const char *dir = d->cfg.record_file[0] ? d->cfg.record_file : "/var/lib/doppel";
		/* record.file names the folder's file; recordings made over the
		 * channel go next to it. */
		const char *slash = strrchr(dir, '/');
		if (d->replay) {
			rc = -EOPNOTSUPP;
			snprintf(reason, sizeof(reason), "a replay cannot be recorded");
			break;
		}
		if (d->cfg.record_file[0] && slash)
			snprintf(path, sizeof(path), "%.*s/%s", (int)(slash - dir), dir, args.name);
		else if (d->cfg.record_file[0])
			snprintf(path, sizeof(path), "%s", args.name);
		else
			snprintf(path, sizeof(path), "%s/%s", dir, args.name);
		rc = start_recording(d, path, t, reason, sizeof(reason));
		if (rc == -EBUSY) {
			respond_error(d, cl, msg.command, CONTROL_E_BUSY, msg.request_id, reason);
			return;
		}
		break;
	}
	case CONTROL_RECORD_STOP:
		rc = stop_recording(d, reason, sizeof(reason));
		break;
	case CONTROL_LEARN_MASK:
		rc = session_param(&d->sess, t, REC_PARAM_LEARN_MASK, args.value, NULL, reason, sizeof(reason));
		break;
	default:
		rc = -EINVAL;
	}
	if (rc) {
		if (!reason[0])
			snprintf(reason, sizeof(reason), "%s", strerror(-rc));
		log_at(LOG_WARN, "control", "%s: %s failed: %s", cl->addr, control_command_name(msg.command), reason);
		respond_error(d, cl, msg.command, CONTROL_E_FAILED, msg.request_id, reason);
		return;
	}
	log_at(LOG_INFO, "control", "%s: %s done", cl->addr, control_command_name(msg.command));
	respond(d, cl, msg.command, CONTROL_OK, msg.request_id, "{}");
}

static void serve_snapshots(struct daemon *d)
{
	static uint8_t buf[DOPPEL_WIRE_HEADER_SIZE + 28 + CHUNK];
	uint32_t frame;
	int ncams, any = 0;
	const struct camera *cams = core_cameras(d->sess.core, &ncams);
	if (!core_snapshot(d->sess.core, 0, &frame))
		return;
	for (int k = 0; k < MAX_CLIENTS; k++) {
		struct client *cl = &d->clients[k];
		if (cl->fd < 0 || !cl->snap_pending)
			continue;
		cl->snap_pending = 0;
		any = 1;
		for (int c = 0; c < ncams && cl->fd >= 0; c++) {
			const uint8_t *px = core_snapshot(d->sess.core, c, &frame);
			uint32_t size = (uint32_t)(cams[c].width * cams[c].height);
			uint16_t count = (uint16_t)((size + CHUNK - 1) / CHUNK);
			for (uint16_t i = 0; i < count && cl->fd >= 0; i++) {
				struct doppel_header hdr = { .box_id = d->box_id, .sequence = d->seq_control++ };
				struct doppel_image_chunk ch = {
					.image_id = frame * 16u + (uint32_t)c,
					.frame_number = frame,
					.camera_id = (uint8_t)c,
					.format = DOPPEL_IMAGE_GRAY8,
					.width = (uint16_t)cams[c].width,
					.height = (uint16_t)cams[c].height,
					.chunk_index = i,
					.chunk_count = count,
					.offset = (uint32_t)i * CHUNK,
					.data = px + (size_t)i * CHUNK,
					.data_length = size - (uint32_t)i * CHUNK < CHUNK ? size - (uint32_t)i * CHUNK : CHUNK,
				};
				int n = doppel_wire_encode_image_chunk(buf, sizeof(buf), &hdr, &ch);
				if (n < 0 || client_send(cl, buf, (size_t)n))
					client_close(cl);
			}
		}
		if (cl->fd >= 0) {
			char body[96];
			snprintf(body, sizeof(body), "{\"frame\":%u,\"cameras\":%d}", frame, ncams);
			respond(d, cl, CONTROL_SNAPSHOT, CONTROL_OK, cl->snap_request, body);
		}
	}
	if (any || 1)
		core_snapshot_clear(d->sess.core);
}

static void client_read(struct daemon *d, struct client *cl)
{
	ssize_t n = recv(cl->fd, cl->buf + cl->len, CLIENT_BUF - cl->len, 0);
	if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
		log_at(LOG_INFO, "control", "%s: disconnected", cl->addr);
		client_close(cl);
		return;
	}
	if (n < 0)
		return;
	cl->len += (size_t)n;
	while (cl->fd >= 0 && cl->len >= DOPPEL_WIRE_HEADER_SIZE) {
		uint32_t plen = (uint32_t)cl->buf[16] | (uint32_t)cl->buf[17] << 8 | (uint32_t)cl->buf[18] << 16 |
				(uint32_t)cl->buf[19] << 24;
		uint32_t magic = (uint32_t)cl->buf[0] | (uint32_t)cl->buf[1] << 8 | (uint32_t)cl->buf[2] << 16 |
				 (uint32_t)cl->buf[3] << 24;
		if (magic != DOPPEL_WIRE_MAGIC || plen > CLIENT_BUF - DOPPEL_WIRE_HEADER_SIZE) {
			/* No way to find the next message in the stream: say why and hang up. */
			log_at(LOG_WARN, "control", "%s: not a Doppel message stream (%s); closing", cl->addr,
			       magic != DOPPEL_WIRE_MAGIC ? "bad magic" : "length over the limit");
			respond_error(d, cl, 0, CONTROL_E_MALFORMED, 0,
				      magic != DOPPEL_WIRE_MAGIC ? "bad magic" : "payload length over the limit");
			client_close(cl);
			return;
		}
		size_t total = DOPPEL_WIRE_HEADER_SIZE + plen;
		if (cl->len < total)
			return;
		handle_request(d, cl, cl->buf, total);
		if (cl->fd < 0)
			return;
		memmove(cl->buf, cl->buf + total, cl->len - total);
		cl->len -= total;
	}
}

static void accept_client(struct daemon *d)
{
	struct sockaddr_in a;
	socklen_t al = sizeof(a);
	int fd = accept4(d->listenfd, (struct sockaddr *)&a, &al, SOCK_CLOEXEC | SOCK_NONBLOCK);
	struct timeval tv = { 0, 200000 };
	if (fd < 0)
		return;
	for (int k = 0; k < MAX_CLIENTS && k < d->cfg.control_max_clients; k++) {
		struct client *cl = &d->clients[k];
		if (cl->fd >= 0)
			continue;
		cl->buf = malloc(CLIENT_BUF);
		if (!cl->buf)
			break;
		cl->fd = fd;
		cl->len = 0;
		/* Sends block at most 200 ms: a client that does not read is dropped. */
		setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
		snprintf(cl->addr, sizeof(cl->addr), "%s:%u", inet_ntoa(a.sin_addr), ntohs(a.sin_port));
		log_at(LOG_INFO, "control", "%s: connected", cl->addr);
		return;
	}
	log_at(LOG_WARN, "control", "too many control connections; refusing one");
	close(fd);
}

/* ---- reload ----------------------------------------------------------------- */

static void reload(struct daemon *d)
{
	struct capd_config nc;
	char err[CONFIG_ERR_MAX], keys[256];
	struct sockaddr_in dest;
	struct calib cal;
	char *ctext = NULL;
	uint64_t t = now_ns();

	if (build_config(d, &nc, err, sizeof(err))) {
		log_at(LOG_ERROR, "config", "reload refused, keeping the running configuration: %s", err);
		return;
	}
	if (config_restart_needed(&d->cfg, &nc, keys, sizeof(keys))) {
		log_at(LOG_ERROR, "config", "reload refused: %s cannot change without a restart; keeping the running configuration",
		       keys);
		return;
	}
	if (parse_hostport(nc.network_dest, &dest, err, sizeof(err), "network.dest")) {
		log_at(LOG_ERROR, "config", "reload refused: %s", err);
		return;
	}
	if (strcmp(nc.vision_calibration, d->cfg.vision_calibration) && nc.vision_calibration[0]) {
		int n;
		if (calib_json_load(nc.vision_calibration, &cal, err, sizeof(err))) {
			log_at(LOG_ERROR, "config", "reload refused: %s", err);
			return;
		}
		core_cameras(d->sess.core, &n);
		if (cal.ncams != n || !(ctext = calib_text(&cal))) {
			log_at(LOG_ERROR, "config", "reload refused: %s has %d cameras, the rig %d", nc.vision_calibration,
			       cal.ncams, n);
			return;
		}
	}
	/* Everything checked: apply. */
	if (ctext) {
		if (session_param(&d->sess, t, REC_PARAM_CALIBRATION, 0, ctext, err, sizeof(err))) {
			log_at(LOG_ERROR, "config", "reload refused: %s", err);
			free(ctext);
			return;
		}
		d->cal = cal;
		free(ctext);
	}
	if (nc.camera_fps != d->cfg.camera_fps && d->sync) {
		d->syncops->set_fps(d->sync, nc.camera_fps);
		set_cam_param(d, CAM_PARAM_FPS, nc.camera_fps);
	}
	if (nc.camera_exposure_us != d->cfg.camera_exposure_us) {
		set_cam_param(d, CAM_PARAM_EXPOSURE_US, nc.camera_exposure_us);
		session_param(&d->sess, t, REC_PARAM_EXPOSURE_US, nc.camera_exposure_us, NULL, err, sizeof(err));
	}
	if (nc.camera_threshold != d->cfg.camera_threshold) {
		set_cam_param(d, CAM_PARAM_THRESHOLD, nc.camera_threshold);
		session_param(&d->sess, t, REC_PARAM_THRESHOLD, nc.camera_threshold, NULL, err, sizeof(err));
	}
	if (nc.frames_deadline_us != d->cfg.frames_deadline_us)
		session_param(&d->sess, t, REC_PARAM_DEADLINE_NS, (int64_t)nc.frames_deadline_us * 1000, NULL, err,
			      sizeof(err));
	if (strcmp(nc.network_dest, d->cfg.network_dest) || strcmp(nc.network_status_dest, d->cfg.network_status_dest) ||
	    nc.network_ttl != d->cfg.network_ttl || strcmp(nc.network_multicast_if, d->cfg.network_multicast_if)) {
		if (open_udp(d, &nc, err, sizeof(err)))
			log_at(LOG_ERROR, "config", "network: %s; still sending to %s", err, d->cfg.network_dest);
	}
	d->box_id = (uint16_t)nc.network_box_id;
	log_threshold = log_level_parse(nc.log_level);
	if (nc.network_status_hz != d->cfg.network_status_hz) {
		struct itimerspec its = { 0 };
		its.it_interval.tv_nsec = 1000000000L / nc.network_status_hz;
		its.it_value = its.it_interval;
		timerfd_settime(d->statusfd, 0, &its, NULL);
	}
	d->cfg = nc;
	log_at(LOG_INFO, "config", "reloaded %s", d->cfg_path);
}

/* ---- booth bus -------------------------------------------------------------- */

static int open_bus(struct daemon *d, char *err, size_t errlen)
{
	struct bus_config bc;
	size_t nids;
	const uint32_t *ids = booth_bus_rx_ids(&nids);
	int rc;

	if (!d->cfg.bus_backend[0])
		return 0;
	d->busops = registry_bus(d->cfg.bus_backend);
	bus_config_default(&bc);
	snprintf(bc.ifname, sizeof(bc.ifname), "%.127s", d->cfg.bus_ifname);
	for (size_t i = 0; i < nids && i < BUS_MAX_FILTERS; i++) {
		bc.filters[i].id = ids[i];
		bc.filters[i].mask = 0x7FF;
		bc.nfilters++;
	}
	if ((rc = d->busops->open(&d->bus, &bc, err, errlen)))
		return rc;
	if (d->cfg.bus_record[0]) {
		struct bus_dev *wrapped;
		/* The log names the interface; a replayed bus has none: "vcan0". */
		const char *iface = strchr(d->cfg.bus_ifname, ':') || strlen(d->cfg.bus_ifname) > 16 ? "vcan0" : d->cfg.bus_ifname;
		if ((rc = bus_record_wrap(&wrapped, d->bus, d->cfg.bus_record, iface, err, errlen))) {
			d->busops->close(d->bus);
			d->bus = NULL;
			return rc;
		}
		d->bus = wrapped;
	}
	d->busfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	struct itimerspec its = { .it_interval = { 0, (long)BOOTH_HEARTBEAT_PERIOD_NS },
				  .it_value = { 0, (long)BOOTH_HEARTBEAT_PERIOD_NS } };
	if (d->busfd < 0 || timerfd_settime(d->busfd, 0, &its, NULL)) {
		snprintf(err, errlen, "bus: timerfd: %s", strerror(errno));
		return -errno;
	}
	log_at(LOG_INFO, "bus", "booth bus on %s (%s)", d->cfg.bus_ifname, d->cfg.bus_backend);
	return 0;
}

static void bus_send(struct daemon *d, const struct bus_frame *f)
{
	uint32_t sup;
	int rc = d->bus->ops->send(d->bus, f);
	if (rc && log_limit_allow(&d->lim_send, now_ns(), d->cfg.log_frame_rate, &sup))
		log_at(LOG_WARN, "bus", "send 0x%03x: %s (%u more suppressed)", f->id, strerror(-rc), sup);
}

static void bus_tick(struct daemon *d)
{
	struct core_status cs;
	struct bus_frame f;
	char err[LOG_MSG_MAX];
	uint64_t t = now_ns(), x;
	if (read(d->busfd, &x, sizeof(x)) <= 0)
		return;
	core_status(d->sess.core, &cs);
	struct booth_heartbeat hb;
	booth_link_heartbeat(&d->booth, &cs, t - d->t_start, &hb);
	if (!booth_bus_encode_heartbeat(&hb, &f, err, sizeof(err)))
		bus_send(d, &f);
	if (++d->bus_ticks % (uint32_t)(BOOTH_STATUS_PERIOD_NS / BOOTH_HEARTBEAT_PERIOD_NS) == 0) {
		struct booth_status st;
		booth_link_status(&d->booth, &cs, d->cfg.camera_fps, t, &st);
		if (booth_bus_encode_status(&st, &f, err, sizeof(err)))
			log_at(LOG_WARN, "bus", "status not sent: %s", err);
		else
			bus_send(d, &f);
	}
}

static void bus_command(struct daemon *d, const struct booth_command *c)
{
	char text[96];
	int rc = 0;
	booth_bus_command_str(c, text, sizeof(text));
	switch (c->kind) {
	case BOOTH_CMD_GAME:
		d->booth.in_game = c->u.game.start;
		d->booth.game_mode = c->u.game.mode;
		break;
	case BOOTH_CMD_ILLUMINATOR:
		for (int i = 0; i < d->cal.ncams && !rc; i++)
			if (!c->u.illuminator.camera_mask || (c->u.illuminator.camera_mask & (1u << i)))
				rc = d->camops->set(d->cam, c->u.illuminator.camera_mask ? i : -1, CAM_PARAM_ILLUMINATION,
						    c->u.illuminator.level_pct);
		break;
	case BOOTH_CMD_TEST_PATTERN:
		if (c->u.test_pattern.pattern == BOOTH_PATTERN_STROBE_BLINK ||
		    (c->u.test_pattern.pattern == BOOTH_PATTERN_SIM_PERFORMER && strcmp(d->camops->name, "sim")))
			rc = -EOPNOTSUPP;
		else
			rc = d->camops->set(d->cam, -1, CAM_PARAM_TEST_PATTERN,
					    c->u.test_pattern.pattern == BOOTH_PATTERN_CAMERA_ID);
		break;
	}
	if (rc)
		log_at(LOG_WARN, "bus", "booth command %s: %s with the %s cameras", text, strerror(-rc), d->camops->name);
	else
		log_at(LOG_INFO, "bus", "booth command %s", text);
}

static void bus_receive(struct daemon *d)
{
	struct bus_frame f;
	struct booth_command c;
	char err[LOG_MSG_MAX];
	uint32_t sup;
	int rc;
	while ((rc = d->bus->ops->receive(d->bus, &f, 0)) == 1) {
		uint64_t t = now_ns();
		if (d->sess.rec && !d->sess.rec_error)
			d->sess.rec_error = rec_write_can(d->sess.rec, t, &f);
		rc = booth_bus_decode_command(&f, &c, err, sizeof(err));
		if (rc == -EBADMSG) {
			if (log_limit_allow(&d->lim_control, t, d->cfg.log_frame_rate, &sup))
				log_at(LOG_WARN, "bus", "bad frame 0x%03x ignored: %s (%u more suppressed)", f.id, err, sup);
		} else if (!rc) {
			bus_command(d, &c);
		}
	}
	if (rc < 0 && rc != -EAGAIN && log_limit_allow(&d->lim_control, now_ns(), d->cfg.log_frame_rate, &sup))
		log_at(LOG_WARN, "bus", "receive: %s (%u more suppressed)", strerror(-rc), sup);
}

static void watchdog(struct daemon *d)
{
	uint64_t t;
	if (!d->watchdog_ns)
		return;
	t = now_ns();
	if (t - d->t_watchdog >= d->watchdog_ns / 2) {
		notify_watchdog();
		d->t_watchdog = t;
	}
}

/* ---- loops ---------------------------------------------------------------- */

static int deliver(void *ctx, const struct cam_frame *f)
{
	struct daemon *d = ctx;
	uint64_t t = now_ns();
	uint32_t sup;
	int rc = session_frame(&d->sess, t, f);

	if (rc == 1 && log_limit_allow(&d->lim_late, t, d->cfg.log_frame_rate, &sup))
		log_at(LOG_WARN, "frames", "cam%d: frame of pulse %u came after its group was published (%u more suppressed)",
		       f->cam, f->sync_id, sup);
	else if (rc < 0 && log_limit_allow(&d->lim_late, t, d->cfg.log_frame_rate, &sup))
		log_at(LOG_WARN, "frames", "cam%d: frame rejected (size %dx%d or payload does not fit) (%u more suppressed)",
		       f->cam, f->width, f->height, sup);
	return 0;
}

static int handle_signal(struct daemon *d)
{
	struct signalfd_siginfo si;
	while (read(d->sigfd, &si, sizeof(si)) == (ssize_t)sizeof(si)) {
		if (si.ssi_signo == SIGHUP) {
			notify_reloading();
			reload(d);
			notify_ready();
		} else {
			log_at(LOG_INFO, "main", "%s: shutting down", si.ssi_signo == SIGTERM ? "SIGTERM" : "SIGINT");
			d->quit = 1;
		}
	}
	return 0;
}

static int live_loop(struct daemon *d)
{
	struct pollfd pfd[10 + MAX_CLIENTS];
	struct sync_event ev[16];
	/* --seconds counts from the start of streaming. */
	uint64_t t_end = d->seconds > 0 ? now_ns() + (uint64_t)(d->seconds * 1e9) : UINT64_MAX;
	int rc, end_of_source = 0;

	while (!d->quit) {
		int np = 0, i_sync, i_cam = -1, i_sig, i_stat, i_listen = -1, i_cl[MAX_CLIENTS], i_bus = -1, i_btick = -1;
		uint64_t t = now_ns(), wake = core_next_deadline(d->sess.core);
		struct timespec ts;
		if (t >= t_end)
			break;
		if (wake > t_end)
			wake = t_end;
		pfd[i_sync = np++] = (struct pollfd){ .fd = d->syncops->poll_fd(d->sync), .events = POLLIN };
		if (d->camops->poll_fd(d->cam) >= 0)
			pfd[i_cam = np++] = (struct pollfd){ .fd = d->camops->poll_fd(d->cam), .events = POLLIN };
		pfd[i_sig = np++] = (struct pollfd){ .fd = d->sigfd, .events = POLLIN };
		pfd[i_stat = np++] = (struct pollfd){ .fd = d->statusfd, .events = POLLIN };
		if (d->listenfd >= 0)
			pfd[i_listen = np++] = (struct pollfd){ .fd = d->listenfd, .events = POLLIN };
		if (d->bus) {
			pfd[i_bus = np++] = (struct pollfd){ .fd = d->bus->ops->poll_fd(d->bus), .events = POLLIN };
			pfd[i_btick = np++] = (struct pollfd){ .fd = d->busfd, .events = POLLIN };
		}
		for (int k = 0; k < MAX_CLIENTS; k++) {
			i_cl[k] = -1;
			if (d->clients[k].fd >= 0)
				pfd[i_cl[k] = np++] = (struct pollfd){ .fd = d->clients[k].fd, .events = POLLIN };
		}
		uint64_t dt = wake > t ? wake - t : 0;
		if (i_cam < 0 && dt > 1000000)
			dt = 1000000; /* backends without a descriptor are polled each millisecond */
		if (dt > 100000000)
			dt = 100000000;
		ts.tv_sec = (time_t)(dt / 1000000000u);
		ts.tv_nsec = (long)(dt % 1000000000u);
		if (ppoll(pfd, (nfds_t)np, &ts, NULL) < 0 && errno != EINTR) {
			log_at(LOG_ERROR, "main", "poll: %s", strerror(errno));
			return 1;
		}
		if (pfd[i_sync].revents & POLLIN) {
			int n = d->syncops->read(d->sync, ev, 16);
			for (int i = 0; i < n && !end_of_source; i++) {
				/* A finite source says when it has nothing for a pulse:
				 * that pulse never reaches the core. */
				if (d->camops->trigger && d->camops->trigger(d->cam, &ev[i]) == -ENODATA) {
					end_of_source = 1;
					break;
				}
				session_sync(&d->sess, now_ns(), &ev[i]);
			}
		}
		/* Software-triggered cameras may have the frames of the pulses
		 * just triggered: dispatch now rather than one poll later. */
		if (i_cam < 0 || (pfd[i_cam].revents & POLLIN) || d->camops->trigger) {
			rc = d->camops->dispatch(d->cam, deliver, d);
			if (rc == -ENODATA) {
				end_of_source = 1;
			} else if (rc < 0) {
				log_at(LOG_ERROR, "camera", "%s: %s", d->camops->name, strerror(-rc));
			}
		}
		t = now_ns();
		if (end_of_source) {
			/* Nothing more will come: publish what is open (recorded as the
			 * expiry at its deadline) and stop. */
			uint64_t last = core_next_deadline(d->sess.core);
			while (last != UINT64_MAX) {
				session_expire(&d->sess, last);
				emit_frames(d);
				last = core_next_deadline(d->sess.core);
			}
			log_at(LOG_INFO, "main", "%s: the source has no more frames; shutting down", d->cfg.camera_source);
			d->quit = 1;
		}
		if (core_next_deadline(d->sess.core) <= t)
			session_expire(&d->sess, t);
		emit_frames(d);
		serve_snapshots(d);
		if (pfd[i_stat].revents & POLLIN) {
			uint64_t x;
			if (read(d->statusfd, &x, sizeof(x)) > 0)
				send_status(d);
		}
		if (i_bus >= 0 && (pfd[i_bus].revents & POLLIN))
			bus_receive(d);
		if (i_btick >= 0 && (pfd[i_btick].revents & POLLIN))
			bus_tick(d);
		if (pfd[i_stat].revents & POLLIN) {
			struct core_status cs;
			char line[128];
			core_status(d->sess.core, &cs);
			snprintf(line, sizeof(line), "%s, %.1f fps, %u marker frames", core_state_name(cs.state), cs.fps,
				 (unsigned)d->frames_sent);
			notify_status(line);
		}
		watchdog(d);
		if (pfd[i_sig].revents & POLLIN)
			handle_signal(d);
		if (i_listen >= 0 && (pfd[i_listen].revents & POLLIN))
			accept_client(d);
		for (int k = 0; k < MAX_CLIENTS; k++)
			if (i_cl[k] >= 0 && d->clients[k].fd >= 0 && (pfd[i_cl[k]].revents & (POLLIN | POLLHUP | POLLERR)))
				client_read(d, &d->clients[k]);
		if (d->sess.rec_error && d->sess.rec) {
			char err[LOG_MSG_MAX];
			stop_recording(d, err, sizeof(err));
			log_at(LOG_ERROR, "record", "%s", err);
		}
	}
	return 0;
}

static int replay_setup(struct daemon *d, struct core_params *cp, char *err, size_t errlen)
{
	const char *meta;
	cJSON *j, *v;
	int rc;
	if ((rc = rec_reader_open(&d->reader, d->cfg.camera_source, err, errlen)))
		return rc;
	meta = rec_reader_metadata(d->reader);
	j = cJSON_Parse(meta);
	if (!j || !cJSON_IsObject(j)) {
		snprintf(err, errlen, "%s: metadata is not a JSON object", d->cfg.camera_source);
		cJSON_Delete(j);
		return -EINVAL;
	}
	v = cJSON_GetObjectItemCaseSensitive(j, "format");
	if (!cJSON_IsString(v) || strcmp(v->valuestring, "doppel-capd-recording")) {
		snprintf(err, errlen, "%s: metadata format is not \"doppel-capd-recording\"", d->cfg.camera_source);
		goto bad;
	}
#define NUM(key, lo, hi, dst)                                                                            \
	v = cJSON_GetObjectItemCaseSensitive(j, key);                                                    \
	if (!cJSON_IsNumber(v) || v->valuedouble < (lo) || v->valuedouble > (hi)) {                     \
		snprintf(err, errlen, "%s: metadata %s: missing or outside %g..%g", d->cfg.camera_source, key, \
			 (double)(lo), (double)(hi));                                                   \
		goto bad;                                                                               \
	}                                                                                               \
	dst = v->valueint;
	NUM("deadline_us", 1, 1000000, d->cfg.frames_deadline_us)
	NUM("threshold", 1, 254, cp->threshold)
	NUM("exposure_us", 1, 1000000, cp->exposure_us)
	NUM("fps", 1, 1000, d->cfg.camera_fps)
#undef NUM
	v = cJSON_GetObjectItemCaseSensitive(j, "calibration");
	if (!cJSON_IsString(v) || calib_json_parse(v->valuestring, strlen(v->valuestring), "recording calibration",
						   &d->cal, err, errlen)) {
		if (!cJSON_IsString(v))
			snprintf(err, errlen, "%s: metadata has no calibration", d->cfg.camera_source);
		goto bad;
	}
	v = cJSON_GetObjectItemCaseSensitive(j, "markerset");
	if (!cJSON_IsString(v) ||
	    markerset_parse(v->valuestring, strlen(v->valuestring), "recording markerset", &d->ms, err, errlen)) {
		if (!cJSON_IsString(v))
			snprintf(err, errlen, "%s: metadata has no markerset", d->cfg.camera_source);
		goto bad;
	}
	cp->deadline_ns = (uint64_t)d->cfg.frames_deadline_us * 1000u;
	cJSON_Delete(j);
	return 0;
bad:
	cJSON_Delete(j);
	return -EINVAL;
}

static int replay_loop(struct daemon *d)
{
	struct rec_record r;
	char err[LOG_MSG_MAX];
	uint64_t t0_rec = 0, t0 = now_ns();
	int rc, first = 1;

	while (!d->quit) {
		rc = rec_reader_next(d->reader, &r, err, sizeof(err));
		if (rc == 0)
			break;
		if (rc < 0) {
			log_at(LOG_ERROR, "replay", "%s", err);
			return 1;
		}
		if (first) {
			t0_rec = r.t_ns;
			first = 0;
		}
		if (d->realtime && r.t_ns > t0_rec) {
			uint64_t due = t0 + (r.t_ns - t0_rec), t = now_ns();
			if (due > t) {
				struct timespec ts = { (time_t)((due - t) / 1000000000u), (long)((due - t) % 1000000000u) };
				nanosleep(&ts, NULL);
			}
		}
		if ((rc = session_apply_record(&d->sess, &r, err, sizeof(err)))) {
			log_at(LOG_ERROR, "replay", "%s: %s", d->cfg.camera_source, err);
			return 1;
		}
		emit_frames(d);
		{
			struct signalfd_siginfo si;
			if (read(d->sigfd, &si, sizeof(si)) == (ssize_t)sizeof(si) && si.ssi_signo != SIGHUP)
				d->quit = 1;
		}
	}
	return 0;
}

int daemon_run(int argc, char **argv, struct daemon_report *report)
{
	struct daemon *d = calloc(1, sizeof(*d));
	struct core_params cp = { 0 };
	struct cam_config cc;
	struct sync_config sc;
	char err[CONFIG_ERR_MAX] = "";
	int check_only = 0, rc, code = 1;
	sigset_t mask;

	sigemptyset(&mask);
	if (!d) {
		fprintf(stderr, "doppel-capd: out of memory\n");
		return 1;
	}
	d->udp = d->sigfd = d->statusfd = d->listenfd = d->busfd = -1;
	for (int k = 0; k < MAX_CLIENTS; k++)
		d->clients[k].fd = -1;
	rc = parse_options(d, argc, argv, &check_only);
	if (rc) {
		code = rc > 0 ? 0 : 2;
		goto out;
	}
	if ((rc = build_config(d, &d->cfg, err, sizeof(err)))) {
		fprintf(stderr, "doppel-capd: %s\n", err);
		code = 2;
		goto out;
	}
	log_threshold = log_level_parse(d->cfg.log_level);
	if (check_only) {
		printf("doppel-capd: %s: configuration ok\n", d->cfg_explicit ? d->cfg_path : "(built-in defaults)");
		code = 0;
		goto out;
	}
	/* Block the signals before any backend starts a thread, so that only
	 * the signalfd of the main loop sees them. */
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	sigaddset(&mask, SIGHUP);
	sigprocmask(SIG_BLOCK, &mask, NULL);
	if (sodium_init() < 0) {
		fprintf(stderr, "doppel-capd: libsodium failed to initialise\n");
		goto out;
	}
	d->replay = !strcmp(d->cfg.camera_backend, "replay");
	d->box_id = (uint16_t)d->cfg.network_box_id;
	cp.deadline_ns = (uint64_t)d->cfg.frames_deadline_us * 1000u;
	cp.threshold = d->cfg.camera_threshold;
	cp.exposure_us = d->cfg.camera_exposure_us;
	cp.recover_groups = 5;

	if (d->replay) {
		if ((rc = replay_setup(d, &cp, err, sizeof(err)))) {
			fprintf(stderr, "doppel-capd: %s\n", err);
			code = 2;
			goto out;
		}
		d->hdr_flags = DOPPEL_HDR_REPLAYED;
	} else {
		d->camops = registry_cam(d->cfg.camera_backend);
		d->syncops = registry_sync(d->cfg.sync_backend);
		cam_config_default(&cc);
		cc.fps = d->cfg.camera_fps;
		cc.exposure_us = d->cfg.camera_exposure_us;
		cc.threshold = d->cfg.camera_threshold;
		cc.payload = !strcmp(d->cfg.camera_payload, "stripes") ? CAM_PAYLOAD_STRIPES : CAM_PAYLOAD_IMAGE;
		snprintf(cc.source, sizeof(cc.source), "%s", d->cfg.camera_source);
		snprintf(cc.script, sizeof(cc.script), "%s", d->cfg.camera_script);
		cc.cadence_hz = d->cfg.camera_cadence_hz;
		cc.seed = (uint64_t)d->cfg.camera_seed;
		cc.strays = d->cfg.camera_strays;
		cc.loop = d->cfg.camera_loop;
		snprintf(cc.faults, sizeof(cc.faults), "%s", d->cfg.camera_faults);
		resolve_markerset(d->cfg.vision_markerset, cc.markerset, sizeof(cc.markerset));
		if ((rc = d->camops->create(&d->cam, &cc, err, sizeof(err)))) {
			fprintf(stderr, "doppel-capd: camera %s: %s\n", d->camops->name, err);
			code = rc == -EINVAL || rc == -ENOENT ? 2 : 1;
			goto out;
		}
		sync_config_default(&sc);
		sc.role = !strcmp(d->cfg.sync_role, "slave") ? SYNC_SLAVE : SYNC_MASTER;
		sc.fps = d->cfg.camera_fps;
		sc.exposure_us = d->cfg.camera_exposure_us;
		sc.jitter_ns = d->cfg.sync_jitter_us * 1000.0;
		sc.seed = (uint64_t)d->cfg.camera_seed;
		snprintf(sc.chip, sizeof(sc.chip), "%s", d->cfg.sync_chip);
		sc.sync_line = d->cfg.sync_line;
		sc.strobe_line = d->cfg.sync_strobe_line;
		sc.strobe_lead_us = d->cfg.sync_strobe_lead_us;
		if ((rc = d->syncops->create(&d->sync, &sc, err, sizeof(err)))) {
			fprintf(stderr, "doppel-capd: sync %s: %s\n", d->syncops->name, err);
			code = rc == -EINVAL ? 2 : 1;
			goto out;
		}
		if ((rc = load_vision(d, err, sizeof(err)))) {
			fprintf(stderr, "doppel-capd: %s\n", err);
			code = 2;
			goto out;
		}
		d->hdr_flags = !strcmp(d->camops->name, "flex3") ? 0 : DOPPEL_HDR_SIMULATED;
	}
	if ((rc = core_create(&d->sess.core, d->cal.cams, d->cal.ncams, &d->ms, &cp))) {
		fprintf(stderr, "doppel-capd: cannot set up the pipeline for %d cameras (%s)\n", d->cal.ncams, strerror(-rc));
		goto out;
	}
	if (d->write_calib[0]) {
		if ((rc = calib_json_save(d->write_calib, &d->cal))) {
			fprintf(stderr, "doppel-capd: --write-calibration: %s: %s\n", d->write_calib, strerror(-rc));
			goto out;
		}
		log_at(LOG_INFO, "main", "calibration of the rig written to %s", d->write_calib);
	}
	if (open_udp(d, &d->cfg, err, sizeof(err))) {
		fprintf(stderr, "doppel-capd: %s\n", err);
		code = 2;
		goto out;
	}
	if ((rc = open_control(d, err, sizeof(err)))) {
		fprintf(stderr, "doppel-capd: %s\n", err);
		code = 2;
		goto out;
	}
	if (d->jsonl_path[0]) {
		if (atomic_file_open(&d->jsonl_out, d->jsonl_path, ATOMIC_FILE_STDOUT, err, sizeof(err))) {
			fprintf(stderr, "doppel-capd: --out-jsonl: %s\n", err);
			goto out;
		}
		d->jsonl = d->jsonl_out.f;
	}
	if (d->dump_path[0]) {
		if (atomic_file_open(&d->dump_out, d->dump_path, ATOMIC_FILE_STDOUT, err, sizeof(err))) {
			fprintf(stderr, "doppel-capd: --dump-frames: %s\n", err);
			goto out;
		}
		d->dump = d->dump_out.f;
	}
	d->sigfd = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
	d->statusfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	if (d->sigfd < 0 || d->statusfd < 0) {
		fprintf(stderr, "doppel-capd: signalfd/timerfd: %s\n", strerror(errno));
		goto out;
	}
	{
		struct itimerspec its = { 0 };
		its.it_interval.tv_nsec = 1000000000L / d->cfg.network_status_hz;
		if (d->cfg.network_status_hz == 1) {
			its.it_interval.tv_sec = 1;
			its.it_interval.tv_nsec = 0;
		}
		its.it_value = its.it_interval;
		timerfd_settime(d->statusfd, 0, &its, NULL);
	}
	d->t_start = now_ns();
	if (d->cfg.record_file[0] && (rc = start_recording(d, d->cfg.record_file, d->t_start, err, sizeof(err)))) {
		fprintf(stderr, "doppel-capd: %s\n", err);
		goto out;
	}
	if (d->replay) {
		log_at(LOG_INFO, "main", "replaying %s to %s", d->cfg.camera_source, d->cfg.network_dest);
		code = replay_loop(d);
	} else {
		if ((rc = d->camops->start(d->cam)) || (rc = d->syncops->start(d->sync))) {
			fprintf(stderr, "doppel-capd: cannot start the cameras or sync: %s\n", strerror(-rc));
			goto out;
		}
		/* The booth bus comes up once the cameras stream. */
		if ((rc = open_bus(d, err, sizeof(err)))) {
			fprintf(stderr, "doppel-capd: bus %s: %s\n", d->cfg.bus_backend, err);
			code = rc == -EINVAL ? 2 : 1;
			goto out;
		}
		if (d->cfg.frames_realtime_priority > 0) {
			struct sched_param sp = { .sched_priority = d->cfg.frames_realtime_priority };
			if (sched_setscheduler(0, SCHED_FIFO, &sp))
				log_at(LOG_WARN, "main", "frames.realtime_priority %d: %s; running with normal scheduling",
				       d->cfg.frames_realtime_priority, strerror(errno));
		}
		log_at(LOG_INFO, "main", "streaming: %s cameras (%d), %s sync at %d Hz -> %s", d->camops->name, d->cal.ncams,
		       d->syncops->name, d->cfg.camera_fps, d->cfg.network_dest);
		d->watchdog_ns = notify_watchdog_usec() * 1000u;
		d->t_watchdog = now_ns();
		notify_ready();
		code = live_loop(d);
		notify_stopping();
		d->syncops->stop(d->sync);
		d->camops->stop(d->cam);
	}
	if (d->sess.rec && stop_recording(d, err, sizeof(err))) {
		fprintf(stderr, "doppel-capd: %s\n", err);
		code = 1;
	}
	log_at(LOG_INFO, "main", "%llu marker frames sent (%llu partial) with %llu markers, %llu labelled",
	       (unsigned long long)d->frames_sent, (unsigned long long)d->frames_partial,
	       (unsigned long long)d->markers_sent, (unsigned long long)d->labelled_sent);
	if (d->latency_report && d->lat_sync.n) {
		printf("doppel-capd: frames available -> datagram sent over %llu frames: p50 %.0f us, p99 %.0f us, max %.0f us\n",
		       (unsigned long long)d->lat_ready.n, lat_pct(&d->lat_ready, 0.5), lat_pct(&d->lat_ready, 0.99),
		       d->lat_ready.max_us);
		printf("doppel-capd: sync edge -> datagram sent (includes the %d us exposure): p50 %.0f us, p99 %.0f us, "
		       "max %.0f us\n", d->cfg.camera_exposure_us, lat_pct(&d->lat_sync, 0.5), lat_pct(&d->lat_sync, 0.99),
		       d->lat_sync.max_us);
		printf("doppel-capd: stages p50/p99 us: mid-exposure -> frames available %.0f/%.0f, available -> "
		       "processing %.0f/%.0f, blobs+reconstruction+labels %.0f/%.0f, encode+send %.0f/%.0f\n",
		       lat_pct(&d->lat_st_exposure, 0.5), lat_pct(&d->lat_st_exposure, 0.99), lat_pct(&d->lat_st_wait, 0.5),
		       lat_pct(&d->lat_st_wait, 0.99), lat_pct(&d->lat_st_vision, 0.5), lat_pct(&d->lat_st_vision, 0.99),
		       lat_pct(&d->lat_st_send, 0.5), lat_pct(&d->lat_st_send, 0.99));
	}
out:
	if (report) {
		memset(report, 0, sizeof(*report));
		report->frames = d->frames_sent;
		report->partial = d->frames_partial;
		report->ready_p50_us = lat_pct(&d->lat_ready, 0.5);
		report->ready_p99_us = lat_pct(&d->lat_ready, 0.99);
		report->ready_max_us = d->lat_ready.max_us;
		report->sync_p50_us = lat_pct(&d->lat_sync, 0.5);
		report->sync_p99_us = lat_pct(&d->lat_sync, 0.99);
		report->sync_max_us = d->lat_sync.max_us;
		const struct lat *st[4] = { &d->lat_st_exposure, &d->lat_st_wait, &d->lat_st_vision, &d->lat_st_send };
		for (int i = 0; i < 4; i++) {
			report->stage_p50_us[i] = lat_pct(st[i], 0.5);
			report->stage_p99_us[i] = lat_pct(st[i], 0.99);
		}
	}
	/* A failed run leaves the previous outputs as they were. */
	if (d->jsonl && finish_output(&d->jsonl_out, code, "--out-jsonl"))
		code = 1;
	if (d->dump && finish_output(&d->dump_out, code, "--dump-frames"))
		code = 1;
	d->jsonl = d->dump = NULL;
	for (int k = 0; k < MAX_CLIENTS; k++)
		if (d->clients[k].fd >= 0)
			client_close(&d->clients[k]);
	if (d->sync)
		d->syncops->destroy(d->sync);
	if (d->cam)
		d->camops->destroy(d->cam);
	rec_reader_close(d->reader);
	if (d->bus)
		d->bus->ops->close(d->bus);
	if (d->busfd >= 0)
		close(d->busfd);
	core_destroy(d->sess.core);
	free(d->ms_text);
	if (d->udp >= 0)
		close(d->udp);
	if (d->listenfd >= 0)
		close(d->listenfd);
	if (d->sigfd >= 0)
		close(d->sigfd);
	sigprocmask(SIG_UNBLOCK, &mask, NULL);
	if (d->statusfd >= 0)
		close(d->statusfd);
	for (int i = 0; i < d->noverrides; i++) {
		free(d->ov_key[i]);
		free(d->ov_val[i]);
	}
	sodium_memzero(&d->key, sizeof(d->key));
	free(d);
	return code;
}
