/* booth.c - booth-bus bookkeeping (see booth.h). */
#include "app/booth.h"

#include <stdlib.h>
#include <string.h>

#define LOST_NS 2000000000ull
#define SECOND_NS 1000000000ull

uint8_t booth_tracking_of(const struct doppel_marker_frame *f, uint64_t t_ns, uint64_t t_last_tracked)
{
	int posed = 0, seen = 0;
	for (int i = 0; i < f->segment_count; i++) {
		if (!(f->segments[i].flags & DOPPEL_SEGMENT_PREDICTED))
			posed++;
		if (!f->segments[i].flags)
			seen++;
	}
	if (posed == 0) {
		if (t_last_tracked && t_ns - t_last_tracked < LOST_NS)
			return BOOTH_TRACK_LOST;
		return f->marker_count ? BOOTH_TRACK_SEARCHING : BOOTH_TRACK_NO_PLAYER;
	}
	return seen >= 3 ? BOOTH_TRACK_TRACKING : BOOTH_TRACK_PARTIAL;
}

void booth_link_frame(struct booth_link *b, const struct doppel_marker_frame *f, uint64_t t_ns, double latency_ms)
{
	int partial = 0;
	b->tracking = booth_tracking_of(f, t_ns, b->t_last_tracked);
	if (b->tracking == BOOTH_TRACK_TRACKING || b->tracking == BOOTH_TRACK_PARTIAL)
		b->t_last_tracked = t_ns;
	b->markers = f->marker_count;
	for (int i = 0; i < f->camera_count; i++)
		partial |= f->camera_status[i] != DOPPEL_CAM_CONTRIBUTED;
	b->t_lat[b->next] = t_ns;
	b->lat_ms[b->next] = (float)latency_ms;
	b->partial[b->next] = (uint8_t)partial;
	b->next = (b->next + 1) % BOOTH_LAT_SAMPLES;
}

void booth_link_heartbeat(struct booth_link *b, const struct core_status *cs, uint64_t uptime_ns,
			  struct booth_heartbeat *out)
{
	memset(out, 0, sizeof(*out));
	out->counter = b->counter++;
	out->state = cs->state == CORE_STARTING ? BOOTH_BOX_STARTING
		     : cs->state == CORE_FAULT  ? BOOTH_BOX_FAULT
		     : b->in_game               ? BOOTH_BOX_IN_GAME
						: BOOTH_BOX_READY;
	out->uptime_s = (uint32_t)(uptime_ns / SECOND_NS);
	out->proto_version = BOOTH_BUS_PROTO_VERSION;
}

static int cmp_float(const void *a, const void *b)
{
	float x = *(const float *)a, y = *(const float *)b;
	return (x > y) - (x < y);
}

void booth_link_status(const struct booth_link *b, const struct core_status *cs, int fps_set, uint64_t t_ns,
		       struct booth_status *out)
{
	float lat[BOOTH_LAT_SAMPLES];
	int n = 0, drops = 0;
	memset(out, 0, sizeof(*out));
	for (int i = 0; i < BOOTH_LAT_SAMPLES; i++)
		if (b->t_lat[i] && b->t_lat[i] <= t_ns && t_ns - b->t_lat[i] < SECOND_NS) {
			lat[n++] = b->lat_ms[i];
			drops += b->partial[i];
		}
	out->fps = n;
	if (out->fps > 655.35)
		out->fps = 655.35;
	out->cameras_total = (uint8_t)(cs->ncams > 8 ? 8 : cs->ncams);
	for (int i = 0; i < out->cameras_total; i++)
		if (cs->cam[i].fps >= 0.9f * (float)fps_set)
			out->cameras_ok |= (uint8_t)(1u << i);
	out->tracking = b->tracking;
	out->player_present = b->tracking != BOOTH_TRACK_NO_PLAYER;
	out->markers = b->markers;
	out->drops = (uint8_t)(drops > 255 ? 255 : drops);
	if (n) {
		qsort(lat, (size_t)n, sizeof(float), cmp_float);
		int k = (int)(0.99 * n);
		if (k >= n)
			k = n - 1;
		/* The wire carries 0.01 ms steps. */
		double v = (double)(long)(lat[k] * 100.0f + 0.5f) / 100.0;
		out->latency_p99_ms = v > 655.35 ? 655.35 : v;
	}
}
