/* SPDX-License-Identifier: Apache-2.0 */
/* The radalign configuration file (JSON): the radar and its layout, the
 * LiDAR, the target description, the rough calibration and the registration,
 * guidance and detection settings. Every error names the JSON path. */
#ifndef RADALIGN_CONFIG_H
#define RADALIGN_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/camera_target.h"
#include "radalign/lidar_target.h"
#include "radalign/register.h"
#include "radalign/target.h"

/* The daemon's section ("daemon"): the live interfaces and the routine. */
struct ra_daemon_config {
	char can_interface[16];     /* radar input and the status frame */
	uint16_t lidar_port;        /* Velodyne data UDP port */
	char lidar_source[16];      /* only datagrams from this IPv4 address ("" any) */
	char state_dir[256];
	char record_dir[256];        /* each routine's input recorded under it ("": off) */
	double sensor_timeout_s;    /* a sensor silent this long is missing */
	double tolerance_deg, k_sigma;
	double drive_s;             /* the drive for the ground plane (its window at most, and the wait for it) */
	double min_drive_s;         /* a shorter drive is no drive (the job's drive finder, drive.h) */
	double drive_wait_s;        /* the drive must begin this long after the last target pose at the latest */
	unsigned bootstrap;
	unsigned min_poses;         /* fewer: the routine fails "target not seen" */
	double collect_idle_s;      /* collection ends when no new pose came for this long (with min_poses) */
	double collect_timeout_s;   /* the routine gives up collecting after this */
	double max_correction_deg;  /* a correction beyond this is "correction too large" */
	uint32_t status_id;         /* with RA_CAN_EFF for a 29-bit id */
	double status_period_s;
	char uds_interface[16];
	uint32_t uds_req, uds_resp, uds_func;
	double s3_timeout_s;
	/* SecurityAccess: the key file ("": off) and what it guards (both by
	 * default when there is a key file) */
	char security_key_file[256];
	bool security_routine, security_clear_dtc;
	unsigned reports_keep;      /* the last routines' reports kept in STATE_DIR/reports (0: none written) */
	bool gpio;                  /* a status line is configured */
	char gpio_chip[64], gpio_name[64];
	int gpio_line;              /* -1: by name */
	bool gpio_active_low;
	double blink_s;
};

/* The camera's part ("calibration.initial_camera", "registration.camera"):
 * used only when a session has camera frames. */
struct ra_camera_config {
	bool have_initial;           /* initial was given: a camera needs it */
	double initial[RA_NCALIB];   /* rough radar ← camera calibration (m, rad) */
	/* registration timing; 0: from the frame rate (ra_core_camera_init) */
	double window_s, lost_s;
	unsigned min_fixes;
	struct ra_camera_target_opts target;
};

/* The vehicle the check is for ("vehicle"), as the report's header names
 * it; every key optional ("" when not given). */
struct ra_vehicle_config {
	char vin[18];             /* 17 characters (ISO 3779: digits and capitals but I, O, Q) */
	char radar_part[64], radar_serial[64];
};

/* calibration.model: the estimator's model (issue #21) */
enum ra_rcs_curve {
	RA_RCS_CURVE_AUTO,    /* "auto": each extension when the data ask for it (ra_two_step_opts.rcs_select,
			       * range_select: the azimuth term, the robust weights, Δr) */
	RA_RCS_CURVE_PAPER,   /* "paper": the paper's two steps, c0 + c2·ψ², as before */
	RA_RCS_CURVE_AZIMUTH, /* "azimuth": c0 + c2·ψ² + c_φ·φ² always, the rest as auto */
};

/* The yaw's check ("check"): the radar's yaw against the thrust line from
 * its Doppler during the drive (job/yaw.c). */
struct ra_yaw_config {
	double tolerance_deg;        /* check.yaw_tolerance_deg (1) */
	bool required;               /* check.yaw_required: a yaw not measured makes the verdict INCONCLUSIVE (false) */
	double min_speed_mps;        /* a slower drive is too slow (1.0) */
	double min_distance_m;       /* a shorter drive is too short (20) */
	double max_turn_deg_per_m;   /* the LiDAR's turn: a drive that turns more is not straight (3) */
	/* a curve of curvature κ turns the radar's velocity off the thrust line by
	 * atan(L·κ): L the radar's distance ahead of the rear axle, taken long
	 * (check.yaw_axle_distance_m, 4: a front radar of a long passenger car),
	 * and a scan-matched curve that could do more than this share of the
	 * tolerance is a turn (check.yaw_max_curve_bias_share, 0.25) */
	double axle_distance_m, max_curve_bias_share;
	double max_segment_shift_deg; /* the radar's: a quarter of the drive whose yaw departs more (0.1) */
	double range_rate_noise_mps; /* the noise beside the layout's quantisation (0.03) */
	double azimuth_noise_deg;    /* the same for the azimuth (0.5) */
	double sigma_floor_deg;      /* added to the CRLB's σ in quadrature (0.035, bench_yaw) */
	bool lidar;                  /* check.yaw_lidar: the LiDAR path too (scan matching over the drive; true) */
	double lidar_sigma_floor_deg; /* check.yaw_lidar_sigma_floor_deg: added to the direction's σ (0.03) */
	double paths_k_sigma;        /* check.yaw_paths_k_sigma: the paths disagree beyond this many σ of their difference (3) */
};

struct ra_config {
	char radar_layout[256];   /* a shipped layout name or a layout JSON file */
	enum ra_rcs_curve rcs_curve;
	unsigned radar_sensor_id;
	char lidar_model[16];     /* "auto", "hdl32e", "vlp16" */
	struct ra_target target;
	struct ra_reg_opts reg;   /* reg.init is the rough calibration */
	struct ra_lidar_target_opts lidar_target;
	struct ra_guidance_opts guidance;
	struct ra_camera_config camera;
	struct ra_daemon_config daemon;
	struct ra_vehicle_config vehicle;
	struct ra_yaw_config yaw;
};

void ra_config_default(struct ra_config *c);
int ra_config_parse(const char *json, struct ra_config *c, char *err, size_t errlen);
int ra_config_read_file(const char *path, struct ra_config *c, char *err, size_t errlen);

#endif
