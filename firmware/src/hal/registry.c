/* registry.c - the backend lists. The only #ifdefs on hardware in the
 * daemon are here: CMake defines DOPPEL_HAVE_* for each real backend it
 * builds (DOPPEL_HW_BACKENDS). */
#include "hal/registry.h"

#include <stdio.h>
#include <string.h>

static const struct cam_ops *const cams[] = {
	&cam_sim_ops,
	&cam_images_ops,
#ifdef DOPPEL_HAVE_LIBUSB
	&cam_flex3_ops,
#endif
	NULL,
};

static const struct sync_ops *const syncs[] = {
	&sync_sim_ops,
#ifdef DOPPEL_HAVE_GPIOD
	&sync_gpiod_ops,
#endif
	NULL,
};

static const struct bus_ops *const buses[] = {
#ifdef DOPPEL_HAVE_BUS_SIM
	&bus_sim_ops,
#endif
#ifdef DOPPEL_HAVE_SOCKETCAN
	&bus_socketcan_ops,
#endif
	NULL,
};

const struct cam_ops *const *registry_cams(void) { return cams; }
const struct sync_ops *const *registry_syncs(void) { return syncs; }
const struct bus_ops *const *registry_buses(void) { return buses; }

/* The three lists have the same shape: an array of pointers to structs whose
 * first member is the name. */
#define FIND(list, name)                                       \
	do {                                                   \
		if (!(name))                                   \
			return NULL;                           \
		for (size_t i = 0; (list)[i]; i++)             \
			if (strcmp((list)[i]->name, (name)) == 0) \
				return (list)[i];              \
		return NULL;                                   \
	} while (0)

const struct cam_ops *registry_cam(const char *name) { FIND(cams, name); }
const struct sync_ops *registry_sync(const char *name) { FIND(syncs, name); }
const struct bus_ops *registry_bus(const char *name) { FIND(buses, name); }

const char *registry_names(const char *kind, char *buf, size_t len)
{
	size_t used = 0;
	if (!len)
		return buf;
	buf[0] = '\0';
#define JOIN(list)                                                                   \
	for (size_t i = 0; (list)[i]; i++) {                                         \
		int n = snprintf(buf + used, len - used, "%s%s", i ? ", " : "", (list)[i]->name); \
		if (n < 0 || (size_t)n >= len - used)                                \
			break;                                                       \
		used += (size_t)n;                                                   \
	}
	if (strcmp(kind, "cam") == 0) {
		JOIN(cams)
	} else if (strcmp(kind, "sync") == 0) {
		JOIN(syncs)
	} else if (strcmp(kind, "bus") == 0) {
		JOIN(buses)
	}
#undef JOIN
	if (!buf[0])
		snprintf(buf, len, "(none)");
	return buf;
}
