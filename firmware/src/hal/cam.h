/* cam.h - camera backends: one const ops table per backend kind (sim, images,
 * flex3), chosen by name through hal/registry.h. (Replaying a recording is
 * the daemon's replay mode, which feeds the core from the file.)
 *
 * One backend instance (struct cam_dev) drives all the cameras of the rig;
 * cameras are numbered 0..count-1 in calibration order. The daemon's core is
 * single-threaded: a backend may run its own threads (USB event handling, a
 * render-ahead producer), but it hands frames over only from dispatch(),
 * which the core calls from its main loop when poll_fd() is readable (or on
 * every loop turn if poll_fd() returns -1).
 *
 * A backend embeds struct cam_dev as its first member and reaches itself
 * with container_of:
 *
 *	struct sim_cam { struct cam_dev dev; ... };
 *	static const struct cam_ops sim_cam_ops = { .name = "sim", .create = ..., };
 *
 * All functions return 0 (or a count) on success and -errno on failure
 * unless stated otherwise. Times are CLOCK_MONOTONIC nanoseconds.
 */
#ifndef DOPPEL_HAL_CAM_H
#define DOPPEL_HAL_CAM_H

#include <stddef.h>
#include <stdint.h>

#include "vision/blob.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CAM_MAX_CAMERAS 8
#define CAM_SERIAL_MAX 32
#define CAM_OPTION_MAX 256

/* What a frame carries. */
enum cam_payload {
	CAM_PAYLOAD_IMAGE = 0,   /* full 8-bit grayscale image */
	CAM_PAYLOAD_STRIPES = 1, /* thresholded runs (TrackIR-family cameras) */
};

/* Per-frame flags. */
enum cam_frame_flag {
	CAM_FRAME_TEST_PATTERN = 1u << 0, /* camera-generated test pattern */
	CAM_FRAME_CORRUPT = 1u << 1,      /* transfer error; content unusable */
};

/* One camera frame, handed to the core by dispatch(). Everything it points
 * to is borrowed and valid only during the deliver callback; the core copies
 * what it keeps. */
struct cam_frame {
	int cam;                 /* camera index, 0..count-1 */
	uint32_t sync_id;        /* id of the sync pulse that triggered the exposure */
	uint64_t t_exposure_ns;  /* mid-exposure */
	uint64_t t_available_ns; /* the whole frame was in the backend's hands */
	uint32_t flags;          /* enum cam_frame_flag */
	enum cam_payload payload;
	int width, height;
	/* CAM_PAYLOAD_IMAGE */
	const uint8_t *pixels;
	size_t stride;
	/* CAM_PAYLOAD_STRIPES: sorted by y then x0 */
	const struct blob_stripe *stripes;
	size_t nstripes;
};

/* A sync event the core passes to backends that are triggered in software
 * (sim, images, replay); the same struct sync.h delivers. */
struct sync_event;

/* Called by dispatch() once per frame, in the core's thread. Returns 0, or
 * -errno to make dispatch() stop and return that error. */
typedef int (*cam_deliver_fn)(void *ctx, const struct cam_frame *f);

/* Settable parameters (cam_ops.set). Values are integers in these units. */
enum cam_param {
	CAM_PARAM_EXPOSURE_US = 0, /* exposure time, microseconds */
	CAM_PARAM_THRESHOLD = 1,   /* stripe / blob threshold, DN 0..255 */
	CAM_PARAM_FPS = 2,         /* frame rate, Hz */
	CAM_PARAM_ILLUMINATION = 3,/* IR illuminator level, 0..100 % */
	CAM_PARAM_TEST_PATTERN = 4,/* 0 off, 1 on */
	CAM_PARAM_PAYLOAD = 5,     /* enum cam_payload the camera should send */
};

/* Static description of one camera. */
struct cam_info {
	char serial[CAM_SERIAL_MAX];
	int width, height;
	enum cam_payload payload; /* what it currently sends */
};

/* Health counters of one camera since start(). */
struct cam_health {
	int connected;            /* 1 if the device is present */
	uint32_t frames;          /* frames delivered */
	uint32_t dropped;         /* frames the backend knows it lost (gaps, errors) */
	uint32_t errors;          /* transfer or decode errors */
	uint64_t t_last_frame_ns; /* t_available_ns of the latest frame, 0 if none */
};

/* Backend configuration, filled by the daemon from its config table. Every
 * backend reads the fields it knows and ignores the rest. Strings are
 * copied by create(). */
struct cam_config {
	int count;                     /* cameras wanted; 0 = what the backend has */
	int fps;                       /* frame rate, Hz */
	int exposure_us;
	int threshold;
	enum cam_payload payload;      /* preferred payload */
	char source[CAM_OPTION_MAX];   /* images: frame folder; flex3: firmware file */
	char script[64];               /* sim: performer script name */
	double cadence_hz;             /* sim: walking cadence */
	uint64_t seed;                 /* sim: noise seed */
	int strays;                    /* sim: stray reflections per camera */
	int loop;                      /* images: start over at the end */
	char markerset[CAM_OPTION_MAX];/* sim: marker-set file the performer wears */
	char faults[CAM_OPTION_MAX];   /* sim: injected faults (hal/cam_sim.h) */
};

struct cam_ops;

/* The base every backend embeds first. */
struct cam_dev {
	const struct cam_ops *ops;
};

struct cam_ops {
	const char *name;        /* "sim", "images", "flex3" */
	const char *description; /* one line for --help */
	/* Opens the cameras. On failure *out is untouched and err (if not NULL,
	 * errlen bytes) holds a one-line reason. */
	int (*create)(struct cam_dev **out, const struct cam_config *cfg, char *err, size_t errlen);
	void (*destroy)(struct cam_dev *dev);
	/* Number of cameras (fixed between create and destroy). */
	int (*count)(struct cam_dev *dev);
	int (*info)(struct cam_dev *dev, int cam, struct cam_info *out);
	int (*start)(struct cam_dev *dev);
	int (*stop)(struct cam_dev *dev);
	/* A file descriptor that is readable when dispatch() has frames, or -1
	 * if the core should call dispatch() on every loop turn. */
	int (*poll_fd)(struct cam_dev *dev);
	/* Hands every ready frame to fn, in the core's thread. Returns the
	 * number of frames delivered or -errno; -ENODATA when a finite source
	 * (a frame folder) has nothing more to play. */
	int (*dispatch)(struct cam_dev *dev, cam_deliver_fn fn, void *ctx);
	/* Optional (NULL for hardware-triggered cameras): a sync pulse
	 * happened; a software-triggered backend makes the frames of that
	 * pulse ready for dispatch(). -ENODATA: a finite source has no frames
	 * for this pulse or any later one. */
	int (*trigger)(struct cam_dev *dev, const struct sync_event *ev);
	/* Sets a parameter on camera cam (-1 = all). -EINVAL for a bad value,
	 * -EOPNOTSUPP if the backend lacks it. */
	int (*set)(struct cam_dev *dev, int cam, enum cam_param p, int value);
	int (*health)(struct cam_dev *dev, int cam, struct cam_health *out);
};

/* Defaults: count 0, 100 fps, exposure 2000 us, threshold 32, image payload,
 * script "perform", cadence 1.8 Hz, seed 1, no strays, no loop. */
void cam_config_default(struct cam_config *cfg);

#ifdef __cplusplus
}
#endif
#endif
