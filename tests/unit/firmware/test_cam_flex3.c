/* The flex3 backend on real hardware: every NaturalPoint (0x131d) camera
 * present initialises, streams stripe frames for 2 s and reports them in
 * its health. Skips (77) when no 0x131d device is on the USB bus. The
 * firmware file, if the cameras need one, comes from $DOPPEL_FLEX3_FIRMWARE. */
#define _GNU_SOURCE
#include <errno.h>
#include <libusb.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../common/check.h"
#include "hal/cam.h"

extern const struct cam_ops cam_flex3_ops;

static int frames_seen[CAM_MAX_CAMERAS];

static int deliver(void *ctx, const struct cam_frame *f)
{
	(void)ctx;
	if (f->cam >= 0 && f->cam < CAM_MAX_CAMERAS)
		frames_seen[f->cam]++;
	CHECK(f->payload == CAM_PAYLOAD_STRIPES);
	for (size_t i = 1; i < f->nstripes; i++)
		CHECK(f->stripes[i].y >= f->stripes[i - 1].y);
	return 0;
}

static int count_devices(void)
{
	libusb_context *ctx;
	libusb_device **list;
	ssize_t n;
	int found = 0;

	if (libusb_init(&ctx))
		return -1;
	n = libusb_get_device_list(ctx, &list);
	for (ssize_t i = 0; i < n; i++) {
		struct libusb_device_descriptor dd;
		if (libusb_get_device_descriptor(list[i], &dd) == 0 && dd.idVendor == 0x131d)
			found++;
	}
	if (n >= 0)
		libusb_free_device_list(list, 1);
	libusb_exit(ctx);
	return found;
}

int main(void)
{
	struct cam_config cfg;
	struct cam_dev *dev;
	char err[512];
	int n = count_devices(), rc;

	if (n <= 0) {
		printf("SKIP: no NaturalPoint (USB vendor 0x131d) device present\n");
		return 77;
	}
	memset(&cfg, 0, sizeof(cfg));
	cfg.fps = 100;
	cfg.exposure_us = 2000;
	cfg.threshold = 100;
	cfg.payload = CAM_PAYLOAD_STRIPES;
	if (getenv("DOPPEL_FLEX3_FIRMWARE"))
		snprintf(cfg.source, sizeof(cfg.source), "%s", getenv("DOPPEL_FLEX3_FIRMWARE"));
	rc = cam_flex3_ops.create(&dev, &cfg, err, sizeof(err));
	if (rc) {
		fprintf(stderr, "%s\n", err);
		CHECK_EQ_INT(rc, 0);
		return check_exit("firmware_cam_flex3_test");
	}
	CHECK_EQ_INT(cam_flex3_ops.count(dev), n);
	CHECK_EQ_INT(cam_flex3_ops.start(dev), 0);
	{
		struct timespec t0, now;
		clock_gettime(CLOCK_MONOTONIC, &t0);
		do {
			struct pollfd p = {cam_flex3_ops.poll_fd(dev), POLLIN, 0};
			poll(&p, 1, 50);
			CHECK(cam_flex3_ops.dispatch(dev, deliver, NULL) >= 0);
			clock_gettime(CLOCK_MONOTONIC, &now);
		} while (now.tv_sec - t0.tv_sec < 2);
	}
	cam_flex3_ops.stop(dev);
	for (int k = 0; k < cam_flex3_ops.count(dev); k++) {
		struct cam_health h;
		struct cam_info info;
		CHECK_EQ_INT(cam_flex3_ops.health(dev, k, &h), 0);
		CHECK_EQ_INT(cam_flex3_ops.info(dev, k, &info), 0);
		printf("cam%d %s: %d frames, %u dropped, %u errors\n", k, info.serial,
		       frames_seen[k], h.dropped, h.errors);
		CHECK(frames_seen[k] > 0);
		CHECK_EQ_INT((int)h.frames, frames_seen[k]);
	}
	cam_flex3_ops.destroy(dev);
	return check_exit("firmware_cam_flex3_test");
}
