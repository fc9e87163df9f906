/* The streaming core: radar CAN frames and LiDAR packets in, in time order;
 * decoded cycles and revolutions, the target found in each revolution,
 * pairs, rest groups and correspondences out. `radalign register` feeds it
 * from recordings; the daemon will feed it from the live drivers. All its
 * memory is taken at ra_core_init. */
#ifndef RADALIGN_CORE_H
#define RADALIGN_CORE_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/can_source.h"
#include "radalign/config.h"
#include "radalign/lidar_source.h"
#include "radalign/radar.h"
#include "radalign/register.h"
#include "radalign/velodyne.h"

#define RA_CORE_MAX_CORR 4096
#define RA_CORE_MAX_GROUPS 8192
#define RA_CORE_REV_POINTS 120000
#define RA_CORE_MAX_GROUND 72000 /* revolutions kept for the ground (2 h at 10 Hz) */

/* The ground plane seen in one revolution (LiDAR frame). */
struct ra_ground_obs {
	double t;
	float n[3];     /* unit normal, up */
	float share;    /* of the points within range on the plane */
	float height;   /* the sensor above the plane, m */
	uint8_t target; /* the target was found in this revolution */
};

struct ra_core_stats {
	unsigned long revolutions, targets_found, radar_cycles, lidar_packets, lidar_refused, can_refused;
	unsigned long lt_status[8]; /* revolutions by ra_lidar_target_status */
	double find_ms_max, find_ms_sum;
	unsigned long bad_log_lines;
};

struct ra_core {
	struct ra_config cfg;
	struct ra_radar_decoder radar;
	struct ra_radar_cycle cycle;
	struct ra_velo_decoder velo;
	struct ra_velo_point pkt[RA_VELO_MAX_POINTS];
	struct ra_lidar_pt *cloud;
	size_t n_cloud;
	struct ra_lidar_target_ctx *finder; /* the target finder's memory */
	bool rev_open;
	double rev_t0, rev_t1;
	struct ra_registrar reg;
	struct ra_corr *corr;
	struct ra_reg_group *groups;
	struct ra_ground_obs *ground;
	size_t n_ground;
	struct ra_core_stats stats;
	bool ground_only;  /* revolutions give the ground plane only (the drive) */
	/* called after each accepted rest group (may be NULL) */
	void (*on_group)(struct ra_core *c, const struct ra_reg_group *g, void *ctx);
	void *ctx;
};

/* lay: the radar layout (from the config's name or file). -errno and err. */
int ra_core_init(struct ra_core *c, const struct ra_config *cfg, const struct ra_radar_layout *lay, char *err,
		 size_t errlen);
void ra_core_can(struct ra_core *c, const struct ra_can_frame *f);
void ra_core_lidar(struct ra_core *c, const struct ra_lidar_packet *p);
void ra_core_finish(struct ra_core *c);
/* Forget the session so far (a new routine), keeping the memory. */
void ra_core_reset(struct ra_core *c);
void ra_core_free(struct ra_core *c);

/* The configuration file at path (over the defaults, into *cfg), its radar
 * layout, and the core built from them. -errno and err. */
int ra_core_open_config(struct ra_core *c, const char *path, struct ra_config *cfg, char *err, size_t errlen);

/* Run a radar log and a LiDAR pcap through the core, merged by time, then
 * finish it. -errno and err when a file cannot be opened. */
int ra_core_run_files(struct ra_core *c, const char *can, const char *lidar, char *err, size_t errlen);

/* A layout by shipped name or from a JSON file. */
int ra_layout_load(const char *spec, struct ra_radar_layout *l, char *err, size_t errlen);

#endif
