/* sync_sim.c - the simulated sync master: pulses at the frame rate from a
 * CLOCK_MONOTONIC timerfd with absolute expiry times, so pulses do not
 * drift. An event's time is the pulse's scheduled edge (what a GPIO edge
 * timestamp would be), plus optional Gaussian jitter. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "hal/registry.h"
#include "hal/sync.h"

struct sync_sim {
	struct sync_dev dev;
	struct sync_config cfg;
	int tfd;
	int running;
	uint64_t t_next_ns;  /* scheduled time of the next pulse */
	uint64_t period_ns;
	uint32_t next_id;
	uint64_t rng;
	struct sync_health health;
};

#define SIM(d) ((struct sync_sim *)(d))

static uint64_t now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static double gauss(uint64_t *s)
{
	/* xorshift64* pair -> Box-Muller */
	double u[2];
	for (int i = 0; i < 2; i++) {
		*s ^= *s >> 12;
		*s ^= *s << 25;
		*s ^= *s >> 27;
		u[i] = ((double)((*s * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
	}
	return sqrt(-2 * log(u[0])) * cos(6.283185307179586 * u[1]);
}

static int arm(struct sync_sim *s)
{
	struct itimerspec its = { 0 };
	its.it_value.tv_sec = (time_t)(s->t_next_ns / 1000000000u);
	its.it_value.tv_nsec = (long)(s->t_next_ns % 1000000000u);
	its.it_interval.tv_sec = (time_t)(s->period_ns / 1000000000u);
	its.it_interval.tv_nsec = (long)(s->period_ns % 1000000000u);
	return timerfd_settime(s->tfd, TFD_TIMER_ABSTIME, &its, NULL) ? -errno : 0;
}

static int sim_create(struct sync_dev **out, const struct sync_config *cfg, char *err, size_t errlen)
{
	struct sync_sim *s;
	if (cfg->role != SYNC_MASTER) {
		snprintf(err, errlen, "sync sim: only the master role is simulated (sync.role = master)");
		return -EINVAL;
	}
	if (cfg->fps < 1 || cfg->fps > 1000) {
		snprintf(err, errlen, "sync sim: %d fps is outside 1..1000", cfg->fps);
		return -EINVAL;
	}
	s = calloc(1, sizeof(*s));
	if (!s)
		return -ENOMEM;
	s->dev.ops = &sync_sim_ops;
	s->cfg = *cfg;
	s->rng = cfg->seed * 0x9E3779B97F4A7C15ull + 1;
	s->period_ns = 1000000000ull / (uint64_t)cfg->fps;
	s->tfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	if (s->tfd < 0) {
		int e = errno;
		snprintf(err, errlen, "sync sim: timerfd: %s", strerror(e));
		free(s);
		return -e;
	}
	*out = &s->dev;
	return 0;
}

static void sim_destroy(struct sync_dev *d)
{
	if (!d)
		return;
	close(SIM(d)->tfd);
	free(d);
}

static int sim_start(struct sync_dev *d)
{
	struct sync_sim *s = SIM(d);
	s->t_next_ns = now_ns() + s->period_ns;
	s->next_id = 0;
	s->running = 1;
	return arm(s);
}

static int sim_stop(struct sync_dev *d)
{
	struct sync_sim *s = SIM(d);
	struct itimerspec its = { 0 };
	s->running = 0;
	return timerfd_settime(s->tfd, 0, &its, NULL) ? -errno : 0;
}

static int sim_poll_fd(struct sync_dev *d)
{
	return SIM(d)->tfd;
}

static int sim_read(struct sync_dev *d, struct sync_event *ev, size_t cap)
{
	struct sync_sim *s = SIM(d);
	uint64_t t = now_ns();
	size_t n = 0;
	uint64_t exp;

	if (!s->running)
		return 0;
	/* Drain the timerfd; the pulses themselves follow from the schedule,
	 * so a late wake-up still reports every pulse at its edge time. */
	if (read(s->tfd, &exp, sizeof(exp)) < 0 && errno != EAGAIN)
		return -errno;
	while (n < cap && s->t_next_ns <= t) {
		double j = s->cfg.jitter_ns > 0 ? s->cfg.jitter_ns * gauss(&s->rng) : 0;
		ev[n].sync_id = s->next_id++;
		ev[n].t_ns = (uint64_t)((double)s->t_next_ns + j);
		s->health.pulses++;
		s->health.t_last_ns = ev[n].t_ns;
		s->t_next_ns += s->period_ns;
		n++;
	}
	return (int)n;
}

static int sim_set_fps(struct sync_dev *d, int fps)
{
	struct sync_sim *s = SIM(d);
	if (fps < 1 || fps > 1000)
		return -EINVAL;
	s->cfg.fps = fps;
	s->t_next_ns = s->t_next_ns - s->period_ns + 1000000000ull / (uint64_t)fps;
	s->period_ns = 1000000000ull / (uint64_t)fps;
	return s->running ? arm(s) : 0;
}

static int sim_health(struct sync_dev *d, struct sync_health *out)
{
	struct sync_sim *s = SIM(d);
	*out = s->health;
	out->period_ns = (double)s->period_ns;
	return 0;
}

const struct sync_ops sync_sim_ops = {
	.name = "sim",
	.description = "simulated sync master: timer pulses at the frame rate",
	.create = sim_create,
	.destroy = sim_destroy,
	.start = sim_start,
	.stop = sim_stop,
	.poll_fd = sim_poll_fd,
	.read = sim_read,
	.set_fps = sim_set_fps,
	.health = sim_health,
};
