/* SPDX-License-Identifier: Apache-2.0 */
/* Correspondence registration (paper section 2.2), streaming: target fixes
 * of one 3D sensor (a LiDAR revolution or a camera frame each) and radar
 * cycles, fed in time order, become rest groups and then averaged
 * correspondences for the estimator. A camera's fixes come in the same
 * struct (ra_lidar_target_fix: status, reflector, covariance).
 *
 * Pairing: a radar cycle takes the LiDAR fix nearest in time within a
 * window; the reflector is mapped into the radar frame with the rough
 * calibration and projected on the radar plane along its range circle; the
 * pair is accepted only if exactly one radar detection lies within the gate.
 * Grouping: while the reflector stays within still_m of where the group
 * began, pairs join the group; when it moves (or is lost) the group closes
 * and is accepted, or rejected with a reason (moving, too few pairs, radar
 * spread too large: obstructed). */
#ifndef RADALIGN_REGISTER_H
#define RADALIGN_REGISTER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/corr.h"
#include "radalign/ground.h"
#include "radalign/lidar_target.h"
#include "radalign/radar.h"
#include "radalign/rcs_floor.h"
#include "radalign/rotation.h"

struct ra_reg_opts {
	double init[RA_NCALIB];     /* rough radar ← 3D-sensor calibration (m, rad) */
	double gate_m;              /* radius in the radar plane (0.5) */
	double window_s;            /* fix–cycle time alignment (0.06) */
	double azimuth_max_rad;     /* exclusion window, |φ| ≤ (45°) */
	double rcs_min_dbsm;        /* detections weaker are ignored (−INFINITY: off) */
	double still_m;             /* the target is at rest while within this (0.03) */
	double lost_s;              /* no fix for this long closes the group (0.5) */
	unsigned min_fixes;         /* fixes for a rest (5: half a second at 10 Hz) */
	unsigned min_pairs;         /* radar pairs for a group (8) */
	double max_range_sd_m;      /* group spread thresholds (0.15 m, 2°, 3 dB) */
	double max_azimuth_sd_rad;
	double max_rcs_sd_db;
	/* The radar's detection floor, for the RCS of rests near it
	 * (rcs_floor.h): AUTO takes the weakest return the radar reports in
	 * the session, FIXED rcs_floor_dbsm, OFF leaves the means as seen. */
	enum { RA_RCS_FLOOR_AUTO, RA_RCS_FLOOR_FIXED, RA_RCS_FLOOR_OFF } rcs_floor_mode;
	double rcs_floor_dbsm;
	enum ra_sensor sensor;      /* whose fixes: the correspondences carry it (RA_SENSOR_LIDAR) */
	/* The radar's resolution as its layout encodes it (0: continuous;
	 * ra_radar_layout_steps fills them): the quantisation error of a
	 * rest's mean is common to its cycles, so it does not shrink with
	 * their count. xy_step_m is a Cartesian layout's (range and azimuth
	 * then get theirs from it at the rest's range). */
	double range_step_m, azimuth_step_rad, rcs_step_db, xy_step_m;
	/* How far from its time a fix may have seen the target (s): a LiDAR
	 * revolution's fix is stamped with its middle and sees the target at
	 * its azimuth, so up to half a revolution off (the core sets it each
	 * revolution). A cycle joins a rest only that far inside its fixes.
	 * 0: the fix's time is the sighting's (pairing by the nearest fix). */
	double sighting_s;
};

void ra_reg_opts_default(struct ra_reg_opts *o);

enum ra_reg_pair_reject {
	RA_PAIR_NO_FIX,          /* no LiDAR fix within the time window */
	RA_PAIR_TARGET_NOT_FOUND,/* the nearest revolution did not show the target */
	RA_PAIR_NONE_IN_GATE,    /* the radar saw nothing where the target is */
	RA_PAIR_TWO_IN_GATE,     /* more than one candidate */
	RA_PAIR_OUTSIDE_AZIMUTH, /* beyond the azimuth window */
	RA_PAIR_WEAK,            /* below the RCS threshold */
	RA_NPAIR_REJECT
};

const char *ra_reg_pair_reject_name(enum ra_reg_pair_reject r);

enum ra_reg_group_status {
	RA_GROUP_ACCEPTED,
	RA_GROUP_MOVING,         /* too short a rest: the target was being moved */
	RA_GROUP_TOO_FEW_PAIRS,
	RA_GROUP_SPREAD,         /* radar range, azimuth or RCS spread over the threshold */
};

const char *ra_reg_group_status_name(enum ra_reg_group_status s);

struct ra_reg_group {
	enum ra_reg_group_status status;
	char reason[96];
	double t_start, t_end;
	unsigned fixes, pairs, cycles;
	double position[3];              /* mean reflector, 3D-sensor frame */
	double position_cov[9];          /* its covariance as the correspondence carries it (see close_group) */
	double range_mean, range_sd, azimuth_mean, azimuth_sd, rcs_mean, rcs_sd;
	double rcs_shift_db;             /* its RCS moved by this for the detection floor */
	int corr_index;                  /* its correspondence, or -1 */
	unsigned rejects[RA_NPAIR_REJECT];
};

struct ra_reg_stats {
	uint64_t fixes, fixes_found, cycles, pairs, groups, accepted;
	uint64_t rejects[RA_NPAIR_REJECT];
	double max_offset_s;             /* largest fix–cycle time offset used */
	double sum_offset_s;
};

#define RA_REG_PENDING 8
#define RA_REG_MAX_DETS 64

struct ra_reg_pending {
	double t;
	unsigned n;
	float r[RA_REG_MAX_DETS], az[RA_REG_MAX_DETS], rcs[RA_REG_MAX_DETS];
};

struct ra_registrar {
	struct ra_reg_opts o;
	struct ra_rot rot;
	struct ra_corr *out;
	size_t n_out, cap_out;
	struct ra_reg_group *groups;
	size_t n_groups, cap_groups;
	/* the last two fixes */
	bool have_prev, have_last;
	double t_prev, t_last;
	struct ra_lidar_target_fix prev, last;
	/* radar cycles waiting for the fix after them */
	struct ra_reg_pending pend[RA_REG_PENDING];
	unsigned n_pend;
	/* the open group */
	bool open;
	struct ra_reg_group g;
	double anchor[3], sum_x[3];
	double sum_cov[9], sum_xx[9];    /* Σ of the fixes' covariances and of x·xᵀ */
	double s_r, s_r2, s_a, s_a2, s_c, s_c2;
	double last_found_t;
	bool just_accepted;
	double rcs_min_seen;             /* the weakest return reported (dBsm) */
	struct ra_rcs_floor_result floor; /* set by ra_reg_finish */
	/* The radar's range and azimuth noise pooled over the accepted rests
	 * (NAN with fewer than 3, or a Cartesian layout), which the quantiser's part of their
	 * variances then takes (set by ra_reg_finish; register.c, restate_vars) */
	struct {
		double range_sigma_m, azimuth_sigma_rad;
		unsigned pooled;
	} noise;
	struct ra_reg_stats stats;
	/* each radar detection paired with a fix (the live adjustment's input;
	 * NULL: none): the cycle's time, the reflector (3D-sensor frame) and the
	 * detection */
	void (*on_pair)(void *ctx, double t, const double *reflector, double range_m, double azimuth_rad, double rcs_dbsm);
	void *pair_ctx;
};

/* out/groups: caller arrays; when full, further groups are counted but not kept. */
/* The variance of a rest's mean of n readings whose sample sd is sd, read
 * through a quantiser of step q (0: none): the readings' noise averages as
 * 1/n (floor_var is the least variance of one reading), the quantiser's
 * error of the mean does not, as it is the same for every reading of the rest. */
double ra_reg_mean_var(double sd, double n, double q, double floor_var);
/* The same with the noise σ behind the readings given (the quantiser's
 * common part depends on σ, not on sd): ra_reg_finish gives the σ pooled
 * over the session's rests. */
double ra_reg_mean_var_sigma(double sd, double n, double q, double floor_var, double sigma);

int ra_reg_init(struct ra_registrar *r, const struct ra_reg_opts *o, struct ra_corr *out, size_t cap,
		struct ra_reg_group *groups, size_t gcap);
/* The calibration the gate predicts with (o.init), e.g. a checked one. */
void ra_reg_set_init(struct ra_registrar *r, const double *calib);
/* Feed in time order. A fix for every revolution, found or not. */
void ra_reg_fix(struct ra_registrar *r, double t, const struct ra_lidar_target_fix *fix);
void ra_reg_cycle(struct ra_registrar *r, const struct ra_radar_cycle *c);
/* End of the session: resolve what is pending, close the open group, and
 * correct the RCS of rests near the detection floor (r->floor says how). */
void ra_reg_finish(struct ra_registrar *r);
/* True (once) when the last call accepted a group. */
bool ra_reg_take_accepted(struct ra_registrar *r);

/* Live guidance over the correspondences so far: the identifiability and
 * what to do next. */
struct ra_guidance_pose {
	double range_m;                  /* horizontal, from the radar */
	double azimuth_deg;              /* from the radar's boresight, positive to the vehicle's left */
	double height_m;                 /* the reflector above the floor (above the LiDAR when !floor_known) */
};

struct ra_guidance {
	unsigned n;                      /* correspondences */
	unsigned rank;                   /* step-1 FIM rank of n_params1 */
	unsigned n_params1;              /* 6, or 7–8 with the fitted model's Δr, k_φ */
	double condition;
	double crlb_deg[3];              /* step-1 CRLB σ of θz, θy, θx */
	double crlb_step2_theta_y_deg;   /* step 2 (RCS) CRLB σ of θy */
	double goal_theta_y_deg;
	/* the judged quantities: the CRLB σ of the radar's pitch and roll
	 * against the floor, from step 1 (p_x, p_y, θz) and step 2 (p_z, θy,
	 * θx) as the verdict's σ without a bootstrap; INFINITY until both steps
	 * are identifiable */
	double pitch_sigma_deg, roll_sigma_deg, goal_sigma_deg;
	bool floor_known;                /* heights are above the floor (else above the LiDAR) */
	/* where the bounds were taken and the poses predicted: the two steps
	 * solved on what was collected (estimated), else the rough calibration
	 * and the assumed curve */
	bool estimated;
	double calib[RA_NCALIB], c0_dbsm, c2;
	/* the model the bounds are of: the extensions the data kept
	 * (select_model), their values (Δr is calib's) */
	bool range_offset, azimuth_scale, rcs_azimuth, rcs_psi4;
	double k_phi, c_phi, c4;
	bool enough;                     /* both σ at or below the goal */
	double progress;                 /* 0..1 towards the goal */
	unsigned more_poses;             /* rough estimate of the poses still needed (σ ∝ 1/√N) */
	/* the next pose: the candidate of the workspace that most reduces
	 * σ_pitch² + σ_roll² (a greedy A-optimal choice), and the σ after it */
	bool have_next;
	struct ra_guidance_pose next;
	double next_pitch_sigma_deg, next_roll_sigma_deg;
	unsigned candidates;             /* workspace poses considered */
	unsigned n_hints;
	char hints[4][120];
};

struct ra_guidance_opts {
	double goal_theta_y_deg;         /* 0.05 */
	double range_sigma_m;            /* for the step-1 FIM (0.05) */
	double rcs_sigma_db;             /* for the step-2 FIM (0.7) */
	double c0_dbsm, c2;              /* the RCS curve assumed */
	double goal_sigma_deg;           /* pitch and roll σ goal (0.1) */
	/* the workspace the next pose is chosen in (the vehicle's words: range
	 * and azimuth from the radar, the reflector's height above the floor) */
	double range_min_m, range_max_m; /* 2, 7 */
	double azimuth_max_deg;          /* 40 */
	double height_min_m, height_max_m; /* 0.15, 2 */
	double lidar_elevation_max_deg;  /* poses the LiDAR sees within ±this (12) */
	double rcs_drop_max_db;          /* poses the radar's beam leaves at most this below c0 (9) */
	/* The two steps' extensions chosen by the data once the guidance solves
	 * them (calibration.model other than "paper"; set by the configuration,
	 * default false: the paper's model), as radalign check will fit them:
	 * the bounds are then of that model (issue #21). */
	bool select_model;
	/* The model the bounds are of: what the data kept (ra_guidance_compute
	 * sets them on its fitted copy; false and 0 in a configuration): Δr
	 * (its value the calibration's), k_φ, c_φ, c4. */
	bool range_offset, azimuth_scale, rcs_azimuth, rcs_psi4;
	double k_phi, c_phi, c4;
};

void ra_guidance_opts_default(struct ra_guidance_opts *o);
/* floor: the latest ground plane seen by the LiDAR (NULL: none yet; heights
 * are then above the LiDAR and the floor taken as its x–y plane). */
void ra_guidance_compute(const struct ra_corr *c, size_t n, const double *rough, const struct ra_guidance_opts *o,
			 const struct ra_ground_obs *floor, struct ra_guidance *g);
/* The judged σ for corr[0..n) (the part of ra_guidance_compute above):
 * 0, or -EDOM when a step is not identifiable yet (σ then INFINITY). */
int ra_guidance_sigma(const struct ra_corr *c, size_t n, const double *calib, const struct ra_guidance_opts *o,
		      const struct ra_ground_obs *floor, double *pitch_sigma_deg, double *roll_sigma_deg);
/* The correspondence a pose would give at calib: the reflector in the
 * LiDAR frame and the radar's range, azimuth and RCS predicted, with the
 * variances of like (the nearest in range of c[0..n), else o's noise). */
/* "target at 4.0 m, 20 deg left, reflector at 1.20 m above the floor" */
void ra_guidance_pose_text(const struct ra_guidance_pose *p, bool floor_known, char *buf, size_t len);
void ra_guidance_pose_corr(const struct ra_guidance_pose *p, const double *calib, const struct ra_guidance_opts *o,
			   const struct ra_ground_obs *floor, const struct ra_corr *c, size_t n, struct ra_corr *out);

#endif
