/* SPDX-License-Identifier: Apache-2.0 */
/* The main job after the streaming core has run: both calibration steps,
 * identifiability, the bootstrap and the baselines (ra_check_calibrate),
 * then the ground over the drive and the verdict (ra_check_ground). The
 * same code behind `radalign check` and the daemon; the drive-only routine
 * runs the second half with a stored calibration. */
#ifndef RADALIGN_CHECK_H
#define RADALIGN_CHECK_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/config.h"
#include "radalign/core.h"
#include "radalign/bootstrap.h"
#include "radalign/calib.h"
#include "radalign/drive.h"
#include "radalign/fim.h"
#include "radalign/reg_starts.h"
#include "radalign/two_step.h"
#include "radalign/verdict.h"
#include "radalign/yaw.h"

/* The radar ← camera calibration (radalign check --camera): both steps on
 * the camera's correspondences, σ from the CRLB of each step. The verdict
 * does not use it. */
struct ra_camera_result {
	bool present;               /* the check had a camera */
	int rc;                     /* 0 solved; -ENODATA too few poses; -EDOM not converged */
	char message[256];          /* why not, when rc */
	const struct ra_corr *corr;
	size_t n;
	struct ra_step_result s1, s2;
	struct ra_fim f1, f2;
	enum ra_ident id1;
	char ident_msg[512];
	double calib[RA_NCALIB], sigma[6];
};

/* Who and what a check was run for, as the workshop files it: the caller
 * (the CLI) fills this in; the report prints it. NULL or "": not known. */
struct ra_check_header {
	const char *vehicle;        /* --vehicle, else the config's vehicle.vin */
	const char *radar_part, *radar_serial; /* vehicle.radar_part, vehicle.radar_serial */
	const char *operator_name;  /* --operator */
	char config_sha256[65];     /* of the configuration file's bytes, hex */
	int64_t time_s;             /* when the check ran, epoch s (0: not known) */
	/* the run's id, 128 random bits in hex, in each file of the run's set
	 * (report.json, report.html, correspondences.csv); "": none */
	char run_id[33];
	const char *program;        /* report.json's "program"; NULL: "radalign check" */
};

struct ra_check_outcome;
/* The drive as the job found it (or was told it: --drive-from), with the
 * evidence: what report.json's ground.drive shows and "no drive found" says. */
struct ra_check_drive {
	bool from_data;            /* found from the data; false: the window was given */
	double after;              /* the collection's end: the search began here */
	unsigned revolutions;      /* after it (until the window's end, or the wait's) */
	unsigned moving;           /* of them, those whose scene changed (the finder's min_change) */
	double spread_deg;         /* the normals' spread over the window (over all of them when none) */
	double change_moving;      /* median scene change of the window's moving revolutions (NAN: none) */
	double change_standing;    /* ... and of the standing ones after the poses (NAN: none) */
	struct ra_drive_opts opts; /* the thresholds it was held to */
};

struct ra_check_result {
	const char *config, *can, *lidar, *camera;
	const struct ra_corr *corr;
	size_t n;
	struct ra_step_result s1, s2, b2d, man;
	int man_rc;
	struct ra_fim f1, f2;
	enum ra_ident id1;
	char ident_msg[512];
	struct ra_bootstrap_result boot;     /* the runs kept (ra_bootstrap_reject) */
	struct ra_bootstrap_result boot_all; /* every converged run, outliers included */
	double *samples;           /* boot.runs × RA_BOOT_SAMPLE_LEN, or NULL */
	unsigned char *boot_rejected; /* boot.runs flags: an outlier left out, or NULL */
	uint32_t *scratch;         /* n entries: the bootstrap's multiplicities, the MAN selection */
	double *rcs_extra;         /* n entries: step 2's robust added RCS variances (the kept rows' first) */
	double calib[RA_NCALIB], cov6[36];
	struct ra_ground_result ground;
	int ground_rc;
	struct ra_misalign mis, mis_man;
	struct ra_misalign mis_all; /* mis with boot_all's covariance (what the outliers would do) */
	struct ra_verdict verdict, verdict_man;
	/* the radar's yaw against the thrust line (yaw.h); in the verdict when measured */
	struct ra_yaw_result yaw;
	char input_reason[400];    /* the degraded input that made the verdict INCONCLUSIVE, "" none */
	/* a step's χ² test failed (ra_step_result.poor_fit): why the verdict is
	 * INCONCLUSIVE, "" none */
	char fit_reason[300];
	/* step 1's outlier test (a mispaired pose): the rows of corr left out,
	 * and corr without them (n − n_rejected rows, for the bootstrap and the
	 * baselines; NULL when none was) */
	size_t rejected[RA_TWO_STEP_MAX_REJECTED];
	size_t n_rejected;
	struct ra_corr *kept;
	/* step 1's start that won (ra_two_step_result.start, .starts, .start_tz) */
	unsigned start, starts;
	double start_tz;
	/* step 2's curve by the data (ra_two_step_result.rcs_azimuth, .rcs_lr_chi2,
	 * .rcs_lr_p, .rcs_aic): with the azimuth term or the paper's */
	bool rcs_azimuth;
	double rcs_lr_chi2, rcs_lr_p, rcs_aic[2];
	/* the quartic elevation term c4 (ra_two_step_result.rcs_psi4,
	 * .psi4_lr_chi2, .psi4_lr_p) */
	bool rcs_psi4;
	double psi4_lr_chi2, psi4_lr_p;
	/* step 1's azimuth scale error k_φ by the data (ra_two_step_result
	 * .azimuth_scale, .scale_lr_p; its value s1.azimuth_scale) */
	bool azimuth_scale;
	double scale_lr_p;
	/* step 2's robust weights (ra_two_step_result.rcs_robust, .rcs_tau2, .rcs_downweighted) */
	bool rcs_robust;
	double rcs_tau2;
	size_t rcs_downweighted;
	double drive_from;         /* the window's first revolution (NAN: no drive found) */
	double drive_to;           /* the last revolution the ground's window took (NAN before ra_check_ground) */
	struct ra_check_drive drive;
	/* the verdict's quantities per bootstrap run: the radar's pitch and roll
	 * against the ground (rad) from each run's final calibration and the
	 * ground normal, 2 × boot.runs [pitch, roll] pairs (NaN where a run
	 * failed), or NULL */
	double *boot_pitch_roll;
	/* the drive: each of core->ground's revolutions' normal as the radar's
	 * pitch and roll (rad, through the final calibration), 2 × n_drive, or NULL */
	double *drive_pitch_roll;
	size_t n_drive;
	const struct ra_core *core;
	struct ra_check_header header;
	struct ra_camera_result cam;
	/* how the run ended, as the caller (the CLI) puts it after the job; NULL:
	 * with the verdict above (ra_check_calibrate clears r, so set it after) */
	const struct ra_check_outcome *outcome;
	/* the registration's start (reg_starts.h), as the caller put it after
	 * the job; NULL: registered once from the configured start */
	const struct ra_reg_start *reg_start;
};

struct ra_check_opts {
	double tolerance_deg;  /* pitch and roll tolerance (1°) */
	double k_sigma;        /* margin for the verdict in σ (2) */
	unsigned bootstrap;    /* runs; 0: CRLB (200) */
	uint64_t seed;
	double drive_from;     /* the ground from this time, an override (NAN: the drive found from the data) */
	double drive_s;        /* ... over this long at most (INFINITY: to the end of data) */
	double drive_after;    /* the drive is looked for after this (NAN: the last pose's end, ra_core_collect_end) */
	struct ra_drive_opts drive; /* the finder's thresholds (min_drive_s from daemon.min_drive_s) */
	unsigned min_poses;    /* fewer registered poses is an error (7) */
	const atomic_bool *cancel; /* NULL, or set by another thread to stop the solve between runs */
};

void ra_check_opts_default(struct ra_check_opts *o);

/* Why a check stopped short. */
enum ra_check_fail {
	RA_CHECK_OK = 0,
	RA_CHECK_TOO_FEW_POSES,
	RA_CHECK_NOT_CONVERGED,
	RA_CHECK_NO_GROUND,
	/* the configuration or a recording could not be used (the caller's), or
	 * a sensor's data is unusable (ra_inputs_diagnose): -ENODATA */
	RA_CHECK_BAD_INPUT,
	RA_CHECK_NO_MEMORY,
	RA_CHECK_CANCELED, /* o->cancel was set: -ECANCELED */
	RA_CHECK_NO_DRIVE, /* no drive after the poses (too short, too little spread, no motion): -ENODATA */
	RA_CHECK_NOT_IDENTIFIABLE,
};

/* The exit status of radalign check, radalign register and radalignd
 * --exit-when-done / --self-test: one table for every program. */
enum ra_exit_status {
	RA_EXIT_OK = 0,           /* PASS (register, dump, ...: success) */
	RA_EXIT_FAIL = 1,         /* FAIL: outside the tolerance */
	RA_EXIT_USAGE = 2,        /* unusable input, a bad configuration or usage */
	RA_EXIT_INCONCLUSIVE = 3, /* a result, but neither PASS nor FAIL (or degraded input) */
	RA_EXIT_NO_RESULT = 4,    /* the procedure fell short: too few poses, no drive, not identifiable, not converged */
};

/* The exit status of a check that stopped with why (RA_CHECK_OK: it gave
 * verdict v; RA_VERDICT_NONE there is no result). */
enum ra_exit_status ra_check_exit_status(enum ra_check_fail why, enum ra_verdict_status v);

/* The calibration from core's correspondences into r (r is cleared; the
 * bootstrap samples and the resampling scratch are allocated in r, so
 * checks on different results can run at once: ra_check_result_free). why and err say
 * what stopped it; 0 on success, -ENODATA / -EDOM / -ENOMEM otherwise. */
int ra_check_calibrate(const struct ra_core *core, const struct ra_config *cfg, const struct ra_check_opts *o,
		       struct ra_check_result *r, enum ra_check_fail *why, char *err, size_t errlen);

/* The ground over the drive and the verdict with r->calib and r->cov6
 * (from ra_check_calibrate, or a stored calibration). The drive is found in
 * core->ground after o->drive_after (drive.h), or taken from o->drive_from
 * for o->drive_s. 0, or -ENODATA with why = RA_CHECK_NO_DRIVE (err begins
 * "no drive found: " and gives the numbers) or RA_CHECK_NO_GROUND. */
int ra_check_ground(const struct ra_core *core, const struct ra_check_opts *o, struct ra_check_result *r,
		    enum ra_check_fail *why, char *err, size_t errlen);

/* The daemon's end of the drive, on the data so far: d made by
 * ra_drive_init with the same after, drive_s and thresholds the job's
 * ra_check_ground will use, *next 0 at the start. Feeds d the revolutions
 * from *next on; true when the window is settled (ra_drive_over at the
 * latest revolution), so ra_check_ground finds on these revolutions the
 * window radalign check finds on the whole recording. */
bool ra_check_drive_over(const struct ra_core *core, struct ra_drive *d, size_t *next);

/* The radar ← camera calibration from core's camera correspondences into
 * r->cam (after ra_check_calibrate, which clears r): both steps weighted,
 * σ from each step's CRLB, the step-1 identifiability. 0, or -ENODATA
 * (fewer than o->min_poses camera poses), -EDOM (no convergence), -EINVAL
 * (the core has no camera), with the reason in r->cam.message and err. */
int ra_check_camera(const struct ra_core *core, const struct ra_config *cfg, const struct ra_check_opts *o,
		    struct ra_check_result *r, char *err, size_t errlen);

void ra_check_result_free(struct ra_check_result *r);

/* The reason as report.json names it ("too_few_poses", ...; "none" for RA_CHECK_OK). */
const char *ra_check_fail_name(enum ra_check_fail w);

/* What the technician does next, one sentence per reason ("" for RA_CHECK_OK). */
const char *ra_check_fail_next(enum ra_check_fail w);

/* What a check saw, whether or not it reached a verdict: report.json's
 * `seen`, and all a run that stopped short can show. */
struct ra_check_seen {
	size_t poses;                  /* target poses registered */
	unsigned long revolutions;     /* LiDAR revolutions */
	unsigned long targets_found;   /* revolutions in which the LiDAR found the target */
	unsigned long radar_cycles;
	unsigned long lidar_packets;
	size_t drive_revolutions;      /* revolutions in the drive's window */
	double drive_from;             /* the window's start, epoch s (NAN: no data) */
	double range_min_m, range_max_m;         /* the poses' radar ranges (NAN: no poses) */
	double azimuth_min_deg, azimuth_max_deg; /* ... and azimuths */
};

/* What the core saw: its counts, the poses' ranges and azimuths, and the
 * revolutions in the drive's window as ra_check_ground takes it
 * (o->drive_from for o->drive_s, else the drive found in the data). core
 * NULL (the run never read its recordings): nothing seen. */
void ra_check_seen(const struct ra_core *core, const struct ra_check_opts *o, struct ra_check_seen *s);

/* How a run ended: with a verdict (stopped == RA_CHECK_OK), or short of one
 * with the job's message. */
struct ra_check_outcome {
	enum ra_check_fail stopped;
	char message[512];
	struct ra_check_seen seen;
};

#endif
