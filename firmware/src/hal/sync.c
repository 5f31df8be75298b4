/* sync.c - defaults of the sync backend configuration. */
#include "hal/sync.h"

#include <string.h>

void sync_config_default(struct sync_config *cfg)
{
	memset(cfg, 0, sizeof *cfg);
	cfg->role = SYNC_MASTER;
	cfg->fps = 100;
	cfg->exposure_us = 2000;
	cfg->strobe_lead_us = 100;
	strcpy(cfg->chip, "gpiochip0");
	cfg->sync_line = 0;
	cfg->strobe_line = -1;
	cfg->seed = 1;
}
