/* test_capd_daemon.c - doppel-capd end to end, the real binary with the sim
 * camera on loopback: streaming, the fault tests (a camera stopping for 2 s,
 * late frames, the client going away, config reloads, signals), record ->
 * replay, the golden recording, bad input files and options, the booth
 * bus (commands in, heartbeat and status out), and the control channel (bad auth, replays and malformed messages change
 * nothing). Each mode is one ctest test of a few seconds:
 *
 *   test_capd_daemon DOPPEL_CAPD MODE [FIXTURES [DOPPEL_SIM_BOOTH [DOPPEL_CAPCTL [DOPPEL_CALIB [BOARD_VIEWS]]]]]
 */
#include <errno.h>
#include <fcntl.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "app/control.h"
#include "hal/booth_bus.h"
#include "capd_check.h"
#include "doppel/wire.h"

#define MAXF 2000

static const char *capd;
static char tmp[256];
/* The sim's frame rate: 100 Hz, or 50 Hz in the sanitizer build (the
 * ASan+UBSan daemon and its render thread are ~3x slower); every window
 * below is a time, turned into pulse numbers with F(). */
static int fps = 100;
static char fps_set[32] = "camera.fps=100";
#define F(seconds) ((uint32_t)((seconds) * fps + 0.5))
/* At least fraction q of n: what the timing checks ask. The sanitizer run
 * is there for memory errors; its timing checks ask two thirds as much. */
static int need(int n, double q)
{
	return (int)(n * (fps == 100 ? q : q * 0.65));
}

struct rx {
	int n;
	struct doppel_marker_frame *f; /* MAXF */
	struct doppel_header *h;
	double *t_rx; /* receive time, s from the start */
	int nstatus, bad;
	struct doppel_status last_status;
};

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int udp_bind(int *port)
{
	struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK) };
	socklen_t al = sizeof(a);
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	int big = 4 << 20;
	a.sin_port = htons((uint16_t)*port);
	setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof(big));
	if (bind(fd, (struct sockaddr *)&a, sizeof(a)))
		return -1;
	getsockname(fd, (struct sockaddr *)&a, &al);
	*port = ntohs(a.sin_port);
	return fd;
}

/* Receives for `seconds` (or until the daemon exits and nothing comes for
 * 0.3 s) into r. */
static void receive(int fd, int sfd, struct rx *r, double seconds, double t0)
{
	double end = now_s() + seconds;
	uint8_t buf[2048];
	while (now_s() < end) {
		struct pollfd p[2] = { { fd, POLLIN, 0 }, { sfd, POLLIN, 0 } };
		int np = sfd >= 0 ? 2 : 1;
		if (poll(p, (nfds_t)np, 50) <= 0)
			continue;
		for (int i = 0; i < np; i++) {
			if (!(p[i].revents & POLLIN))
				continue;
			ssize_t n = recv(p[i].fd, buf, sizeof(buf), 0);
			struct doppel_header h;
			if (n <= 0)
				continue;
			if (doppel_wire_peek(buf, (size_t)n, &h, NULL)) {
				r->bad++;
				continue;
			}
			if (h.type == DOPPEL_MSG_STATUS) {
				if (!doppel_wire_decode_status(buf, (size_t)n, NULL, &r->last_status, NULL))
					r->nstatus++;
			} else if (h.type == DOPPEL_MSG_MARKER_FRAME && r->n < MAXF) {
				if (doppel_wire_decode_marker_frame(buf, (size_t)n, &r->h[r->n], &r->f[r->n], NULL))
					r->bad++;
				else
					r->t_rx[r->n++] = now_s() - t0;
			} else {
				r->bad++;
			}
		}
	}
}

static struct rx *rx_new(void)
{
	struct rx *r = calloc(1, sizeof(*r));
	r->f = calloc(MAXF, sizeof(*r->f));
	r->h = calloc(MAXF, sizeof(*r->h));
	r->t_rx = calloc(MAXF, sizeof(double));
	return r;
}

static void rx_free(struct rx *r)
{
	free(r->f);
	free(r->h);
	free(r->t_rx);
	free(r);
}

/* Starts the daemon with args (NULL-terminated); stderr to tmp/NAME.err. */
static pid_t spawn(const char *name, const char *const *args)
{
	char errpath[512];
	const char *argv[64];
	int n = 0;
	pid_t pid;
	snprintf(errpath, sizeof(errpath), "%s/%s.err", tmp, name);
	argv[n++] = capd;
	while (*args && n < 58)
		argv[n++] = *args++;
	argv[n++] = "--set";
	argv[n++] = fps_set;
	/* A 15 ms deadline (6 ms by default): on the shared, loaded CI machine
	 * the sim's render thread sometimes falls a few ms behind, which would
	 * flag groups the tests expect complete. The faults below are well past
	 * it. */
	argv[n++] = "--set";
	argv[n++] = "frames.deadline_us=15000";
	argv[n] = NULL;
	pid = fork();
	if (pid == 0) {
		int fd = open(errpath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
		dup2(fd, 2);
		int nul = open("/dev/null", O_WRONLY);
		dup2(nul, 1);
		execv(capd, (char *const *)argv);
		_exit(127);
	}
	return pid;
}

static int wait_exit(pid_t pid, double timeout)
{
	double end = now_s() + timeout;
	int st;
	while (now_s() < end) {
		pid_t w = waitpid(pid, &st, WNOHANG);
		if (w == pid)
			return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
		usleep(10000);
	}
	kill(pid, SIGKILL);
	waitpid(pid, &st, 0);
	return -1;
}

static char *slurp(const char *path)
{
	FILE *f = fopen(path, "rb");
	char *b;
	long n;
	if (!f)
		return strdup("");
	fseek(f, 0, SEEK_END);
	n = ftell(f);
	fseek(f, 0, SEEK_SET);
	b = calloc(1, (size_t)n + 1);
	if (fread(b, 1, (size_t)n, f) != (size_t)n)
		b[0] = '\0';
	fclose(f);
	return b;
}

static char *errlog(const char *name)
{
	char p[512];
	snprintf(p, sizeof(p), "%s/%s.err", tmp, name);
	return slurp(p);
}

static int labelled(const struct doppel_marker_frame *f)
{
	int n = 0;
	for (int i = 0; i < f->marker_count; i++)
		n += f->markers[i].label != DOPPEL_WIRE_LABEL_NONE;
	return n;
}

#define ARGS(...) ((const char *const[]){ __VA_ARGS__, NULL })

/* ---- modes ---------------------------------------------------------------- */

static void mode_stream(void)
{
	int port = 0, sport = 0, fd = udp_bind(&port), sfd = udp_bind(&sport);
	char dest[64], sdest[96];
	struct rx *r = rx_new();
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	snprintf(sdest, sizeof(sdest), "network.status_dest=127.0.0.1:%d", sport);
	char jsonl[400];
	snprintf(jsonl, sizeof(jsonl), "%s/stream.jsonl", tmp);
	double t0 = now_s();
	pid_t pid = spawn("stream", ARGS("--camera", "sim", "--dest", dest, "--set", sdest, "--seconds", "2.2", "--out-jsonl",
					 jsonl));
	receive(fd, sfd, r, 3.5, t0);
	CHECK_EQ(wait_exit(pid, 5), 0, "daemon exit code");
	{
		/* The same frames as marker JSONL, one line each, labels by name. */
		char *j = slurp(jsonl);
		int lines = 0;
		for (char *p = j; *p; p++)
			lines += *p == '\n';
		CHECK(lines == r->n, "marker JSONL lines %d = datagrams %d", lines, r->n);
		CHECK_HAS(j, "\"label\":\"lhand\"", "labels by name");
		CHECK_HAS(j, "\"segments\":[{\"label\":\"", "segments");
		free(j);
	}
	/* fps for ~2.2 s: frame numbers are pulse numbers. */
	CHECK(r->n >= (int)F(1.9), "marker frames received: %d", r->n);
	int seq_ok = 1, full = 0, lab = 0, stamps = 1;
	for (int i = 1; i < r->n; i++)
		seq_ok &= r->h[i].sequence == r->h[i - 1].sequence + 1 && r->f[i].frame_number > r->f[i - 1].frame_number;
	for (int i = 0; i < r->n; i++) {
		const struct doppel_marker_frame *f = &r->f[i];
		int ok = f->camera_count == 3;
		for (int c = 0; c < 3; c++)
			ok &= f->camera_status[c] == DOPPEL_CAM_CONTRIBUTED;
		full += ok;
		lab += labelled(f) >= 10;
		stamps &= f->t_exposure_ns < f->t_sent_ns && f->t_processed_ns <= f->t_sent_ns;
		CHECK(r->h[i].flags & DOPPEL_HDR_SIMULATED, "sim frames flagged simulated");
	}
	if (r->n > 1) {
		double span = (double)(r->f[r->n - 1].t_exposure_ns - r->f[0].t_exposure_ns) * 1e-9;
		double rate = (r->f[r->n - 1].frame_number - r->f[0].frame_number) / span;
		CHECK(rate > fps - 1 && rate < fps + 1, "pulse rate %.2f Hz", rate);
	}
	CHECK(seq_ok, "sequence numbers consecutive, frame numbers increasing");
	CHECK(full >= need(r->n, 0.9), "complete groups: %d of %d", full, r->n);
	CHECK(lab >= need(r->n, 0.8), "frames with >= 10 labelled markers: %d of %d", lab, r->n);
	CHECK(stamps, "t_exposure < t_sent, t_processed <= t_sent");
	CHECK(r->nstatus >= 1, "STATUS on its port: %d", r->nstatus);
	CHECK_EQ(r->last_status.camera_count, 3, "status cameras");
	CHECK(r->bad == 0, "undecodable datagrams: %d", r->bad);
	close(fd);
	close(sfd);
	rx_free(r);
}

static void mode_faults_stop(void)
{
	int port = 0, fd = udp_bind(&port);
	char dest[64];
	struct rx *r = rx_new();
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	double t0 = now_s();
	/* Camera 1 stops for 2 s from 0.5 s to 2.5 s (performer time = pulse / fps). */
	pid_t pid = spawn("faults_stop", ARGS("--camera", "sim", "--dest", dest, "--seconds", "3.4", "--set",
					      "camera.faults=stop:1:0.5:2.0", "--set", "network.status_hz=10"));
	receive(fd, -1, r, 4.5, t0);
	CHECK_EQ(wait_exit(pid, 5), 0, "daemon exit code");
	int in_win = 0, dropped = 0, others = 0, after = 0, back = 0, first_back = -1;
	for (int i = 0; i < r->n; i++) {
		const struct doppel_marker_frame *f = &r->f[i];
		uint32_t k = f->frame_number;
		if (k >= F(0.55) && k < F(2.45)) {
			in_win++;
			dropped += f->camera_status[1] == DOPPEL_CAM_DROPPED;
			others += f->camera_status[0] == DOPPEL_CAM_CONTRIBUTED && f->camera_status[2] == DOPPEL_CAM_CONTRIBUTED;
		}
		if (k >= F(2.5) && f->camera_status[1] == DOPPEL_CAM_CONTRIBUTED && first_back < 0)
			first_back = (int)k;
		if (k >= F(3.0)) {
			after++;
			back += f->camera_status[1] == DOPPEL_CAM_CONTRIBUTED;
		}
	}
	CHECK(in_win >= (int)F(1.7), "streaming went on while camera 1 was stopped: %d of %u frames", in_win, F(1.9));
	CHECK(dropped == in_win, "frames flagged with camera 1 dropped: %d of %d", dropped, in_win);
	CHECK(others >= need(in_win, 0.9), "the other cameras kept contributing: %d of %d", others, in_win);
	CHECK(first_back >= (int)F(2.5) && first_back <= (int)F(3.0),
	      "camera 1 back at pulse %d (returned at %u, within 0.5 s = %u)", first_back, F(2.5), F(3.0));
	CHECK(after > 0 && back >= need(after, 0.9), "camera 1 contributing after recovery: %d of %d", back, after);
	close(fd);
	rx_free(r);
}

static void mode_faults_late(void)
{
	int port = 0, fd = udp_bind(&port);
	char dest[64];
	struct rx *r = rx_new();
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	double t0 = now_s();
	/* A burst of 0.5 s of camera-0 frames 25 ms late (past the 15 ms
	 * deadline), then 0.3 s of camera-2 frames 2 ms late (4 ms after the
	 * edge with the exposure: in time). */
	pid_t pid = spawn("faults_late", ARGS("--camera", "sim", "--dest", dest, "--seconds", "2.0", "--set",
					      "camera.faults=late:0:0.5:0.5:25;late:2:1.2:0.3:2"));
	receive(fd, -1, r, 3.0, t0);
	CHECK_EQ(wait_exit(pid, 5), 0, "daemon exit code");
	int burst = 0, flagged = 0, mild = 0, mild_ok = 0, outside = 0, outside_ok = 0;
	for (int i = 0; i < r->n; i++) {
		const struct doppel_marker_frame *f = &r->f[i];
		uint32_t k = f->frame_number;
		int all = f->camera_status[0] == DOPPEL_CAM_CONTRIBUTED && f->camera_status[1] == DOPPEL_CAM_CONTRIBUTED &&
			  f->camera_status[2] == DOPPEL_CAM_CONTRIBUTED;
		if (k >= F(0.52) && k < F(0.98)) {
			burst++;
			flagged += f->camera_status[0] != DOPPEL_CAM_CONTRIBUTED;
		} else if (k >= F(1.22) && k < F(1.48)) {
			mild++;
			mild_ok += all;
		} else if (k >= F(0.1) && (k < F(0.48) || (k > F(1.02) && k < F(1.18)) || k > F(1.52))) {
			outside++;
			outside_ok += all;
		}
	}
	CHECK(burst >= (int)F(0.4) && flagged == burst, "late burst: %d of %d frames flag camera 0", flagged, burst);
	CHECK(mild >= (int)F(0.2) && mild_ok >= need(mild, 0.9), "2 ms late (inside the deadline) not flagged: %d of %d", mild_ok, mild);
	CHECK(outside >= (int)F(0.8) && outside_ok >= need(outside, 0.9), "outside the bursts: %d of %d complete", outside_ok, outside);
	close(fd);
	rx_free(r);
}

static void mode_client(void)
{
	int port = 0, fd = udp_bind(&port);
	char dest[64];
	struct rx *r1 = rx_new(), *r2 = rx_new();
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	double t0 = now_s();
	pid_t pid = spawn("client", ARGS("--camera", "sim", "--dest", dest, "--seconds", "2.5"));
	struct pollfd first = { fd, POLLIN, 0 };
	poll(&first, 1, 5000); /* streaming has begun */
	receive(fd, -1, r1, 0.8, t0);
	close(fd); /* the client goes away: datagrams to a closed port */
	usleep(700000);
	fd = udp_bind(&port); /* and comes back on the same port */
	CHECK(fd >= 0, "rebind the port");
	receive(fd, -1, r2, 1.5, t0);
	CHECK_EQ(wait_exit(pid, 5), 0, "daemon survived the client going away, exit code");
	CHECK(r1->n >= (int)F(0.5), "frames before: %d", r1->n);
	CHECK(r2->n >= (int)F(0.6), "frames after the client came back: %d", r2->n);
	if (r1->n && r2->n)
		CHECK(r2->f[0].frame_number > r1->f[r1->n - 1].frame_number + F(0.5), "the stream went on meanwhile");
	close(fd);
	rx_free(r1);
	rx_free(r2);
}

static void write_file(const char *path, const char *text)
{
	char t[600];
	FILE *f;
	snprintf(t, sizeof(t), "%s.new", path);
	f = fopen(t, "w");
	fputs(text, f);
	fclose(f);
	rename(t, path);
}

static void mode_reload(void)
{
	int port = 0, fd = udp_bind(&port);
	char dest[64], conf[400], text[256];
	struct rx *r = rx_new();
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	snprintf(conf, sizeof(conf), "%s/reload.conf", tmp);
	snprintf(text, sizeof(text), "[network]\ndest = %s\n[camera]\nthreshold = 32\n", dest);
	write_file(conf, text);
	double t0 = now_s();
	pid_t pid = spawn("reload", ARGS("-c", conf, "--seconds", "3.0"));
	receive(fd, -1, r, 0.8, t0);
	snprintf(text, sizeof(text), "[network]\ndest = %s\n[camera]\nthreshold = 40\n[frames]\ndeadline_us = 7000\n", dest);
	write_file(conf, text);
	kill(pid, SIGHUP);
	receive(fd, -1, r, 0.5, t0);
	write_file(conf, "[camera]\nfps = 999\n"); /* bad: refused, the old one kept */
	kill(pid, SIGHUP);
	receive(fd, -1, r, 0.5, t0);
	snprintf(text, sizeof(text), "[network]\ndest = %s\n[camera]\nbackend = images\nsource = /tmp\n", dest);
	write_file(conf, text); /* needs a restart: refused */
	kill(pid, SIGHUP);
	receive(fd, -1, r, 2.0, t0);
	CHECK_EQ(wait_exit(pid, 5), 0, "daemon exit code");
	char *log = errlog("reload");
	CHECK_HAS(log, "reloaded", "good reload applied");
	CHECK_HAS(log, "reload refused, keeping the running configuration", "bad reload refused");
	CHECK_HAS(log, "camera.fps", "the refusal names the key");
	CHECK_HAS(log, "cannot change without a restart", "restart-only key refused");
	CHECK_HAS(log, "camera.backend", "the restart-only key named");
	double gap = 0;
	for (int i = 1; i < r->n; i++)
		if (r->t_rx[i] - r->t_rx[i - 1] > gap)
			gap = r->t_rx[i] - r->t_rx[i - 1];
	CHECK(r->n >= (int)F(2.5), "frames over the reloads: %d", r->n);
	CHECK(gap < 0.25, "longest gap in the stream %.3f s", gap);
	free(log);
	close(fd);
	rx_free(r);
}

static void mode_signals(void)
{
	int port = 0, fd = udp_bind(&port);
	char dest[64], rec[400];
	struct rx *r = rx_new();
	struct stat st;
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	snprintf(rec, sizeof(rec), "%s/sig.rec", tmp);
	unlink(rec);
	double t0 = now_s();
	pid_t pid = spawn("signals", ARGS("--camera", "sim", "--dest", dest, "--set", "camera.payload=stripes", "--record", rec));
	receive(fd, -1, r, 0.8, t0);
	kill(pid, SIGTERM);
	double t = now_s();
	CHECK_EQ(wait_exit(pid, 3), 0, "SIGTERM: clean exit");
	CHECK(now_s() - t < 1.0, "shut down within 1 s");
	CHECK(stat(rec, &st) == 0 && st.st_size > 1000, "the recording was finished and renamed into place");
	pid = spawn("signals_int", ARGS("--camera", "sim", "--dest", dest));
	usleep(500000);
	kill(pid, SIGINT);
	CHECK_EQ(wait_exit(pid, 3), 0, "SIGINT: clean exit");
	/* The SIGTERM recording replays. */
	pid = spawn("signals_replay", ARGS("--replay", rec, "--dest", dest));
	CHECK_EQ(wait_exit(pid, 10), 0, "the recording of an interrupted run replays");
	close(fd);
	rx_free(r);
}

static int same_file(const char *a, const char *b, const char *what)
{
	char *x = slurp(a), *y = slurp(b);
	int same = strlen(x) > 0 && !strcmp(x, y);
	if (!same) {
		size_t i = 0;
		while (x[i] && x[i] == y[i])
			i++;
		CHECK(same, "%s: %s and %s differ at byte %zu (%zu vs %zu bytes)", what, a, b, i, strlen(x), strlen(y));
	}
	free(x);
	free(y);
	return same;
}

static void mode_record_replay(void)
{
	int port = 0, fd = udp_bind(&port);
	char dest[64], rec[400], live[400], rep[400];
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	/* Legend: payload, seconds, script. */
	static const char *const cases[][3] = { { "stripes", "1.5", "punches" }, { "image", "0.6", "walk" } };
	for (int i = 0; i < 2; i++) {
		char pay[64], scr[64];
		snprintf(rec, sizeof(rec), "%s/rr%d.rec", tmp, i);
		snprintf(live, sizeof(live), "%s/rr%d.live", tmp, i);
		snprintf(rep, sizeof(rep), "%s/rr%d.replay", tmp, i);
		snprintf(pay, sizeof(pay), "camera.payload=%s", cases[i][0]);
		snprintf(scr, sizeof(scr), "%s", cases[i][2]);
		/* A late burst and a stopped camera make partial groups part of what must replay. */
		pid_t pid = spawn("rr_live", ARGS("--camera", "sim", "--script", scr, "--dest", dest, "--seconds", cases[i][1],
						  "--set", pay, "--set", "camera.faults=late:0:0.3:0.2:20;stop:2:0.4:0.1", "--record",
						  rec, "--dump-frames", live));
		CHECK_EQ(wait_exit(pid, 10), 0, "live run");
		pid = spawn("rr_replay", ARGS("--replay", rec, "--dest", dest, "--dump-frames", rep));
		CHECK_EQ(wait_exit(pid, 20), 0, "replay");
		same_file(live, rep, cases[i][0]);
		char *d = slurp(live);
		int lines = 0;
		for (char *p = d; *p; p++)
			lines += *p == '\n';
		CHECK(lines >= (int)(i ? F(0.5) : F(1.4)), "%s: %d frames compared", cases[i][0], lines);
		free(d);
		unlink(rec);
	}
	close(fd);
}

static void mode_golden(const char *fixtures)
{
	char rec[400], gold[400], out[400], dest[64];
	int port = 0, fd = udp_bind(&port);
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	snprintf(rec, sizeof(rec), "%s/golden.rec", fixtures);
	snprintf(gold, sizeof(gold), "%s/golden.frames", fixtures);
	snprintf(out, sizeof(out), "%s/golden.out", tmp);
	pid_t pid = spawn("golden", ARGS("--replay", rec, "--dest", dest, "--dump-frames", out));
	CHECK_EQ(wait_exit(pid, 20), 0, "replay of the golden recording");
	same_file(gold, out, "golden marker frames (scripts/regen-capd-goldens regenerates them)");
	close(fd);
}

static void expect_fail(const char *name, const char *const *args, int code, const char *part1, const char *part2)
{
	pid_t pid = spawn(name, args);
	int rc = wait_exit(pid, 10);
	char *log = errlog(name);
	size_t lines = 0;
	for (char *p = log; *p; p++)
		lines += *p == '\n';
	CHECK(code ? rc == code : rc != 0, "%s: exit %d, want %d", name, rc, code);
	CHECK(lines == 1, "%s: %zu lines on stderr, want one: %s", name, lines, log);
	CHECK_HAS(log, part1, name);
	if (part2)
		CHECK_HAS(log, part2, name);
	free(log);
}

static void mode_bad_input(const char *fixtures)
{
	char conf[400], cal[400], rec[400], golden[400], cmd[1400];
	snprintf(conf, sizeof(conf), "%s/bad.conf", tmp);
	write_file(conf, "[camera]\nfps = 100\nthreshold = 300\n");
	expect_fail("bad_conf", ARGS("-c", conf), 2, "bad.conf:3:", "camera.threshold");
	expect_fail("bad_conf_check", ARGS("-c", conf, "--check-config"), 2, "bad.conf:3:", "1..254");
	write_file(conf, "[camera]\nfps 100\n");
	expect_fail("bad_conf_syntax", ARGS("-c", conf), 2, "bad.conf:2:", "INI");
	expect_fail("missing_conf", ARGS("-c", "/nonexistent/capd.conf"), 2, "/nonexistent/capd.conf", NULL);
	snprintf(cal, sizeof(cal), "%s/bad_cal.json", tmp);
	write_file(cal, "{\"format\":\"doppel-calibration\",\"version\":1,\"cameras\":[{\"id\":0}]}");
	expect_fail("bad_calibration", ARGS("--camera", "sim", "--calibration", cal, "--seconds", "0.1"), 2, "bad_cal.json",
		    NULL);
	write_file(cal, "{ not json");
	expect_fail("bad_calibration_json", ARGS("--camera", "sim", "--calibration", cal, "--seconds", "0.1"), 2,
		    "bad_cal.json", NULL);
	snprintf(golden, sizeof(golden), "%s/golden.rec", fixtures);
	snprintf(rec, sizeof(rec), "%s/bad.rec", tmp);
	/* Truncated recording: replays up to the damage, then says where. */
	snprintf(cmd, sizeof(cmd), "head -c 100000 %s > %s", golden, rec);
	CHECK(system(cmd) == 0, "truncate");
	expect_fail("bad_recording_truncated", ARGS("--replay", rec, "--dest", "127.0.0.1:9", "--log-level", "error"), 1, "bad.rec: record",
		    "truncated");
	snprintf(cmd, sizeof(cmd), "cp %s %s && printf '\\377' | dd of=%s bs=1 seek=60000 conv=notrunc 2>/dev/null", golden,
		 rec, rec);
	CHECK(system(cmd) == 0, "flip");
	expect_fail("bad_recording_flipped", ARGS("--replay", rec, "--dest", "127.0.0.1:9", "--log-level", "error"), 1, "bad.rec", "CRC");
	write_file(rec, "this is not a recording at all, just text........");
	expect_fail("bad_recording_magic", ARGS("--replay", rec, "--dest", "127.0.0.1:9"), 2, "bad.rec", "magic");
	expect_fail("bad_option", ARGS("--fps", "0"), 2, "camera.fps", "1..250");
	expect_fail("bad_seconds", ARGS("--seconds", "soon"), 2, "--seconds", NULL);
	expect_fail("bad_script", ARGS("--script", "moonwalk"), 2, "camera.script", "perform|idle");
	expect_fail("bad_faults", ARGS("--set", "camera.faults=stop:9:1:1"), 2, "camera.faults", NULL);
	expect_fail("bad_dest", ARGS("--dest", "localhost", "--seconds", "0.1"), 2, "network.dest", "HOST:PORT");
	expect_fail("unknown_key", ARGS("--set", "camera.colour=red"), 2, "camera.colour", "unknown key");
	expect_fail("bad_frames", ARGS("--frames", "/nonexistent/frames"), 2, "/nonexistent/frames", NULL);
}

static void mode_images(const char *sim_booth)
{
	int port = 0, fd = udp_bind(&port);
	char dest[64], dir[400], cal[480], cmd[1200];
	struct rx *r = rx_new();
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	snprintf(dir, sizeof(dir), "%s/frames", tmp);
	snprintf(cal, sizeof(cal), "%s/calibration.json", dir);
	/* 0.5 s of the booth as a frame folder; then camera 1 loses 10 frames. */
	snprintf(cmd, sizeof(cmd), "%s --out %s --start 5 --seconds 0.5 >/dev/null 2>&1 && rm %s/cam1/00002?.pgm", sim_booth,
		 dir, dir);
	CHECK(system(cmd) == 0, "doppel-sim-booth wrote the frame folder");
	double t0 = now_s();
	pid_t pid = spawn("images", ARGS("--frames", dir, "--calibration", cal, "--dest", dest));
	receive(fd, -1, r, 1.5, t0);
	CHECK_EQ(wait_exit(pid, 5), 0, "the daemon stops at the end of the folder");
	CHECK(r->n >= 48 && r->n <= 50, "one marker frame per frame group: %d of 50", r->n);
	int lab = 0, gap = 0;
	for (int i = 0; i < r->n; i++) {
		lab += labelled(&r->f[i]) >= 10;
		if (r->f[i].frame_number - r->f[0].frame_number >= 20 && r->f[i].frame_number - r->f[0].frame_number < 30)
			gap += r->f[i].camera_status[1] == DOPPEL_CAM_DROPPED;
	}
	CHECK(lab >= need(r->n, 0.8), "labelled frames: %d of %d", lab, r->n);
	CHECK(gap == 10, "the 10 missing camera-1 files are flagged dropped: %d", gap);
	CHECK(!(r->h[0].flags & DOPPEL_HDR_REPLAYED), "live, not replayed");
	close(fd);
	rx_free(r);
}

/* Parses "(T) IF ID#HEX" candump lines with this id into frames. */
static int candump_frames(const char *log, uint32_t id, struct bus_frame *out, int cap)
{
	int n = 0;
	for (const char *p = log; p && *p && n < cap; p = strchr(p, '\n') ? strchr(p, '\n') + 1 : NULL) {
		unsigned fid;
		char hex[32] = "";
		if (sscanf(p, "(%*[0-9.]) %*s %x#%31[0-9A-Fa-f]", &fid, hex) < 1 || fid != id)
			continue;
		memset(&out[n], 0, sizeof(out[n]));
		out[n].id = fid;
		out[n].dlc = (uint8_t)(strlen(hex) / 2);
		for (int i = 0; i < out[n].dlc && i < 8; i++) {
			unsigned b;
			sscanf(hex + 2 * i, "%2x", &b);
			out[n].data[i] = (uint8_t)b;
		}
		n++;
	}
	return n;
}

static void mode_bus(void)
{
	int port = 0, fd = udp_bind(&port);
	char dest[64], cmds[400], out[400], ifn[420], rec[420];
	struct rx *r = rx_new();
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	snprintf(cmds, sizeof(cmds), "%s/cmds.log", tmp);
	snprintf(out, sizeof(out), "%s/bus.log", tmp);
	/* The booth controller: start a game, lights off at 0.6 s, on at 1.4 s,
	 * a test pattern and back, a malformed frame, stop the game. */
	write_file(cmds, "(100.000000) can0 200#0103\n"
			 "(100.600000) can0 201#0000\n"
			 "(101.400000) can0 201#6400\n"
			 "(101.600000) can0 202#0300\n"
			 "(101.700000) can0 202#0000\n"
			 "(101.800000) can0 201#FF00\n"
			 "(102.300000) can0 200#0003\n");
	snprintf(ifn, sizeof(ifn), "bus.ifname=replay:%s", cmds);
	snprintf(rec, sizeof(rec), "bus.record=%s", out);
	double t0 = now_s();
	pid_t pid = spawn("bus", ARGS("--camera", "sim", "--dest", dest, "--seconds", "3.0", "--set", "bus.backend=sim",
				      "--set", ifn, "--set", rec));
	receive(fd, -1, r, 3.5, t0);
	CHECK_EQ(wait_exit(pid, 5), 0, "daemon exit code");
	char *log = errlog("bus"), *can = slurp(out);
	CHECK_HAS(log, "booth command game start mode 3", "game start applied");
	CHECK_HAS(log, "booth command illuminator 0%", "lights off applied");
	CHECK_HAS(log, "booth command test pattern camera_id", "test pattern applied");
	CHECK_HAS(log, "bad frame 0x201 ignored", "malformed command rejected");
	CHECK_HAS(log, "booth command game stop", "game stop applied");
	struct bus_frame f[64];
	int nhb = candump_frames(can, BOOTH_MSG_HEARTBEAT, f, 64), in_game = 0, bad = 0;
	for (int i = 0; i < nhb; i++) {
		struct booth_heartbeat hb;
		if (booth_bus_decode_heartbeat(&f[i], &hb, NULL, 0))
			bad++;
		else
			in_game += hb.state == BOOTH_BOX_IN_GAME;
	}
	CHECK(nhb >= 12 && nhb <= 16, "heartbeats at 5 Hz over 3 s: %d", nhb);
	CHECK(!bad, "undecodable heartbeats: %d", bad);
	CHECK(in_game >= 3, "heartbeats saying in game: %d", in_game);
	int nst = candump_frames(can, BOOTH_MSG_STATUS, f, 64), ok = 0;
	for (int i = 0; i < nst; i++) {
		struct booth_status st;
		ok += !booth_bus_decode_status(&f[i], &st, NULL, 0) && st.cameras_total == 3;
	}
	CHECK(nst >= 2 && ok == nst, "status messages: %d, %d decode with 3 cameras", nst, ok);
	/* Lights off: the cameras see no markers; back on: they do. */
	int dark = 0, lit_after = 0, after = 0;
	for (int i = 0; i < r->n; i++) {
		const struct doppel_marker_frame *m = &r->f[i];
		int blobs = m->camera_blob_count[0] + m->camera_blob_count[1] + m->camera_blob_count[2];
		dark += blobs == 0;
		if (r->t_rx[i] > r->t_rx[r->n - 1] - 0.3 && r->t_rx[i] < r->t_rx[r->n - 1] - 0.05) {
			after++;
			lit_after += blobs >= 15;
		}
	}
	CHECK(dark >= (int)F(0.3), "frames with no blobs while the lights were off: %d", dark);
	CHECK(after > 0 && lit_after >= need(after, 0.8), "frames with markers after the lights came back: %d of %d",
	      lit_after, after);
	free(log);
	free(can);
	close(fd);
	rx_free(r);
}

/* ---- control ---------------------------------------------------------------- */

static int tcp_connect(int port)
{
	struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK),
				 .sin_port = htons((uint16_t)port) };
	for (int i = 0; i < 100; i++) {
		int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
		if (!connect(fd, (struct sockaddr *)&a, sizeof(a)))
			return fd;
		close(fd);
		usleep(20000);
	}
	return -1;
}

static int read_full(int fd, uint8_t *buf, size_t n)
{
	size_t off = 0;
	while (off < n) {
		struct pollfd p = { fd, POLLIN, 0 };
		if (poll(&p, 1, 3000) <= 0)
			return -1;
		ssize_t r = recv(fd, buf + off, n - off, 0);
		if (r <= 0)
			return -1;
		off += (size_t)r;
	}
	return 0;
}

/* Reads one message into buf (cap), returns its length or -1. */
static int read_msg(int fd, uint8_t *buf, size_t cap)
{
	uint32_t plen;
	if (read_full(fd, buf, DOPPEL_WIRE_HEADER_SIZE))
		return -1;
	plen = (uint32_t)buf[16] | (uint32_t)buf[17] << 8 | (uint32_t)buf[18] << 16 | (uint32_t)buf[19] << 24;
	if (DOPPEL_WIRE_HEADER_SIZE + plen > cap || read_full(fd, buf + DOPPEL_WIRE_HEADER_SIZE, plen))
		return -1;
	return (int)(DOPPEL_WIRE_HEADER_SIZE + plen);
}

static uint8_t rbuf[70000];

/* Sends msg, returns the response status (and its body in body). Image
 * chunks before the response are counted in *chunks. */
static int exchange(int fd, const struct control_key *k, const uint8_t *msg, size_t len, char *body, size_t blen,
		    int *chunks)
{
	struct doppel_control resp;
	struct doppel_header h;
	if (send(fd, msg, len, MSG_NOSIGNAL) != (ssize_t)len)
		return -1;
	for (;;) {
		int n = read_msg(fd, rbuf, sizeof(rbuf));
		if (n < 0 || doppel_wire_peek(rbuf, (size_t)n, &h, NULL))
			return -1;
		if (h.type == DOPPEL_MSG_IMAGE_CHUNK) {
			if (chunks)
				(*chunks)++;
			continue;
		}
		if (doppel_wire_decode_control(rbuf, (size_t)n, &h, &resp, NULL) || h.type != DOPPEL_MSG_CONTROL_RESPONSE)
			return -1;
		CHECK(control_tag_ok(k, rbuf, (size_t)n), "response signed with the key");
		snprintf(body, blen, "%.*s", (int)resp.body_length, resp.body ? (const char *)resp.body : "");
		return resp.status;
	}
}

static int command(int fd, const struct control_key *k, uint32_t counter, int cmd, const char *jbody, char *out,
		   size_t olen)
{
	uint8_t msg[70000];
	int n = control_encode(k, msg, sizeof(msg), DOPPEL_MSG_CONTROL_REQUEST, 1, 0, (uint16_t)cmd, 0, counter, jbody,
			       jbody ? (uint32_t)strlen(jbody) : 0);
	return exchange(fd, k, msg, (size_t)n, out, olen, NULL);
}

static void mode_control(void)
{
	struct control_key k = { .len = 32 }, wrong = { .len = 32 };
	char keyf[400], badkeyf[400], listen_s[64], dest[64], body[4096], cal[400];
	int port = 0, ufd = udp_bind(&port), cport = 0;
	uint8_t msg[4096], saved[4096];
	int n, saved_len;

	if (sodium_init() < 0)
		return;
	randombytes_buf(k.key, 32);
	memcpy(wrong.key, k.key, 32);
	wrong.key[7] ^= 1;
	snprintf(keyf, sizeof(keyf), "%s/capd.key", tmp);
	int kfd = open(keyf, O_WRONLY | O_CREAT | O_TRUNC, 0600);
	CHECK(write(kfd, k.key, 32) == 32, "key file");
	close(kfd);
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	/* A free TCP port for the control channel. */
	{
		int s = socket(AF_INET, SOCK_STREAM, 0);
		struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK) };
		socklen_t al = sizeof(a);
		bind(s, (struct sockaddr *)&a, sizeof(a));
		getsockname(s, (struct sockaddr *)&a, &al);
		cport = ntohs(a.sin_port);
		close(s);
	}
	snprintf(listen_s, sizeof(listen_s), "127.0.0.1:%d", cport);
	/* A key others can read is refused at start. */
	snprintf(badkeyf, sizeof(badkeyf), "%s/open.key", tmp);
	kfd = open(badkeyf, O_WRONLY | O_CREAT | O_TRUNC, 0644);
	CHECK(write(kfd, k.key, 32) == 32, "open key file");
	close(kfd);
	chmod(badkeyf, 0644);
	expect_fail("control_open_key", ARGS("--camera", "sim", "--dest", dest, "--control", listen_s, "--key", badkeyf), 2,
		    "open.key", "chmod 600");

	snprintf(cal, sizeof(cal), "%s/cal.json", tmp);
	pid_t pid = spawn("control", ARGS("--camera", "sim", "--dest", dest, "--control", listen_s, "--key", keyf,
					  "--seconds", "6", "--write-calibration", cal, "--set",
					  "vision.calibration=", "--log-level", "info"));
	int fd = tcp_connect(cport);
	CHECK(fd >= 0, "connect to the control channel");
	if (fd < 0) {
		wait_exit(pid, 8);
		return;
	}
	CHECK_EQ(command(fd, &k, 10, CONTROL_STATUS, NULL, body, sizeof(body)), CONTROL_OK, "status");
	CHECK_HAS(body, "\"threshold\":32", "threshold before");
	char before[4096];
	snprintf(before, sizeof(before), "%s", body);

	/* Wrong key, replayed message, malformed and stale-counter requests:
	 * each rejected with its status, and the state does not change. */
	n = control_encode(&wrong, msg, sizeof(msg), DOPPEL_MSG_CONTROL_REQUEST, 1, 0, CONTROL_SET_THRESHOLD, 0, 11,
			   "{\"value\":77}", 12);
	CHECK_EQ(exchange(fd, &k, msg, (size_t)n, body, sizeof(body), NULL), CONTROL_E_AUTH, "wrong key rejected");
	saved_len = control_encode(&k, saved, sizeof(saved), DOPPEL_MSG_CONTROL_REQUEST, 1, 0, CONTROL_SET_EXPOSURE, 0, 12,
				   "{\"value\":1500}", 14);
	CHECK_EQ(exchange(fd, &k, saved, (size_t)saved_len, body, sizeof(body), NULL), CONTROL_OK, "set exposure");
	CHECK_EQ(exchange(fd, &k, saved, (size_t)saved_len, body, sizeof(body), NULL), CONTROL_E_REPLAY,
		 "the same bytes again: replay rejected");
	CHECK_EQ(command(fd, &k, 12, CONTROL_SET_THRESHOLD, "{\"value\":78}", body, sizeof(body)), CONTROL_E_REPLAY,
		 "a fresh message with an old counter rejected");
	n = control_encode(&k, msg, sizeof(msg), DOPPEL_MSG_CONTROL_REQUEST, 1, 0, CONTROL_SET_THRESHOLD, 0, 13,
			   "{\"value\":79}", 12);
	msg[n - 2] ^= 0x40; /* tampered in transit, CRC now wrong */
	CHECK_EQ(exchange(fd, &k, msg, (size_t)n, body, sizeof(body), NULL), CONTROL_E_MALFORMED, "corrupt message rejected");
	CHECK_EQ(command(fd, &k, 14, CONTROL_SET_THRESHOLD, "{\"value\":999}", body, sizeof(body)), CONTROL_E_VALUE,
		 "out-of-range value rejected");
	CHECK_EQ(command(fd, &k, 15, CONTROL_UPLOAD_CALIBRATION, "{\"format\":\"nope\"}", body, sizeof(body)),
		 CONTROL_E_VALUE, "bad calibration upload rejected");
	CHECK_EQ(command(fd, &k, 16, CONTROL_STATUS, NULL, body, sizeof(body)), CONTROL_OK, "status after the rejects");
	CHECK_HAS(body, "\"threshold\":32", "threshold unchanged by the rejected commands");
	CHECK_HAS(body, "\"exposure_us\":1500", "the one good command applied");
	{
		/* Only frames_sent/groups/fps/counter move; the settings are the same. */
		const char *keys[] = { "\"threshold\":", "\"fps_set\":", "\"calibration_fx0\":", "\"recording\":", "\"masked\":" };
		for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++) {
			const char *a = strstr(before, keys[i]), *b = strstr(body, keys[i]);
			CHECK(a && b && !strncmp(a, b, strcspn(a, ",}")), "%s unchanged", keys[i]);
		}
	}
	/* Garbage on the stream: rejected and the connection closed. */
	{
		int g = tcp_connect(cport);
		const char junk[] = "GET / HTTP/1.0\r\n\r\nxxxxxxxxxxxxxxxxxxxx";
		CHECK(send(g, junk, sizeof(junk), MSG_NOSIGNAL) > 0, "send junk");
		int m = read_msg(g, rbuf, sizeof(rbuf));
		struct doppel_control resp;
		CHECK(m > 0 && !doppel_wire_decode_control(rbuf, (size_t)m, NULL, &resp, NULL) && resp.status == CONTROL_E_MALFORMED,
		      "junk answered as malformed");
		close(g);
	}
	CHECK_EQ(command(fd, &k, 20, CONTROL_SET_THRESHOLD, "{\"value\":40}", body, sizeof(body)), CONTROL_OK,
		 "good set-threshold");
	CHECK_EQ(command(fd, &k, 21, CONTROL_STATUS, NULL, body, sizeof(body)), CONTROL_OK, "status");
	CHECK_HAS(body, "\"threshold\":40", "threshold changed by the authenticated command");
	/* Snapshot: one image per camera, in chunks, then the response. */
	{
		int chunks = 0;
		n = control_encode(&k, msg, sizeof(msg), DOPPEL_MSG_CONTROL_REQUEST, 1, 0, CONTROL_SNAPSHOT, 0, 22, NULL, 0);
		CHECK_EQ(exchange(fd, &k, msg, (size_t)n, body, sizeof(body), &chunks), CONTROL_OK, "snapshot");
		CHECK_EQ(chunks, 3 * ((640 * 480 + 32767) / 32768), "image chunks of three 640x480 images");
	}
	/* Calibration upload with no vision.calibration file: refused, kept. */
	{
		char *text = slurp(cal);
		CHECK(strlen(text) > 100, "written calibration");
		CHECK_EQ(command(fd, &k, 23, CONTROL_UPLOAD_CALIBRATION, text, body, sizeof(body)), CONTROL_E_FAILED,
			 "upload without a calibration file to keep it in");
		free(text);
	}
	CHECK_EQ(command(fd, &k, 24, CONTROL_LEARN_MASK, "{\"value\":5}", body, sizeof(body)), CONTROL_OK, "learn mask");
	usleep(200000);
	CHECK_EQ(command(fd, &k, 25, CONTROL_STATUS, NULL, body, sizeof(body)), CONTROL_OK, "status");
	CHECK_HAS(body, "\"masked\":1", "mask learnt");
	close(fd);
	CHECK_EQ(wait_exit(pid, 8), 0, "daemon exit code");
	char *log = errlog("control");
	CHECK_HAS(log, "request rejected: HMAC tag does not match", "bad auth logged");
	CHECK_HAS(log, "request rejected: counter", "replay logged");
	free(log);
	close(ufd);
}

/* Multicast on loopback: 77 (skip) where the loopback interface cannot
 * join a group. */
static int mode_multicast(void)
{
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0), one = 1, port;
	struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_ANY) };
	struct ip_mreq mreq;
	socklen_t al = sizeof(a);
	char dest[64];
	struct rx *r = rx_new();
	setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
	if (bind(fd, (struct sockaddr *)&a, sizeof(a)))
		return 77;
	getsockname(fd, (struct sockaddr *)&a, &al);
	port = ntohs(a.sin_port);
	inet_pton(AF_INET, "239.255.77.1", &mreq.imr_multiaddr);
	inet_pton(AF_INET, "127.0.0.1", &mreq.imr_interface);
	if (setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof(mreq))) {
		fprintf(stderr, "SKIP: cannot join a multicast group on loopback: %s\n", strerror(errno));
		close(fd);
		rx_free(r);
		return 77;
	}
	snprintf(dest, sizeof(dest), "239.255.77.1:%d", port);
	double t0 = now_s();
	pid_t pid = spawn("multicast", ARGS("--camera", "sim", "--dest", dest, "--set", "network.multicast_if=127.0.0.1",
					    "--max-frames", "60"));
	receive(fd, -1, r, 2.5, t0);
	CHECK_EQ(wait_exit(pid, 5), 0, "daemon exit code");
	CHECK(r->n == 60, "marker frames from the group: %d of 60", r->n);
	close(fd);
	rx_free(r);
	return 0;
}

/* doppel-capctl against a running daemon: status, a setting, snapshots
 * into a frame folder, a refused value. */
static void mode_capctl(const char *capctl)
{
	char keyf[400], listen_s[64], dest[64], dir[400], cmd[2000], out[480];
	int port = 0, ufd = udp_bind(&port), cport;
	uint8_t key[32];
	struct stat st;
	if (sodium_init() < 0)
		return;
	randombytes_buf(key, sizeof(key));
	snprintf(keyf, sizeof(keyf), "%s/capd.key", tmp);
	int kfd = open(keyf, O_WRONLY | O_CREAT | O_TRUNC, 0600);
	CHECK(write(kfd, key, 32) == 32, "key file");
	close(kfd);
	{
		int s2 = socket(AF_INET, SOCK_STREAM, 0);
		struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK) };
		socklen_t al = sizeof(a);
		bind(s2, (struct sockaddr *)&a, sizeof(a));
		getsockname(s2, (struct sockaddr *)&a, &al);
		cport = ntohs(a.sin_port);
		close(s2);
	}
	snprintf(listen_s, sizeof(listen_s), "127.0.0.1:%d", cport);
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	snprintf(dir, sizeof(dir), "%s/snaps", tmp);
	snprintf(out, sizeof(out), "%s/capctl.out", tmp);
	pid_t pid = spawn("capctl", ARGS("--camera", "sim", "--dest", dest, "--control", listen_s, "--key", keyf, "--seconds", "4"));
	close(tcp_connect(cport));
	const char *steps[][3] = { { "status", "", "0" }, { "set-threshold", "44", "0" }, { "status", "", "0" },
				   { "snapshot", dir, "0" }, { "snapshot", dir, "0" }, { "set-threshold", "0", "1" } };
	for (size_t i = 0; i < sizeof(steps) / sizeof(steps[0]); i++) {
		snprintf(cmd, sizeof(cmd), "%s -c %s -k %s %s %s >%s 2>&1", capctl, listen_s, keyf, steps[i][0], steps[i][1], out);
		int rc = system(cmd);
		CHECK(WIFEXITED(rc) && WEXITSTATUS(rc) == atoi(steps[i][2]), "capctl %s %s: exit %d, want %s", steps[i][0],
		      steps[i][1], WEXITSTATUS(rc), steps[i][2]);
		if (i == 2) {
			char *o = slurp(out);
			CHECK_HAS(o, "\"threshold\":44", "the setting took");
			free(o);
		}
	}
	for (int c = 0; c < 3; c++)
		for (int k = 0; k < 2; k++) {
			char p[600];
			snprintf(p, sizeof(p), "%s/cam%d/%06d.pgm", dir, c, k);
			CHECK(stat(p, &st) == 0 && st.st_size > 640 * 480, "snapshot %s written", p);
		}
	CHECK_EQ(wait_exit(pid, 8), 0, "daemon exit code");
	close(ufd);
}

/* doppel-calib capture against the sim daemon: the frame folder fills, the
 * coverage lines come, and with no board in the sim's views it says what
 * is missing and exits 1. */
static void mode_calib_capture(const char *calib, const char *capctl, const char *views_tool)
{
	char keyf[400], listen_s[64], dest[64], dir[400], board[400], cmd[2400], out[480];
	int port = 0, ufd = udp_bind(&port), cport;
	uint8_t key[32];
	struct stat st;
	if (sodium_init() < 0)
		return;
	randombytes_buf(key, sizeof(key));
	snprintf(keyf, sizeof(keyf), "%s/capd.key", tmp);
	int kfd = open(keyf, O_WRONLY | O_CREAT | O_TRUNC, 0600);
	CHECK(write(kfd, key, 32) == 32, "key file");
	close(kfd);
	{
		int s2 = socket(AF_INET, SOCK_STREAM, 0);
		struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK) };
		socklen_t al = sizeof(a);
		bind(s2, (struct sockaddr *)&a, sizeof(a));
		getsockname(s2, (struct sockaddr *)&a, &al);
		cport = ntohs(a.sin_port);
		close(s2);
	}
	snprintf(listen_s, sizeof(listen_s), "127.0.0.1:%d", cport);
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	snprintf(dir, sizeof(dir), "%s/views", tmp);
	snprintf(board, sizeof(board), "%s/board", tmp);
	snprintf(out, sizeof(out), "%s/capture.out", tmp);
	snprintf(cmd, sizeof(cmd), "cd %s && %s board --out %s >/dev/null", tmp, calib, board);
	CHECK(system(cmd) == 0, "doppel-calib board");
	char cal[480];
	snprintf(cal, sizeof(cal), "%s/rig.json", tmp);
	pid_t pid = spawn("calib_capture", ARGS("--camera", "sim", "--dest", dest, "--control", listen_s, "--key", keyf,
						"--seconds", "5", "--write-calibration", cal));
	close(tcp_connect(cport));
	snprintf(cmd, sizeof(cmd), "%s capture --board %s.json --out %s --views 3 --interval 0.1 --connect %s --key %s "
		 "--capctl %s >%s 2>&1", calib, board, dir, listen_s, keyf, capctl, out);
	int rc = system(cmd);
	char *o = slurp(out);
	CHECK(WIFEXITED(rc) && WEXITSTATUS(rc) == 1, "capture exit %d (1: views missing): %s", WEXITSTATUS(rc), o);
	CHECK_HAS(o, "view 3/3 (frame 2): cam0 0 tags [...|...|...]; cam1 0 tags", "coverage line per view");
	CHECK_HAS(o, "cam2: the board was never seen", "says what is missing");
	CHECK_HAS(o, "cam0 and cam1: no view where both saw the board", "pairs missing");
	for (int c = 0; c < 3; c++)
		for (int k = 0; k < 3; k++) {
			char p[600];
			snprintf(p, sizeof(p), "%s/cam%d/%06d.pgm", dir, c, k);
			CHECK(stat(p, &st) == 0 && st.st_size > 640 * 480, "%s in the frame folder", p);
		}
	free(o);
	CHECK_EQ(wait_exit(pid, 8), 0, "daemon exit code");
	if (views_tool) {
		/* With the board in view: the calibration tests' synthetic booth
		 * played in a loop by the images backend. */
		char bdir[480] = "", vcmd[1024];
		snprintf(vcmd, sizeof(vcmd), "%s %s/board-views", views_tool, tmp);
		FILE *pp = popen(vcmd, "r");
		CHECK(pp && fgets(bdir, sizeof(bdir), pp) && pclose(pp) == 0, "render the synthetic booth");
		bdir[strcspn(bdir, "\n")] = '\0';
		snprintf(dir, sizeof(dir), "%s/views2", tmp);
		pid = spawn("calib_capture2", ARGS("--frames", bdir, "--calibration", cal, "--set", "camera.loop=1", "--dest",
						   dest, "--control", listen_s, "--key", keyf, "--seconds", "6"));
		close(tcp_connect(cport));
		snprintf(cmd, sizeof(cmd),
			 "%s capture --board %s/board.json --out %s --views 6 --interval 0.05 --connect %s --key %s "
			 "--capctl %s >%s 2>&1",
			 calib, bdir, dir, listen_s, keyf, capctl, out);
		rc = system(cmd);
		o = slurp(out);
		CHECK(WIFEXITED(rc) && WEXITSTATUS(rc) <= 1, "capture with the board: exit %d: %s", WEXITSTATUS(rc), o);
		int seen = 0;
		for (int c = 0; c < 3; c++) {
			char want[64];
			snprintf(want, sizeof(want), "cam%d saw the board in ", c);
			const char *p = strstr(o, want);
			seen += p && atoi(p + strlen(want)) > 0;
		}
		CHECK(seen == 3, "every camera saw the board in some view (%d of 3): %s", seen, o);
		CHECK(strstr(o, " tags [") && strstr(o, "#"), "coverage maps with tags");
		free(o);
		CHECK_EQ(wait_exit(pid, 8), 0, "images daemon exit code");
	}
	close(ufd);
}

int main(int argc, char **argv)
{
	if (argc < 3) {
		fprintf(stderr, "usage: %s DOPPEL_CAPD MODE [FIXTURES]\n", argv[0]);
		return 2;
	}
	capd = argv[1];
	if (getenv("DOPPEL_CAPD_TEST_FPS")) {
		fps = atoi(getenv("DOPPEL_CAPD_TEST_FPS"));
		if (fps < 10 || fps > 250)
			fps = 100;
	}
	snprintf(fps_set, sizeof(fps_set), "camera.fps=%d", fps);
	snprintf(tmp, sizeof(tmp), "/tmp/capd_daemon_test_%s_%ld", argv[2], (long)getpid());
	mkdir(tmp, 0700);
	const char *fixtures = argc > 3 ? argv[3] : "tests/fixtures/firmware/capd";
	{
		/* Under qemu-user without binfmt_misc an emulated process cannot
		 * start another arm64 program: then there is nothing to test here. */
		pid_t pid = spawn("preflight", ARGS("--check-config"));
		int rc = wait_exit(pid, 30);
		if (rc == 126 || rc == 127) {
			fprintf(stderr, "SKIP: cannot run %s from this process (exit %d)\n", capd, rc);
			return 77;
		}
	}
	if (!strcmp(argv[2], "stream")) mode_stream();
	else if (!strcmp(argv[2], "faults-stop")) mode_faults_stop();
	else if (!strcmp(argv[2], "faults-late")) mode_faults_late();
	else if (!strcmp(argv[2], "client")) mode_client();
	else if (!strcmp(argv[2], "reload")) mode_reload();
	else if (!strcmp(argv[2], "signals")) mode_signals();
	else if (!strcmp(argv[2], "record-replay")) mode_record_replay();
	else if (!strcmp(argv[2], "golden")) mode_golden(fixtures);
	else if (!strcmp(argv[2], "bad-input")) mode_bad_input(fixtures);
	else if (!strcmp(argv[2], "control")) mode_control();
	else if (!strcmp(argv[2], "bus")) mode_bus();
	else if (!strcmp(argv[2], "images")) mode_images(argc > 4 ? argv[4] : "build/firmware/doppel-sim-booth");
	else if (!strcmp(argv[2], "calib-capture")) mode_calib_capture(argc > 6 ? argv[6] : "build/calibration-rig/doppel-calib",
								    argc > 5 ? argv[5] : "build/firmware/doppel-capctl",
								    argc > 7 ? argv[7] : NULL);
	else if (!strcmp(argv[2], "multicast")) {
		if (mode_multicast() == 77)
			return 77;
	} else if (!strcmp(argv[2], "capctl")) mode_capctl(argc > 5 ? argv[5] : "build/firmware/doppel-capctl");
	else {
		fprintf(stderr, "unknown mode %s\n", argv[2]);
		return 2;
	}
	if (!check_failures) {
		char cmd[400];
		snprintf(cmd, sizeof(cmd), "rm -rf %s", tmp);
		if (system(cmd))
			fprintf(stderr, "could not remove %s\n", tmp);
	} else {
		fprintf(stderr, "logs kept in %s\n", tmp);
	}
	CHECK_DONE();
}
