/* bus_sim.h - the booth bus's simulated twin (bus_sim_ops, name "sim").
 *
 * open() makes a socketpair (AF_UNIX, SOCK_SEQPACKET): the box's end is the
 * bus_dev, the other end is the "booth" side. bus_config.ifname selects who
 * drives the booth side:
 *
 *   "" or a name       the caller: bus_sim_peer_fd() returns that end, and
 *                      bus_sim_peer_send()/bus_sim_peer_receive() talk on it
 *                      (tests, the booth-controller twin);
 *   "replay:FILE"      a thread plays FILE (a candump log, hal/candump.h) into
 *                      the box at the log's pace, from open() on, and drains
 *                      what the box sends. The whole log is read and checked
 *                      at open(): a bad line fails open() with "FILE:LINE: why".
 *
 * Receive filters and loopback behave as CAN_RAW's do. One message on the
 * socketpair is 16 bytes: id (u32 LE), flags, dlc, 2 zero bytes, 8 data.
 */
#ifndef DOPPEL_HAL_SIM_BUS_SIM_H
#define DOPPEL_HAL_SIM_BUS_SIM_H

#include "hal/bus.h"

#ifdef __cplusplus
extern "C" {
#endif

#define BUS_SIM_REPLAY_PREFIX "replay:"
#define BUS_SIM_REPLAY_MAX 1000000 /* records a replayed log may hold */

extern const struct bus_ops bus_sim_ops;

/* The booth end of a sim bus opened without "replay:"; -1 otherwise. The
 * fd stays owned by dev. */
int bus_sim_peer_fd(struct bus_dev *dev);

/* Booth side: send one frame to the box, or receive one the box sent
 * (waiting up to timeout_ms; 1 = frame, 0 = timeout). 0/1 or -errno. */
int bus_sim_peer_send(int peer_fd, const struct bus_frame *f);
int bus_sim_peer_receive(int peer_fd, struct bus_frame *f, int timeout_ms);

#ifdef __cplusplus
}
#endif
#endif
