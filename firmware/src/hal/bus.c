/* bus.c - defaults of the CAN transport configuration. */
#include "hal/bus.h"

#include <string.h>

void bus_config_default(struct bus_config *cfg)
{
	memset(cfg, 0, sizeof *cfg);
	strcpy(cfg->ifname, "can0");
}
