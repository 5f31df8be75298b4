/* bus_record.h - records a booth bus in the candump log format.
 *
 * bus_record_wrap() puts a recorder around any open bus (sim or
 * socketcan): every frame sent or received through the returned bus_dev is
 * passed on unchanged and also written to a candump log (hal/candump.h)
 * with the wall-clock time, as `candump -l` does. Frames the box sent and
 * frames it received are both in the log; replaying it through the sim bus
 * ("replay:FILE") with the daemon's receive filters delivers the received
 * ones again. The log is written atomically: it appears at path when the
 * wrapped bus is closed (a crash leaves the previous file).
 */
#ifndef DOPPEL_HAL_BUS_RECORD_H
#define DOPPEL_HAL_BUS_RECORD_H

#include <stddef.h>

#include "hal/bus.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Wraps inner (ownership moves to the wrapper: closing *out closes inner).
 * iface is the interface name written in the log ("can0"). On failure
 * inner is left open and untouched, err says why. 0 or -errno. */
int bus_record_wrap(struct bus_dev **out, struct bus_dev *inner, const char *path,
		    const char *iface, char *err, size_t errlen);

/* Frames that could not be written to the log (a full disk); the bus
 * keeps working without them. */
unsigned long bus_record_lost(struct bus_dev *dev);

#ifdef __cplusplus
}
#endif
#endif
