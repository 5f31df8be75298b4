/* notify.h - the systemd notification protocol (sd_notify(3)) without
 * libsystemd: one datagram to the AF_UNIX socket named by $NOTIFY_SOCKET.
 *
 * The daemon calls notify_ready() once it streams, notify_watchdog() from
 * its main loop at least twice per WatchdogSec (notify_watchdog_usec()
 * tells the interval systemd expects), notify_reloading()/notify_ready()
 * around a SIGHUP reload, notify_stopping() on shutdown, and
 * notify_status() for the line `systemctl status` shows.
 *
 * Outside systemd ($NOTIFY_SOCKET unset) every call does nothing and
 * returns 0. Otherwise 0 or -errno (a bad socket path: -EINVAL). The calls
 * never block and are async-signal-safe except notify_status() (snprintf).
 */
#ifndef DOPPEL_HAL_LINUX_NOTIFY_H
#define DOPPEL_HAL_LINUX_NOTIFY_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

int notify_ready(void);
int notify_reloading(void);
int notify_stopping(void);
int notify_watchdog(void);
int notify_status(const char *text);

/* Sends a raw state string ("READY=1\nSTATUS=..."). */
int notify_send(const char *state);

/* The watchdog interval systemd asked for ($WATCHDOG_USEC, honouring
 * $WATCHDOG_PID), or 0 if none. Ping at half of it. */
uint64_t notify_watchdog_usec(void);

#ifdef __cplusplus
}
#endif
#endif
