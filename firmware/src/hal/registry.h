/* registry.h - the backends this build has, by device kind, found by the
 * name the config gives (cam.backend = sim). Real hardware backends are in
 * the lists only when CMake built them (DOPPEL_HW_BACKENDS); call sites never
 * carry #ifdefs. */
#ifndef DOPPEL_HAL_REGISTRY_H
#define DOPPEL_HAL_REGISTRY_H

#include "hal/bus.h"
#include "hal/cam.h"
#include "hal/sync.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The ops table called name, or NULL if this build has no such backend. */
const struct cam_ops *registry_cam(const char *name);
const struct sync_ops *registry_sync(const char *name);
const struct bus_ops *registry_bus(const char *name);

/* NULL-terminated lists of every backend of a kind, in preference order
 * (the first is the default). */
const struct cam_ops *const *registry_cams(void);
const struct sync_ops *const *registry_syncs(void);
const struct bus_ops *const *registry_buses(void);

/* Writes the names of a kind's backends as "sim, images, replay" into buf;
 * kind is "cam", "sync" or "bus". Returns buf. */
const char *registry_names(const char *kind, char *buf, size_t len);

/* The backends (defined in their own files). */
extern const struct cam_ops cam_sim_ops;
extern const struct cam_ops cam_images_ops;
extern const struct cam_ops cam_flex3_ops;
extern const struct sync_ops sync_sim_ops;
extern const struct sync_ops sync_gpiod_ops;
extern const struct bus_ops bus_sim_ops;
extern const struct bus_ops bus_socketcan_ops;

#ifdef __cplusplus
}
#endif
#endif
