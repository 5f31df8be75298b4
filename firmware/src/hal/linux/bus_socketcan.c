/* bus_socketcan.c - the booth bus on Linux SocketCAN (CAN_RAW), with the
 * kernel doing the receive filtering (CAN_RAW_FILTER). bus_socketcan_ops,
 * name "socketcan"; bus_config.ifname is the interface ("can0").
 *
 * open() fails with -EAFNOSUPPORT where the kernel has no AF_CAN and
 * -ENODEV where the interface does not exist, each with a one-line reason.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "hal/bus.h"

struct bus_socketcan {
	struct bus_dev dev;
	int fd;
};

const struct bus_ops bus_socketcan_ops;

#define to_can(d) ((struct bus_socketcan *)((char *)(d) - offsetof(struct bus_socketcan, dev)))

static uint64_t now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static int can_open(struct bus_dev **out, const struct bus_config *cfg, char *err, size_t errlen)
{
	struct can_filter filters[BUS_MAX_FILTERS];
	struct sockaddr_can addr;
	struct ifreq ifr;
	struct bus_socketcan *c;
	int fd, rc, on;
	can_err_mask_t errmask = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_RESTARTED;

	if (cfg->nfilters < 0 || cfg->nfilters > BUS_MAX_FILTERS) {
		snprintf(err, errlen, "socketcan: %d filters (0..%d)", cfg->nfilters,
			 BUS_MAX_FILTERS);
		return -EINVAL;
	}
	if (strlen(cfg->ifname) == 0 || strlen(cfg->ifname) >= IFNAMSIZ) {
		snprintf(err, errlen, "socketcan: interface name '%s' must be 1..%d characters",
			 cfg->ifname, IFNAMSIZ - 1);
		return -EINVAL;
	}
	fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
	if (fd < 0) {
		rc = -errno;
		snprintf(err, errlen, "socketcan: no CAN_RAW socket: %s%s", strerror(-rc),
			 rc == -EAFNOSUPPORT ? " (kernel without AF_CAN: modprobe can-raw)" : "");
		return rc;
	}
	memset(&ifr, 0, sizeof(ifr));
	memcpy(ifr.ifr_name, cfg->ifname, strlen(cfg->ifname));
	if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
		rc = errno == ENODEV ? -ENODEV : -errno;
		snprintf(err, errlen, "socketcan: interface %s: %s", cfg->ifname, strerror(errno));
		goto err_close_fd;
	}
	for (int i = 0; i < cfg->nfilters; i++) {
		const struct bus_filter *bf = &cfg->filters[i];
		/* A filter names the frame format too: 11-bit ids match only
		 * standard frames, larger ones only extended frames. */
		int eff = bf->id > CAN_SFF_MASK;
		filters[i].can_id = bf->id | (eff ? CAN_EFF_FLAG : 0);
		filters[i].can_mask = (bf->mask & (eff ? CAN_EFF_MASK : CAN_SFF_MASK)) |
				      CAN_EFF_FLAG | CAN_RTR_FLAG;
	}
	if (cfg->nfilters &&
	    setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters,
		       (socklen_t)(sizeof(filters[0]) * (size_t)cfg->nfilters)) < 0) {
		rc = -errno;
		snprintf(err, errlen, "socketcan: %s: CAN_RAW_FILTER: %s", cfg->ifname,
			 strerror(-rc));
		goto err_close_fd;
	}
	on = cfg->loopback ? 1 : 0;
	if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &on, sizeof(on)) < 0 ||
	    setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errmask, sizeof(errmask)) < 0) {
		rc = -errno;
		snprintf(err, errlen, "socketcan: %s: socket options: %s", cfg->ifname,
			 strerror(-rc));
		goto err_close_fd;
	}
	memset(&addr, 0, sizeof(addr));
	addr.can_family = AF_CAN;
	addr.can_ifindex = ifr.ifr_ifindex;
	if (bind(fd, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
		rc = -errno;
		snprintf(err, errlen, "socketcan: bind %s: %s", cfg->ifname, strerror(-rc));
		goto err_close_fd;
	}
	c = calloc(1, sizeof(*c));
	if (!c) {
		rc = -ENOMEM;
		goto err_close_fd;
	}
	c->fd = fd;
	c->dev.ops = &bus_socketcan_ops;
	*out = &c->dev;
	return 0;

err_close_fd:
	close(fd);
	return rc;
}

static void can_close(struct bus_dev *dev)
{
	struct bus_socketcan *c = to_can(dev);
	close(c->fd);
	free(c);
}

static int can_send(struct bus_dev *dev, const struct bus_frame *f)
{
	struct bus_socketcan *c = to_can(dev);
	struct can_frame cf;
	ssize_t n;

	if (f->dlc > 8 || (f->flags & BUS_FRAME_ERROR) ||
	    ((f->flags & BUS_FRAME_EXTENDED) ? f->id > CAN_EFF_MASK : f->id > CAN_SFF_MASK))
		return -EINVAL;
	memset(&cf, 0, sizeof(cf));
	cf.can_id = f->id | ((f->flags & BUS_FRAME_EXTENDED) ? CAN_EFF_FLAG : 0) |
		    ((f->flags & BUS_FRAME_RTR) ? CAN_RTR_FLAG : 0);
	cf.can_dlc = f->dlc;
	memcpy(cf.data, f->data, 8);
	n = write(c->fd, &cf, sizeof(cf));
	if (n < 0)
		return (errno == EAGAIN || errno == ENOBUFS) ? -EAGAIN : -errno;
	return n == (ssize_t)sizeof(cf) ? 0 : -EIO;
}

static int can_receive(struct bus_dev *dev, struct bus_frame *f, int timeout_ms)
{
	struct bus_socketcan *c = to_can(dev);
	struct pollfd p = {c->fd, POLLIN, 0};
	struct can_frame cf;
	ssize_t n;
	int rc = poll(&p, 1, timeout_ms);

	if (rc < 0)
		return -errno;
	if (rc == 0)
		return 0;
	n = read(c->fd, &cf, sizeof(cf));
	if (n < 0)
		return errno == EAGAIN ? 0 : -errno;
	if (n != (ssize_t)sizeof(cf) || cf.can_dlc > 8)
		return -EBADMSG;
	memset(f, 0, sizeof(*f));
	f->t_ns = now_ns();
	if (cf.can_id & CAN_ERR_FLAG) {
		f->flags = BUS_FRAME_ERROR;
		f->id = cf.can_id & CAN_ERR_MASK;
	} else {
		f->flags = (uint8_t)(((cf.can_id & CAN_EFF_FLAG) ? BUS_FRAME_EXTENDED : 0) |
				     ((cf.can_id & CAN_RTR_FLAG) ? BUS_FRAME_RTR : 0));
		f->id = cf.can_id & ((cf.can_id & CAN_EFF_FLAG) ? CAN_EFF_MASK : CAN_SFF_MASK);
	}
	f->dlc = cf.can_dlc;
	memcpy(f->data, cf.data, 8);
	return 1;
}

static int can_poll_fd(struct bus_dev *dev)
{
	return to_can(dev)->fd;
}

const struct bus_ops bus_socketcan_ops = {
	.name = "socketcan",
	.description = "Linux SocketCAN CAN_RAW with kernel receive filters (ifname can0)",
	.open = can_open,
	.close = can_close,
	.send = can_send,
	.receive = can_receive,
	.poll_fd = can_poll_fd,
};
