/* cam_images.c - plays a frame folder (DIR/camN/NNNNNN.pgm or .png, the
 * frame-folder contract of DESIGN.md) as cameras triggered by the sync
 * pulses: pulse k after the first shows frame k of every camera. A missing
 * or unreadable file is a dropped frame of that camera (counted in its
 * health). A frame counts as available at its pulse's edge + the exposure,
 * as from a camera. At the end of the folder trigger() and dispatch() return
 * -ENODATA, unless the config asks to loop. */
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "hal/registry.h"
#include "hal/sync.h"
#include "image_io.h"

#define MAX_PATH 4096

struct cam_images {
	struct cam_dev dev;
	struct cam_config cfg;
	int ncams, nframes;
	int width[CAM_MAX_CAMERAS], height[CAM_MAX_CAMERAS];
	int running, have_first, exhausted;
	uint32_t first_id;
	/* the frames of the latest pulse, waiting for dispatch() */
	int pending;
	struct image img[CAM_MAX_CAMERAS];
	int have[CAM_MAX_CAMERAS];
	struct sync_event ev;
	struct cam_health health[CAM_MAX_CAMERAS];
};

#define IMG(d) ((struct cam_images *)(d))

static uint64_t now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static int frame_path(const struct cam_images *s, int cam, int idx, char *buf, size_t len)
{
	struct stat st;
	int n = snprintf(buf, len, "%s/cam%d/%06d.pgm", s->cfg.source, cam, idx);
	if (n < 0 || (size_t)n >= len)
		return -ENAMETOOLONG;
	if (!stat(buf, &st))
		return 0;
	snprintf(buf, len, "%s/cam%d/%06d.png", s->cfg.source, cam, idx);
	return stat(buf, &st) ? -ENOENT : 0;
}

static int images_create(struct cam_dev **out, const struct cam_config *cfg, char *err, size_t errlen)
{
	struct cam_images *s = calloc(1, sizeof(*s));
	char path[MAX_PATH];
	struct stat st;

	if (!s)
		return -ENOMEM;
	s->dev.ops = &cam_images_ops;
	s->cfg = *cfg;
	if (stat(cfg->source, &st) || !S_ISDIR(st.st_mode)) {
		snprintf(err, errlen, "%s: not a frame folder (%s)", cfg->source[0] ? cfg->source : "(none)",
			 errno ? strerror(errno) : "not a directory");
		free(s);
		return -ENOENT;
	}
	while (s->ncams < CAM_MAX_CAMERAS) {
		snprintf(path, sizeof(path), "%s/cam%d", cfg->source, s->ncams);
		if (stat(path, &st) || !S_ISDIR(st.st_mode))
			break;
		s->ncams++;
	}
	if (s->ncams < 2 || (cfg->count && cfg->count != s->ncams)) {
		snprintf(err, errlen, "%s: %d camera folders (cam0, cam1, ...), need %s", cfg->source, s->ncams,
			 cfg->count ? "the configured count" : "at least 2");
		free(s);
		return -EINVAL;
	}
	while (s->nframes < 10000000 && !frame_path(s, 0, s->nframes, path, sizeof(path)))
		s->nframes++;
	if (!s->nframes) {
		snprintf(err, errlen, "%s/cam0: no frame 000000.pgm or 000000.png", cfg->source);
		free(s);
		return -EINVAL;
	}
	for (int c = 0; c < s->ncams; c++) {
		struct image im;
		if (frame_path(s, c, 0, path, sizeof(path)) || image_io_read(path, &im, err, errlen)) {
			if (!err[0])
				snprintf(err, errlen, "%s/cam%d: no first frame", cfg->source, c);
			free(s);
			return -EINVAL;
		}
		s->width[c] = im.width;
		s->height[c] = im.height;
		free(im.px);
	}
	*out = &s->dev;
	return 0;
}

static void drop_pending(struct cam_images *s)
{
	for (int c = 0; c < s->ncams; c++) {
		free(s->img[c].px);
		s->img[c].px = NULL;
		s->have[c] = 0;
	}
	s->pending = 0;
}

static void images_destroy(struct cam_dev *d)
{
	if (!d)
		return;
	drop_pending(IMG(d));
	free(d);
}

static int images_count(struct cam_dev *d)
{
	return IMG(d)->ncams;
}

static int images_info(struct cam_dev *d, int cam, struct cam_info *out)
{
	struct cam_images *s = IMG(d);
	if (cam < 0 || cam >= s->ncams)
		return -EINVAL;
	memset(out, 0, sizeof(*out));
	snprintf(out->serial, sizeof(out->serial), "cam%d", cam);
	out->width = s->width[cam];
	out->height = s->height[cam];
	out->payload = CAM_PAYLOAD_IMAGE;
	return 0;
}

static int images_start(struct cam_dev *d)
{
	struct cam_images *s = IMG(d);
	s->running = 1;
	for (int c = 0; c < s->ncams; c++)
		s->health[c].connected = 1;
	return 0;
}

static int images_stop(struct cam_dev *d)
{
	IMG(d)->running = 0;
	return 0;
}

static int images_poll_fd(struct cam_dev *d)
{
	(void)d;
	return -1;
}

static int images_trigger(struct cam_dev *d, const struct sync_event *ev)
{
	struct cam_images *s = IMG(d);
	char path[MAX_PATH], err[256];
	long idx;

	if (s->exhausted)
		return -ENODATA;
	if (!s->running)
		return 0;
	if (!s->have_first) {
		s->first_id = ev->sync_id;
		s->have_first = 1;
	}
	idx = (long)(uint32_t)(ev->sync_id - s->first_id);
	if (idx >= s->nframes) {
		if (!s->cfg.loop) {
			s->exhausted = 1;
			return -ENODATA;
		}
		idx %= s->nframes;
	}
	drop_pending(s);
	for (int c = 0; c < s->ncams; c++) {
		err[0] = '\0';
		if (frame_path(s, c, (int)idx, path, sizeof(path)) || image_io_read(path, &s->img[c], err, sizeof(err)) ||
		    s->img[c].width != s->width[c] || s->img[c].height != s->height[c]) {
			free(s->img[c].px);
			s->img[c].px = NULL;
			s->health[c].dropped++;
			s->health[c].errors++;
			continue;
		}
		s->have[c] = 1;
	}
	s->ev = *ev;
	s->pending = 1;
	return 0;
}

static int images_dispatch(struct cam_dev *d, cam_deliver_fn fn, void *ctx)
{
	struct cam_images *s = IMG(d);
	int n = 0, rc = 0;
	if (!s->pending)
		return s->exhausted ? -ENODATA : 0;
	uint64_t now = now_ns();
	for (int c = 0; c < s->ncams && !rc; c++) {
		if (!s->have[c])
			continue;
		struct cam_frame f = {
			.cam = c,
			.sync_id = s->ev.sync_id,
			.t_exposure_ns = s->ev.t_ns + (uint64_t)s->cfg.exposure_us * 500u,
			/* As from a camera whose exposure started at the edge: the
			 * file's read time is not the camera's. */
			.t_available_ns = s->ev.t_ns + (uint64_t)s->cfg.exposure_us * 1000u,
			.payload = CAM_PAYLOAD_IMAGE,
			.width = s->width[c],
			.height = s->height[c],
			.pixels = s->img[c].px,
			.stride = (size_t)s->width[c],
		};
		rc = fn(ctx, &f);
		s->health[c].frames++;
		s->health[c].t_last_frame_ns = now;
		n++;
	}
	drop_pending(s);
	return rc ? rc : n;
}

static int images_set(struct cam_dev *d, int cam, enum cam_param p, int value)
{
	struct cam_images *s = IMG(d);
	if (cam < -1 || cam >= s->ncams)
		return -EINVAL;
	switch (p) {
	case CAM_PARAM_EXPOSURE_US:
		if (value < 50 || value > 20000)
			return -EINVAL;
		s->cfg.exposure_us = value;
		return 0;
	case CAM_PARAM_FPS:
		return value >= 1 && value <= 250 ? 0 : -EINVAL; /* the sync pulses set the pace */
	default:
		return -EOPNOTSUPP; /* recorded images: exposure and threshold are fixed */
	}
}

static int images_health(struct cam_dev *d, int cam, struct cam_health *out)
{
	struct cam_images *s = IMG(d);
	if (cam < 0 || cam >= s->ncams)
		return -EINVAL;
	*out = s->health[cam];
	return 0;
}

const struct cam_ops cam_images_ops = {
	.name = "images",
	.description = "a frame folder DIR/camN/NNNNNN.pgm|png, one frame group per sync pulse",
	.create = images_create,
	.destroy = images_destroy,
	.count = images_count,
	.info = images_info,
	.start = images_start,
	.stop = images_stop,
	.poll_fd = images_poll_fd,
	.dispatch = images_dispatch,
	.trigger = images_trigger,
	.set = images_set,
	.health = images_health,
};
