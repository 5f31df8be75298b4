/* sync_sched.h - the arithmetic of sync and strobe timing, for the gpiod
 * sync backend (hal/linux/sync_gpiod.c) and its tests.
 *
 * Master: pulse k rises at t0 + k * 1e9 / fps nanoseconds, computed from k
 * each time (no accumulated rounding drift). Around each rising edge the
 * strobe-enable line is high from edge - strobe_lead to edge + exposure;
 * the sync line is high for pulse_width. A pulse whose first action is
 * already past when the thread gets to it is skipped and counted missed,
 * so a late thread never emits a burst of stale pulses.
 *
 * Slave: external edges get consecutive ids; a gap of about n periods
 * means n - 1 pulses were missed (their ids are skipped); an edge sooner
 * than half a period after the last one is a glitch and is dropped.
 *
 * Pure: no clock reads, no I/O. Times are CLOCK_MONOTONIC nanoseconds.
 */
#ifndef DOPPEL_HAL_SYNC_SCHED_H
#define DOPPEL_HAL_SYNC_SCHED_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SYNC_SCHED_FPS_MIN 1
#define SYNC_SCHED_FPS_MAX 1000

struct sync_sched {
	uint64_t t0_ns;        /* time of pulse k = 0 of the current rate */
	uint64_t k;            /* next pulse index at this rate */
	uint32_t next_id;      /* sync id of that pulse */
	int fps;
	uint64_t lead_ns, exposure_ns, pulse_ns;
};

/* The line changes of one pulse, in time order. */
enum sync_line_kind { SYNC_LINE_SYNC = 0, SYNC_LINE_STROBE = 1 };

struct sync_action {
	uint64_t t_ns;
	enum sync_line_kind line;
	int value; /* 1 = high */
};

struct sync_slot {
	uint32_t id;
	uint64_t edge_ns;               /* sync rising edge */
	struct sync_action actions[4];  /* strobe on, sync high, sync low, strobe off; sorted */
	int nactions;                   /* 4, or 2 without a strobe line */
};

/* Checks and stores the timing. exposure_us and strobe_lead_us must fit in
 * one period together (lead + exposure < period); the sync pulse is
 * 100 us wide (a quarter period above 2500 fps, outside the range). Returns 0 or -EINVAL. */
int sync_sched_init(struct sync_sched *s, uint64_t t0_ns, int fps, int exposure_us,
		    int strobe_lead_us);

/* Rising edge time of pulse k of the current rate. */
uint64_t sync_sched_edge(const struct sync_sched *s, uint64_t k);

/* The next pulse whose first action is not before now_ns; pulses skipped
 * to get there are added to *missed. with_strobe = 0 leaves out the strobe
 * actions. Advances the schedule. */
void sync_sched_next(struct sync_sched *s, uint64_t now_ns, int with_strobe,
		     struct sync_slot *out, uint32_t *missed);

/* Changes the rate from the next pulse on: the next pulse keeps its time
 * and id, later ones follow the new period. 0 or -EINVAL. */
int sync_sched_set_fps(struct sync_sched *s, int fps);

/* Slave side. */
struct sync_edges {
	uint64_t period_ns;   /* expected period */
	uint64_t last_ns;     /* last accepted edge, 0 before the first */
	uint32_t next_id;
	uint32_t missed, glitches;
};

/* 0 or -EINVAL (fps outside SYNC_SCHED_FPS_MIN..MAX). */
int sync_edges_init(struct sync_edges *e, int fps);

/* Classifies one edge at t_ns. Returns 1 and sets *id for a pulse (ids
 * skip the pulses a gap says were missed), 0 for a glitch (too soon after
 * the last edge, or earlier than it), never fails. */
int sync_edges_add(struct sync_edges *e, uint64_t t_ns, uint32_t *id);

#ifdef __cplusplus
}
#endif
#endif
