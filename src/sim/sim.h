/* SPDX-License-Identifier: Apache-2.0 */
/* The workshop-session simulator: a world (ground, walls, clutter, people),
 * the calibration target moved through the paper's session protocol, a drive
 * for the ground-plane step, and the sensors mounted on the vehicle. It
 * writes what the real sensors would put on the wire (a candump log of the
 * radar, a pcap of HDL-32E packets) and the truth beside it.
 *
 * Frames: world W (z up, ground through the origin); vehicle V (x forward,
 * y left, z up, on the ground); each sensor S mounted in V as
 * x_V = Rz(yaw)·Ry(pitch)·Rx(roll)·x_S + pos. The radar frame has x along
 * the boresight; the LiDAR frame is the Velodyne's own (y forward at
 * azimuth 0, azimuth clockwise). */
#ifndef RADALIGN_SIM_H
#define RADALIGN_SIM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/target.h"

#define RA_SIM_MAX_BOXES 16
#define RA_SIM_MAX_PEOPLE 4

struct ra_mount {
	double pos[3];
	double roll_deg, pitch_deg, yaw_deg;
};

/* A box: walls are thin ones. */
struct ra_sim_box {
	double center[3], size[3], yaw_deg;
	double rcs_dbsm;      /* its radar return */
	unsigned intensity;   /* LiDAR intensity 0..255 */
};

/* Someone walking through, back and forth between two points. */
struct ra_sim_person {
	double from[2], to[2];
	double speed_mps;
};

/* An optional camera (off unless the scenario has a "camera" section). Its
 * frame is OpenCV's optical frame: x right, y down, z along the optical
 * axis. The mount places that frame itself in the vehicle, as for the other
 * sensors: a camera looking straight ahead is roll -90°, pitch 0, yaw -90°,
 * and tilting it down by a makes roll -90° - a. Pinhole with radial
 * distortion on normalised coordinates, x_d = x·(1 + k1·r² + k2·r⁴). */
struct ra_sim_camera {
	bool enabled;
	struct ra_mount mount;
	unsigned width, height;      /* pixels */
	double fx, fy, cx, cy;       /* pixels; pixel centres at whole numbers */
	double k1, k2;
	double rate_hz;              /* frames while the target session runs */
	double blur_px;              /* Gaussian σ of the optics, pixels */
	double noise_sigma;          /* Gaussian noise, grey levels of 255 */
};

/* Radar physics the estimator does not assume (issue #21; sim_physics.c,
 * the scenario's "physics" section). Every member 0/false is off, and then
 * a session is byte for byte what it was without them. */
enum ra_sim_elev_pattern { RA_SIM_ELEV_QUADRATIC, RA_SIM_ELEV_SINC2 };
enum ra_sim_aim { RA_SIM_AIM_LEVEL, RA_SIM_AIM_RADAR };
struct ra_sim_physics {
	double azimuth_gain_db;      /* two-way antenna gain at azimuth_edge_deg (≤ 0 dB), quadratic in dB */
	double azimuth_edge_deg;     /* the nominal horizontal half field of view */
	enum ra_sim_elev_pattern elevation;
	bool directivity;            /* the trihedral's RCS loss off its axis */
	double reflector_3db_deg;    /* off-axis angle of its −3 dB */
	enum ra_sim_aim aim;         /* its axis level (aimed in azimuth) or aimed at the radar */
	double aim_sigma_deg;        /* the technician's aiming error per pose, each axis */
	bool multipath;              /* the two-ray floor reflection */
	double frequency_ghz;
	bool vertical_pol;           /* the radar's polarisation (horizontal unless set) */
	double floor_rms_m;          /* the floor's micro-roughness (Ament's specular loss) */
	double azimuth_scale_error;  /* reported azimuth = (1 + this)·true */
};

/* The drive's path: the workshop's circle (3 m radius, the default), a
 * straight line (the yaw's drive: the radar's Doppler needs one) or an arc
 * of drive_radius_m (a gentle curve the yaw's drive tests must catch). */
enum ra_sim_drive_path { RA_SIM_PATH_CIRCLE = 0, RA_SIM_PATH_STRAIGHT, RA_SIM_PATH_ARC };

/* The radar's Doppler during the drive (sim_doppler.c; off unless the
 * scenario's "doppler" section enables it, so older sessions stay byte for
 * byte what they were): every return gets the radial velocity the vehicle's
 * motion gives it, the static world adds returns over the field of view,
 * a few moving objects and multipath ghosts are the outliers. */
struct ra_sim_doppler {
	bool enabled;
	double static_per_cycle;     /* mean static-world returns per cycle, drive only */
	unsigned movers;             /* moving objects (other traffic) */
	double mover_speed_mps;      /* their mean speed */
	double ghost_probability;    /* per static return: a ghost at twice range and range rate */
	double range_rate_sigma_mps; /* the radar's velocity noise before its quantisation */
	/* the static world's extent (a world to test the yaw's tilt terms on:
	 * tall walls or low kerbs, near or far, more on one side) */
	double static_height_m[2];   /* above the ground, uniform (0.1, 1.5) */
	double static_range_m[2];    /* from the radar, uniform (3, 45) */
	double static_left_share;    /* of the 140-deg span left of the boresight (0.5) */
};

struct ra_scenario {
	uint64_t seed;
	double start_time_s;         /* epoch seconds of t = 0 */
	/* ground */
	double slope_deg;            /* rising along +x of the world */
	double roughness_m;          /* amplitude of the unevenness */
	double roughness_wavelength_m;
	unsigned n_boxes, n_people;
	struct ra_sim_box box[RA_SIM_MAX_BOXES];
	struct ra_sim_person person[RA_SIM_MAX_PEOPLE];
	struct ra_target target;
	/* the session: heights × positions, each pose held rest_s after move_s */
	unsigned heights, positions_per_height;
	double height_min_m, height_max_m;    /* reflector above the ground */
	double range_min_m, range_max_m, azimuth_max_deg;
	double azimuth_center_deg;  /* the poses spread around it (vehicle frame): a corner radar's boresight (0) */
	double rest_s, move_s;
	/* the drive */
	double drive_s, drive_speed_mps, drive_pitch_deg, drive_roll_deg, drive_period_s;
	enum ra_sim_drive_path drive_path;
	double drive_heading_deg;    /* the straight drive's (the arc's first) direction of travel in the world (0: +x) */
	double drive_radius_m;       /* the arc's radius at the vehicle's origin, positive turning left (arc only) */
	/* the thrust line (the direction the vehicle drives) against the body's
	 * x axis, positive to the left: a misaligned rear axle */
	double thrust_angle_deg;
	/* the LiDAR turned on its mount by this about the vehicle's vertical
	 * during the drive only (a knocked bracket after the calibration): the
	 * LiDAR path of the yaw off by as much, for its fault test (0) */
	double drive_lidar_yaw_deg;
	struct ra_sim_doppler doppler;
	/* sensors */
	struct ra_mount radar_mount, lidar_mount;
	char radar_layout[256];      /* a shipped layout name or a layout JSON file (as the config's) */
	double radar_rate_hz;
	double range_sigma_m, azimuth_sigma_deg, rcs_sigma_db;
	double rcs_c0_dbsm, rcs_c2;  /* the radar's RCS–elevation curve c2·ψ² + c0 */
	double detect_threshold_dbsm; /* returns weaker than this are not reported */
	double detect_probability;
	double range_bias_m;
	double cycle_drop_probability;
	double clutter_per_cycle;    /* mean wall/clutter detections per cycle */
	double ghost_probability;    /* a multipath ghost of the reflector at twice its range */
	bool stand_visible;          /* the Delphi effect */
	double stand_visible_range_m;
	double lidar_rate_hz;
	double lidar_range_sigma_m;
	double lidar_dropout;        /* probability a return is missing */
	struct ra_sim_camera camera;
	struct ra_sim_physics phys;
};

/* The defaults: the paper's Continental case (radar pitched 4.8°, roll −0.8°),
 * an SRR208 at 20 Hz, an HDL-32E at 10 Hz, 17 heights, a 2-minute drive. */
/* Target pose k of the session's fixed design (heights go up one by one; the
 * positions at each height spread over range and azimuth by golden-ratio
 * steps, jittered by the seed): the horizontal range and azimuth from the
 * radar (degrees, positive to the left, around session.azimuth_center_deg)
 * and the reflector's height above the ground. */
void ra_sim_pose_design(const struct ra_scenario *s, unsigned k, double *range_m, double *azimuth_deg, double *height_m);
void ra_scenario_default(struct ra_scenario *s);

/* From JSON over the defaults. -EINVAL and "PATH: reason" in err. */
int ra_scenario_from_json(const char *json, struct ra_scenario *s, char *err, size_t errlen);

/* Rigid transform x_to = R·x_from + t. */
struct ra_pose {
	double R[9], t[3];
};

void ra_mount_pose(const struct ra_mount *m, struct ra_pose *p);
void ra_pose_apply(const struct ra_pose *p, const double *x, double *y);
void ra_pose_compose(const struct ra_pose *a, const struct ra_pose *b, struct ra_pose *ab); /* a∘b */
void ra_pose_inverse(const struct ra_pose *p, struct ra_pose *inv);

/* The session timeline. */
enum ra_sim_phase { RA_SIM_MOVING, RA_SIM_REST, RA_SIM_DRIVE, RA_SIM_END };

struct ra_sim_state {
	enum ra_sim_phase phase;
	int pose_index;             /* target pose, -1 during the drive */
	double target_pos[3];       /* reflector origin, world */
	double target_yaw;          /* of the target's x axis, world, rad */
	struct ra_pose vehicle;     /* V → W */
};

double ra_sim_duration(const struct ra_scenario *s);
unsigned ra_sim_pose_count(const struct ra_scenario *s);
void ra_sim_state_at(const struct ra_scenario *s, double t, struct ra_sim_state *st);

/* Run the whole session into DIR: radar.log, lidar.pcap, truth.json (and
 * camera/ when the scenario has a camera).
 * progress (may be NULL) is called now and then with the fraction done.
 * Returns 0 or a negative errno with a message in err. */
int ra_simulate(const struct ra_scenario *s, const char *dir, void (*progress)(double done, void *ctx),
		void *ctx, char *err, size_t errlen);

/* Stream the session in DIR in real time (speed: recorded seconds per
 * second, 1 = real time): radar.log to CAN interface can_if, lidar.pcap's
 * datagrams to udp_dest ("HOST:PORT"); either may be NULL. Stops at the end
 * or when *stop is set. */
#include <signal.h>
int ra_sim_live(const char *dir, const char *can_if, const char *udp_dest, double speed, volatile sig_atomic_t *stop,
		unsigned long *sent_frames, unsigned long *sent_packets, char *err, size_t errlen);

#endif
