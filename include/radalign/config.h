/* The radalign configuration file (JSON): the radar and its layout, the
 * LiDAR, the target description, the rough calibration and the registration,
 * guidance and detection settings. Every error names the JSON path. */
#ifndef RADALIGN_CONFIG_H
#define RADALIGN_CONFIG_H

#include <stddef.h>

#include "radalign/lidar_target.h"
#include "radalign/register.h"
#include "radalign/target.h"

struct ra_config {
	char radar_layout[256];   /* a shipped layout name or a layout JSON file */
	unsigned radar_sensor_id;
	char lidar_model[16];     /* "auto", "hdl32e", "vlp16" */
	struct ra_target target;
	struct ra_reg_opts reg;   /* reg.init is the rough calibration */
	struct ra_lidar_target_opts lidar_target;
	struct ra_guidance_opts guidance;
};

void ra_config_default(struct ra_config *c);
int ra_config_parse(const char *json, struct ra_config *c, char *err, size_t errlen);
int ra_config_read_file(const char *path, struct ra_config *c, char *err, size_t errlen);

#endif
