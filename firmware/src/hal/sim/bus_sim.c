/* bus_sim.c - socketpair twin of the booth CAN bus, with candump replay
 * (see bus_sim.h). */
#define _GNU_SOURCE
#include "hal/sim/bus_sim.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "hal/candump.h"

#define MSG_LEN 16

struct bus_sim {
	struct bus_dev dev;
	int fd, peer;
	struct bus_config cfg;
	/* replay */
	struct candump_record *rec;
	size_t nrec;
	pthread_t thread;
	int thread_running;
	int stop_pipe[2];
};

#define to_sim(d) ((struct bus_sim *)((char *)(d) - offsetof(struct bus_sim, dev)))

static uint64_t now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static int frame_ok(const struct bus_frame *f)
{
	if (f->dlc > 8 || (f->flags & BUS_FRAME_ERROR))
		return 0;
	return (f->flags & BUS_FRAME_EXTENDED) ? f->id <= 0x1fffffffu : f->id <= 0x7ffu;
}

static void pack(const struct bus_frame *f, uint8_t m[MSG_LEN])
{
	memset(m, 0, MSG_LEN);
	m[0] = (uint8_t)f->id;
	m[1] = (uint8_t)(f->id >> 8);
	m[2] = (uint8_t)(f->id >> 16);
	m[3] = (uint8_t)(f->id >> 24);
	m[4] = f->flags;
	m[5] = f->dlc;
	memcpy(m + 8, f->data, 8);
}

static int unpack(const uint8_t m[MSG_LEN], struct bus_frame *f)
{
	memset(f, 0, sizeof(*f));
	f->id = (uint32_t)m[0] | (uint32_t)m[1] << 8 | (uint32_t)m[2] << 16 | (uint32_t)m[3] << 24;
	f->flags = m[4];
	f->dlc = m[5];
	memcpy(f->data, m + 8, 8);
	return frame_ok(f) ? 0 : -EBADMSG;
}

static int send_msg(int fd, const struct bus_frame *f)
{
	uint8_t m[MSG_LEN];
	ssize_t n;

	if (!frame_ok(f))
		return -EINVAL;
	pack(f, m);
	n = send(fd, m, sizeof(m), MSG_DONTWAIT | MSG_NOSIGNAL);
	if (n < 0)
		return (errno == EWOULDBLOCK || errno == ENOBUFS) ? -EAGAIN : -errno;
	return n == MSG_LEN ? 0 : -EIO;
}

/* 1 with a frame, 0 on timeout, -errno; -EPIPE once the other end closed. */
static int recv_msg(int fd, struct bus_frame *f, int timeout_ms)
{
	uint8_t m[MSG_LEN + 1];
	struct pollfd p = {fd, POLLIN, 0};
	ssize_t n;
	int rc;

	rc = poll(&p, 1, timeout_ms);
	if (rc < 0)
		return -errno;
	if (rc == 0)
		return 0;
	n = recv(fd, m, sizeof(m), MSG_DONTWAIT);
	if (n < 0)
		return errno == EWOULDBLOCK ? 0 : -errno;
	if (n == 0)
		return -EPIPE;
	if (n != MSG_LEN)
		return -EBADMSG;
	rc = unpack(m, f);
	if (rc)
		return rc;
	f->t_ns = now_ns();
	return 1;
}

int bus_sim_peer_send(int peer_fd, const struct bus_frame *f)
{
	return send_msg(peer_fd, f);
}

int bus_sim_peer_receive(int peer_fd, struct bus_frame *f, int timeout_ms)
{
	return recv_msg(peer_fd, f, timeout_ms);
}

static int passes(const struct bus_config *c, const struct bus_frame *f)
{
	if (c->nfilters == 0)
		return 1;
	for (int i = 0; i < c->nfilters; i++)
		if ((f->id & c->filters[i].mask) == (c->filters[i].id & c->filters[i].mask))
			return 1;
	return 0;
}

/* Plays the log into the box at the log's pace; drains the box's frames. */
static void *replay_thread(void *arg)
{
	struct bus_sim *s = arg;
	uint64_t start = now_ns(), t_first = s->nrec ? s->rec[0].t_ns : 0;

	for (size_t i = 0; i < s->nrec; i++) {
		uint64_t due = start + (s->rec[i].t_ns - t_first);
		for (;;) {
			uint64_t now = now_ns();
			struct pollfd p[2] = {{s->peer, POLLIN, 0}, {s->stop_pipe[0], POLLIN, 0}};
			int wait_ms = now >= due ? 0 : (int)((due - now + 999999) / 1000000);
			if (poll(p, 2, wait_ms) < 0 && errno != EINTR)
				return NULL;
			if (p[1].revents)
				return NULL;
			if (p[0].revents & POLLIN) {
				uint8_t m[MSG_LEN];
				if (recv(s->peer, m, sizeof(m), MSG_DONTWAIT) == 0)
					return NULL;
			}
			if (now_ns() >= due)
				break;
		}
		/* The queue is deep (tens of frames); a box that stops reading
		 * loses frames, as on a real bus. */
		send_msg(s->peer, &s->rec[i].frame);
	}
	/* Log done: keep draining until stopped. */
	for (;;) {
		struct pollfd p[2] = {{s->peer, POLLIN, 0}, {s->stop_pipe[0], POLLIN, 0}};
		uint8_t m[MSG_LEN];
		if (poll(p, 2, -1) < 0 && errno != EINTR)
			return NULL;
		if (p[1].revents)
			return NULL;
		if ((p[0].revents & POLLIN) && recv(s->peer, m, sizeof(m), MSG_DONTWAIT) == 0)
			return NULL;
		if (p[0].revents & (POLLHUP | POLLERR))
			return NULL;
	}
}

static int load_log(struct bus_sim *s, const char *path, char *err, size_t errlen)
{
	struct candump_reader *r;
	size_t cap = 0;
	int rc = candump_reader_open(&r, path, err, errlen);

	if (rc)
		return rc;
	for (;;) {
		struct candump_record rec;
		rc = candump_reader_next(r, &rec, err, errlen);
		if (rc <= 0)
			break;
		if (s->nrec && rec.t_ns < s->rec[s->nrec - 1].t_ns) {
			snprintf(err, errlen, "%s: timestamps go backwards at record %zu", path,
				 s->nrec + 1);
			rc = -EINVAL;
			break;
		}
		if (s->nrec == BUS_SIM_REPLAY_MAX) {
			snprintf(err, errlen, "%s: more than %d records", path, BUS_SIM_REPLAY_MAX);
			rc = -EFBIG;
			break;
		}
		if (s->nrec == cap) {
			size_t ncap = cap ? cap * 2 : 256;
			struct candump_record *n = realloc(s->rec, ncap * sizeof(*n));
			if (!n) {
				rc = -ENOMEM;
				break;
			}
			s->rec = n;
			cap = ncap;
		}
		s->rec[s->nrec++] = rec;
	}
	candump_reader_close(r);
	return rc;
}

static void sim_close(struct bus_dev *dev)
{
	struct bus_sim *s = to_sim(dev);

	if (s->thread_running) {
		char c = 1;
		if (write(s->stop_pipe[1], &c, 1) != 1)
			pthread_cancel(s->thread);
		pthread_join(s->thread, NULL);
	}
	if (s->stop_pipe[0] >= 0) {
		close(s->stop_pipe[0]);
		close(s->stop_pipe[1]);
	}
	close(s->fd);
	close(s->peer);
	free(s->rec);
	free(s);
}

static int sim_open(struct bus_dev **out, const struct bus_config *cfg, char *err, size_t errlen)
{
	struct bus_sim *s = calloc(1, sizeof(*s));
	int sv[2], rc;

	if (!s)
		return -ENOMEM;
	s->stop_pipe[0] = s->stop_pipe[1] = -1;
	if (cfg->nfilters < 0 || cfg->nfilters > BUS_MAX_FILTERS) {
		snprintf(err, errlen, "bus sim: %d filters (0..%d)", cfg->nfilters, BUS_MAX_FILTERS);
		free(s);
		return -EINVAL;
	}
	s->cfg = *cfg;
	s->dev.ops = &bus_sim_ops;
	if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) < 0) {
		rc = -errno;
		snprintf(err, errlen, "bus sim: socketpair: %s", strerror(-rc));
		free(s);
		return rc;
	}
	s->fd = sv[0];
	s->peer = sv[1];
	if (strncmp(cfg->ifname, BUS_SIM_REPLAY_PREFIX, strlen(BUS_SIM_REPLAY_PREFIX)) == 0) {
		const char *path = cfg->ifname + strlen(BUS_SIM_REPLAY_PREFIX);
		rc = load_log(s, path, err, errlen);
		if (rc)
			goto err_close;
		if (pipe2(s->stop_pipe, O_CLOEXEC) < 0) {
			rc = -errno;
			goto err_close;
		}
		rc = -pthread_create(&s->thread, NULL, replay_thread, s);
		if (rc) {
			snprintf(err, errlen, "bus sim: replay thread: %s", strerror(-rc));
			goto err_close;
		}
		s->thread_running = 1;
	}
	*out = &s->dev;
	return 0;

err_close:
	sim_close(&s->dev);
	return rc;
}

static int sim_send(struct bus_dev *dev, const struct bus_frame *f)
{
	struct bus_sim *s = to_sim(dev);
	int rc = send_msg(s->fd, f);

	/* CAN_RAW loopback: our own frame comes back to our own socket. */
	if (rc == 0 && s->cfg.loopback && passes(&s->cfg, f))
		send_msg(s->peer, f);
	return rc;
}

static int sim_receive(struct bus_dev *dev, struct bus_frame *f, int timeout_ms)
{
	struct bus_sim *s = to_sim(dev);
	uint64_t deadline = timeout_ms > 0 ? now_ns() + (uint64_t)timeout_ms * 1000000ull : 0;

	for (;;) {
		int rc = recv_msg(s->fd, f, timeout_ms);
		if (rc <= 0)
			return rc == -EPIPE ? -ENETDOWN : rc;
		if (passes(&s->cfg, f))
			return 1;
		if (timeout_ms > 0) { /* a filtered frame does not extend the wait */
			uint64_t now = now_ns();
			if (now >= deadline)
				return 0;
			timeout_ms = (int)((deadline - now + 999999) / 1000000);
		}
	}
}

static int sim_poll_fd(struct bus_dev *dev)
{
	return to_sim(dev)->fd;
}

int bus_sim_peer_fd(struct bus_dev *dev)
{
	struct bus_sim *s;

	if (!dev || dev->ops != &bus_sim_ops)
		return -1;
	s = to_sim(dev);
	return s->thread_running ? -1 : s->peer;
}

const struct bus_ops bus_sim_ops = {
	.name = "sim",
	.description = "booth bus twin over a socketpair; ifname replay:FILE plays a candump log",
	.open = sim_open,
	.close = sim_close,
	.send = sim_send,
	.receive = sim_receive,
	.poll_fd = sim_poll_fd,
};
