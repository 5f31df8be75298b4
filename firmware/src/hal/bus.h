/* bus.h - raw CAN transport backends (sim socketpair, socketcan), chosen by
 * name through hal/registry.h. The booth's messages on top of it (ids,
 * signals, the DBC file) are hal/booth_bus.h; this layer moves frames only.
 *
 * A backend embeds struct bus_dev as its first member (linuxptp style).
 * Functions return 0 (or a count) or -errno.
 */
#ifndef DOPPEL_HAL_BUS_H
#define DOPPEL_HAL_BUS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define BUS_OPTION_MAX 128
#define BUS_MAX_FILTERS 16

enum bus_frame_flag {
	BUS_FRAME_EXTENDED = 1u << 0, /* 29-bit identifier */
	BUS_FRAME_RTR = 1u << 1,      /* remote transmission request */
	BUS_FRAME_ERROR = 1u << 2,    /* error frame (received only) */
};

struct bus_frame {
	uint32_t id;     /* 11-bit, or 29-bit with BUS_FRAME_EXTENDED */
	uint8_t flags;   /* enum bus_frame_flag */
	uint8_t dlc;     /* 0..8 */
	uint8_t data[8];
	uint64_t t_ns;   /* receive time (CLOCK_MONOTONIC); ignored by send() */
};

/* Receive filter: a frame passes if (frame.id & mask) == (id & mask). */
struct bus_filter {
	uint32_t id, mask;
};

struct bus_config {
	char ifname[BUS_OPTION_MAX]; /* socketcan: "can0"; sim: peer name or "" */
	int nfilters;                /* 0 = receive everything */
	struct bus_filter filters[BUS_MAX_FILTERS];
	int loopback;                /* receive our own frames */
};

struct bus_ops;

struct bus_dev {
	const struct bus_ops *ops;
};

struct bus_ops {
	const char *name;        /* "sim", "socketcan" */
	const char *description; /* one line for --help */
	/* On failure *out is untouched and err holds a one-line reason;
	 * -EAFNOSUPPORT where the kernel lacks AF_CAN. */
	int (*open)(struct bus_dev **out, const struct bus_config *cfg, char *err, size_t errlen);
	void (*close)(struct bus_dev *dev);
	/* Sends one frame. -EINVAL for a bad id/dlc, -EAGAIN if the queue is full. */
	int (*send)(struct bus_dev *dev, const struct bus_frame *f);
	/* Receives one frame, waiting up to timeout_ms (0 = do not wait, -1 =
	 * forever). 1 if a frame was stored, 0 on timeout, or -errno. */
	int (*receive)(struct bus_dev *dev, struct bus_frame *f, int timeout_ms);
	/* Readable when receive() has a frame. */
	int (*poll_fd)(struct bus_dev *dev);
};

void bus_config_default(struct bus_config *cfg);

#ifdef __cplusplus
}
#endif
#endif
