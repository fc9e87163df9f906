/* SPDX-License-Identifier: Apache-2.0 */
/* The streaming core: radar CAN frames, LiDAR packets and (optionally)
 * camera frames in, in time order; decoded cycles and revolutions, the
 * target found in each revolution and each frame, pairs, rest groups and
 * correspondences out: one registrar pairs the radar with the LiDAR,
 * another (when the camera is on) the radar with the camera, and every
 * radar cycle goes to both. `radalign register` feeds it from recordings;
 * the daemon feeds it from the live drivers. All its memory is taken at
 * ra_core_init (the camera's at ra_core_camera_init). */
#ifndef RADALIGN_CORE_H
#define RADALIGN_CORE_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/camera_target.h"
#include "radalign/can_source.h"
#include "radalign/config.h"
#include "radalign/doppler_yaw.h"
#include "radalign/inputs.h"
#include "radalign/tally.h"
#include "radalign/ground.h"
#include "radalign/lidar_source.h"
#include "radalign/lidar_yaw.h"
#include "radalign/radar.h"
#include "radalign/register.h"
#include "radalign/scene_change.h"
#include "radalign/velodyne.h"

#define RA_CORE_MAX_CORR 4096
#define RA_CORE_MAX_GROUPS 8192
#define RA_CORE_REV_POINTS 120000
#define RA_CORE_MAX_GROUND 72000 /* revolutions kept for the ground (2 h at 10 Hz) */
/* radar detections with a radial velocity kept (the latest), for the yaw
 * (job/yaw.c): 3 MB, over 2 minutes of 40 detections at 20 Hz */
#define RA_CORE_MAX_DOP 131072
/* the LiDAR path of the yaw (lidar_yaw.h): a keyframe every this many
 * revolutions of the drive (half a second at 10 Hz: 1 m at 2 m/s, well
 * above the matcher's noise, well within its reach) and the motions
 * between them kept (an hour of keyframes) */
#define RA_CORE_LYAW_EVERY 5
#define RA_CORE_MAX_LYAW 7200

struct ra_core_stats {
	unsigned long revolutions, targets_found, radar_cycles, lidar_packets, lidar_refused, can_refused;
	unsigned long lt_status[8]; /* revolutions by ra_lidar_target_status */
	double find_ms_max, find_ms_sum;
	double scene_us_max, scene_us_sum; /* the scene-change evidence's cost per revolution */
	unsigned long bad_log_lines;
	/* what the radar decoder could not use, by identifier (RA_CAN_EFF
	 * kept): the ids a wrong layout or sensor id would show */
	struct ra_tally can_ids;
	unsigned long can_frames, can_eff, can_fd;
	unsigned long lidar_datagrams;  /* UDP payloads given to the core */
	unsigned long lidar_not_data;   /* of them not a 1206-byte data packet */
	struct ra_time_span can_span, lidar_span;
};

/* What became of a camera frame. */
enum ra_cam_frame_status {
	RA_CAM_FOUND = 0,
	RA_CAM_NOT_FOUND,       /* no pattern in the image */
	RA_CAM_NOT_BELIEVABLE,  /* a pose, but out of range, a poor fit or facing away */
	RA_CAM_UNREADABLE,      /* the file is missing or not an image (skipped) */
	RA_CAM_WRONG_SIZE,      /* not the intrinsics' size (skipped) */
	RA_CAM_ERROR,           /* the detector failed */
	RA_CAM_NSTATUS
};

const char *ra_cam_frame_status_name(enum ra_cam_frame_status s);

struct ra_core_camera_stats {
	unsigned long frames, found;
	unsigned long status[RA_CAM_NSTATUS];
	double detect_ms_sum, detect_ms_max; /* over the frames given to the detector */
	double frame_dt_s;                   /* the frame period the timing was set for */
	char last_reason[96];                /* the last miss's reason, for the operator */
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
	/* the latest radar detections that carry a radial velocity, for the
	 * yaw over the drive: a ring in time order from dop[dop_first], n_dop of
	 * them (none when the layout has no velocity) */
	bool dop_layout;           /* the layout carries range rate or vx/vy */
	struct ra_dop_det *dop;
	size_t n_dop, dop_first;
	unsigned long dop_dropped; /* the oldest, overwritten */
	/* the last RA_SCENE_LAG + 1 revolutions' range images, a ring (the
	 * drive's motion evidence): scene[scene_cur] is the latest, scene_n how
	 * many were made since the reset */
	struct ra_scene_image *scene;
	unsigned scene_cur, scene_n;
	/* the LiDAR path of the yaw (the drive's window is the job's): two scans
	 * (the last keyframe and the new one), the matcher's memory, and the
	 * motions between keyframes in time order (NULL when check.yaw_lidar is
	 * off) */
	struct ra_lyaw_ctx *lyaw_ctx;
	struct ra_lyaw_scan *lyaw_scan;
	unsigned lyaw_cur;
	bool lyaw_have;             /* lyaw_scan[lyaw_cur] is a keyframe */
	unsigned long lyaw_rev;     /* the drive's revolutions with a ground plane, for the keyframes' rhythm */
	struct ra_lyaw_motion *lyaw;
	size_t n_lyaw;
	struct ra_core_stats stats;
	/* the sources' counters, filled by the file runner (or the daemon) at
	 * the end of the recordings; the diagnosis and the report read them */
	struct ra_inputs inputs;
	/* the camera: off until ra_core_camera_init, which also sets
	 * camera_finish. The core calls the camera only through that pointer,
	 * so a program without a camera (radalignd) links none of its code
	 * (core_camera.c and OpenCV live in libradalign-camera.a). */
	bool camera;
	void (*camera_finish)(struct ra_core *c);
	struct ra_camera_intrinsics K;
	uint8_t *image;                      /* one frame, K.width × K.height, for the file runner */
	struct ra_registrar cam_reg;
	struct ra_corr *cam_corr;
	struct ra_reg_group *cam_groups;
	struct ra_core_camera_stats cam_stats;
	bool ground_only;  /* revolutions give the ground plane only (the drive; set by the seal) */
	/* The job's phases, decided from the data alone so that every program
	 * feeding the same recording splits it the same way. The data clock runs
	 * on the LiDAR's decoded packets since the last reset. */
	bool collect_rule;   /* seal when ra_core_collect_over says so, not only at the end of data */
	bool sealed;         /* ra_core_seal ran: the registrars take no more input */
	bool clock_started;
	double t_begin, t_now; /* the first and the latest LiDAR packet (epoch s) */
	double t_last_pose;  /* the last rest's end, a pose the radar saw or not (t_begin before the first) */
	size_t groups_seen;  /* the registrar's groups looked at for t_last_pose */
	double t_rev;        /* the last completed revolution's mid-time (its ground's time) */
	/* called after each accepted rest group (may be NULL) */
	void (*on_group)(struct ra_core *c, const struct ra_reg_group *g, void *ctx);
	/* the same for the camera's groups (may be NULL) */
	void (*on_camera_group)(struct ra_core *c, const struct ra_reg_group *g, void *ctx);
	void *ctx;
};

/* lay: the radar layout (from the config's name or file). -errno and err. */
int ra_core_init(struct ra_core *c, const struct ra_config *cfg, const struct ra_radar_layout *lay, char *err,
		 size_t errlen);
void ra_core_can(struct ra_core *c, const struct ra_can_frame *f);
void ra_core_lidar(struct ra_core *c, const struct ra_lidar_packet *p);
/* The end of data: seals the core if it is not sealed yet. */
void ra_core_finish(struct ra_core *c);

/* The seal: the radar decoder flushed, the registrar finished (its RCS
 * detection-floor correction included) and the camera's too; from here on
 * the registrars ignore further input and the revolutions give the ground
 * only, so a solver may read the correspondences while the core is still fed
 * the drive. Nobody solves before it. Idempotent. */
void ra_core_seal(struct ra_core *c);
/* The collection's end, the daemon's rule on the data clock: cfg.daemon's
 * collect_idle_s after the last rest (a pose the LiDAR held at rest, the
 * radar seeing it or not) once min_poses are registered,
 * or collect_timeout_s after the first packet. (The end of data ends it too:
 * ra_core_finish.) */
bool ra_core_collect_over(const struct ra_core *c);
/* The collection's end as the data shows it: the last rest's end, a pose the
 * radar saw or not (the top of a session above a pitched radar's beam), 0
 * when there is none. The job looks for the drive after it (drive.h). */
double ra_core_collect_end(const struct ra_core *c);
/* The floor as the LiDAR saw it last (NULL before any ground plane): the
 * guidance's heights are above it. */
const struct ra_ground_obs *ra_core_floor(const struct ra_core *c);

/* Turn the camera on: its intrinsics and frame period (s) set the second
 * registrar (radar ← camera with cfg.camera.initial; window_s, lost_s and
 * min_fixes from cfg.camera, or, where those are 0, scaled from the frame
 * period as the LiDAR's defaults are for 10 Hz: 0.6 period, 5 periods but at
 * least 0.5 s, half a second of frames but at least 3). Allocates the image
 * buffer and the camera's correspondences. -EINVAL (no
 * calibration.initial_camera, bad intrinsics), -ENOMEM; err says why. */
int ra_core_camera_init(struct ra_core *c, const struct ra_camera_intrinsics *K, double frame_dt_s, char *err,
			size_t errlen);
/* One camera frame at time t (epoch s): the target looked for, the fix to
 * the camera registrar. gray: width × height, rows stride bytes apart. */
void ra_core_camera(struct ra_core *c, double t, const uint8_t *gray, unsigned width, unsigned height, size_t stride);
/* A frame that could not be used (RA_CAM_UNREADABLE, RA_CAM_WRONG_SIZE):
 * counted with its reason, not given to the registrar. */
void ra_core_camera_skip(struct ra_core *c, enum ra_cam_frame_status why, const char *reason);
/* The camera registrar's end of session (ra_core_finish calls it). */
void ra_core_camera_finish(struct ra_core *c);
/* Forget the session so far (a new routine), keeping the memory: the
 * decoders too (a radar cycle in progress, the LiDAR's last azimuth and its
 * auto model), so the core after a reset is the one a fresh ra_core_init
 * gives, and a recording of the routine from here replays to its answer. */
void ra_core_reset(struct ra_core *c);
void ra_core_free(struct ra_core *c);

/* The configuration file at path (over the defaults, into *cfg), its radar
 * layout, and the core built from them. -errno and err. */
int ra_core_open_config(struct ra_core *c, const char *path, struct ra_config *cfg, char *err, size_t errlen);

/* Run a radar log and a LiDAR pcap through the core, merged by time, then
 * finish it. -errno and err when a file cannot be opened. (The file runner
 * is in libradalign-camera.a, with the camera: src/core/feed_camera.c.) */
int ra_core_run_files(struct ra_core *c, const char *can, const char *lidar, char *err, size_t errlen);

/* The same with a camera: lidar may be NULL (no LiDAR), camera a session's
 * camera directory (intrinsics.json and frames.csv), or a session directory
 * holding camera/; NULL for none. The camera is turned on with the frame
 * period of frames.csv (its median step). -errno and err for a file that
 * cannot be opened or read (frames.csv, intrinsics.json, a broken line);
 * frames whose image cannot be read are counted and skipped. */
int ra_core_run_session(struct ra_core *c, const char *can, const char *lidar, const char *camera, char *err,
			size_t errlen);

/* A layout by shipped name or from a JSON file. */
int ra_layout_load(const char *spec, struct ra_radar_layout *l, char *err, size_t errlen);

#endif
