/* The SocketCAN booth bus on a real kernel interface (vcan0 or $DOPPEL_CAN_IF):
 * kernel filters pass commands and drop other ids, loopback, frame bytes.
 * Skips (77) where the kernel has no AF_CAN or the interface is missing. */
#define _GNU_SOURCE
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "../common/check.h"
#include "hal/booth_bus.h"
#include "hal/bus.h"

extern const struct bus_ops bus_socketcan_ops;

int main(void)
{
	const char *ifname = getenv("DOPPEL_CAN_IF") ? getenv("DOPPEL_CAN_IF") : "vcan0";
	struct bus_config box, booth;
	struct bus_dev *a, *b;
	struct bus_frame f, g;
	char err[256];
	size_t n;
	const uint32_t *rx = booth_bus_rx_ids(&n);
	int rc;

	memset(&box, 0, sizeof(box));
	snprintf(box.ifname, sizeof(box.ifname), "%s", ifname);
	for (size_t i = 0; i < n; i++) {
		box.filters[i].id = rx[i];
		box.filters[i].mask = 0x7ff;
	}
	box.nfilters = (int)n;
	rc = bus_socketcan_ops.open(&a, &box, err, sizeof(err));
	if (rc == -EAFNOSUPPORT || rc == -ENODEV || rc == -EPROTONOSUPPORT) {
		printf("SKIP: %s (needs AF_CAN and %s: modprobe vcan; ip link add dev vcan0 type "
		       "vcan; ip link set up vcan0)\n",
		       err, ifname);
		return 77;
	}
	CHECK_EQ_INT(rc, 0);
	if (rc) {
		fprintf(stderr, "%s\n", err);
		return check_exit("firmware_bus_socketcan_test");
	}
	memset(&booth, 0, sizeof(booth));
	snprintf(booth.ifname, sizeof(booth.ifname), "%s", ifname);
	CHECK_EQ_INT(bus_socketcan_ops.open(&b, &booth, err, sizeof(err)), 0);

	check_case = "filtered id does not reach the box";
	memset(&f, 0, sizeof(f));
	f.id = 0x123;
	f.dlc = 2;
	CHECK_EQ_INT(bus_socketcan_ops.send(b, &f), 0);
	CHECK_EQ_INT(bus_socketcan_ops.receive(a, &g, 100), 0);

	check_case = "a command does";
	{
		struct booth_command c;
		memset(&c, 0, sizeof(c));
		c.kind = BOOTH_CMD_ILLUMINATOR;
		c.u.illuminator.level_pct = 42;
		CHECK_EQ_INT(booth_bus_encode_command(&c, &f, err, sizeof(err)), 0);
	}
	CHECK_EQ_INT(bus_socketcan_ops.send(b, &f), 0);
	CHECK_EQ_INT(bus_socketcan_ops.receive(a, &g, 1000), 1);
	CHECK_EQ_INT(g.id, BOOTH_MSG_ILLUMINATOR);
	CHECK_EQ_INT(g.dlc, 2);
	CHECK_EQ_INT(g.data[0], 42);

	check_case = "extended frame and bad frames";
	f.id = 0x1234567;
	f.flags = BUS_FRAME_EXTENDED;
	CHECK_EQ_INT(bus_socketcan_ops.send(a, &f), 0);
	CHECK_EQ_INT(bus_socketcan_ops.receive(b, &g, 1000), 1);
	CHECK_EQ_INT(g.id, 0x1234567);
	CHECK(g.flags & BUS_FRAME_EXTENDED);
	f.flags = 0;
	f.id = 0x800;
	CHECK_EQ_INT(bus_socketcan_ops.send(a, &f), -EINVAL);

	bus_socketcan_ops.close(a);
	bus_socketcan_ops.close(b);
	return check_exit("firmware_bus_socketcan_test");
}
