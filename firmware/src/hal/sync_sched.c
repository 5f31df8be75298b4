/* sync_sched.c - sync pulse schedule and slave edge classification (see
 * sync_sched.h). */
#include "hal/sync_sched.h"

#include <errno.h>
#include <string.h>

#define NS_PER_S 1000000000ull
#define PULSE_MAX_NS 100000ull

static int check_timing(int fps, int exposure_us, int strobe_lead_us)
{
	uint64_t period;

	if (fps < SYNC_SCHED_FPS_MIN || fps > SYNC_SCHED_FPS_MAX || exposure_us <= 0 ||
	    strobe_lead_us < 0)
		return -EINVAL;
	period = NS_PER_S / (uint64_t)fps;
	if ((uint64_t)exposure_us * 1000 + (uint64_t)strobe_lead_us * 1000 >= period)
		return -EINVAL;
	return 0;
}

static void set_rate(struct sync_sched *s, int fps)
{
	uint64_t period = NS_PER_S / (uint64_t)fps;
	s->fps = fps;
	s->pulse_ns = period / 4 < PULSE_MAX_NS ? period / 4 : PULSE_MAX_NS;
}

int sync_sched_init(struct sync_sched *s, uint64_t t0_ns, int fps, int exposure_us,
		    int strobe_lead_us)
{
	if (check_timing(fps, exposure_us, strobe_lead_us))
		return -EINVAL;
	memset(s, 0, sizeof(*s));
	s->t0_ns = t0_ns;
	s->lead_ns = (uint64_t)strobe_lead_us * 1000;
	s->exposure_ns = (uint64_t)exposure_us * 1000;
	set_rate(s, fps);
	return 0;
}

uint64_t sync_sched_edge(const struct sync_sched *s, uint64_t k)
{
	/* k * 1e9 / fps in two parts, so that k * 1e9 cannot overflow. */
	uint64_t whole = k / (uint64_t)s->fps, rest = k % (uint64_t)s->fps;
	return s->t0_ns + whole * NS_PER_S + rest * NS_PER_S / (uint64_t)s->fps;
}

static void sort_actions(struct sync_action *a, int n)
{
	for (int i = 1; i < n; i++) /* insertion sort, stable: 4 items */
		for (int j = i; j > 0 && a[j].t_ns < a[j - 1].t_ns; j--) {
			struct sync_action t = a[j];
			a[j] = a[j - 1];
			a[j - 1] = t;
		}
}

void sync_sched_next(struct sync_sched *s, uint64_t now_ns, int with_strobe,
		     struct sync_slot *out, uint32_t *missed)
{
	for (;;) {
		uint64_t edge = sync_sched_edge(s, s->k);
		/* edge - lead cannot underflow in practice (t0 is a monotonic
		 * time in the future), but keep it at 0 if it would. */
		uint64_t first = with_strobe ? (edge > s->lead_ns ? edge - s->lead_ns : 0) : edge;

		if (first < now_ns) {
			s->k++;
			s->next_id++;
			if (missed)
				(*missed)++;
			continue;
		}
		memset(out, 0, sizeof(*out));
		out->id = s->next_id;
		out->edge_ns = edge;
		out->actions[0] = (struct sync_action){edge, SYNC_LINE_SYNC, 1};
		out->actions[1] = (struct sync_action){edge + s->pulse_ns, SYNC_LINE_SYNC, 0};
		out->nactions = 2;
		if (with_strobe) {
			out->actions[2] = (struct sync_action){first, SYNC_LINE_STROBE, 1};
			out->actions[3] =
				(struct sync_action){edge + s->exposure_ns, SYNC_LINE_STROBE, 0};
			out->nactions = 4;
		}
		sort_actions(out->actions, out->nactions);
		s->k++;
		s->next_id++;
		return;
	}
}

int sync_sched_set_fps(struct sync_sched *s, int fps)
{
	uint64_t next_edge;

	if (check_timing(fps, (int)(s->exposure_ns / 1000), (int)(s->lead_ns / 1000)))
		return -EINVAL;
	next_edge = sync_sched_edge(s, s->k);
	s->t0_ns = next_edge;
	s->k = 0;
	set_rate(s, fps);
	return 0;
}

int sync_edges_init(struct sync_edges *e, int fps)
{
	if (fps < SYNC_SCHED_FPS_MIN || fps > SYNC_SCHED_FPS_MAX)
		return -EINVAL;
	memset(e, 0, sizeof(*e));
	e->period_ns = NS_PER_S / (uint64_t)fps;
	return 0;
}

int sync_edges_add(struct sync_edges *e, uint64_t t_ns, uint32_t *id)
{
	if (e->last_ns) {
		uint64_t gap;
		uint64_t periods;

		if (t_ns <= e->last_ns || t_ns - e->last_ns < e->period_ns / 2) {
			e->glitches++;
			return 0;
		}
		gap = t_ns - e->last_ns;
		/* Nearest whole number of periods: 1 is the normal case. */
		periods = (gap + e->period_ns / 2) / e->period_ns;
		if (periods > 1) {
			uint64_t skip = periods - 1;
			if (skip > UINT32_MAX - e->missed)
				skip = UINT32_MAX - e->missed;
			e->missed += (uint32_t)skip;
			e->next_id += (uint32_t)(periods - 1);
		}
	}
	e->last_ns = t_ns;
	*id = e->next_id++;
	return 1;
}
