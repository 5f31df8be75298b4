/* fault_test.c - the booth's fault tests end to end (issue 14): the real
 * doppel-capd (sim camera) streaming over loopback to the real host
 * receiver (doppel-solve --listen), with the damage done on purpose:
 *
 *   lossy    through doppel-lossy-proxy: 10 % loss, 5 % duplication, 5 %
 *            reordering; the receiver's lost/duplicate/late counts must be
 *            the proxy's own, and every frame that came is solved
 *   restart  doppel-capd killed with SIGKILL mid-stream and started again:
 *            the receiver reports one restart and solved postures of the
 *            new run come within 1 s of the restart
 *   camera   camera 1 stops for 2 s: every frame meanwhile flags it
 *            dropped, the box's STATUS says degraded, and the host goes on
 *            solving every frame with two cameras, without a jump
 *   disk     recording onto a tmpfs that fills up, one that is full and a
 *            read-only one, and calibration uploads onto full and
 *            read-only disks: clear errors naming the cause, streaming
 *            goes on, no partial file left, the old calibration file byte
 *            for byte intact and still the one in use (needs root for the
 *            mounts, else 77)
 *   flood    the control channel flooded with wrongly signed commands
 *            while streaming: every one refused, no marker frame lost, the
 *            rate stays the sim's, and the right key still works after
 *
 *   fault_test MODE DOPPEL_CAPD DOPPEL_SOLVE DOPPEL_LOSSY_PROXY
 *
 * Figures go to stdout ("fault_test: ..."), failures to stderr; exit 0 =
 * pass, 77 = skipped (with the reason), else the number of failed checks.
 * DOPPEL_CAPD_TEST_FPS sets the sim's rate (the sanitizer build runs 50).
 */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "../unit/firmware/capd_check.h"
#include "app/control.h"
#include "doppel/wire.h"

static const char *capd, *solve, *proxy;
static char tmp[256];
static int fps = 100;
static char fps_set[32];

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* A UDP socket on 127.0.0.1:*port (0: any; the port chosen goes back). */
static int udp_bind(int *port)
{
	struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK) };
	socklen_t al = sizeof(a);
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0), big = 4 << 20;
	a.sin_port = htons((uint16_t)*port);
	setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof(big));
	if (fd < 0 || bind(fd, (struct sockaddr *)&a, sizeof(a)))
		return -1;
	getsockname(fd, (struct sockaddr *)&a, &al);
	*port = ntohs(a.sin_port);
	return fd;
}

/* A port of this type free right now. */
static int free_port(int type)
{
	struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK) };
	socklen_t al = sizeof(a);
	int fd = socket(AF_INET, type | SOCK_CLOEXEC, 0), port;
	bind(fd, (struct sockaddr *)&a, sizeof(a));
	getsockname(fd, (struct sockaddr *)&a, &al);
	port = ntohs(a.sin_port);
	close(fd);
	return port;
}

/* Starts argv (NULL-terminated); stdout to tmp/NAME.out, stderr to
 * tmp/NAME.err. */
static pid_t spawn(const char *name, const char *const *argv)
{
	char out[512], err[512];
	snprintf(out, sizeof(out), "%s/%s.out", tmp, name);
	snprintf(err, sizeof(err), "%s/%s.err", tmp, name);
	pid_t pid = fork();
	if (pid == 0) {
		int o = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0644), e = open(err, O_WRONLY | O_CREAT | O_TRUNC, 0644);
		dup2(o, 1);
		dup2(e, 2);
		execv(argv[0], (char *const *)argv);
		_exit(127);
	}
	return pid;
}

/* The daemon with the test's frame rate and deadline after args. */
static pid_t spawn_capd(const char *name, const char *const *args)
{
	const char *argv[64];
	int n = 0;
	argv[n++] = capd;
	while (*args && n < 56)
		argv[n++] = *args++;
	argv[n++] = "--set";
	argv[n++] = fps_set;
	/* The deadline the daemon tests use: the shared CI machine's render
	 * thread sometimes falls a few ms behind the 6 ms default. */
	argv[n++] = "--set";
	argv[n++] = "frames.deadline_us=15000";
	argv[n] = NULL;
	return spawn(name, argv);
}

static int wait_exit(pid_t pid, double timeout)
{
	double end = now_s() + timeout;
	int st;
	while (now_s() < end) {
		if (waitpid(pid, &st, WNOHANG) == pid)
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

static char *file_of(const char *name, const char *ext)
{
	char p[512];
	snprintf(p, sizeof(p), "%s/%s.%s", tmp, name, ext);
	return slurp(p);
}

static int lines_of(const char *text)
{
	int n = 0;
	for (; *text; text++)
		n += *text == '\n';
	return n;
}

/* doppel-solve's receiver summary. */
struct rx_summary {
	int ok;
	long long frames, lost, late, dups, bad, rejected, bad_frames, other_box, restarts;
	double p50, p99;
};

static struct rx_summary solve_summary(const char *err)
{
	struct rx_summary s = { 0 };
	const char *p = strstr(err, "doppel-solve: received ");
	if (p && sscanf(p,
			"doppel-solve: received %lld frames, %lld lost, %lld late, %lld duplicates, %lld bad, %lld "
			"rejected; %lld frames out of range or time, %lld from other boxes, %lld restarts",
			&s.frames, &s.lost, &s.late, &s.dups, &s.bad, &s.rejected, &s.bad_frames, &s.other_box,
			&s.restarts) == 9)
		s.ok = 1;
	p = strstr(err, "latency p50 ");
	if (p)
		sscanf(p, "latency p50 %lf ms p99 %lf", &s.p50, &s.p99);
	return s;
}

/* A key=value figure from the proxy's summary line. */
static long long kv(const char *text, const char *key)
{
	char pat[64];
	snprintf(pat, sizeof(pat), " %s=", key);
	const char *p = strstr(text, pat);
	if (!p && !strncmp(text, pat + 1, strlen(pat) - 1))
		p = text - 1;
	return p ? atoll(p + strlen(pat)) : -1;
}

static pid_t spawn_solve(const char *name, int port, const char *out, const char *idle_ms)
{
	char listen_s[64];
	snprintf(listen_s, sizeof(listen_s), "127.0.0.1:%d", port);
	const char *argv[] = { solve, "--listen", listen_s, "--out", out, "--idle-ms", idle_ms, NULL };
	return spawn(name, argv);
}

/* Waits until the solver's socket is bound (its port taken). */
static void wait_bound(int port)
{
	for (int i = 0; i < 300; i++) {
		int p = port, fd = udp_bind(&p);
		if (fd < 0)
			return;
		close(fd);
		usleep(10000);
	}
}

/* ---- lossy ------------------------------------------------------------------ */

static void mode_lossy(void)
{
	int sport = free_port(SOCK_DGRAM), pport = free_port(SOCK_DGRAM), stport = 0;
	int stfd = udp_bind(&stport); /* STATUS sink: the solver takes marker frames only */
	char out[400], plog[400], to[64], lis[64], dest[64], stdest[96];
	snprintf(out, sizeof(out), "%s/lossy.jsonl", tmp);
	snprintf(plog, sizeof(plog), "%s/proxy.log", tmp);
	snprintf(to, sizeof(to), "127.0.0.1:%d", sport);
	snprintf(lis, sizeof(lis), "127.0.0.1:%d", pport);
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", pport);
	snprintf(stdest, sizeof(stdest), "network.status_dest=127.0.0.1:%d", stport);
	pid_t sp = spawn_solve("lossy_solve", sport, out, "1500");
	wait_bound(sport);
	const char *pargv[] = { proxy, "--listen", lis, "--to", to, "--loss", "0.10", "--duplicate", "0.05",
				"--reorder", "0.05", "--reorder-depth", "2", "--seed", "14", "--spare", "20",
				"--log", plog, "--idle-ms", "800", NULL };
	pid_t pp = spawn("lossy_proxy", pargv);
	wait_bound(pport);
	pid_t cp = spawn_capd("lossy_capd", (const char *const[]){ "--camera", "sim", "--dest", dest, "--set", stdest,
								    "--seconds", "4.5", NULL });
	CHECK_EQ(wait_exit(cp, 15), 0, "doppel-capd exit code");
	CHECK_EQ(wait_exit(pp, 10), 0, "proxy exit code");
	CHECK_EQ(wait_exit(sp, 15), 0, "doppel-solve exit code (the host coped)");
	char *ps = file_of("lossy_proxy", "out"), *se = file_of("lossy_solve", "err"), *post = slurp(out);
	struct rx_summary s = solve_summary(se);
	long long mf = kv(ps, "mf_received"), drop = kv(ps, "mf_dropped"), dup = kv(ps, "mf_duplicated"),
		  reo = kv(ps, "mf_reordered"), inside = kv(ps, "mf_lost_inside");
	printf("fault_test: lossy: proxy saw %lld marker frames: dropped %lld (%lld inside the stream), duplicated %lld, "
	       "reordered %lld\n",
	       mf, drop, inside, dup, reo);
	printf("fault_test: lossy: receiver: %lld frames, %lld lost, %lld duplicates, %lld late, %lld bad; %d postures "
	       "solved; box-to-host latency p50 %.2f ms p99 %.2f ms\n",
	       s.frames, s.lost, s.dups, s.late, s.bad, lines_of(post), s.p50, s.p99);
	CHECK(s.ok, "the receiver's summary on stderr: %s", se);
	CHECK(mf >= (long long)(3.5 * fps), "marker frames through the proxy: %lld", mf);
	CHECK(drop >= mf * 6 / 100 && drop <= mf * 14 / 100, "about 10 %% dropped: %lld of %lld", drop, mf);
	CHECK(dup > 0 && reo > 0, "duplicated %lld and reordered %lld", dup, reo);
	CHECK_EQ(s.frames, mf - drop, "frames the receiver took = marker frames forwarded");
	CHECK_EQ(s.lost, inside, "the receiver's lost count = the proxy's drops inside the stream");
	CHECK_EQ(s.dups, dup, "the receiver's duplicate count = the proxy's duplicates");
	CHECK_EQ(s.late, 0, "reordering within the jitter buffer: nothing late");
	CHECK_EQ(s.bad + s.bad_frames + s.rejected, 0, "bad packets, bad frames, rejected sources");
	CHECK_EQ(lines_of(post), (long long)s.frames, "every frame that came was solved (posture lines)");
	free(ps);
	free(se);
	free(post);
	close(stfd);
}

/* ---- restart ---------------------------------------------------------------- */

/* The posture JSONL as it grows: each line's "t" and the time it was seen. */
struct tail {
	FILE *f;
	char part[65536];
	size_t plen;
	int n;
	double t[20000], seen[20000];
};

static void tail_poll(struct tail *tl, const char *path)
{
	if (!tl->f)
		tl->f = fopen(path, "r");
	if (!tl->f)
		return;
	char buf[65536];
	size_t r;
	clearerr(tl->f);
	while ((r = fread(buf, 1, sizeof(buf), tl->f)) > 0) {
		double now = now_s();
		for (size_t i = 0; i < r; i++) {
			if (buf[i] != '\n') {
				if (tl->plen < sizeof(tl->part) - 1)
					tl->part[tl->plen++] = buf[i];
				continue;
			}
			tl->part[tl->plen] = '\0';
			const char *p = strstr(tl->part, "\"t\":");
			if (p && tl->n < 20000) {
				tl->t[tl->n] = atof(p + 4);
				tl->seen[tl->n++] = now;
			}
			tl->plen = 0;
		}
	}
}

static void mode_restart(void)
{
	int sport = free_port(SOCK_DGRAM), stport = 0, stfd = udp_bind(&stport);
	char out[400], dest[64], stdest[96];
	static struct tail tl;
	/* Postures to stdout (tmp/restart_solve.out), which grows line by line;
	 * --out FILE would appear only at the end (written atomically). */
	snprintf(out, sizeof(out), "%s/restart_solve.out", tmp);
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", sport);
	snprintf(stdest, sizeof(stdest), "network.status_dest=127.0.0.1:%d", stport);
	pid_t sp = spawn_solve("restart_solve", sport, "-", "3000");
	wait_bound(sport);
	const char *const args[] = { "--camera", "sim", "--dest", dest, "--set", stdest, "--seconds", "30", NULL };
	pid_t a = spawn_capd("restart_capd1", args);
	/* Run until the host has calibrated (2 s of frames) and solved live
	 * frames for a while, then kill the box without warning. */
	double start = now_s();
	while (now_s() - start < 20 && (tl.n == 0 || now_s() - tl.seen[0] < 1.0)) {
		tail_poll(&tl, out);
		usleep(10000);
	}
	CHECK(tl.n > 0, "postures before the kill: %d", tl.n);
	double t_kill = now_s();
	kill(a, SIGKILL);
	waitpid(a, NULL, 0);
	int before = tl.n;
	double t_respawn = now_s();
	pid_t b = spawn_capd("restart_capd2", (const char *const[]){ "--camera", "sim", "--dest", dest, "--set", stdest,
								     "--seconds", "2", NULL });
	while (now_s() - t_respawn < 5) {
		tail_poll(&tl, out);
		usleep(5000);
	}
	CHECK_EQ(wait_exit(b, 10), 0, "the restarted doppel-capd's exit code");
	CHECK_EQ(wait_exit(sp, 15), 0, "doppel-solve exit code");
	tail_poll(&tl, out);
	int first_new = -1;
	for (int i = before; i < tl.n; i++)
		if (tl.t[i] > t_kill) {
			first_new = i;
			break;
		}
	char *se = file_of("restart_solve", "err");
	struct rx_summary s = solve_summary(se);
	CHECK(first_new >= 0, "postures of the restarted box: none (%d lines after the kill)", tl.n - before);
	if (first_new >= 0) {
		double resume = tl.seen[first_new] - t_respawn, since_kill = tl.seen[first_new] - t_kill;
		double exposed = tl.t[first_new] - t_respawn;
		printf("fault_test: restart: first posture of the new run seen %.3f s after the restart (%.3f s after "
		       "the SIGKILL; its frame exposed %.3f s after the restart); %d postures before, %d after\n",
		       resume, since_kill, exposed, before, tl.n - first_new);
		CHECK(resume <= 1.0, "streaming resumed %.3f s after the restart (bar 1 s)", resume);
		CHECK(tl.n - first_new >= (int)(1.5 * fps * 0.9), "postures of the new run: %d", tl.n - first_new);
	}
	printf("fault_test: restart: receiver: %lld frames, %lld restarts, %lld lost, %lld late, %lld bad frames\n",
	       s.frames, s.restarts, s.lost, s.late, s.bad_frames);
	CHECK(s.ok, "receiver summary: %s", se);
	CHECK_EQ(s.restarts, 1, "the receiver reports the restart");
	CHECK_HAS(se, "restarted: sequence", "the restart named in the receiver's last error");
	free(se);
	close(stfd);
}

/* ---- camera ----------------------------------------------------------------- */

/* Reads "pelvis":[x,y,z] of a posture line. */
static int pelvis_of(const char *line, double p[3])
{
	const char *q = strstr(line, "\"pelvis\":[");
	return q && sscanf(q, "\"pelvis\":[%lf,%lf,%lf", &p[0], &p[1], &p[2]) == 3 ? 0 : -1;
}

static void mode_camera(void)
{
	int sport = free_port(SOCK_DGRAM), tport = 0, tfd = udp_bind(&tport);
	char out[400], dest[64];
	snprintf(out, sizeof(out), "%s/camera.jsonl", tmp);
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", tport);
	pid_t sp = spawn_solve("camera_solve", sport, out, "1500");
	wait_bound(sport);
	/* Camera 1 stops from 2.5 s to 4.5 s (after the host's 2 s calibration). The test taps the stream:
	 * it decodes every datagram and passes the marker frames on to the host. */
	pid_t cp = spawn_capd("camera_capd", (const char *const[]){ "--camera", "sim", "--dest", dest, "--seconds", "5.5",
								    "--set", "camera.faults=stop:1:2.5:2.0", "--set",
								    "network.status_hz=10", NULL });
	struct sockaddr_in to = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK),
				  .sin_port = htons((uint16_t)sport) };
	int win = 0, win_flagged = 0, win_two = 0, win_lab = 0, after = 0, after_back = 0, degraded = 0,
	    streaming_after = 0, nmf = 0, pre = 0;
	long lab_win = 0, lab_pre = 0;
	double end = now_s() + 9;
	uint8_t buf[4096];
	static struct doppel_marker_frame f;
	while (now_s() < end) {
		struct pollfd p = { tfd, POLLIN, 0 };
		if (poll(&p, 1, 50) <= 0) {
			if (waitpid(cp, NULL, WNOHANG) == cp) {
				cp = -1;
				break;
			}
			continue;
		}
		ssize_t n = recv(tfd, buf, sizeof(buf), 0);
		struct doppel_header h;
		if (n <= 0 || doppel_wire_peek(buf, (size_t)n, &h, NULL))
			continue;
		if (h.type == DOPPEL_MSG_STATUS) {
			struct doppel_status st;
			if (!doppel_wire_decode_status(buf, (size_t)n, NULL, &st, NULL)) {
				double up = (double)st.uptime_ns * 1e-9;
				degraded += st.health == DOPPEL_HEALTH_DEGRADED;
				streaming_after += up > 5.0 && st.health == DOPPEL_HEALTH_OK;
			}
			continue;
		}
		if (h.type != DOPPEL_MSG_MARKER_FRAME || doppel_wire_decode_marker_frame(buf, (size_t)n, NULL, &f, NULL))
			continue;
		sendto(tfd, buf, (size_t)n, 0, (struct sockaddr *)&to, sizeof(to));
		nmf++;
		double k = (double)f.frame_number / fps;
		int labelled = 0;
		for (int i = 0; i < f.marker_count; i++)
			labelled += f.markers[i].label != DOPPEL_WIRE_LABEL_NONE;
		if (k >= 2.55 && k < 4.45) {
			win++;
			win_flagged += f.camera_status[1] == DOPPEL_CAM_DROPPED;
			int two = f.camera_status[0] == DOPPEL_CAM_CONTRIBUTED && f.camera_status[2] == DOPPEL_CAM_CONTRIBUTED;
			win_two += two;
			win_lab += two && labelled >= 8;
			lab_win += two ? labelled : 0;
		} else if (k >= 0.5 && k < 2.45) {
			pre++;
			lab_pre += labelled;
		} else if (k >= 5.0) {
			after++;
			after_back += f.camera_status[1] == DOPPEL_CAM_CONTRIBUTED;
		}
	}
	if (cp > 0)
		CHECK_EQ(wait_exit(cp, 5), 0, "doppel-capd exit code");
	CHECK_EQ(wait_exit(sp, 15), 0, "doppel-solve exit code");
	char *post = slurp(out), *se = file_of("camera_solve", "err");
	struct rx_summary s = solve_summary(se);
	/* The host's postures meanwhile: every frame solved, the pelvis path smooth. */
	int solved_win = 0;
	double jump = 0, prev[3] = { 0 }, have_prev = 0;
	for (char *line = post; line && *line;) {
		char *nl = strchr(line, '\n');
		if (nl)
			*nl = '\0';
		const char *fr = strstr(line, "\"frame\":");
		double p[3];
		if (fr && !pelvis_of(line, p)) {
			double k = atof(fr + 8) / fps;
			if (k >= 2.55 && k < 4.45) {
				solved_win++;
				if (have_prev)
					jump = fmax(jump, sqrt((p[0] - prev[0]) * (p[0] - prev[0]) + (p[1] - prev[1]) * (p[1] - prev[1]) +
							       (p[2] - prev[2]) * (p[2] - prev[2])));
				memcpy(prev, p, sizeof(prev));
				have_prev = 1;
			}
		}
		line = nl ? nl + 1 : NULL;
	}
	printf("fault_test: camera: %d frames while camera 1 was out: %d flag it dropped, %d with cameras 0 and 2, %d "
	       "of those with >= 8 labelled markers (mean %.1f labelled, %.1f with three cameras before); host solved %d of them, "
	       "largest pelvis step %.1f mm; STATUS degraded %d times, streaming again %d; camera 1 back in %d of %d "
	       "frames after\n",
	       win, win_flagged, win_two, win_lab, win_two ? (double)lab_win / win_two : 0.0, pre ? (double)lab_pre / pre : 0.0,
	       solved_win, jump * 1000, degraded, streaming_after, after_back, after);
	CHECK(nmf >= (int)(5.0 * fps), "marker frames: %d", nmf);
	CHECK(win >= (int)(1.8 * fps), "streaming went on with camera 1 out: %d frames", win);
	CHECK(win_flagged == win, "frames flagging camera 1 dropped: %d of %d", win_flagged, win);
	/* On a starved machine the sim's render thread can fall behind and miss
	 * the deadline for every camera (flagged, not a fault of the pipeline):
	 * most frames must still have cameras 0 and 2, and those must track. */
	CHECK(win_two >= win * 6 / 10, "cameras 0 and 2 contributing: %d of %d", win_two, win);
	CHECK(win_lab >= win_two * 8 / 10, "labelled markers with two cameras: %d of %d", win_lab, win_two);
	CHECK(solved_win == win, "the host solved every frame of the outage: %d of %d", solved_win, win);
	CHECK(jump < 0.05, "tracking continuous with two cameras: largest pelvis step %.1f mm (bar 50)", jump * 1000);
	CHECK(degraded >= 1, "STATUS flags the box degraded: %d", degraded);
	CHECK(streaming_after >= 1, "STATUS back to streaming: %d", streaming_after);
	CHECK(after > 0 && after_back >= after * 9 / 10, "camera 1 back: %d of %d", after_back, after);
	CHECK(s.ok && s.lost == 0, "receiver: %s", se);
	free(post);
	free(se);
	close(tfd);
}

/* ---- control-channel helpers ------------------------------------------------- */

static int tcp_connect(int port)
{
	struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK),
				 .sin_port = htons((uint16_t)port) };
	for (int i = 0; i < 200; i++) {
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
		if (poll(&p, 1, 5000) <= 0)
			return -1;
		ssize_t r = recv(fd, buf + off, n - off, 0);
		if (r <= 0)
			return -1;
		off += (size_t)r;
	}
	return 0;
}

static uint8_t rbuf[70000];

/* Sends msg and returns the response's status, its body in body. */
static int exchange(int fd, const uint8_t *msg, size_t len, char *body, size_t blen)
{
	struct doppel_control resp;
	struct doppel_header h;
	if (send(fd, msg, len, MSG_NOSIGNAL) != (ssize_t)len)
		return -1;
	for (;;) {
		if (read_full(fd, rbuf, DOPPEL_WIRE_HEADER_SIZE))
			return -1;
		uint32_t plen = (uint32_t)rbuf[16] | (uint32_t)rbuf[17] << 8 | (uint32_t)rbuf[18] << 16 |
				(uint32_t)rbuf[19] << 24;
		if (DOPPEL_WIRE_HEADER_SIZE + plen > sizeof(rbuf) || read_full(fd, rbuf + DOPPEL_WIRE_HEADER_SIZE, plen))
			return -1;
		size_t n = DOPPEL_WIRE_HEADER_SIZE + plen;
		if (doppel_wire_peek(rbuf, n, &h, NULL))
			return -1;
		if (h.type == DOPPEL_MSG_IMAGE_CHUNK)
			continue;
		if (doppel_wire_decode_control(rbuf, n, &h, &resp, NULL))
			return -1;
		if (body)
			snprintf(body, blen, "%.*s", (int)resp.body_length, resp.body ? (const char *)resp.body : "");
		return resp.status;
	}
}

static int command(int fd, const struct control_key *k, uint32_t counter, int cmd, const char *jbody, char *out,
		   size_t olen)
{
	static uint8_t msg[70000];
	int n = control_encode(k, msg, sizeof(msg), DOPPEL_MSG_CONTROL_REQUEST, 1, 0, (uint16_t)cmd, 0, counter, jbody,
			       jbody ? (uint32_t)strlen(jbody) : 0);
	return n < 0 ? -1 : exchange(fd, msg, (size_t)n, out, olen);
}

static void write_key(const char *path, struct control_key *k)
{
	randombytes_buf(k->key, 32);
	k->len = 32;
	int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
	CHECK(fd >= 0 && write(fd, k->key, 32) == 32, "key file %s", path);
	close(fd);
}

/* Marker frames received on fd for `seconds`: count, sequence gaps. */
struct stream {
	int n, gaps;
	uint32_t first, last;
	double t_first, t_last;
};

static void drain(int fd, struct stream *s, double seconds)
{
	double end = now_s() + seconds;
	uint8_t buf[4096];
	while (now_s() < end) {
		struct pollfd p = { fd, POLLIN, 0 };
		if (poll(&p, 1, 20) <= 0)
			continue;
		ssize_t n;
		while ((n = recv(fd, buf, sizeof(buf), MSG_DONTWAIT)) > 0) {
			struct doppel_header h;
			if (doppel_wire_peek(buf, (size_t)n, &h, NULL) || h.type != DOPPEL_MSG_MARKER_FRAME)
				continue;
			if (s->n && h.sequence != s->last + 1)
				s->gaps++;
			if (!s->n) {
				s->first = h.sequence;
				s->t_first = now_s();
			}
			s->last = h.sequence;
			s->t_last = now_s();
			s->n++;
		}
	}
}

/* ---- disk ------------------------------------------------------------------- */

static int is_dir_empty(const char *dir)
{
	char cmd[600];
	snprintf(cmd, sizeof(cmd), "test -z \"$(ls -A %s)\"", dir);
	return system(cmd) == 0;
}

static int fill_up(const char *dir)
{
	char p[600];
	snprintf(p, sizeof(p), "%s/filler", dir);
	int fd = open(p, O_WRONLY | O_CREAT | O_TRUNC, 0644);
	static char block[4096];
	ssize_t w;
	if (fd < 0)
		return -1;
	while ((w = write(fd, block, sizeof(block))) > 0)
		;
	while (write(fd, block, 1) > 0)
		;
	close(fd);
	return errno == ENOSPC ? 0 : -1;
}

static int mode_disk(void)
{
	char full[400], ro[400], cal[480], keyf[400], listen_s[64], dest[64], rec[480];
	int port = 0, ufd = udp_bind(&port), cport = free_port(SOCK_STREAM);
	snprintf(full, sizeof(full), "%s/full", tmp);
	snprintf(ro, sizeof(ro), "%s/ro", tmp);
	mkdir(full, 0755);
	mkdir(ro, 0755);
	if (mount("tmpfs", full, "tmpfs", 0, "size=128k")) {
		fprintf(stderr, "SKIP: cannot mount a tmpfs for the disk-full case (%s; needs root or CAP_SYS_ADMIN)\n",
			strerror(errno));
		return 77;
	}
	if (mount("tmpfs", ro, "tmpfs", 0, "size=128k")) {
		fprintf(stderr, "SKIP: cannot mount a second tmpfs: %s\n", strerror(errno));
		umount(full);
		return 77;
	}
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);

	/* 1. Recording onto a full disk: images at ~90 MB/s into 128 kB. */
	snprintf(rec, sizeof(rec), "%s/take.rec", full);
	struct stream s1 = { 0 };
	pid_t p = spawn_capd("disk_rec_full", (const char *const[]){ "--camera", "sim", "--dest", dest, "--record", rec,
								      "--seconds", "2", NULL });
	drain(ufd, &s1, 2.8);
	int rc = wait_exit(p, 8);
	char *log = file_of("disk_rec_full", "err");
	printf("fault_test: disk: recording onto a full tmpfs: exit %d, %d marker frames streamed; log: %s", rc, s1.n, log);
	CHECK(strstr(log, "No space left on device") && strstr(log, rec), "the error names the file and the cause: %s",
	      log);
	CHECK(s1.n >= (int)(1.7 * fps), "streaming went on after the recording failed: %d frames", s1.n);
	CHECK(is_dir_empty(full), "no partial recording or temporary file left on the full disk");
	free(log);

	/* 2. Recording into a read-only folder: refused at the start. */
	CHECK(mount(NULL, ro, NULL, MS_REMOUNT | MS_RDONLY, NULL) == 0, "remount read-only: %s", strerror(errno));
	snprintf(rec, sizeof(rec), "%s/take.rec", ro);
	p = spawn_capd("disk_rec_ro", (const char *const[]){ "--camera", "sim", "--dest", dest, "--record", rec, "--seconds",
							      "0.5", NULL });
	rc = wait_exit(p, 8);
	log = file_of("disk_rec_ro", "err");
	printf("fault_test: disk: recording into a read-only folder: exit %d; log: %s", rc, log);
	CHECK(rc != 0 && rc < 128, "refused with an exit code, no crash: %d", rc);
	CHECK(strstr(log, "Read-only file system") && strstr(log, ro), "the error names the folder and the cause: %s", log);
	free(log);
	CHECK(mount(NULL, ro, NULL, MS_REMOUNT, NULL) == 0, "remount read-write: %s", strerror(errno));

	/* 3. Calibration upload when the calibration's disk is full, then
	 * read-only: refused, the file byte for byte as it was and still the
	 * one in use. */
	struct control_key k;
	snprintf(keyf, sizeof(keyf), "%s/capd.key", tmp);
	write_key(keyf, &k);
	snprintf(cal, sizeof(cal), "%s/calibration.json", ro);
	snprintf(listen_s, sizeof(listen_s), "127.0.0.1:%d", cport);
	char setcal[600];
	snprintf(setcal, sizeof(setcal), "vision.calibration=%s", cal);
	/* The daemon writes its calibration there first (--write-calibration). */
	p = spawn_capd("disk_writecal", (const char *const[]){ "--camera", "sim", "--dest", dest, "--write-calibration", cal,
								"--seconds", "0.1", NULL });
	CHECK_EQ(wait_exit(p, 8), 0, "write the calibration");
	char *old = slurp(cal);
	CHECK(strlen(old) > 100, "calibration written: %zu bytes", strlen(old));
	CHECK(fill_up(ro) == 0, "fill the calibration's disk");
	/* A recording onto that full disk: refused at the start, with the cause. */
	snprintf(rec, sizeof(rec), "%s/take.rec", ro);
	p = spawn_capd("disk_rec_nospace", (const char *const[]){ "--camera", "sim", "--dest", dest, "--record", rec,
								   "--seconds", "0.5", NULL });
	rc = wait_exit(p, 8);
	log = file_of("disk_rec_nospace", "err");
	printf("fault_test: disk: recording onto a full disk: exit %d; log: %s", rc, log);
	CHECK(rc != 0 && rc < 128, "refused with an exit code, no crash: %d", rc);
	CHECK(strstr(log, "No space left on device") && strstr(log, rec), "the error names the file and the cause: %s",
	      log);
	free(log);
	struct stream s3 = { 0 }, stale = { 0 };
	drain(ufd, &stale, 0.1); /* the earlier runs' frames */
	p = spawn_capd("disk_upload", (const char *const[]){ "--camera", "sim", "--dest", dest, "--control", listen_s, "--key",
							      keyf, "--set", setcal, "--seconds", "4", NULL });
	int fd = tcp_connect(cport);
	CHECK(fd >= 0, "connect to the control channel");
	if (fd >= 0) {
		char status0[4096] = "", reason[4096] = "";
		/* A valid calibration that differs: every focal length fx (K[0]) 1 % longer. */
		char *up = malloc(strlen(old) * 2 + 64), *q = up;
		for (const char *c = old; *c;) {
			const char *fx = strstr(c, "\"K\":");
			if (!fx) {
				strcpy(q, c);
				break;
			}
			const char *v = fx + 4;
			while (*v == ' ' || *v == '[')
				v++;
			memcpy(q, c, (size_t)(v - c));
			q += v - c;
			char *e;
			double x = strtod(v, &e);
			q += sprintf(q, "%.6f", x * 1.01);
			c = e;
		}
		CHECK_EQ(command(fd, &k, 1, CONTROL_STATUS, NULL, status0, sizeof(status0)), CONTROL_OK, "status");
		int st = command(fd, &k, 2, CONTROL_UPLOAD_CALIBRATION, up, reason, sizeof(reason));
		printf("fault_test: disk: upload onto a full disk: status %s: %s\n", control_status_name(st), reason);
		CHECK_EQ(st, CONTROL_E_FAILED, "upload onto a full disk refused");
		CHECK_HAS(reason, "No space left on device", "the reason says why");
		char *now = slurp(cal);
		CHECK(!strcmp(now, old), "the old calibration file intact after the full-disk upload");
		free(now);
		char status1[4096] = "";
		CHECK_EQ(command(fd, &k, 3, CONTROL_STATUS, NULL, status1, sizeof(status1)), CONTROL_OK, "status");
		const char *a = strstr(status0, "\"calibration_fx0\":"), *b = strstr(status1, "\"calibration_fx0\":");
		CHECK(a && b && !strncmp(a, b, strcspn(a, ",}")), "the calibration in use is still the old one: %.40s vs %.40s",
		      a ? a : "?", b ? b : "?");
		/* Now read-only. */
		CHECK(mount(NULL, ro, NULL, MS_REMOUNT | MS_RDONLY, NULL) == 0, "remount read-only: %s", strerror(errno));
		st = command(fd, &k, 6, CONTROL_UPLOAD_CALIBRATION, up, reason, sizeof(reason));
		printf("fault_test: disk: upload onto a read-only disk: status %s: %s\n", control_status_name(st), reason);
		CHECK_EQ(st, CONTROL_E_FAILED, "upload onto a read-only disk refused");
		CHECK_HAS(reason, "Read-only file system", "the reason says why");
		now = slurp(cal);
		CHECK(!strcmp(now, old), "the old calibration file intact after the read-only upload");
		free(now);
		CHECK_EQ(command(fd, &k, 7, CONTROL_STATUS, NULL, status1, sizeof(status1)), CONTROL_OK, "status");
		b = strstr(status1, "\"calibration_fx0\":");
		CHECK(a && b && !strncmp(a, b, strcspn(a, ",}")), "the calibration in use is still the old one: %.40s vs %.40s",
		      a ? a : "?", b ? b : "?");
		free(up);
		close(fd);
	}
	drain(ufd, &s3, 0.5);
	CHECK_EQ(wait_exit(p, 10), 0, "daemon exit code after the refused uploads");
	drain(ufd, &s3, 0.3);
	CHECK(s3.n >= (int)(2.0 * fps) && s3.gaps == 0, "streaming went on through the refusals: %d frames, %d gaps", s3.n,
	      s3.gaps);
	free(old);
	umount2(ro, MNT_DETACH);
	umount2(full, MNT_DETACH);
	close(ufd);
	return 0;
}

/* ---- flood ------------------------------------------------------------------ */

static void mode_flood(void)
{
	char keyf[400], listen_s[64], dest[64];
	int port = 0, ufd = udp_bind(&port), cport = free_port(SOCK_STREAM);
	struct control_key k, wrong;
	snprintf(keyf, sizeof(keyf), "%s/capd.key", tmp);
	write_key(keyf, &k);
	wrong = k;
	wrong.key[5] ^= 0x20;
	snprintf(listen_s, sizeof(listen_s), "127.0.0.1:%d", cport);
	snprintf(dest, sizeof(dest), "127.0.0.1:%d", port);
	pid_t p = spawn_capd("flood_capd", (const char *const[]){ "--camera", "sim", "--dest", dest, "--control", listen_s,
								   "--key", keyf, "--seconds", "5", NULL });
	int fd = tcp_connect(cport);
	CHECK(fd >= 0, "connect");
	if (fd < 0) {
		wait_exit(p, 8);
		return;
	}
	struct stream before = { 0 }, during = { 0 }, after = { 0 };
	drain(ufd, &before, 0.8);
	/* The flood, from a child on its own connections: wrongly signed
	 * commands as fast as the daemon answers them, for 2 s. */
	int pipefd[2];
	CHECK(pipe(pipefd) == 0, "pipe");
	double t0 = now_s();
	pid_t child = fork();
	if (child == 0) {
		int sent = 0, refused = 0, other = 0;
		int c1 = tcp_connect(cport), c2 = tcp_connect(cport);
		static uint8_t msg[4096];
		uint32_t id = 1000;
		const int cmds[] = { CONTROL_SET_THRESHOLD, CONTROL_SET_FPS, CONTROL_RECORD_START, CONTROL_UPLOAD_CALIBRATION,
				     CONTROL_SNAPSHOT, CONTROL_STATUS };
		const char *bodies[] = { "{\"value\":7}", "{\"value\":1}", "{\"name\":\"x.rec\"}", "{}", NULL, NULL };
		while (now_s() - t0 < 2.0) {
			int i = sent % 6, c = sent % 2 ? c2 : c1;
			int n = control_encode(&wrong, msg, sizeof(msg), DOPPEL_MSG_CONTROL_REQUEST, 1, 0, (uint16_t)cmds[i], 0,
					       id++, bodies[i], bodies[i] ? (uint32_t)strlen(bodies[i]) : 0);
			int st = exchange(c, msg, (size_t)n, NULL, 0);
			sent++;
			if (st == CONTROL_E_AUTH)
				refused++;
			else
				other++;
		}
		char line[128];
		int len = snprintf(line, sizeof(line), "%d %d %d", sent, refused, other);
		if (write(pipefd[1], line, (size_t)len) != len)
			_exit(3);
		_exit(0);
	}
	close(pipefd[1]);
	drain(ufd, &during, 2.0);
	int cst;
	waitpid(child, &cst, 0);
	char res[128] = "";
	ssize_t rn = read(pipefd[0], res, sizeof(res) - 1);
	res[rn > 0 ? rn : 0] = '\0';
	close(pipefd[0]);
	int sent = 0, refused = 0, other = 0;
	sscanf(res, "%d %d %d", &sent, &refused, &other);
	/* The right key still works after the flood. */
	char body[4096] = "";
	int st = command(fd, &k, 1, CONTROL_STATUS, NULL, body, sizeof(body));
	drain(ufd, &after, 0.5);
	close(fd);
	CHECK_EQ(wait_exit(p, 8), 0, "daemon exit code");
	double rate = during.n > 1 ? (during.n - 1) / (during.t_last - during.t_first) : 0;
	char *log = file_of("flood_capd", "err");
	int rejected_lines = 0;
	for (const char *q = log; (q = strstr(q, "request rejected")); q++)
		rejected_lines++;
	printf("fault_test: flood: %d wrongly signed commands in 2 s (%.0f/s): %d refused as bad auth, %d otherwise; "
	       "marker frames meanwhile %d at %.1f Hz with %d gaps (before %d, after %d); %d rejection lines logged\n",
	       sent, sent / 2.0, refused, other, during.n, rate, during.gaps, before.n, after.n, rejected_lines);
	CHECK(sent >= 200, "flood size: %d commands", sent);
	CHECK(refused == sent && other == 0, "every bad-auth command refused: %d of %d", refused, sent);
	CHECK(during.n >= (int)(1.9 * fps), "streaming during the flood: %d frames in 2 s", during.n);
	CHECK(rate > fps * 0.97, "rate during the flood %.1f Hz (sim %d Hz)", rate, fps);
	CHECK_EQ(during.gaps + before.gaps + after.gaps, 0, "sequence gaps (lost frames)");
	CHECK(during.n && before.n && during.first == before.last + 1, "no frame lost as the flood began");
	CHECK_EQ(st, CONTROL_OK, "the right key works after the flood");
	CHECK(rejected_lines <= 60, "rejections are logged rate-limited: %d lines", rejected_lines);
	free(log);
	close(ufd);
}

int main(int argc, char **argv)
{
	if (argc < 5) {
		fprintf(stderr, "usage: %s MODE DOPPEL_CAPD DOPPEL_SOLVE DOPPEL_LOSSY_PROXY\n", argv[0]);
		return 2;
	}
	capd = argv[2];
	solve = argv[3];
	proxy = argv[4];
	if (getenv("DOPPEL_CAPD_TEST_FPS")) {
		fps = atoi(getenv("DOPPEL_CAPD_TEST_FPS"));
		if (fps < 10 || fps > 250)
			fps = 100;
	}
	snprintf(fps_set, sizeof(fps_set), "camera.fps=%d", fps);
	if (sodium_init() < 0) {
		fprintf(stderr, "fault_test: libsodium init failed\n");
		return 2;
	}
	signal(SIGPIPE, SIG_IGN);
	snprintf(tmp, sizeof(tmp), "/tmp/fault_test_%s_%ld", argv[1], (long)getpid());
	mkdir(tmp, 0700);
	const char *mode = argv[1];
	if (!strcmp(mode, "lossy"))
		mode_lossy();
	else if (!strcmp(mode, "restart"))
		mode_restart();
	else if (!strcmp(mode, "camera"))
		mode_camera();
	else if (!strcmp(mode, "disk")) {
		if (mode_disk() == 77)
			return 77;
	} else if (!strcmp(mode, "flood"))
		mode_flood();
	else {
		fprintf(stderr, "fault_test: unknown mode '%s'\n", mode);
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
