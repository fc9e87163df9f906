/* The workshop report: report.json (schema_version 1; the camera section
 * is additive) and a self-contained
 * report.html whose SVG plots radalign draws itself. */
#ifndef RADALIGN_REPORT_H
#define RADALIGN_REPORT_H

#include <stdbool.h>
#include <stdio.h>

#include "radalign/bootstrap.h"
#include "radalign/calib.h"
#include "radalign/fim.h"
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
	double calib[RA_NCALIB], cov6[36];
	struct ra_ground_result ground;
	int ground_rc;
	struct ra_misalign mis, mis_man;
	struct ra_misalign mis_all; /* mis with boot_all's covariance (what the outliers would do) */
	struct ra_verdict verdict, verdict_man;
	double drive_from;
	const struct ra_core *core;
	struct ra_camera_result cam;
};

struct cJSON;
struct ra_rcs_floor_result;

/* How the RCS was corrected for the radar's detection floor, as a JSON
 * object (registration.json's and report.json's `rcs_floor`); NULL when
 * out of memory. */
struct cJSON *ra_report_rcs_floor_json(const struct ra_rcs_floor_result *f);

/* Both files into dir, each written atomically. -errno and err. */
int ra_report_write(const struct ra_check_result *r, const char *dir, char *err, size_t errlen);

#endif
