/* libFuzzer: doppel-capd's configuration file (INI, libinih, validated key
 * by key against the table in app/config.c) and the sim's fault list.
 * Any text must load or be refused with a "FILE:LINE: ..." reason; a
 * refused file must leave the configuration exactly as it was; a loaded
 * one must pass or fail config_validate() cleanly, and its camera.faults
 * must parse or be refused with a reason. The first line is also tried as
 * a --set KEY=VALUE override. */
#define _GNU_SOURCE
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "app/config.h"
#include "hal/cam_sim.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int memfd = -1;
static char path[64];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct capd_config def, c;
	char err[CONFIG_ERR_MAX] = "";
	if (size > 65536)
		return 0;
	if (memfd < 0) {
		memfd = memfd_create("capd.conf", 0);
		if (memfd < 0)
			abort();
		snprintf(path, sizeof(path), "/proc/self/fd/%d", memfd);
	}
	if (ftruncate(memfd, 0) || pwrite(memfd, data, size, 0) != (ssize_t)size)
		abort();
	config_default(&def);
	c = def;
	int rc = config_load(&c, path, err, sizeof(err));
	if (rc) {
		if (memcmp(&c, &def, sizeof(c)) || strncmp(err, path, strlen(path)))
			abort(); /* refused: unchanged, and the reason names the file */
	} else {
		err[0] = '\0';
		if (config_validate(&c, err, sizeof(err)) && !err[0])
			abort();
		if (c.camera_faults[0]) {
			struct cam_sim_fault f[8];
			err[0] = '\0';
			if (cam_sim_parse_faults(c.camera_faults, 3, f, 8, err, sizeof(err)) < 0 && !err[0])
				abort();
		}
		char changed[1024];
		(void)config_restart_needed(&def, &c, changed, sizeof(changed));
	}
	/* The first line as KEY=VALUE (a --set override). */
	char line[CONFIG_STR_MAX + 128];
	size_t n = 0;
	while (n < size && n < sizeof(line) - 1 && data[n] != '\n')
		n++;
	memcpy(line, data, n);
	line[n] = '\0';
	char *eq = strchr(line, '=');
	if (eq) {
		*eq = '\0';
		c = def;
		err[0] = '\0';
		if (config_set(&c, line, eq + 1, err, sizeof(err)) && !err[0])
			abort();
	}
	return 0;
}
