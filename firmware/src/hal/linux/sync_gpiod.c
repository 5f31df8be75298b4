/* sync_gpiod.c - sync and strobe on GPIO lines with libgpiod 1.6
 * (sync_gpiod_ops, name "gpiod").
 *
 * Master: a thread (SCHED_FIFO at sync_config.realtime_priority when > 0)
 * sleeps to absolute CLOCK_MONOTONIC times with clock_nanosleep(TIMER_ABSTIME)
 * and drives the lines as hal/sync_sched.h schedules them: strobe-enable
 * high strobe_lead_us before each sync edge, the sync line high for 100 us,
 * strobe-enable low after exposure_us. Each event carries the time read
 * right after the sync line went high.
 *
 * Slave: a thread waits for rising edges on the sync line (line events)
 * and timestamps each with the kernel's event time; hal/sync_sched.h's
 * sync_edges gives ids (gaps skip ids) and drops glitches. Kernels since
 * 5.7 stamp line events with CLOCK_MONOTONIC; older ones use
 * CLOCK_REALTIME, which is detected and converted.
 *
 * Events reach the core through a ring of SYNC_GPIOD_RING events and an
 * eventfd (poll_fd). A full ring drops the oldest event (counted missed).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <gpiod.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include "hal/sync.h"
#include "hal/sync_sched.h"

#define SYNC_GPIOD_RING 256
#define SYNC_GPIOD_CONSUMER "doppel-capd"
#define HISTORY 128 /* event times kept for the measured period */

struct sync_gpiod {
	struct sync_dev dev;
	struct sync_config cfg;
	struct gpiod_chip *chip;
	struct gpiod_line *sync_line, *strobe_line;
	int efd;      /* eventfd: readable when the ring has events */
	int stop_efd; /* wakes the slave thread */
	pthread_t thread;
	int thread_running;
	atomic_int running;
	atomic_int pending_fps; /* master: new rate, 0 = none */
	pthread_mutex_t lock;   /* ring, health */
	struct sync_event ring[SYNC_GPIOD_RING];
	size_t head, count;
	uint64_t hist[HISTORY];
	size_t hist_n, hist_i;
	struct sync_health health;
	int thread_error; /* -errno the thread stopped with */
};

const struct sync_ops sync_gpiod_ops;

#define to_gpiod(d) ((struct sync_gpiod *)((char *)(d) - offsetof(struct sync_gpiod, dev)))

static uint64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static uint64_t ts_ns(const struct timespec *ts)
{
	return (uint64_t)ts->tv_sec * 1000000000ull + (uint64_t)ts->tv_nsec;
}

static void push_event(struct sync_gpiod *g, uint32_t id, uint64_t t, uint32_t missed)
{
	uint64_t one = 1;

	pthread_mutex_lock(&g->lock);
	if (g->count == SYNC_GPIOD_RING) { /* the core fell behind: drop the oldest */
		g->head = (g->head + 1) % SYNC_GPIOD_RING;
		g->count--;
		g->health.missed++;
	}
	g->ring[(g->head + g->count) % SYNC_GPIOD_RING] = (struct sync_event){id, t};
	g->count++;
	g->health.pulses++;
	g->health.missed += missed;
	g->health.t_last_ns = t;
	g->hist[g->hist_i] = t;
	g->hist_i = (g->hist_i + 1) % HISTORY;
	if (g->hist_n < HISTORY)
		g->hist_n++;
	pthread_mutex_unlock(&g->lock);
	if (write(g->efd, &one, sizeof(one)) < 0) {
		/* eventfd saturated (2^64 - 1 writes): the core is readable anyway */
	}
}

static int set_line(struct gpiod_line *line, int value)
{
	return gpiod_line_set_value(line, value) < 0 ? -errno : 0;
}

static void sleep_until(uint64_t t)
{
	struct timespec ts = {(time_t)(t / 1000000000ull), (long)(t % 1000000000ull)};
	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
		;
}

static void *master_thread(void *arg)
{
	struct sync_gpiod *g = arg;
	struct sync_sched sched;
	/* First pulse 20 ms from now: time for the cameras to arm. */
	int rc = sync_sched_init(&sched, mono_ns() + 20000000ull, g->cfg.fps, g->cfg.exposure_us,
				 g->cfg.strobe_lead_us);

	if (rc) {
		g->thread_error = rc;
		return NULL;
	}
	while (atomic_load(&g->running)) {
		struct sync_slot slot;
		uint32_t missed = 0;
		int fps = atomic_exchange(&g->pending_fps, 0);

		if (fps)
			sync_sched_set_fps(&sched, fps); /* checked by set_fps() */
		sync_sched_next(&sched, mono_ns(), g->strobe_line != NULL, &slot, &missed);
		for (int i = 0; i < slot.nactions; i++) {
			const struct sync_action *a = &slot.actions[i];
			struct gpiod_line *line =
				a->line == SYNC_LINE_SYNC ? g->sync_line : g->strobe_line;
			sleep_until(a->t_ns);
			rc = set_line(line, a->value);
			if (rc) {
				g->thread_error = rc;
				return NULL;
			}
			if (a->line == SYNC_LINE_SYNC && a->value == 1)
				push_event(g, slot.id, mono_ns(), missed);
		}
	}
	set_line(g->sync_line, 0);
	if (g->strobe_line)
		set_line(g->strobe_line, 0);
	return NULL;
}

static void *slave_thread(void *arg)
{
	struct sync_gpiod *g = arg;
	struct sync_edges edges;
	int lfd = gpiod_line_event_get_fd(g->sync_line);

	if (lfd < 0 || sync_edges_init(&edges, g->cfg.fps)) {
		g->thread_error = -EINVAL;
		return NULL;
	}
	while (atomic_load(&g->running)) {
		struct pollfd p[2] = {{lfd, POLLIN, 0}, {g->stop_efd, POLLIN, 0}};
		struct gpiod_line_event ev;
		uint64_t t, mono, real;
		struct timespec now_real;
		uint32_t id, missed_before = edges.missed;

		if (poll(p, 2, -1) < 0) {
			if (errno == EINTR)
				continue;
			g->thread_error = -errno;
			return NULL;
		}
		if (p[1].revents)
			break;
		if (!(p[0].revents & POLLIN))
			continue;
		if (gpiod_line_event_read(g->sync_line, &ev) < 0) {
			g->thread_error = -errno;
			return NULL;
		}
		if (ev.event_type != GPIOD_LINE_EVENT_RISING_EDGE)
			continue;
		t = ts_ns(&ev.ts);
		/* A pre-5.7 kernel stamps CLOCK_REALTIME: an event time far
		 * from the monotonic clock but near the wall clock. */
		mono = mono_ns();
		clock_gettime(CLOCK_REALTIME, &now_real);
		real = ts_ns(&now_real);
		if ((t > mono + 1000000000ull || t + 1000000000ull < mono) &&
		    t + 1000000000ull > real && t < real + 1000000000ull)
			t = t - real + mono;
		if (sync_edges_add(&edges, t, &id))
			push_event(g, id, t, edges.missed - missed_before);
	}
	return NULL;
}

static void gpiod_destroy(struct sync_dev *dev);

static int gpiod_create(struct sync_dev **out, const struct sync_config *cfg, char *err,
			size_t errlen)
{
	struct sync_gpiod *g;
	struct sync_sched check;
	int rc;

	if (cfg->role == SYNC_MASTER &&
	    sync_sched_init(&check, 0, cfg->fps, cfg->exposure_us, cfg->strobe_lead_us)) {
		snprintf(err, errlen,
			 "gpiod: fps %d, exposure %d us, strobe lead %d us: need fps %d..%d and "
			 "lead + exposure shorter than a frame",
			 cfg->fps, cfg->exposure_us, cfg->strobe_lead_us, SYNC_SCHED_FPS_MIN,
			 SYNC_SCHED_FPS_MAX);
		return -EINVAL;
	}
	if (cfg->fps < SYNC_SCHED_FPS_MIN || cfg->fps > SYNC_SCHED_FPS_MAX) {
		snprintf(err, errlen, "gpiod: fps %d outside %d..%d", cfg->fps, SYNC_SCHED_FPS_MIN,
			 SYNC_SCHED_FPS_MAX);
		return -EINVAL;
	}
	if (cfg->sync_line < 0 || (cfg->strobe_line >= 0 && cfg->strobe_line == cfg->sync_line)) {
		snprintf(err, errlen, "gpiod: sync line %d, strobe line %d: need a sync line >= 0 "
			 "and a different strobe line (or -1)", cfg->sync_line, cfg->strobe_line);
		return -EINVAL;
	}
	g = calloc(1, sizeof(*g));
	if (!g)
		return -ENOMEM;
	g->cfg = *cfg;
	g->dev.ops = &sync_gpiod_ops;
	g->efd = g->stop_efd = -1;
	pthread_mutex_init(&g->lock, NULL);
	g->chip = gpiod_chip_open_lookup(cfg->chip);
	if (!g->chip) {
		rc = errno ? -errno : -ENODEV;
		snprintf(err, errlen, "gpiod: chip %s: %s", cfg->chip, strerror(-rc));
		goto err_destroy;
	}
	g->sync_line = gpiod_chip_get_line(g->chip, (unsigned)cfg->sync_line);
	if (!g->sync_line) {
		rc = -errno;
		snprintf(err, errlen, "gpiod: %s has no line %d (%u lines)", cfg->chip,
			 cfg->sync_line, gpiod_chip_num_lines(g->chip));
		goto err_destroy;
	}
	rc = cfg->role == SYNC_MASTER
		     ? gpiod_line_request_output(g->sync_line, SYNC_GPIOD_CONSUMER, 0)
		     : gpiod_line_request_rising_edge_events(g->sync_line, SYNC_GPIOD_CONSUMER);
	if (rc < 0) {
		rc = -errno;
		snprintf(err, errlen, "gpiod: %s line %d (sync %s): %s%s", cfg->chip, cfg->sync_line,
			 cfg->role == SYNC_MASTER ? "output" : "input", strerror(-rc),
			 rc == -EBUSY ? " (used by another program)" : "");
		g->sync_line = NULL;
		goto err_destroy;
	}
	if (cfg->role == SYNC_MASTER && cfg->strobe_line >= 0) {
		g->strobe_line = gpiod_chip_get_line(g->chip, (unsigned)cfg->strobe_line);
		if (!g->strobe_line ||
		    gpiod_line_request_output(g->strobe_line, SYNC_GPIOD_CONSUMER, 0) < 0) {
			rc = -errno;
			snprintf(err, errlen, "gpiod: %s strobe line %d: %s", cfg->chip,
				 cfg->strobe_line, strerror(-rc));
			g->strobe_line = NULL;
			goto err_destroy;
		}
	}
	g->efd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	g->stop_efd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	if (g->efd < 0 || g->stop_efd < 0) {
		rc = -errno;
		snprintf(err, errlen, "gpiod: eventfd: %s", strerror(-rc));
		goto err_destroy;
	}
	*out = &g->dev;
	return 0;

err_destroy:
	gpiod_destroy(&g->dev);
	return rc;
}

static int gpiod_stop(struct sync_dev *dev)
{
	struct sync_gpiod *g = to_gpiod(dev);
	uint64_t one = 1;

	if (!g->thread_running)
		return 0;
	atomic_store(&g->running, 0);
	if (write(g->stop_efd, &one, sizeof(one)) < 0) {
		/* cannot fail on a fresh eventfd; the master exits within a period */
	}
	pthread_join(g->thread, NULL);
	g->thread_running = 0;
	return g->thread_error;
}

static void gpiod_destroy(struct sync_dev *dev)
{
	struct sync_gpiod *g = to_gpiod(dev);

	gpiod_stop(dev);
	if (g->strobe_line)
		gpiod_line_release(g->strobe_line);
	if (g->sync_line)
		gpiod_line_release(g->sync_line);
	if (g->chip)
		gpiod_chip_close(g->chip);
	if (g->efd >= 0)
		close(g->efd);
	if (g->stop_efd >= 0)
		close(g->stop_efd);
	pthread_mutex_destroy(&g->lock);
	free(g);
}

static int gpiod_start(struct sync_dev *dev)
{
	struct sync_gpiod *g = to_gpiod(dev);
	pthread_attr_t attr;
	struct sched_param sp = {.sched_priority = g->cfg.realtime_priority};
	uint64_t drain;
	int rc;

	if (g->thread_running)
		return -EBUSY;
	if (read(g->stop_efd, &drain, sizeof(drain)) < 0) {
		/* nothing to drain: EAGAIN */
	}
	g->thread_error = 0;
	atomic_store(&g->running, 1);
	pthread_attr_init(&attr);
	if (g->cfg.realtime_priority > 0) {
		pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
		pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
		pthread_attr_setschedparam(&attr, &sp);
	}
	rc = -pthread_create(&g->thread, &attr,
			     g->cfg.role == SYNC_MASTER ? master_thread : slave_thread, g);
	pthread_attr_destroy(&attr);
	if (rc) {
		atomic_store(&g->running, 0);
		/* EPERM: SCHED_FIFO needs CAP_SYS_NICE or LimitRTPRIO (the unit sets it) */
		return rc;
	}
	g->thread_running = 1;
	return 0;
}

static int gpiod_poll_fd(struct sync_dev *dev)
{
	return to_gpiod(dev)->efd;
}

static int gpiod_read(struct sync_dev *dev, struct sync_event *ev, size_t cap)
{
	struct sync_gpiod *g = to_gpiod(dev);
	uint64_t drain;
	size_t n = 0;

	if (read(g->efd, &drain, sizeof(drain)) < 0) {
		/* EAGAIN: no new events signalled; the ring may still hold some */
	}
	pthread_mutex_lock(&g->lock);
	while (n < cap && g->count) {
		ev[n++] = g->ring[g->head];
		g->head = (g->head + 1) % SYNC_GPIOD_RING;
		g->count--;
	}
	if (g->count) { /* more than cap: stay readable */
		uint64_t one = 1;
		if (write(g->efd, &one, sizeof(one)) < 0) {
			/* saturated: still readable */
		}
	}
	pthread_mutex_unlock(&g->lock);
	if (n == 0 && g->thread_error)
		return g->thread_error;
	return (int)n;
}

static int gpiod_set_fps(struct sync_dev *dev, int fps)
{
	struct sync_gpiod *g = to_gpiod(dev);
	struct sync_sched check;

	if (g->cfg.role != SYNC_MASTER)
		return -EOPNOTSUPP;
	if (sync_sched_init(&check, 0, fps, g->cfg.exposure_us, g->cfg.strobe_lead_us))
		return -EINVAL;
	g->cfg.fps = fps;
	atomic_store(&g->pending_fps, fps);
	return 0;
}

static int gpiod_health(struct sync_dev *dev, struct sync_health *out)
{
	struct sync_gpiod *g = to_gpiod(dev);

	pthread_mutex_lock(&g->lock);
	*out = g->health;
	out->period_ns = 0;
	if (g->hist_n >= 2) {
		/* Mean period over the events of the last second. */
		size_t newest = (g->hist_i + HISTORY - 1) % HISTORY, k = newest, n = 1;
		uint64_t t_new = g->hist[newest];
		while (n < g->hist_n) {
			size_t prev = (k + HISTORY - 1) % HISTORY;
			if (t_new - g->hist[prev] > 1000000000ull)
				break;
			k = prev;
			n++;
		}
		if (n >= 2)
			out->period_ns = (double)(t_new - g->hist[k]) / (double)(n - 1);
	}
	pthread_mutex_unlock(&g->lock);
	return 0;
}

const struct sync_ops sync_gpiod_ops = {
	.name = "gpiod",
	.description = "GPIO sync pulses (master) or edge timestamps (slave), strobe gating; libgpiod",
	.create = gpiod_create,
	.destroy = gpiod_destroy,
	.start = gpiod_start,
	.stop = gpiod_stop,
	.poll_fd = gpiod_poll_fd,
	.read = gpiod_read,
	.set_fps = gpiod_set_fps,
	.health = gpiod_health,
};
