/* pipeline.c - blobs -> reconstruction -> labelling (see pipeline.h). */
#include "vision/pipeline.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

struct pipeline {
	int ncams;
	struct camera cams[RECON_MAX_CAMERAS];
	struct blob_extractor *ex[RECON_MAX_CAMERAS];
	const struct blob_mask *mask[RECON_MAX_CAMERAS];
	struct recon *rc;
	struct tracker *tk;
};

void pipeline_params_default(struct pipeline_params *p)
{
	blob_params_default(&p->blob);
	recon_params_default(&p->recon);
	track_params_default(&p->track);
}

int pipeline_create(struct pipeline **out, const struct camera *cams, int ncams,
		    const struct markerset *ms, const struct pipeline_params *p)
{
	struct pipeline *pl;
	int rc;

	if (ncams < 2 || ncams > RECON_MAX_CAMERAS)
		return -EINVAL;
	pl = calloc(1, sizeof(*pl));
	if (!pl)
		return -ENOMEM;
	pl->ncams = ncams;
	memcpy(pl->cams, cams, sizeof(*cams) * ncams);
	for (int c = 0; c < ncams; c++)
		if ((rc = blob_extractor_create(&pl->ex[c], &p->blob, cams[c].width, cams[c].height)))
			goto err_destroy;
	if ((rc = recon_create(&pl->rc, cams, ncams, &p->recon)))
		goto err_destroy;
	if ((rc = track_create(&pl->tk, ms, &p->track)))
		goto err_destroy;
	*out = pl;
	return 0;
err_destroy:
	pipeline_destroy(pl);
	return rc;
}

void pipeline_destroy(struct pipeline *pl)
{
	if (!pl)
		return;
	for (int c = 0; c < pl->ncams; c++)
		blob_extractor_destroy(pl->ex[c]);
	recon_destroy(pl->rc);
	track_destroy(pl->tk);
	free(pl);
}

int pipeline_set_mask(struct pipeline *pl, int cam, const struct blob_mask *mask)
{
	if (cam < 0 || cam >= pl->ncams)
		return -EINVAL;
	pl->mask[cam] = mask;
	return 0;
}

int pipeline_process(struct pipeline *pl, const uint8_t *const *frames, const size_t *strides,
		     double dt, struct pipeline_result *out)
{
	const struct blob *bl[RECON_MAX_CAMERAS];
	int nb[RECON_MAX_CAMERAS];

	if (!(dt > 0))
		return -EINVAL;
	out->ncams = pl->ncams;
	for (int c = 0; c < pl->ncams; c++) {
		int n = 0;
		if (frames[c])
			n = blob_extract(pl->ex[c], frames[c], strides[c], pl->mask[c], out->blobs[c],
					 PIPELINE_MAX_BLOBS);
		out->nblobs[c] = n;
		bl[c] = out->blobs[c];
		nb[c] = n > 0 ? n : 0;
	}
	out->npoints = recon_run(pl->rc, bl, nb, out->points, PIPELINE_MAX_POINTS);
	return track_update(pl->tk, dt, out->points, out->npoints, &out->track);
}

int pipeline_process_input(struct pipeline *pl, const struct pipeline_input *in, double dt,
			   struct pipeline_result *out)
{
	const struct blob *bl[RECON_MAX_CAMERAS];
	int nb[RECON_MAX_CAMERAS];

	if (!(dt > 0))
		return -EINVAL;
	out->ncams = pl->ncams;
	for (int c = 0; c < pl->ncams; c++) {
		int n = 0;
		if (in[c].pixels)
			n = blob_extract(pl->ex[c], in[c].pixels, in[c].stride, pl->mask[c], out->blobs[c],
					 PIPELINE_MAX_BLOBS);
		else if (in[c].stripes || in[c].nstripes)
			n = blob_extract_stripes(pl->ex[c], in[c].stripes, in[c].nstripes, out->blobs[c],
						 PIPELINE_MAX_BLOBS);
		out->nblobs[c] = n;
		bl[c] = out->blobs[c];
		nb[c] = n > 0 ? n : 0;
	}
	out->npoints = recon_run(pl->rc, bl, nb, out->points, PIPELINE_MAX_POINTS);
	return track_update(pl->tk, dt, out->points, out->npoints, &out->track);
}

int pipeline_set_threshold(struct pipeline *pl, int threshold)
{
	if (threshold < 1 || threshold > 254)
		return -EINVAL;
	for (int c = 0; c < pl->ncams; c++)
		blob_extractor_set_threshold(pl->ex[c], threshold);
	return 0;
}
