/* cam.c - defaults of the camera backend configuration. */
#include "hal/cam.h"

#include <string.h>

void cam_config_default(struct cam_config *cfg)
{
	memset(cfg, 0, sizeof *cfg);
	cfg->fps = 100;
	cfg->exposure_us = 2000;
	cfg->threshold = 32;
	cfg->payload = CAM_PAYLOAD_IMAGE;
	strcpy(cfg->script, "perform");
	cfg->cadence_hz = 1.8;
	cfg->seed = 1;
}
