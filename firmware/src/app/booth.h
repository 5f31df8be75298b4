/* booth.h - what the box tells the booth controller over the booth bus, and
 * the tracking state it reports: pure bookkeeping over the marker frames
 * the daemon sends (hal/booth_bus.h encodes the messages). */
#ifndef DOPPEL_APP_BOOTH_H
#define DOPPEL_APP_BOOTH_H

#include <stdint.h>

#include "app/core.h"
#include "doppel/wire.h"
#include "hal/booth_bus.h"

#ifdef __cplusplus
extern "C" {
#endif

#define BOOTH_LAT_SAMPLES 256

struct booth_link {
	uint8_t counter;
	int in_game;
	uint8_t game_mode;
	uint8_t tracking;         /* enum booth_tracking_state of the latest frame */
	uint8_t markers;          /* markers in the latest frame */
	uint64_t t_last_tracked;  /* latest frame with a cluster posed, 0 if none */
	/* the last second: partial groups and latencies */
	uint64_t t_lat[BOOTH_LAT_SAMPLES];
	float lat_ms[BOOTH_LAT_SAMPLES];
	uint8_t partial[BOOTH_LAT_SAMPLES];
	int next;
};

/* The tracking state of one frame, given when a cluster was last posed
 * (LOST for 2 s after tracking stops). Pure. */
uint8_t booth_tracking_of(const struct doppel_marker_frame *f, uint64_t t_ns, uint64_t t_last_tracked);

/* A marker frame was sent at t_ns, latency_ms after its sync edge. */
void booth_link_frame(struct booth_link *b, const struct doppel_marker_frame *f, uint64_t t_ns, double latency_ms);

/* The next heartbeat (the counter advances). */
void booth_link_heartbeat(struct booth_link *b, const struct core_status *cs, uint64_t uptime_ns,
			  struct booth_heartbeat *out);

/* The status over the last second before t_ns; fps_set is the configured
 * rate (a camera is ok at >= 90 % of it). */
void booth_link_status(const struct booth_link *b, const struct core_status *cs, int fps_set, uint64_t t_ns,
		       struct booth_status *out);

#ifdef __cplusplus
}
#endif
#endif
