/* sim_booth.c - the synthetic booth (see sim_booth.h). */
#include "sim/sim_booth.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

struct sim_booth {
	struct markerset ms;
	struct sim_booth_params p;
	struct camera cams[BOOTH_CAMERAS];
	struct sim_renderer *rend[BOOTH_CAMERAS];
	int nstrays;
	struct sim_disc strays[BOOTH_CAMERAS][BOOTH_MAX_STRAYS];
	uint8_t *bases; /* noise_frames x BOOTH_CAMERAS frames, or NULL */
	struct sim_rng base_rng;
};

void sim_booth_params_default(struct sim_booth_params *p)
{
	sim_render_params_default(&p->render);
	p->peak = 220;
	p->events = 1;
	p->strays = 0;
	p->noise_frames = 0;
}

int sim_booth_create(struct sim_booth **out, const struct markerset *ms,
		     const struct sim_booth_params *p, uint64_t seed)
{
	struct sim_booth *b = calloc(1, sizeof(*b));
	int rc;

	if (!b)
		return -ENOMEM;
	if (p->strays < 0 || p->strays > BOOTH_MAX_STRAYS || p->noise_frames < 0 || p->noise_frames > 64) {
		free(b);
		return -EINVAL;
	}
	b->ms = *ms;
	b->p = *p;
	performer_booth_rig(b->cams);
	{
		/* Fixed stray reflections (lamps, shiny fittings): small and
		 * large, dim and bright, placed from the seed. */
		struct sim_rng rng;
		sim_rng_seed(&rng, seed ^ 0x5354524159ull);
		b->nstrays = p->strays;
		for (int c = 0; c < BOOTH_CAMERAS; c++)
			for (int i = 0; i < p->strays; i++) {
				struct sim_disc *d = &b->strays[c][i];
				d->x = 8 + (BOOTH_WIDTH - 16) * sim_rng_uniform(&rng);
				d->y = 8 + (BOOTH_HEIGHT - 16) * sim_rng_uniform(&rng);
				d->radius = 0.8 + 3.0 * sim_rng_uniform(&rng);
				d->peak = 60 + 190 * sim_rng_uniform(&rng);
				d->id = -1;
			}
	}
	for (int c = 0; c < BOOTH_CAMERAS; c++)
		if ((rc = sim_renderer_create(&b->rend[c], BOOTH_WIDTH, BOOTH_HEIGHT, &p->render,
					      seed * 7919 + (uint64_t)c))) {
			sim_booth_destroy(b);
			return rc;
		}
	if (p->noise_frames) {
		const size_t fs = (size_t)BOOTH_WIDTH * BOOTH_HEIGHT;
		b->bases = malloc(fs * BOOTH_CAMERAS * (size_t)p->noise_frames);
		if (!b->bases) {
			sim_booth_destroy(b);
			return -ENOMEM;
		}
		for (int k = 0; k < p->noise_frames; k++)
			for (int c = 0; c < BOOTH_CAMERAS; c++)
				sim_render(b->rend[c], NULL, 0, b->bases + fs * ((size_t)k * BOOTH_CAMERAS + (size_t)c),
					   BOOTH_WIDTH);
		sim_rng_seed(&b->base_rng, seed ^ 0x4241534553ull);
	}
	*out = b;
	return 0;
}

void sim_booth_destroy(struct sim_booth *b)
{
	if (!b)
		return;
	free(b->bases);
	for (int c = 0; c < BOOTH_CAMERAS; c++)
		sim_renderer_destroy(b->rend[c]);
	free(b);
}

const struct camera *sim_booth_cameras(const struct sim_booth *b)
{
	return b->cams;
}

int sim_booth_render(struct sim_booth *b, double t, uint8_t *const *frames,
		     struct performer_frame *truth, int *views)
{
	return sim_booth_render_script(b, PERFORMER_PERFORM, 1.8, t, frames, truth, views);
}

int sim_booth_render_script(struct sim_booth *b, int script, double cadence_hz, double t,
			    uint8_t *const *frames, struct performer_frame *truth, int *views)
{
	int rc = performer_eval_script(&b->ms, script, cadence_hz, t, b->p.peak, truth);

	if (rc)
		return rc;
	if (views)
		memset(views, 0, sizeof(int) * (size_t)truth->nmarkers);
	const uint8_t *base = NULL;
	if (b->bases)
		base = b->bases + (size_t)BOOTH_WIDTH * BOOTH_HEIGHT * BOOTH_CAMERAS *
					  (size_t)(sim_rng_next(&b->base_rng) % (uint64_t)b->p.noise_frames);
	for (int c = 0; c < BOOTH_CAMERAS; c++) {
		struct sim_marker shown[MARKERSET_MAX_MARKERS];
		struct sim_disc d[MARKERSET_MAX_MARKERS + BOOTH_MAX_STRAYS];
		uint8_t vis[MARKERSET_MAX_MARKERS];
		int idx[MARKERSET_MAX_MARKERS];
		size_t ns = 0, nd;

		for (int m = 0; m < truth->nmarkers; m++)
			if (!b->p.events || performer_event_visible(&b->ms, t, c, m)) {
				idx[ns] = m;
				shown[ns++] = truth->markers[m];
			}
		nd = sim_project(&b->cams[c], shown, ns, truth->occluders, (size_t)truth->noccluders, d,
				 MARKERSET_MAX_MARKERS, vis);
		if (views)
			for (size_t i = 0; i < ns; i++)
				views[idx[i]] += vis[i];
		if (b->p.events && performer_camera_blocked(t, c)) {
			nd = 0;
		} else {
			memcpy(d + nd, b->strays[c], sizeof(struct sim_disc) * (size_t)b->nstrays);
			nd += (size_t)b->nstrays;
		}
		rc = base ? sim_render_over(b->rend[c], d, nd, base + (size_t)BOOTH_WIDTH * BOOTH_HEIGHT * (size_t)c,
					    frames[c], BOOTH_WIDTH)
			  : sim_render(b->rend[c], d, nd, frames[c], BOOTH_WIDTH);
		if (rc)
			return rc;
	}
	return 0;
}

int sim_booth_set_peak(struct sim_booth *b, double peak)
{
	if (!(peak >= 0 && peak <= 255))
		return -EINVAL;
	b->p.peak = peak;
	return 0;
}

int sim_booth_render_empty(struct sim_booth *b, uint8_t *const *frames)
{
	for (int c = 0; c < BOOTH_CAMERAS; c++) {
		int rc = sim_render(b->rend[c], b->strays[c], (size_t)b->nstrays, frames[c], BOOTH_WIDTH);
		if (rc)
			return rc;
	}
	return 0;
}

const struct sim_disc *sim_booth_strays(const struct sim_booth *b, int cam, int *n)
{
	if (cam < 0 || cam >= BOOTH_CAMERAS)
		return NULL;
	*n = b->nstrays;
	return b->strays[cam];
}
