/* assembler.c - frame-group assembly by sync id (see assembler.h). */
#include "app/assembler.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "doppel/wire.h"

enum slot_state { SLOT_FREE = 0, SLOT_OPEN, SLOT_READY, SLOT_HELD };

struct slot {
	enum slot_state state;
	uint64_t deadline_ns;
	uint32_t have; /* cameras answered (frame or late) */
	struct assembler_group g;
	uint8_t *pixels[CAM_MAX_CAMERAS];
	struct blob_stripe *stripes[CAM_MAX_CAMERAS];
};

struct assembler {
	struct assembler_params p;
	struct slot slot[ASSEMBLER_SLOTS];
	int head, count; /* ring of used slots, oldest at head */
	int have_newest;
	uint32_t newest; /* newest sync id opened */
	struct assembler_stats st;
};

int assembler_create(struct assembler **out, const struct assembler_params *p)
{
	struct assembler *a;

	if (!p || p->ncams < 1 || p->ncams > CAM_MAX_CAMERAS)
		return -EINVAL;
	for (int c = 0; c < p->ncams; c++)
		if (p->width[c] < 1 || p->height[c] < 1 || p->width[c] > 4096 || p->height[c] > 4096)
			return -EINVAL;
	a = calloc(1, sizeof(*a));
	if (!a)
		return -ENOMEM;
	a->p = *p;
	for (int s = 0; s < ASSEMBLER_SLOTS; s++)
		for (int c = 0; c < p->ncams; c++) {
			a->slot[s].pixels[c] = malloc((size_t)p->width[c] * (size_t)p->height[c]);
			a->slot[s].stripes[c] = malloc(sizeof(struct blob_stripe) * ASSEMBLER_MAX_STRIPES);
			if (!a->slot[s].pixels[c] || !a->slot[s].stripes[c]) {
				assembler_destroy(a);
				return -ENOMEM;
			}
		}
	*out = a;
	return 0;
}

void assembler_destroy(struct assembler *a)
{
	if (!a)
		return;
	for (int s = 0; s < ASSEMBLER_SLOTS; s++)
		for (int c = 0; c < a->p.ncams; c++) {
			free(a->slot[s].pixels[c]);
			free(a->slot[s].stripes[c]);
		}
	free(a);
}

void assembler_set_deadline(struct assembler *a, uint64_t deadline_ns)
{
	a->p.deadline_ns = deadline_ns;
}

static struct slot *at(struct assembler *a, int i)
{
	return &a->slot[(a->head + i) % ASSEMBLER_SLOTS];
}

static int all_cams(const struct assembler *a)
{
	return (int)((1u << a->p.ncams) - 1u);
}

/* Marks a slot ready: the cameras that did not answer are dropped. */
static void close_slot(struct assembler *a, struct slot *s)
{
	s->state = SLOT_READY;
	s->g.partial = 0;
	s->g.t_ready_ns = 0;
	for (int c = 0; c < a->p.ncams; c++) {
		if (!(s->have & (1u << c))) {
			s->g.cams[c].status = DOPPEL_CAM_DROPPED;
			a->st.cam[c].dropped++;
		}
		if (s->g.cams[c].status != DOPPEL_CAM_CONTRIBUTED)
			s->g.partial = 1;
		else if (s->g.cams[c].t_available_ns > s->g.t_ready_ns)
			s->g.t_ready_ns = s->g.cams[c].t_available_ns;
	}
	if (s->g.partial)
		s->g.t_ready_ns = s->deadline_ns;
	a->st.groups++;
	if (s->g.partial)
		a->st.partial++;
}

static struct slot *open_slot(struct assembler *a, uint32_t id, uint64_t t_sync)
{
	struct slot *s;

	if (a->count == ASSEMBLER_SLOTS) {
		/* Full: close the oldest open group early rather than lose the new one. */
		for (int i = 0; i < a->count; i++) {
			s = at(a, i);
			if (s->state == SLOT_OPEN) {
				close_slot(a, s);
				a->st.forced++;
				break;
			}
		}
		return NULL; /* the consumer frees a slot; the new pulse waits no longer */
	}
	s = at(a, a->count++);
	s->state = SLOT_OPEN;
	s->have = 0;
	s->deadline_ns = t_sync + a->p.deadline_ns;
	memset(&s->g, 0, sizeof(s->g));
	s->g.sync_id = id;
	s->g.t_sync_ns = t_sync;
	s->g.ncams = a->p.ncams;
	for (int c = 0; c < a->p.ncams; c++)
		s->g.cams[c].status = DOPPEL_CAM_DROPPED;
	a->newest = id;
	a->have_newest = 1;
	return s;
}

int assembler_sync(struct assembler *a, const struct sync_event *ev)
{
	if (a->have_newest && (int32_t)(ev->sync_id - a->newest) <= 0)
		return -EALREADY;
	if (!open_slot(a, ev->sync_id, ev->t_ns)) {
		/* A slot was forced closed; try once more after the consumer ran.
		 * Until then the pulse has no group: its frames will count late. */
		return 0;
	}
	return 0;
}

static int frame_fits(const struct assembler *a, const struct cam_frame *f)
{
	if (f->cam < 0 || f->cam >= a->p.ncams)
		return 0;
	if (f->width != a->p.width[f->cam] || f->height != a->p.height[f->cam])
		return 0;
	if (f->flags & CAM_FRAME_CORRUPT)
		return 0;
	if (f->payload == CAM_PAYLOAD_IMAGE)
		return f->pixels && f->stride >= (size_t)f->width;
	if (f->payload == CAM_PAYLOAD_STRIPES)
		return f->nstripes <= ASSEMBLER_MAX_STRIPES && (f->stripes || !f->nstripes);
	return 0;
}

int assembler_frame(struct assembler *a, const struct cam_frame *f, uint64_t t_now)
{
	/* Lateness is the camera's (t_available against the deadline); t_now
	 * only dates a group opened by a frame that came before its edge. */
	struct slot *s = NULL;
	int c = f->cam;

	if (!frame_fits(a, f)) {
		if (c >= 0 && c < a->p.ncams)
			a->st.cam[c].rejected++;
		return -EINVAL;
	}
	for (int i = 0; i < a->count; i++)
		if (at(a, i)->g.sync_id == f->sync_id && at(a, i)->state != SLOT_FREE) {
			s = at(a, i);
			break;
		}
	if (!s && (!a->have_newest || (int32_t)(f->sync_id - a->newest) > 0)) {
		/* The frame came before its sync edge was read: open its group
		 * with the frame's arrival as the reference time. */
		s = open_slot(a, f->sync_id, t_now);
	}
	if (!s || s->state != SLOT_OPEN || (s->have & (1u << c))) {
		a->st.cam[c].late++;
		return 1;
	}
	s->have |= 1u << c;
	struct assembler_cam *ac = &s->g.cams[c];
	ac->t_exposure_ns = f->t_exposure_ns;
	ac->t_available_ns = f->t_available_ns;
	if (f->t_available_ns > s->deadline_ns) {
		ac->status = DOPPEL_CAM_LATE;
		a->st.cam[c].late++;
	} else {
		ac->status = DOPPEL_CAM_CONTRIBUTED;
		ac->payload = f->payload;
		if (f->payload == CAM_PAYLOAD_IMAGE) {
			size_t w = (size_t)f->width;
			for (int y = 0; y < f->height; y++)
				memcpy(s->pixels[c] + (size_t)y * w, f->pixels + (size_t)y * f->stride, w);
			ac->pixels = s->pixels[c];
			ac->stripes = NULL;
			ac->nstripes = 0;
		} else {
			if (f->nstripes)
				memcpy(s->stripes[c], f->stripes, f->nstripes * sizeof(*f->stripes));
			ac->stripes = s->stripes[c];
			ac->nstripes = f->nstripes;
			ac->pixels = NULL;
		}
		a->st.cam[c].frames++;
		a->st.cam[c].latency_ns_last = f->t_available_ns > s->g.t_sync_ns
						       ? f->t_available_ns - s->g.t_sync_ns : 0;
	}
	if ((int)s->have == all_cams(a))
		close_slot(a, s);
	return ac->status == DOPPEL_CAM_LATE;
}

void assembler_expire(struct assembler *a, uint64_t t_now)
{
	for (int i = 0; i < a->count; i++) {
		struct slot *s = at(a, i);
		if (s->state == SLOT_OPEN && s->deadline_ns <= t_now)
			close_slot(a, s);
	}
}

uint64_t assembler_next_deadline(const struct assembler *a)
{
	uint64_t d = UINT64_MAX;
	for (int i = 0; i < a->count; i++) {
		const struct slot *s = &a->slot[(a->head + i) % ASSEMBLER_SLOTS];
		if (s->state == SLOT_OPEN && s->deadline_ns < d)
			d = s->deadline_ns;
	}
	return d;
}

const struct assembler_group *assembler_peek(struct assembler *a)
{
	struct slot *s;
	if (!a->count)
		return NULL;
	s = at(a, 0);
	if (s->state != SLOT_READY && s->state != SLOT_HELD)
		return NULL;
	s->state = SLOT_HELD;
	return &s->g;
}

void assembler_release(struct assembler *a)
{
	struct slot *s;
	if (!a->count || (s = at(a, 0))->state != SLOT_HELD)
		return;
	s->state = SLOT_FREE;
	a->head = (a->head + 1) % ASSEMBLER_SLOTS;
	a->count--;
}

const struct assembler_stats *assembler_stats(const struct assembler *a)
{
	return &a->st;
}
