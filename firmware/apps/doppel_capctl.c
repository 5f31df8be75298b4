/* doppel-capctl - talks to a running doppel-capd over its authenticated
 * control channel: status, settings, synchronised snapshots into a frame
 * folder (the layout doppel-calib solve reads), calibration upload,
 * recording, background-mask learning. */
#include <arpa/inet.h>
#include <errno.h>
#include <getopt.h>
#include <netdb.h>
#include <poll.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "app/control.h"
#include "doppel/wire.h"
#include "cli.h"
#include "image_io.h"

#define MAX_MSG (DOPPEL_WIRE_HEADER_SIZE + 72 + DOPPEL_WIRE_MAX_CONTROL_BODY)

static void usage(FILE *f)
{
	fprintf(f,
		"usage: doppel-capctl --connect HOST:PORT --key FILE COMMAND [ARG]\n"
		"Sends one authenticated command to doppel-capd's control channel and prints the\n"
		"answer (JSON) on stdout.\n\n"
		"commands:\n"
		"  status                    the daemon's state, rates and settings\n"
		"  set-exposure US           exposure, microseconds (50..20000)\n"
		"  set-threshold DN          blob threshold (1..254)\n"
		"  set-fps HZ                frame rate (1..250)\n"
		"  snapshot DIR              one synchronised grayscale image per camera, written as\n"
		"                            DIR/camN/NNNNNN.pgm (the next free number; the frame\n"
		"                            folder doppel-calib solve reads)\n"
		"  upload-calibration FILE   send calibration.json (validated and applied live; a bad\n"
		"                            one changes nothing)\n"
		"  record-start NAME         record to NAME next to the daemon's record.file\n"
		"  record-stop\n"
		"  learn-mask GROUPS         learn the background masks from the next GROUPS groups\n\n"
		"options:\n"
		"  -c, --connect HOST:PORT   the daemon's control.listen (default 127.0.0.1:41100)\n"
		"  -k, --key FILE            the pre-shared key (mode 0600; default /etc/doppel/capd.key)\n"
		"  -h, --help\n"
		"Exit: 0 ok, 1 the daemon refused or failed (its reason on stderr), 2 bad usage.\n");
}

static int connect_to(const char *hostport)
{
	char host[256];
	const char *colon = strrchr(hostport, ':');
	struct addrinfo hints = { 0 }, *res;
	int fd;
	if (!colon || colon == hostport || (size_t)(colon - hostport) >= sizeof(host)) {
		fprintf(stderr, "doppel-capctl: --connect: '%s' is not HOST:PORT\n", hostport);
		return -2;
	}
	memcpy(host, hostport, (size_t)(colon - hostport));
	host[colon - hostport] = '\0';
	hints.ai_family = AF_INET;
	hints.ai_socktype = SOCK_STREAM;
	if (getaddrinfo(host, colon + 1, &hints, &res)) {
		fprintf(stderr, "doppel-capctl: --connect: cannot resolve '%s'\n", hostport);
		return -2;
	}
	fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
	if (fd < 0 || connect(fd, res->ai_addr, res->ai_addrlen)) {
		fprintf(stderr, "doppel-capctl: %s: %s\n", hostport, strerror(errno));
		freeaddrinfo(res);
		if (fd >= 0)
			close(fd);
		return -1;
	}
	freeaddrinfo(res);
	return fd;
}

static int read_full(int fd, uint8_t *buf, size_t n)
{
	size_t off = 0;
	while (off < n) {
		struct pollfd p = { fd, POLLIN, 0 };
		if (poll(&p, 1, 10000) <= 0)
			return -ETIMEDOUT;
		ssize_t r = recv(fd, buf + off, n - off, 0);
		if (r <= 0)
			return r ? -errno : -ECONNRESET;
		off += (size_t)r;
	}
	return 0;
}

static int read_msg(int fd, uint8_t *buf, size_t cap)
{
	int rc;
	if ((rc = read_full(fd, buf, DOPPEL_WIRE_HEADER_SIZE)))
		return rc;
	uint32_t plen = (uint32_t)buf[16] | (uint32_t)buf[17] << 8 | (uint32_t)buf[18] << 16 | (uint32_t)buf[19] << 24;
	if (DOPPEL_WIRE_HEADER_SIZE + (size_t)plen > cap)
		return -EMSGSIZE;
	if ((rc = read_full(fd, buf + DOPPEL_WIRE_HEADER_SIZE, plen)))
		return rc;
	return (int)(DOPPEL_WIRE_HEADER_SIZE + plen);
}

/* The next free frame number in DIR/cam0. */
static int next_index(const char *dir)
{
	char p[4200];
	struct stat st;
	for (int i = 0; i < 1000000; i++) {
		snprintf(p, sizeof(p), "%s/cam0/%06d.pgm", dir, i);
		if (stat(p, &st))
			return i;
	}
	return -1;
}

/* Sends a status request with counter c; 0 and the daemon's next counter
 * in *next, or the response status (> 0) and, for a stale counter, the
 * last one the daemon accepted in *next. */
static int status_at(int fd, const struct control_key *k, uint32_t c, uint32_t *next)
{
	static uint8_t buf[MAX_MSG];
	struct doppel_control resp;
	char text[512];
	int n = control_encode(k, buf, sizeof(buf), DOPPEL_MSG_CONTROL_REQUEST, 0, 0, CONTROL_STATUS, 0, c, NULL, 0);
	if (n < 0 || send(fd, buf, (size_t)n, MSG_NOSIGNAL) != n)
		return -EIO;
	if ((n = read_msg(fd, buf, sizeof(buf))) < 0 || doppel_wire_decode_control(buf, (size_t)n, NULL, &resp, NULL))
		return -EIO;
	snprintf(text, sizeof(text), "%.*s", (int)resp.body_length, resp.body ? (const char *)resp.body : "");
	const char *p = strstr(text, resp.status == CONTROL_OK ? "\"next_counter\":" : "last accepted ");
	if (p)
		*next = (uint32_t)strtoul(strchr(p, resp.status == CONTROL_OK ? ':' : 'd') + 1, NULL, 10);
	return p ? resp.status : (resp.status ? resp.status : -EPROTO);
}

/* The daemon takes only increasing counters: start from the clock (tenths
 * of a second since 2026, times 8), and if another client got further,
 * continue from the last one the daemon accepted. */
static int ask_counter(int fd, const struct control_key *k, uint32_t *counter)
{
	uint32_t c = (uint32_t)((time(NULL) - 1767225600) * 10) * 8u, next = 0;
	int st = status_at(fd, k, c, &next);
	if (st == CONTROL_E_REPLAY)
		st = status_at(fd, k, next + 1, &next);
	if (st)
		return st;
	*counter = next;
	return 0;
}

int main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "connect", required_argument, NULL, 'c' },
		{ "key", required_argument, NULL, 'k' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	static const struct { const char *name; int cmd, args; } cmds[] = {
		{ "status", CONTROL_STATUS, 0 }, { "set-exposure", CONTROL_SET_EXPOSURE, 1 },
		{ "set-threshold", CONTROL_SET_THRESHOLD, 1 }, { "set-fps", CONTROL_SET_FPS, 1 },
		{ "snapshot", CONTROL_SNAPSHOT, 1 }, { "upload-calibration", CONTROL_UPLOAD_CALIBRATION, 1 },
		{ "record-start", CONTROL_RECORD_START, 1 }, { "record-stop", CONTROL_RECORD_STOP, 0 },
		{ "learn-mask", CONTROL_LEARN_MASK, 1 },
	};
	const char *hostport = "127.0.0.1:41100", *keyfile = "/etc/doppel/capd.key";
	static uint8_t buf[MAX_MSG];
	static char body[DOPPEL_WIRE_MAX_CONTROL_BODY + 1];
	struct control_key key;
	char err[512];
	int o, cmd = -1, nargs = 0, fd, n, index = 0;
	uint32_t counter;
	size_t blen = 0;

	opterr = 0;
	while ((o = getopt_long(argc, argv, ":c:k:h", opts, NULL)) != -1) {
		switch (o) {
		case 'c': hostport = optarg; break;
		case 'k': keyfile = optarg; break;
		case 'h': usage(stdout); return 0;
		default: cli_bad_option("doppel-capctl", o, argv[optind - 1]); return 2;
		}
	}
	if (optind >= argc) {
		fprintf(stderr, "doppel-capctl: no command (see --help)\n");
		return 2;
	}
	for (size_t i = 0; i < sizeof(cmds) / sizeof(cmds[0]); i++)
		if (!strcmp(argv[optind], cmds[i].name)) {
			cmd = cmds[i].cmd;
			nargs = cmds[i].args;
		}
	if (cmd < 0 || argc - optind - 1 != nargs) {
		fprintf(stderr, "doppel-capctl: %s: %s (see --help)\n", argv[optind],
			cmd < 0 ? "unknown command" : nargs ? "needs one argument" : "takes no argument");
		return 2;
	}
	const char *arg = nargs ? argv[optind + 1] : NULL;
	if (sodium_init() < 0 || control_key_load(&key, keyfile, err, sizeof(err))) {
		fprintf(stderr, "doppel-capctl: %s\n", err);
		return 2;
	}
	switch (cmd) {
	case CONTROL_SET_EXPOSURE: case CONTROL_SET_THRESHOLD: case CONTROL_SET_FPS: case CONTROL_LEARN_MASK: {
		char *end;
		long v = strtol(arg, &end, 10);
		if (end == arg || *end) {
			fprintf(stderr, "doppel-capctl: %s: '%s' is not an integer\n", argv[optind], arg);
			return 2;
		}
		blen = (size_t)snprintf(body, sizeof(body), "{\"value\":%ld}", v);
		break;
	}
	case CONTROL_RECORD_START:
		if (strlen(arg) > 100 || strpbrk(arg, "\"\\")) {
			fprintf(stderr, "doppel-capctl: record-start: '%s' is not a plain file name\n", arg);
			return 2;
		}
		blen = (size_t)snprintf(body, sizeof(body), "{\"name\":\"%s\"}", arg);
		break;
	case CONTROL_UPLOAD_CALIBRATION: {
		FILE *f = fopen(arg, "rb");
		if (!f) {
			fprintf(stderr, "doppel-capctl: %s: %s\n", arg, strerror(errno));
			return 2;
		}
		blen = fread(body, 1, sizeof(body), f);
		fclose(f);
		if (blen >= sizeof(body) - 1) {
			fprintf(stderr, "doppel-capctl: %s: larger than the %u-byte control body\n", arg,
				DOPPEL_WIRE_MAX_CONTROL_BODY);
			return 2;
		}
		break;
	}
	case CONTROL_SNAPSHOT:
		if ((index = next_index(arg)) < 0) {
			fprintf(stderr, "doppel-capctl: %s: no free frame number\n", arg);
			return 2;
		}
		break;
	}
	if ((fd = connect_to(hostport)) < 0)
		return fd == -2 ? 2 : 1;
	if (ask_counter(fd, &key, &counter)) {
		fprintf(stderr, "doppel-capctl: %s: the daemon refused the status request (wrong key?)\n", hostport);
		close(fd);
		return 1;
	}
	n = control_encode(&key, buf, sizeof(buf), DOPPEL_MSG_CONTROL_REQUEST, 0, 0, (uint16_t)cmd, 0, counter, body,
			   (uint32_t)blen);
	if (n < 0 || send(fd, buf, (size_t)n, MSG_NOSIGNAL) != n) {
		fprintf(stderr, "doppel-capctl: %s: send failed\n", hostport);
		close(fd);
		return 1;
	}
	/* Image chunks (snapshot) come first, then the response. */
	uint8_t *img[DOPPEL_WIRE_MAX_CAMERAS] = { 0 };
	int w[DOPPEL_WIRE_MAX_CAMERAS] = { 0 }, h[DOPPEL_WIRE_MAX_CAMERAS] = { 0 }, rc = 1;
	for (;;) {
		struct doppel_header hdr;
		struct doppel_wire_diag diag;
		if ((n = read_msg(fd, buf, sizeof(buf))) < 0) {
			fprintf(stderr, "doppel-capctl: %s: no answer (%s)\n", hostport, strerror(-n));
			break;
		}
		if (doppel_wire_peek(buf, (size_t)n, &hdr, &diag)) {
			fprintf(stderr, "doppel-capctl: %s: bad message: %s\n", hostport, diag.message);
			break;
		}
		if (hdr.type == DOPPEL_MSG_IMAGE_CHUNK) {
			struct doppel_image_chunk ch;
			if (doppel_wire_decode_image_chunk(buf, (size_t)n, NULL, &ch, &diag) || ch.camera_id >= DOPPEL_WIRE_MAX_CAMERAS)
				continue;
			if (!img[ch.camera_id]) {
				w[ch.camera_id] = ch.width;
				h[ch.camera_id] = ch.height;
				img[ch.camera_id] = calloc(1, (size_t)ch.width * ch.height);
			}
			if (img[ch.camera_id] && ch.width == w[ch.camera_id] && ch.height == h[ch.camera_id])
				memcpy(img[ch.camera_id] + ch.offset, ch.data, ch.data_length);
			continue;
		}
		struct doppel_control resp;
		if (doppel_wire_decode_control(buf, (size_t)n, NULL, &resp, &diag) || !control_tag_ok(&key, buf, (size_t)n)) {
			fprintf(stderr, "doppel-capctl: %s: a response that is not authentic or not valid\n", hostport);
			break;
		}
		printf("%.*s\n", (int)resp.body_length, resp.body ? (const char *)resp.body : "");
		if (resp.status != CONTROL_OK) {
			fprintf(stderr, "doppel-capctl: %s refused: %s\n", argv[optind], control_status_name(resp.status));
			break;
		}
		rc = 0;
		if (cmd == CONTROL_SNAPSHOT) {
			for (int c = 0; c < DOPPEL_WIRE_MAX_CAMERAS && !rc; c++) {
				char p[4200];
				if (!img[c])
					continue;
				snprintf(p, sizeof(p), "%s/cam%d", arg, c);
				mkdir(arg, 0755);
				mkdir(p, 0755);
				snprintf(p, sizeof(p), "%s/cam%d/%06d.pgm", arg, c, index);
				if (image_io_write_pgm(p, img[c], w[c], h[c])) {
					fprintf(stderr, "doppel-capctl: %s: cannot write\n", p);
					rc = 1;
				} else {
					fprintf(stderr, "doppel-capctl: wrote %s\n", p);
				}
			}
		}
		break;
	}
	for (int c = 0; c < DOPPEL_WIRE_MAX_CAMERAS; c++)
		free(img[c]);
	close(fd);
	return rc;
}
