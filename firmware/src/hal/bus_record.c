/* bus_record.c - candump recorder around a bus (see bus_record.h). */
#define _POSIX_C_SOURCE 200809L
#include "hal/bus_record.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hal/candump.h"

struct bus_rec {
	struct bus_dev dev;
	struct bus_dev *inner;
	struct candump_writer *w;
	char iface[CANDUMP_IFACE_MAX + 1];
	unsigned long lost;
};

static const struct bus_ops bus_record_ops;

#define to_rec(d) ((struct bus_rec *)(d))

static void log_frame(struct bus_rec *r, const struct bus_frame *f)
{
	struct candump_record rec;
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	memset(&rec, 0, sizeof(rec));
	rec.t_ns = (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
	memcpy(rec.iface, r->iface, sizeof(rec.iface));
	rec.frame = *f;
	if (candump_writer_write(r->w, &rec))
		r->lost++;
}

int bus_record_wrap(struct bus_dev **out, struct bus_dev *inner, const char *path,
		    const char *iface, char *err, size_t errlen)
{
	struct bus_rec *r;
	size_t n = strlen(iface);
	int rc;

	if (n == 0 || n > CANDUMP_IFACE_MAX || strpbrk(iface, " \t\n")) {
		snprintf(err, errlen, "bus record: interface name '%s' must be 1..%d characters "
			 "without spaces", iface, CANDUMP_IFACE_MAX);
		return -EINVAL;
	}
	r = calloc(1, sizeof(*r));
	if (!r)
		return -ENOMEM;
	rc = candump_writer_open(&r->w, path, err, errlen);
	if (rc) {
		free(r);
		return rc;
	}
	memcpy(r->iface, iface, n + 1);
	r->inner = inner;
	r->dev.ops = &bus_record_ops;
	*out = &r->dev;
	return 0;
}

unsigned long bus_record_lost(struct bus_dev *dev)
{
	return dev && dev->ops == &bus_record_ops ? to_rec(dev)->lost : 0;
}

static int rec_open(struct bus_dev **out, const struct bus_config *cfg, char *err, size_t errlen)
{
	(void)out;
	(void)cfg;
	snprintf(err, errlen, "bus record: wraps an open bus (bus_record_wrap)");
	return -EOPNOTSUPP;
}

static void rec_close(struct bus_dev *dev)
{
	struct bus_rec *r = to_rec(dev);
	char err[256];

	r->inner->ops->close(r->inner);
	if (candump_writer_close(r->w, err, sizeof(err)))
		fprintf(stderr, "bus record: %s\n", err);
	free(r);
}

static int rec_send(struct bus_dev *dev, const struct bus_frame *f)
{
	struct bus_rec *r = to_rec(dev);
	int rc = r->inner->ops->send(r->inner, f);
	if (rc == 0)
		log_frame(r, f);
	return rc;
}

static int rec_receive(struct bus_dev *dev, struct bus_frame *f, int timeout_ms)
{
	struct bus_rec *r = to_rec(dev);
	int rc = r->inner->ops->receive(r->inner, f, timeout_ms);
	if (rc == 1)
		log_frame(r, f);
	return rc;
}

static int rec_poll_fd(struct bus_dev *dev)
{
	struct bus_rec *r = to_rec(dev);
	return r->inner->ops->poll_fd(r->inner);
}

static const struct bus_ops bus_record_ops = {
	.name = "record",
	.description = "candump recorder around another bus",
	.open = rec_open,
	.close = rec_close,
	.send = rec_send,
	.receive = rec_receive,
	.poll_fd = rec_poll_fd,
};
