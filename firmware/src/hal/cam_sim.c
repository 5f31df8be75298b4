/* cam_sim.c - the simulated cameras: the scripted booth performer rendered
 * by src/sim for the three-camera rig (the embedded default, no hardware).
 *
 * A real camera exposes and reads out on its own hardware; here a producer
 * thread renders the frames of the next pulses ahead of time. A pulse's
 * frames become available when its exposure ends (sync edge + exposure;
 * mid-exposure is edge + exposure / 2), as from a camera with an instant
 * readout. A frame whose render is not done by then is delivered when it is
 * done (late, as a slow camera would be).
 *
 * Injected faults (cam_config.faults, for the fault tests):
 *   stop:CAM:START_S:LEN_S           camera CAM sends nothing (unplugged)
 *   late:CAM:START_S:LEN_S:DELAY_MS  camera CAM's frames come DELAY_MS late
 * Times are performer (sim) time from the first pulse.
 */
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "hal/cam_sim.h"
#include "hal/registry.h"
#include "sim/sim.h"
#include "sim/sim_booth.h"
#include "vision/markerset.h"

#define DEPTH 8           /* pulses rendered ahead (and late ones held) */
#define MAX_FAULTS 8
#define MAX_STRIPES 8192

enum slot_state { SLOT_FREE = 0, SLOT_RENDERING, SLOT_READY };

struct slot {
	enum slot_state state;
	uint32_t id;
	double t_sim;
	uint64_t ready_ns; /* when its render was done */
	uint8_t *img[BOOTH_CAMERAS];
	struct blob_stripe *st[BOOTH_CAMERAS];
	size_t nst[BOOTH_CAMERAS];
	/* trigger state */
	int triggered;
	uint64_t t_sync_ns;
	uint64_t due_ns[BOOTH_CAMERAS];
	uint32_t pending; /* cameras still to deliver */
};

struct fault {
	int kind; /* 0 stop, 1 late */
	int cam;
	double start, len;
	uint64_t delay_ns;
};

struct cam_sim {
	struct cam_dev dev;
	struct cam_config cfg;
	struct sim_booth *booth;
	int script;
	int tfd;
	pthread_t thread;
	int thread_up;
	pthread_mutex_t mu;
	pthread_cond_t cv;
	int quit, running;
	struct slot slot[DEPTH];
	uint32_t next_render;  /* id the producer renders next */
	uint32_t newest_trig;  /* newest triggered id */
	int have_trig;
	double fps;
	int nfaults;
	struct fault faults[MAX_FAULTS];
	int threshold, test_pattern;
	enum cam_payload payload;
	struct cam_health health[BOOTH_CAMERAS];
};

#define SIM(d) ((struct cam_sim *)(d))

static uint64_t now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

int cam_sim_parse_faults(const char *text, int ncams, struct cam_sim_fault *out, int cap, char *err,
			 size_t errlen)
{
	int n = 0;
	const char *p = text;
	while (p && *p) {
		char kind[8];
		int cam, used = 0;
		double start, len, delay = 0;
		const char *end = strchr(p, ';');
		size_t l = end ? (size_t)(end - p) : strlen(p);
		char item[96];
		if (l >= sizeof(item)) {
			snprintf(err, errlen, "camera.faults: item '%.20s...' is too long", p);
			return -EINVAL;
		}
		memcpy(item, p, l);
		item[l] = '\0';
		if (n == cap) {
			snprintf(err, errlen, "camera.faults: more than %d faults", cap);
			return -EINVAL;
		}
		if (sscanf(item, "%7[a-z]:%d:%lf:%lf%n", kind, &cam, &start, &len, &used) != 4)
			goto bad;
		if (!strcmp(kind, "late")) {
			int u2 = 0;
			if (sscanf(item + used, ":%lf%n", &delay, &u2) != 1)
				goto bad;
			used += u2;
			out[n].kind = CAM_SIM_FAULT_LATE;
		} else if (!strcmp(kind, "stop")) {
			out[n].kind = CAM_SIM_FAULT_STOP;
		} else {
			goto bad;
		}
		if (item[used] || cam < 0 || cam >= ncams || !(start >= 0) || !(len > 0) || len > 3600 ||
		    !(delay >= 0) || delay > 50)
			goto bad;
		out[n].cam = cam;
		out[n].start_s = start;
		out[n].len_s = len;
		out[n].delay_ms = delay;
		n++;
		p = end ? end + 1 : NULL;
		continue;
	bad:
		snprintf(err, errlen,
			 "camera.faults: '%s' is not stop:CAM:START_S:LEN_S or late:CAM:START_S:LEN_S:DELAY_MS "
			 "(CAM 0..%d, LEN 0..3600 s, DELAY 0..50 ms)", item, ncams - 1);
		return -EINVAL;
	}
	return n;
}

/* The fault state of camera c at sim time t: 0 normal, -1 stopped, or the
 * delay in ns (> 0). */
static int64_t fault_at(const struct cam_sim *s, int c, double t)
{
	int64_t r = 0;
	for (int i = 0; i < s->nfaults; i++) {
		const struct fault *f = &s->faults[i];
		if (f->cam != c || t < f->start || t >= f->start + f->len)
			continue;
		if (f->kind == 0)
			return -1;
		r = (int64_t)f->delay_ns;
	}
	return r;
}

static void render_slot(struct cam_sim *s, struct slot *sl)
{
	struct performer_frame truth;
	uint8_t *frames[BOOTH_CAMERAS];
	for (int c = 0; c < BOOTH_CAMERAS; c++)
		frames[c] = sl->img[c];
	if (sim_booth_render_script(s->booth, s->script, s->cfg.cadence_hz, sl->t_sim, frames, &truth, NULL))
		for (int c = 0; c < BOOTH_CAMERAS; c++)
			memset(sl->img[c], 0, BOOTH_WIDTH * BOOTH_HEIGHT);
	if (s->test_pattern)
		for (int c = 0; c < BOOTH_CAMERAS; c++)
			for (int y = 0; y < BOOTH_HEIGHT; y++)
				for (int x = 0; x < BOOTH_WIDTH; x++)
					sl->img[c][y * BOOTH_WIDTH + x] = (uint8_t)((x / 40 + y / 40) % 2 ? 200 : 20);
	for (int c = 0; c < BOOTH_CAMERAS; c++) {
		sl->nst[c] = 0;
		if (s->payload == CAM_PAYLOAD_STRIPES) {
			int n = sim_stripes(sl->img[c], BOOTH_WIDTH, BOOTH_HEIGHT, BOOTH_WIDTH, (uint8_t)s->threshold,
					    sl->st[c], MAX_STRIPES);
			sl->nst[c] = n > 0 ? (size_t)n : 0;
		}
	}
}

static void arm_at(struct cam_sim *s, uint64_t t)
{
	struct itimerspec its = { 0 };
	if (t == 0)
		t = 1; /* 0 would disarm; 1 ns is in the past: fire now */
	its.it_value.tv_sec = (time_t)(t / 1000000000u);
	its.it_value.tv_nsec = (long)(t % 1000000000u);
	timerfd_settime(s->tfd, TFD_TIMER_ABSTIME, &its, NULL);
}

/* Earliest due time of a triggered, rendered slot; UINT64_MAX if none. */
static uint64_t next_due(const struct cam_sim *s)
{
	uint64_t d = UINT64_MAX;
	for (int i = 0; i < DEPTH; i++) {
		const struct slot *sl = &s->slot[i];
		if (sl->state != SLOT_READY || !sl->triggered)
			continue;
		for (int c = 0; c < BOOTH_CAMERAS; c++)
			if ((sl->pending & (1u << c)) && sl->due_ns[c] < d)
				d = sl->due_ns[c];
	}
	return d;
}

static void *producer(void *arg)
{
	struct cam_sim *s = arg;
	pthread_mutex_lock(&s->mu);
	while (!s->quit) {
		uint32_t id = s->next_render;
		struct slot *sl = &s->slot[id % DEPTH];
		/* Render at most DEPTH-1 pulses beyond the newest trigger, into a
		 * free slot. */
		int ahead_ok = !s->have_trig ? id < DEPTH - 1 : (int32_t)(id - s->newest_trig) < DEPTH - 1;
		if (!s->running || !ahead_ok || sl->state != SLOT_FREE) {
			pthread_cond_wait(&s->cv, &s->mu);
			continue;
		}
		sl->state = SLOT_RENDERING;
		sl->id = id;
		sl->triggered = 0;
		sl->t_sim = (double)id / s->fps;
		s->next_render = id + 1;
		pthread_mutex_unlock(&s->mu);
		render_slot(s, sl);
		pthread_mutex_lock(&s->mu);
		sl->state = SLOT_READY;
		sl->ready_ns = now_ns();
		pthread_cond_broadcast(&s->cv);
		if (sl->triggered)
			arm_at(s, 1); /* its pulse already came: deliver now */
	}
	pthread_mutex_unlock(&s->mu);
	return NULL;
}

static int sim_create(struct cam_dev **out, const struct cam_config *cfg, char *err, size_t errlen)
{
	struct cam_sim *s;
	struct markerset ms;
	struct sim_booth_params bp;
	struct cam_sim_fault faults[MAX_FAULTS];
	int rc, nf;

	if (cfg->count && cfg->count != BOOTH_CAMERAS) {
		snprintf(err, errlen, "cam sim: the simulated rig has %d cameras, not %d", BOOTH_CAMERAS, cfg->count);
		return -EINVAL;
	}
	int script = performer_script_find(cfg->script);
	if (script < 0) {
		snprintf(err, errlen, "cam sim: unknown script '%s' (%s)", cfg->script, performer_script_names());
		return -EINVAL;
	}
	if ((nf = cam_sim_parse_faults(cfg->faults, BOOTH_CAMERAS, faults, MAX_FAULTS, err, errlen)) < 0)
		return nf;
	if ((rc = markerset_load(cfg->markerset, &ms, err, errlen)))
		return rc;
	s = calloc(1, sizeof(*s));
	if (!s)
		return -ENOMEM;
	s->dev.ops = &cam_sim_ops;
	s->cfg = *cfg;
	s->script = script;
	s->fps = cfg->fps > 0 ? cfg->fps : 100;
	s->threshold = cfg->threshold;
	s->payload = cfg->payload;
	s->nfaults = nf;
	for (int i = 0; i < nf; i++) {
		s->faults[i].kind = faults[i].kind == CAM_SIM_FAULT_STOP ? 0 : 1;
		s->faults[i].cam = faults[i].cam;
		s->faults[i].start = faults[i].start_s;
		s->faults[i].len = faults[i].len_s;
		s->faults[i].delay_ns = (uint64_t)(faults[i].delay_ms * 1e6);
	}
	pthread_mutex_init(&s->mu, NULL);
	pthread_cond_init(&s->cv, NULL);
	s->tfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	if (s->tfd < 0) {
		rc = -errno;
		snprintf(err, errlen, "cam sim: timerfd: %s", strerror(errno));
		goto err_free;
	}
	sim_booth_params_default(&bp);
	bp.events = !strcmp(cfg->script, "perform");
	bp.strays = cfg->strays;
	bp.noise_frames = 8; /* frozen noise: a frame costs a copy and the discs */
	if ((rc = sim_booth_create(&s->booth, &ms, &bp, cfg->seed))) {
		snprintf(err, errlen, "cam sim: cannot create the booth (%s)", strerror(-rc));
		goto err_close;
	}
	for (int i = 0; i < DEPTH; i++)
		for (int c = 0; c < BOOTH_CAMERAS; c++) {
			s->slot[i].img[c] = malloc(BOOTH_WIDTH * BOOTH_HEIGHT);
			s->slot[i].st[c] = malloc(sizeof(struct blob_stripe) * MAX_STRIPES);
			if (!s->slot[i].img[c] || !s->slot[i].st[c]) {
				rc = -ENOMEM;
				snprintf(err, errlen, "cam sim: out of memory");
				goto err_slots;
			}
		}
	if ((rc = -pthread_create(&s->thread, NULL, producer, s))) {
		snprintf(err, errlen, "cam sim: cannot start the render thread (%s)", strerror(-rc));
		goto err_slots;
	}
	s->thread_up = 1;
	*out = &s->dev;
	return 0;
err_slots:
	for (int i = 0; i < DEPTH; i++)
		for (int c = 0; c < BOOTH_CAMERAS; c++) {
			free(s->slot[i].img[c]);
			free(s->slot[i].st[c]);
		}
	sim_booth_destroy(s->booth);
err_close:
	close(s->tfd);
err_free:
	pthread_mutex_destroy(&s->mu);
	pthread_cond_destroy(&s->cv);
	free(s);
	return rc;
}

static void sim_destroy(struct cam_dev *d)
{
	struct cam_sim *s = SIM(d);
	if (!d)
		return;
	pthread_mutex_lock(&s->mu);
	s->quit = 1;
	pthread_cond_broadcast(&s->cv);
	pthread_mutex_unlock(&s->mu);
	if (s->thread_up)
		pthread_join(s->thread, NULL);
	for (int i = 0; i < DEPTH; i++)
		for (int c = 0; c < BOOTH_CAMERAS; c++) {
			free(s->slot[i].img[c]);
			free(s->slot[i].st[c]);
		}
	sim_booth_destroy(s->booth);
	close(s->tfd);
	pthread_mutex_destroy(&s->mu);
	pthread_cond_destroy(&s->cv);
	free(s);
}

static int sim_count(struct cam_dev *d)
{
	(void)d;
	return BOOTH_CAMERAS;
}

static int sim_info(struct cam_dev *d, int cam, struct cam_info *out)
{
	struct cam_sim *s = SIM(d);
	if (cam < 0 || cam >= BOOTH_CAMERAS)
		return -EINVAL;
	memset(out, 0, sizeof(*out));
	snprintf(out->serial, sizeof(out->serial), "%s", sim_booth_cameras(s->booth)[cam].serial);
	out->width = BOOTH_WIDTH;
	out->height = BOOTH_HEIGHT;
	out->payload = s->payload;
	return 0;
}

static int sim_start(struct cam_dev *d)
{
	struct cam_sim *s = SIM(d);
	pthread_mutex_lock(&s->mu);
	s->running = 1;
	for (int c = 0; c < BOOTH_CAMERAS; c++)
		s->health[c].connected = 1;
	pthread_cond_broadcast(&s->cv);
	/* A camera is streaming when it starts: wait (up to 2 s) until the
	 * render thread is as far ahead as it goes. */
	struct timespec until;
	clock_gettime(CLOCK_REALTIME, &until);
	until.tv_sec += 2;
	while (s->slot[DEPTH - 2].state != SLOT_READY && !s->quit)
		if (pthread_cond_timedwait(&s->cv, &s->mu, &until))
			break;
	pthread_mutex_unlock(&s->mu);
	return 0;
}

static int sim_stop(struct cam_dev *d)
{
	struct cam_sim *s = SIM(d);
	pthread_mutex_lock(&s->mu);
	s->running = 0;
	pthread_mutex_unlock(&s->mu);
	return 0;
}

static int sim_poll_fd(struct cam_dev *d)
{
	return SIM(d)->tfd;
}

static int sim_trigger(struct cam_dev *d, const struct sync_event *ev)
{
	struct cam_sim *s = SIM(d);
	pthread_mutex_lock(&s->mu);
	if (s->have_trig && (int32_t)(ev->sync_id - s->newest_trig) <= 0) {
		pthread_mutex_unlock(&s->mu);
		return 0;
	}
	s->newest_trig = ev->sync_id;
	s->have_trig = 1;
	/* Pulses the producer has not reached are skipped: it jumps to this one. */
	if ((int32_t)(ev->sync_id - s->next_render) > 0) {
		for (int i = 0; i < DEPTH; i++)
			if (s->slot[i].state == SLOT_READY && !s->slot[i].triggered)
				s->slot[i].state = SLOT_FREE;
		s->next_render = ev->sync_id;
	}
	/* Slots of older pulses that never got a trigger will not get one. */
	for (int i = 0; i < DEPTH; i++) {
		struct slot *sl = &s->slot[i];
		if (sl->state == SLOT_READY && !sl->triggered && (int32_t)(sl->id - ev->sync_id) < 0)
			sl->state = SLOT_FREE;
	}
	struct slot *sl = &s->slot[ev->sync_id % DEPTH];
	if (sl->state != SLOT_FREE && sl->id == ev->sync_id) {
		sl->triggered = 1;
		sl->t_sync_ns = ev->t_ns;
		sl->pending = 0;
		for (int c = 0; c < BOOTH_CAMERAS; c++) {
			int64_t f = fault_at(s, c, sl->t_sim);
			s->health[c].connected = f >= 0;
			if (f < 0)
				continue;
			sl->pending |= 1u << c;
			/* Exposure starts at the edge; the frame is the camera's to send
			 * when the exposure ends (readout is not modelled). */
			sl->due_ns[c] = ev->t_ns + (uint64_t)s->cfg.exposure_us * 1000u + (uint64_t)f;
		}
		if (!sl->pending)
			sl->state = SLOT_FREE;
		else if (sl->state == SLOT_READY)
			arm_at(s, next_due(s));
	}
	pthread_cond_broadcast(&s->cv);
	pthread_mutex_unlock(&s->mu);
	return 0;
}

static int sim_dispatch(struct cam_dev *d, cam_deliver_fn fn, void *ctx)
{
	struct cam_sim *s = SIM(d);
	uint64_t exp, now;
	int n = 0, rc = 0;

	if (read(s->tfd, &exp, sizeof(exp)) < 0 && errno != EAGAIN)
		return -errno;
	pthread_mutex_lock(&s->mu);
	now = now_ns();
	for (int i = 0; i < DEPTH && !rc; i++) {
		struct slot *sl = &s->slot[i];
		if (sl->state != SLOT_READY || !sl->triggered)
			continue;
		for (int c = 0; c < BOOTH_CAMERAS && !rc; c++) {
			if (!(sl->pending & (1u << c)) || sl->due_ns[c] > now)
				continue;
			struct cam_frame f = {
				.cam = c,
				.sync_id = sl->id,
				.t_exposure_ns = sl->t_sync_ns + (uint64_t)s->cfg.exposure_us * 500u,
				/* In the camera's hands when both its pulse's readout
				 * (due) and the render were done. */
				.t_available_ns = sl->due_ns[c] > sl->ready_ns ? sl->due_ns[c] : sl->ready_ns,
				.flags = s->test_pattern ? CAM_FRAME_TEST_PATTERN : 0,
				.payload = s->payload,
				.width = BOOTH_WIDTH,
				.height = BOOTH_HEIGHT,
				.pixels = s->payload == CAM_PAYLOAD_IMAGE ? sl->img[c] : NULL,
				.stride = BOOTH_WIDTH,
				.stripes = s->payload == CAM_PAYLOAD_STRIPES ? sl->st[c] : NULL,
				.nstripes = s->payload == CAM_PAYLOAD_STRIPES ? sl->nst[c] : 0,
			};
			/* The slot is READY and triggered: the producer leaves it alone,
			 * so the lock can be dropped around the core's copy. */
			pthread_mutex_unlock(&s->mu);
			rc = fn(ctx, &f);
			pthread_mutex_lock(&s->mu);
			sl->pending &= ~(1u << c);
			s->health[c].frames++;
			s->health[c].t_last_frame_ns = now;
			n++;
		}
		if (!sl->pending) {
			sl->state = SLOT_FREE;
			pthread_cond_broadcast(&s->cv);
		}
	}
	uint64_t due = next_due(s);
	if (due != UINT64_MAX)
		arm_at(s, due);
	pthread_mutex_unlock(&s->mu);
	return rc ? rc : n;
}

static int sim_set(struct cam_dev *d, int cam, enum cam_param p, int value)
{
	struct cam_sim *s = SIM(d);
	int rc = 0;
	if (cam < -1 || cam >= BOOTH_CAMERAS)
		return -EINVAL;
	pthread_mutex_lock(&s->mu);
	switch (p) {
	case CAM_PARAM_EXPOSURE_US:
		if (value < 50 || value > 20000)
			rc = -EINVAL;
		else
			s->cfg.exposure_us = value;
		break;
	case CAM_PARAM_THRESHOLD:
		if (value < 1 || value > 254)
			rc = -EINVAL;
		else
			s->threshold = value;
		break;
	case CAM_PARAM_FPS:
		if (value < 1 || value > 250)
			rc = -EINVAL;
		else
			s->fps = value; /* performer time of later renders follows the new rate */
		break;
	case CAM_PARAM_TEST_PATTERN:
		s->test_pattern = value != 0;
		break;
	case CAM_PARAM_ILLUMINATION:
		/* The rig's IR light: the markers' brightness scales with it
		 * (220 DN at 100 %). One light for the whole sim rig. */
		if (value < 0 || value > 100)
			rc = -EINVAL;
		else
			sim_booth_set_peak(s->booth, 220.0 * value / 100.0);
		break;
	case CAM_PARAM_PAYLOAD:
		if (value != CAM_PAYLOAD_IMAGE && value != CAM_PAYLOAD_STRIPES)
			rc = -EINVAL;
		else
			s->payload = (enum cam_payload)value;
		break;
	default:
		rc = -EOPNOTSUPP;
	}
	pthread_mutex_unlock(&s->mu);
	return rc;
}

static int sim_health(struct cam_dev *d, int cam, struct cam_health *out)
{
	struct cam_sim *s = SIM(d);
	if (cam < 0 || cam >= BOOTH_CAMERAS)
		return -EINVAL;
	pthread_mutex_lock(&s->mu);
	*out = s->health[cam];
	pthread_mutex_unlock(&s->mu);
	return 0;
}

const struct camera *cam_sim_rig(struct cam_dev *d)
{
	return sim_booth_cameras(SIM(d)->booth);
}

const struct cam_ops cam_sim_ops = {
	.name = "sim",
	.description = "simulated booth: the scripted performer rendered for the three-camera rig",
	.create = sim_create,
	.destroy = sim_destroy,
	.count = sim_count,
	.info = sim_info,
	.start = sim_start,
	.stop = sim_stop,
	.poll_fd = sim_poll_fd,
	.dispatch = sim_dispatch,
	.trigger = sim_trigger,
	.set = sim_set,
	.health = sim_health,
};
