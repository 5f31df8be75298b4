/* sync.h - sync and strobe backends (sim, gpiod), chosen by name through
 * hal/registry.h.
 *
 * A master generates the sync pulses at the frame rate (and gates the
 * strobe-enable line around each exposure); a slave timestamps the edges of
 * an external sync signal. Either way the core sees the same thing: one
 * struct sync_event per pulse, read from the main loop when poll_fd() is
 * readable. Sync ids count up by one per pulse from 0 at start(); a gap in
 * the ids means pulses were missed (and is counted in sync_health.missed).
 *
 * A backend embeds struct sync_dev as its first member (linuxptp style).
 * Functions return 0 (or a count) or -errno. Times are CLOCK_MONOTONIC ns.
 */
#ifndef DOPPEL_HAL_SYNC_H
#define DOPPEL_HAL_SYNC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SYNC_OPTION_MAX 128

struct sync_event {
	uint32_t sync_id; /* pulse number since start() */
	uint64_t t_ns;    /* edge time, CLOCK_MONOTONIC */
};

enum sync_role {
	SYNC_MASTER = 0, /* we generate the pulses */
	SYNC_SLAVE = 1,  /* we timestamp external edges */
};

struct sync_config {
	enum sync_role role;
	int fps;                      /* pulse rate, Hz (master; expected rate, slave) */
	int exposure_us;              /* strobe-enable window around each exposure */
	int strobe_lead_us;           /* strobe on this long before the sync edge */
	int realtime_priority;        /* SCHED_FIFO priority of the pulse thread; 0 = none */
	char chip[SYNC_OPTION_MAX];   /* gpiod: "gpiochip0" or a path */
	int sync_line;                /* gpiod: sync output (master) or input (slave) line */
	int strobe_line;              /* gpiod: strobe-enable output line; -1 = none */
	double jitter_ns;             /* sim: RMS jitter added to the edge times */
	uint64_t seed;                /* sim: jitter seed */
};

struct sync_health {
	uint32_t pulses;     /* events delivered */
	uint32_t missed;     /* ids skipped (slave) or pulses emitted late (master) */
	uint64_t t_last_ns;  /* time of the latest event, 0 if none */
	double period_ns;    /* measured mean period over the last second */
};

struct sync_ops;

struct sync_dev {
	const struct sync_ops *ops;
};

struct sync_ops {
	const char *name;        /* "sim", "gpiod" */
	const char *description; /* one line for --help */
	/* On failure *out is untouched and err holds a one-line reason. */
	int (*create)(struct sync_dev **out, const struct sync_config *cfg, char *err, size_t errlen);
	void (*destroy)(struct sync_dev *dev);
	int (*start)(struct sync_dev *dev);
	int (*stop)(struct sync_dev *dev);
	/* Readable when read() has events. Never -1. */
	int (*poll_fd)(struct sync_dev *dev);
	/* Moves up to cap pending events into ev, oldest first; 0 if none
	 * (never blocks). */
	int (*read)(struct sync_dev *dev, struct sync_event *ev, size_t cap);
	/* Master: changes the pulse rate from the next pulse on. Slave:
	 * -EOPNOTSUPP. */
	int (*set_fps)(struct sync_dev *dev, int fps);
	int (*health)(struct sync_dev *dev, struct sync_health *out);
};

/* Defaults: master, 100 fps, 2000 us exposure, 100 us strobe lead, no
 * real-time priority, gpiochip0 line 0 sync, no strobe, no jitter, seed 1. */
void sync_config_default(struct sync_config *cfg);

#ifdef __cplusplus
}
#endif
#endif
