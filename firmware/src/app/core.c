/* core.c - the daemon's pure core (see core.h). */
#include "app/core.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define RATE_WINDOW_NS 1000000000ull

struct rate {
	uint64_t t0;
	uint32_t n;
	float value;
};

struct core {
	struct core_params p;
	int ncams;
	struct camera cams[CAM_MAX_CAMERAS];
	struct markerset ms;
	struct assembler *as;
	struct pipeline *pl;
	struct pipeline_params pp;
	struct pipeline_result res;
	struct core_health health;
	uint64_t last_t_sync;
	int have_last;
	struct rate group_rate, cam_rate[CAM_MAX_CAMERAS];
	uint8_t last_status[CAM_MAX_CAMERAS];
	/* background masks: in use, and being learnt */
	struct blob_mask *mask[CAM_MAX_CAMERAS], *learn[CAM_MAX_CAMERAS];
	int learn_left;
	/* snapshot */
	int snap_wanted, snap_ready;
	uint32_t snap_frame;
	uint8_t *snap[CAM_MAX_CAMERAS];
};

const char *core_state_name(enum core_state s)
{
	switch (s) {
	case CORE_STARTING: return "starting";
	case CORE_STREAMING: return "streaming";
	case CORE_DEGRADED: return "degraded";
	case CORE_FAULT: return "fault";
	}
	return "unknown";
}

enum core_state core_health_step(struct core_health *h, int contributing, int ncams, int recover)
{
	if (contributing < 2) {
		h->state = CORE_FAULT;
		h->full_run = 0;
	} else if (contributing < ncams) {
		h->state = CORE_DEGRADED;
		h->full_run = 0;
	} else {
		h->full_run++;
		if (h->state == CORE_STARTING || h->full_run >= recover)
			h->state = CORE_STREAMING;
	}
	return h->state;
}

/* Counts an event (if hit) at group time t; the rate is updated once a
 * window of group time has passed, so a camera that stops reads 0. */
static void rate_tick(struct rate *r, uint64_t t, int hit)
{
	if (!r->t0) {
		r->t0 = t;
		return;
	}
	r->n += hit != 0;
	if (t - r->t0 >= RATE_WINDOW_NS) {
		r->value = (float)((double)r->n * 1e9 / (double)(t - r->t0));
		r->t0 = t;
		r->n = 0;
	}
}

static int make_pipeline(struct core *c)
{
	struct pipeline *pl;
	int rc = pipeline_create(&pl, c->cams, c->ncams, &c->ms, &c->pp);
	if (rc)
		return rc;
	for (int i = 0; i < c->ncams; i++)
		pipeline_set_mask(pl, i, c->mask[i]);
	pipeline_destroy(c->pl);
	c->pl = pl;
	return 0;
}

int core_create(struct core **out, const struct camera *cams, int ncams, const struct markerset *ms,
		const struct core_params *p)
{
	struct assembler_params ap = { 0 };
	struct core *c;
	int rc;

	if (ncams < 2 || ncams > CAM_MAX_CAMERAS || ncams > RECON_MAX_CAMERAS || ncams > DOPPEL_WIRE_MAX_CAMERAS)
		return -EINVAL;
	if (p->threshold < 1 || p->threshold > 254 || p->recover_groups < 1)
		return -EINVAL;
	c = calloc(1, sizeof(*c));
	if (!c)
		return -ENOMEM;
	c->p = *p;
	c->ncams = ncams;
	memcpy(c->cams, cams, sizeof(*cams) * (size_t)ncams);
	c->ms = *ms;
	pipeline_params_default(&c->pp);
	c->pp.blob.threshold = (uint8_t)p->threshold;
	ap.ncams = ncams;
	ap.deadline_ns = p->deadline_ns;
	for (int i = 0; i < ncams; i++) {
		ap.width[i] = cams[i].width;
		ap.height[i] = cams[i].height;
	}
	if ((rc = assembler_create(&c->as, &ap)) || (rc = make_pipeline(c))) {
		core_destroy(c);
		return rc;
	}
	*out = c;
	return 0;
}

void core_destroy(struct core *c)
{
	if (!c)
		return;
	assembler_destroy(c->as);
	pipeline_destroy(c->pl);
	for (int i = 0; i < CAM_MAX_CAMERAS; i++) {
		blob_mask_destroy(c->mask[i]);
		blob_mask_destroy(c->learn[i]);
		free(c->snap[i]);
	}
	free(c);
}

void core_sync(struct core *c, const struct sync_event *ev)
{
	assembler_sync(c->as, ev);
}

int core_frame(struct core *c, const struct cam_frame *f, uint64_t t_now)
{
	return assembler_frame(c->as, f, t_now);
}

void core_expire(struct core *c, uint64_t t_now)
{
	assembler_expire(c->as, t_now);
}

uint64_t core_next_deadline(const struct core *c)
{
	return assembler_next_deadline(c->as);
}

/* Pixel residual to millimetres at the point: mean depth / focal length
 * over the cameras that have it in front (as doppel-recon's JSONL). */
static double res_mm(const struct core *c, const double p[3], double px)
{
	double s = 0;
	int n = 0;
	for (int i = 0; i < c->ncams; i++) {
		double Xc[3];
		camera_to_cam(&c->cams[i], p, Xc);
		if (Xc[2] > 0) {
			s += Xc[2] / c->cams[i].K[0];
			n++;
		}
	}
	return n ? px * s / n * 1000.0 : 0.0;
}

static void learn_step(struct core *c, const struct assembler_group *g)
{
	for (int i = 0; i < c->ncams; i++)
		if (g->cams[i].status != DOPPEL_CAM_CONTRIBUTED || !g->cams[i].pixels)
			return; /* only groups where every camera sent an image */
	for (int i = 0; i < c->ncams; i++)
		blob_mask_learn(c->learn[i], g->cams[i].pixels, (size_t)c->cams[i].width,
				(uint8_t)c->p.threshold, 8);
	if (--c->learn_left > 0)
		return;
	for (int i = 0; i < c->ncams; i++) {
		blob_mask_finish(c->learn[i], 1);
		pipeline_set_mask(c->pl, i, c->learn[i]);
		blob_mask_destroy(c->mask[i]);
		c->mask[i] = c->learn[i];
		c->learn[i] = NULL;
	}
}

int core_next(struct core *c, struct doppel_marker_frame *out, struct core_times *times)
{
	const struct assembler_group *g = assembler_peek(c->as);
	struct pipeline_input in[CAM_MAX_CAMERAS];
	double dt, texp = 0;
	int contributing = 0;

	if (!g)
		return 0;
	memset(in, 0, sizeof(in));
	for (int i = 0; i < c->ncams; i++) {
		const struct assembler_cam *ac = &g->cams[i];
		if (ac->status != DOPPEL_CAM_CONTRIBUTED)
			continue;
		contributing++;
		texp += (double)ac->t_exposure_ns;
		if (ac->payload == CAM_PAYLOAD_IMAGE) {
			in[i].pixels = ac->pixels;
			in[i].stride = (size_t)c->cams[i].width;
		} else {
			in[i].stripes = ac->stripes;
			in[i].nstripes = ac->nstripes;
			if (!ac->nstripes)
				in[i].stripes = ac->stripes; /* present, nothing lit */
		}
	}
	if (c->learn_left > 0)
		learn_step(c, g);
	if (c->snap_wanted && !c->snap_ready) {
		int all = 1;
		for (int i = 0; i < c->ncams; i++)
			all &= g->cams[i].status == DOPPEL_CAM_CONTRIBUTED && g->cams[i].pixels != NULL;
		if (all) {
			for (int i = 0; i < c->ncams; i++)
				memcpy(c->snap[i], g->cams[i].pixels, (size_t)c->cams[i].width * (size_t)c->cams[i].height);
			c->snap_frame = g->sync_id;
			c->snap_ready = 1;
			c->snap_wanted = 0;
		}
	}
	dt = c->have_last && g->t_sync_ns > c->last_t_sync ? (double)(g->t_sync_ns - c->last_t_sync) * 1e-9 : 0.01;
	if (dt > 1.0)
		dt = 1.0;
	c->last_t_sync = g->t_sync_ns;
	c->have_last = 1;
	pipeline_process_input(c->pl, in, dt, &c->res);

	memset(out, 0, sizeof(*out));
	out->frame_number = g->sync_id;
	out->t_exposure_ns = contributing ? (uint64_t)(texp / contributing)
					  : g->t_sync_ns + (uint64_t)c->p.exposure_us * 500u;
	out->camera_count = (uint8_t)c->ncams;
	for (int i = 0; i < c->ncams; i++) {
		int nb = c->res.nblobs[i];
		out->camera_status[i] = g->cams[i].status;
		out->camera_blob_count[i] = (uint8_t)(nb < 0 ? 0 : nb > 255 ? 255 : nb);
		c->last_status[i] = g->cams[i].status;
		rate_tick(&c->cam_rate[i], g->t_sync_ns, g->cams[i].status == DOPPEL_CAM_CONTRIBUTED);
	}
	const struct track_frame *tf = &c->res.track;
	for (int i = 0; i < tf->nmarkers && out->marker_count < DOPPEL_WIRE_MAX_MARKERS; i++) {
		const struct track_marker *m = &tf->markers[i];
		struct doppel_marker *o = &out->markers[out->marker_count++];
		o->track_id = (uint16_t)m->track_id;
		o->label = m->label >= 0 ? m->wire_id : DOPPEL_WIRE_LABEL_NONE;
		o->flags = (uint8_t)(((m->flags & TRACK_PREDICTED) ? DOPPEL_MARKER_PREDICTED : 0) |
				     ((m->flags & TRACK_TWO_VIEW) ? DOPPEL_MARKER_TWO_VIEW : 0));
		for (int k = 0; k < 3; k++)
			o->position[k] = (float)m->p[k];
		o->residual_mm = (float)res_mm(c, m->p, m->rms_px);
		o->camera_count = m->ncams;
	}
	for (int i = 0; i < tf->nsegments && out->segment_count < DOPPEL_WIRE_MAX_SEGMENTS; i++) {
		const struct track_segment *s = &tf->segments[i];
		struct doppel_segment_pose *o = &out->segments[out->segment_count++];
		int size = s->cluster >= 0 && s->cluster < c->ms.nclusters ? c->ms.clusters[s->cluster].nmarkers : 3;
		o->label = (uint8_t)s->cluster;
		o->flags = (uint8_t)(s->nseen == 0 ? DOPPEL_SEGMENT_PREDICTED
				     : s->nseen < size ? DOPPEL_SEGMENT_PARTIAL : 0);
		o->error_mm = (float)s->err_mm;
		for (int k = 0; k < 3; k++)
			o->position[k] = (float)s->p[k];
		for (int k = 0; k < 4; k++)
			o->orientation[k] = (float)s->q[k];
	}
	core_health_step(&c->health, contributing, c->ncams, c->p.recover_groups);
	rate_tick(&c->group_rate, g->t_sync_ns, 1);
	if (times) {
		times->t_sync_ns = g->t_sync_ns;
		times->t_ready_ns = g->t_ready_ns;
	}
	assembler_release(c->as);
	return 1;
}

int core_set_threshold(struct core *c, int threshold)
{
	int rc = pipeline_set_threshold(c->pl, threshold);
	if (!rc) {
		c->p.threshold = threshold;
		c->pp.blob.threshold = (uint8_t)threshold;
	}
	return rc;
}

void core_set_deadline(struct core *c, uint64_t deadline_ns)
{
	c->p.deadline_ns = deadline_ns;
	assembler_set_deadline(c->as, deadline_ns);
}

int core_set_exposure(struct core *c, int exposure_us)
{
	if (exposure_us < 1 || exposure_us > 1000000)
		return -EINVAL;
	c->p.exposure_us = exposure_us;
	return 0;
}

int core_set_cameras(struct core *c, const struct camera *cams, int ncams)
{
	struct camera old[CAM_MAX_CAMERAS];
	int rc;
	if (ncams != c->ncams)
		return -EINVAL;
	for (int i = 0; i < ncams; i++)
		if (cams[i].width != c->cams[i].width || cams[i].height != c->cams[i].height)
			return -EINVAL;
	memcpy(old, c->cams, sizeof(old));
	memcpy(c->cams, cams, sizeof(*cams) * (size_t)ncams);
	if ((rc = make_pipeline(c)))
		memcpy(c->cams, old, sizeof(old));
	return rc;
}

int core_learn_mask(struct core *c, int n)
{
	if (n < 1 || n > 1000)
		return -EINVAL;
	for (int i = 0; i < c->ncams; i++) {
		blob_mask_destroy(c->learn[i]);
		c->learn[i] = NULL;
		if (blob_mask_create(&c->learn[i], c->cams[i].width, c->cams[i].height)) {
			for (int j = 0; j <= i; j++) {
				blob_mask_destroy(c->learn[j]);
				c->learn[j] = NULL;
			}
			return -ENOMEM;
		}
	}
	c->learn_left = n;
	return 0;
}

void core_status(const struct core *c, struct core_status *out)
{
	const struct assembler_stats *st = assembler_stats(c->as);
	memset(out, 0, sizeof(*out));
	out->state = c->health.state;
	out->groups = st->groups;
	out->partial = st->partial;
	out->fps = c->group_rate.value;
	out->ncams = c->ncams;
	out->learning_mask = c->learn_left;
	out->masked = c->mask[0] != NULL;
	for (int i = 0; i < c->ncams; i++) {
		out->cam[i].status = c->last_status[i];
		out->cam[i].fps = c->cam_rate[i].value;
		out->cam[i].dropped = st->cam[i].dropped;
		out->cam[i].late = st->cam[i].late;
		out->cam[i].frames = st->cam[i].frames;
		out->cam[i].latency_ns = st->cam[i].latency_ns_last;
	}
}

const struct camera *core_cameras(const struct core *c, int *ncams)
{
	*ncams = c->ncams;
	return c->cams;
}

int core_threshold(const struct core *c)
{
	return c->p.threshold;
}

int core_reset(struct core *c)
{
	struct assembler_params ap = { 0 };
	struct assembler *as;
	int rc;

	ap.ncams = c->ncams;
	ap.deadline_ns = c->p.deadline_ns;
	for (int i = 0; i < c->ncams; i++) {
		ap.width[i] = c->cams[i].width;
		ap.height[i] = c->cams[i].height;
	}
	if ((rc = assembler_create(&as, &ap)))
		return rc;
	if ((rc = make_pipeline(c))) {
		assembler_destroy(as);
		return rc;
	}
	assembler_destroy(c->as);
	c->as = as;
	c->have_last = 0;
	c->last_t_sync = 0;
	memset(&c->health, 0, sizeof(c->health));
	return 0;
}

int core_snapshot_request(struct core *c)
{
	for (int i = 0; i < c->ncams; i++)
		if (!c->snap[i] && !(c->snap[i] = malloc((size_t)c->cams[i].width * (size_t)c->cams[i].height)))
			return -ENOMEM;
	c->snap_wanted = 1;
	c->snap_ready = 0;
	return 0;
}

const uint8_t *core_snapshot(const struct core *c, int cam, uint32_t *frame)
{
	if (!c->snap_ready || cam < 0 || cam >= c->ncams)
		return NULL;
	if (frame)
		*frame = c->snap_frame;
	return c->snap[cam];
}

void core_snapshot_clear(struct core *c)
{
	c->snap_ready = 0;
	c->snap_wanted = 0;
}
