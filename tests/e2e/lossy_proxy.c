/* doppel-lossy-proxy - a UDP relay that damages the stream on purpose:
 * it drops, duplicates and reorders datagrams with given probabilities, and
 * logs what it did to each, so a test can compare the receiver's own loss,
 * duplicate and late counts with the truth.
 *
 * Each datagram gets one fate, drawn from a seeded generator:
 *   drop       with probability --loss
 *   duplicate  with probability --duplicate (sent twice, back to back)
 *   reorder    with probability --reorder (held back and sent after the
 *              next 1..--reorder-depth forwarded datagrams)
 *   forward    otherwise (always for the first --spare datagrams)
 * The log (--log FILE) has one line per datagram received:
 *   "SEQ TYPE FATE" (SEQ: the wire header's sequence, or -1 when the
 *   datagram has no valid header; TYPE: the wire message type number)
 * and the summary on stdout at the end is one line of key=value pairs
 * ("received=N dropped=N ..."), the marker frames' figures prefixed "mf_".
 * mf_lost_inside counts the dropped marker frames between the first and the
 * last forwarded one, which is what a receiver can count as lost.
 *
 * The proxy stops after --seconds, after --idle-ms without datagrams once
 * one has come, or on SIGTERM/SIGINT; a datagram still held back is sent
 * before it stops.
 */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <getopt.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "doppel/wire.h"

#define MAX_HELD 16

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
	(void)sig;
	stop = 1;
}

static const char *usage =
	"usage: doppel-lossy-proxy --listen A.B.C.D:PORT --to A.B.C.D:PORT [options]\n"
	"Relay UDP datagrams (doppel-capd -> doppel-solve --listen), dropping,\n"
	"duplicating and reordering them on purpose; log each datagram's fate.\n"
	"\n"
	"  --listen A.B.C.D:PORT  where to receive (PORT 0: any free port, printed\n"
	"                         as \"listening on PORT\" on stdout)\n"
	"  --to A.B.C.D:PORT      where to forward\n"
	"  --loss P               drop probability, 0..1 (default 0)\n"
	"  --duplicate P          duplicate probability, 0..1 (default 0)\n"
	"  --reorder P            reorder probability, 0..1 (default 0)\n"
	"  --reorder-depth N      a reordered datagram goes out after 1..N later\n"
	"                         ones (default 2; 1..16)\n"
	"  --seed N               random seed (default 1)\n"
	"  --spare N              forward the first N datagrams untouched (default 0;\n"
	"                         a receiver takes its first datagram as the start)\n"
	"  --log FILE             one line per datagram: SEQ TYPE FATE\n"
	"  --seconds S            stop after S seconds (default: never)\n"
	"  --idle-ms N            stop N ms after the last datagram (default 2000)\n"
	"  --help                 this text\n";

static int parse_endpoint(const char *s, struct sockaddr_in *out, int port_zero_ok)
{
	char host[64];
	const char *colon = strrchr(s, ':');
	char *end;
	long port;
	if (!colon || (size_t)(colon - s) >= sizeof(host))
		return -1;
	memcpy(host, s, (size_t)(colon - s));
	host[colon - s] = '\0';
	errno = 0;
	port = strtol(colon + 1, &end, 10);
	if (errno || *end || end == colon + 1 || port < (port_zero_ok ? 0 : 1) || port > 65535)
		return -1;
	memset(out, 0, sizeof(*out));
	out->sin_family = AF_INET;
	out->sin_port = htons((uint16_t)port);
	return inet_pton(AF_INET, host, &out->sin_addr) == 1 ? 0 : -1;
}

static int parse_prob(const char *s, double *out)
{
	char *end;
	errno = 0;
	*out = strtod(s, &end);
	return errno || *end || end == s || !(*out >= 0.0 && *out <= 1.0) ? -1 : 0;
}

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* xorshift64*: small, seeded, the same sequence on every machine. */
static uint64_t rng_state;
static double rng_uniform(void)
{
	rng_state ^= rng_state >> 12;
	rng_state ^= rng_state << 25;
	rng_state ^= rng_state >> 27;
	return (double)((rng_state * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

struct held {
	uint8_t data[65536];
	size_t len;
	int after; /* forwarded datagrams still to go before this one */
};

struct counts {
	unsigned long received, forwarded, dropped, duplicated, reordered, sent, bad;
	unsigned long mf_received, mf_dropped, mf_duplicated, mf_reordered;
	unsigned long mf_lost_inside;
};

int main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "listen", required_argument, NULL, 'l' }, { "to", required_argument, NULL, 't' },
		{ "loss", required_argument, NULL, 'p' },   { "duplicate", required_argument, NULL, 'd' },
		{ "reorder", required_argument, NULL, 'r' }, { "reorder-depth", required_argument, NULL, 'D' },
		{ "seed", required_argument, NULL, 's' },   { "log", required_argument, NULL, 'L' },
		{ "seconds", required_argument, NULL, 'S' }, { "idle-ms", required_argument, NULL, 'i' },
		{ "spare", required_argument, NULL, 'n' },  { "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 }
	};
	struct sockaddr_in listen_a, to_a;
	int have_listen = 0, have_to = 0, depth = 2, opt;
	long spare = 0;
	double loss = 0, dup = 0, reorder = 0, seconds = 0, idle_ms = 2000;
	unsigned long long seed = 1;
	const char *log_path = NULL;
	char *end;
	while ((opt = getopt_long(argc, argv, "", opts, NULL)) != -1) {
		switch (opt) {
		case 'l':
			if (parse_endpoint(optarg, &listen_a, 1)) {
				fprintf(stderr, "doppel-lossy-proxy: --listen: '%s': expected A.B.C.D:PORT\n", optarg);
				return 2;
			}
			have_listen = 1;
			break;
		case 't':
			if (parse_endpoint(optarg, &to_a, 0)) {
				fprintf(stderr, "doppel-lossy-proxy: --to: '%s': expected A.B.C.D:PORT (PORT 1..65535)\n", optarg);
				return 2;
			}
			have_to = 1;
			break;
		case 'p':
		case 'd':
		case 'r': {
			double *dst = opt == 'p' ? &loss : opt == 'd' ? &dup : &reorder;
			if (parse_prob(optarg, dst)) {
				fprintf(stderr, "doppel-lossy-proxy: --%s: '%s': expected a probability 0..1\n",
					opt == 'p' ? "loss" : opt == 'd' ? "duplicate" : "reorder", optarg);
				return 2;
			}
			break;
		}
		case 'D':
			depth = (int)strtol(optarg, &end, 10);
			if (*end || end == optarg || depth < 1 || depth > MAX_HELD) {
				fprintf(stderr, "doppel-lossy-proxy: --reorder-depth: '%s': expected 1..%d\n", optarg, MAX_HELD);
				return 2;
			}
			break;
		case 's':
			errno = 0;
			seed = strtoull(optarg, &end, 10);
			if (errno || *end || end == optarg) {
				fprintf(stderr, "doppel-lossy-proxy: --seed: '%s': expected a whole number\n", optarg);
				return 2;
			}
			break;
		case 'n':
			spare = strtol(optarg, &end, 10);
			if (*end || end == optarg || spare < 0 || spare > 1000000) {
				fprintf(stderr, "doppel-lossy-proxy: --spare: '%s': expected 0..1000000\n", optarg);
				return 2;
			}
			break;
		case 'L': log_path = optarg; break;
		case 'S':
		case 'i': {
			double *dst = opt == 'S' ? &seconds : &idle_ms;
			*dst = strtod(optarg, &end);
			if (*end || end == optarg || !(*dst > 0 && *dst < 1e7)) {
				fprintf(stderr, "doppel-lossy-proxy: --%s: '%s': expected a positive number\n",
					opt == 'S' ? "seconds" : "idle-ms", optarg);
				return 2;
			}
			break;
		}
		case 'h': fputs(usage, stdout); return 0;
		default: fputs(usage, stderr); return 2;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "doppel-lossy-proxy: unexpected argument '%s'\n", argv[optind]);
		return 2;
	}
	if (!have_listen || !have_to) {
		fprintf(stderr, "doppel-lossy-proxy: --listen and --to are required (--help)\n");
		return 2;
	}
	if (loss + dup + reorder > 1.0) {
		fprintf(stderr, "doppel-lossy-proxy: --loss + --duplicate + --reorder is %.3f, more than 1\n",
			loss + dup + reorder);
		return 2;
	}
	rng_state = seed * 0x9E3779B97F4A7C15ull + 1;
	FILE *log = NULL;
	if (log_path && !(log = fopen(log_path, "w"))) {
		fprintf(stderr, "doppel-lossy-proxy: --log: %s: %s\n", log_path, strerror(errno));
		return 2;
	}
	/* One socket: datagrams go out from the listening address, so the
	 * receiver sees one steady source (--allow 127.0.0.1 accepts it). */
	int in = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0), outfd = in;
	int big = 4 << 20;
	if (in < 0 || bind(in, (struct sockaddr *)&listen_a, sizeof(listen_a))) {
		fprintf(stderr, "doppel-lossy-proxy: --listen: bind: %s\n", strerror(errno));
		return 1;
	}
	setsockopt(in, SOL_SOCKET, SO_RCVBUF, &big, sizeof(big));
	struct sockaddr_in bound;
	socklen_t bl = sizeof(bound);
	getsockname(in, (struct sockaddr *)&bound, &bl);
	printf("listening on %u\n", ntohs(bound.sin_port));
	fflush(stdout);
	struct sigaction sa = { .sa_handler = on_signal };
	sigaction(SIGTERM, &sa, NULL);
	sigaction(SIGINT, &sa, NULL);

	static struct held held[MAX_HELD];
	static uint8_t buf[65536];
	int nheld = 0;
	struct counts c = { 0 };
	long long mf_first = -1, mf_last = -1; /* forwarded marker frames' sequence span */
	static long long mf_dropped_seq[1 << 16];
	size_t n_mf_dropped = 0;
	double t0 = now_s(), last = 0;
	int any = 0;

#define SEND(p, n)                                                                                  \
	do {                                                                                        \
		if (sendto(outfd, (p), (n), 0, (struct sockaddr *)&to_a, sizeof(to_a)) == (ssize_t)(n)) \
			c.sent++;                                                                   \
	} while (0)

	while (!stop) {
		double t = now_s();
		if (seconds > 0 && t - t0 >= seconds)
			break;
		if (any && (t - last) * 1000.0 >= idle_ms)
			break;
		struct pollfd p = { in, POLLIN, 0 };
		if (poll(&p, 1, 20) <= 0)
			continue;
		ssize_t n = recv(in, buf, sizeof(buf), 0);
		if (n < 0)
			continue;
		any = 1;
		last = now_s();
		c.received++;
		struct doppel_header h;
		long long seq = -1;
		int type = -1, mf = 0;
		if (!doppel_wire_peek(buf, (size_t)n, &h, NULL)) {
			seq = h.sequence;
			type = h.type;
			mf = type == DOPPEL_MSG_MARKER_FRAME;
		} else {
			c.bad++;
		}
		c.mf_received += (unsigned long)mf;
		double u = rng_uniform();
		const char *fate;
		if ((long)c.received <= spare)
			u = 1.0; /* spared: forwarded */
		if (u < loss) {
			fate = "drop";
			c.dropped++;
			if (mf) {
				c.mf_dropped++;
				if (n_mf_dropped < sizeof(mf_dropped_seq) / sizeof(mf_dropped_seq[0]))
					mf_dropped_seq[n_mf_dropped++] = seq;
			}
		} else if (u < loss + dup) {
			fate = "duplicate";
			c.duplicated++;
			c.mf_duplicated += (unsigned long)mf;
		} else if (u < loss + dup + reorder && nheld < MAX_HELD) {
			fate = "reorder";
			c.reordered++;
			c.mf_reordered += (unsigned long)mf;
		} else {
			fate = "forward";
		}
		if (log)
			fprintf(log, "%lld %d %s\n", seq, type, fate);
		if (!strcmp(fate, "drop"))
			continue;
		if (mf) {
			if (mf_first < 0)
				mf_first = seq;
			mf_last = seq;
		}
		if (!strcmp(fate, "reorder")) {
			memcpy(held[nheld].data, buf, (size_t)n);
			held[nheld].len = (size_t)n;
			held[nheld].after = 1 + (int)(rng_uniform() * depth);
			if (held[nheld].after > depth)
				held[nheld].after = depth;
			nheld++;
			continue;
		}
		SEND(buf, (size_t)n);
		c.forwarded++;
		if (!strcmp(fate, "duplicate"))
			SEND(buf, (size_t)n);
		/* Release what has waited long enough, oldest first. */
		for (int i = 0; i < nheld;) {
			if (--held[i].after > 0) {
				i++;
				continue;
			}
			SEND(held[i].data, held[i].len);
			c.forwarded++;
			memmove(&held[i], &held[i + 1], (size_t)(nheld - i - 1) * sizeof(held[0]));
			nheld--;
		}
	}
	for (int i = 0; i < nheld; i++) {
		SEND(held[i].data, held[i].len);
		c.forwarded++;
	}
	for (size_t i = 0; i < n_mf_dropped; i++)
		c.mf_lost_inside += mf_dropped_seq[i] > mf_first && mf_dropped_seq[i] < mf_last;
	if (log && fclose(log)) {
		fprintf(stderr, "doppel-lossy-proxy: --log: %s: write error\n", log_path);
		return 1;
	}
	printf("received=%lu forwarded=%lu dropped=%lu duplicated=%lu reordered=%lu sent=%lu bad=%lu "
	       "mf_received=%lu mf_dropped=%lu mf_duplicated=%lu mf_reordered=%lu mf_lost_inside=%lu "
	       "mf_first=%lld mf_last=%lld\n",
	       c.received, c.forwarded, c.dropped, c.duplicated, c.reordered, c.sent, c.bad, c.mf_received,
	       c.mf_dropped, c.mf_duplicated, c.mf_reordered, c.mf_lost_inside, mf_first, mf_last);
	return 0;
}
