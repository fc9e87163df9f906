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
#include "radalign/fim.h"
#include "radalign/two_step.h"
#include "radalign/verdict.h"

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
	double calib[RA_NCALIB], cov6[36];
	struct ra_ground_result ground;
	int ground_rc;
	struct ra_misalign mis, mis_man;
	struct ra_misalign mis_all; /* mis with boot_all's covariance (what the outliers would do) */
	struct ra_verdict verdict, verdict_man;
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
	double drive_from;
	double drive_to;           /* the last revolution the ground's window took (NAN before ra_check_ground) */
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
};

struct ra_check_opts {
	double tolerance_deg;  /* pitch and roll tolerance (1°) */
	double k_sigma;        /* margin for the verdict in σ (2) */
	unsigned bootstrap;    /* runs; 0: CRLB (200) */
	uint64_t seed;
	double drive_from;     /* the ground from this time (NAN: 2 s after the last pose) */
	double drive_s;        /* ... over this long at most (INFINITY: to the end of data) */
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
	RA_CHECK_NO_MEMORY,
	RA_CHECK_CANCELED, /* o->cancel was set: -ECANCELED */
	RA_CHECK_NO_DRIVE,
	RA_CHECK_BAD_INPUT, /* a sensor's data is unusable (ra_inputs_diagnose): -ENODATA */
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
 * (from ra_check_calibrate, or a stored calibration). 0, or -ENODATA with
 * why = RA_CHECK_NO_GROUND. */
int ra_check_ground(const struct ra_core *core, const struct ra_check_opts *o, struct ra_check_result *r,
		    enum ra_check_fail *why, char *err, size_t errlen);

/* The radar ← camera calibration from core's camera correspondences into
 * r->cam (after ra_check_calibrate, which clears r): both steps weighted,
 * σ from each step's CRLB, the step-1 identifiability. 0, or -ENODATA
 * (fewer than o->min_poses camera poses), -EDOM (no convergence), -EINVAL
 * (the core has no camera), with the reason in r->cam.message and err. */
int ra_check_camera(const struct ra_core *core, const struct ra_config *cfg, const struct ra_check_opts *o,
		    struct ra_check_result *r, char *err, size_t errlen);

void ra_check_result_free(struct ra_check_result *r);

#endif
