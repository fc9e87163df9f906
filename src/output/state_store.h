/* SPDX-License-Identifier: Apache-2.0 */
/* The daemon's state directory: the last result (with the calibration it
 * came from) in result.json, and the DTC status bytes in dtc.json. Both are
 * written atomically (atomic_file.h), so a power cut leaves the previous
 * or the new file; a file that does not parse is refused with its reason
 * and the daemon starts as "not calibrated". */
#ifndef RADALIGN_STATE_STORE_H
#define RADALIGN_STATE_STORE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/verdict.h"

#define RA_STORE_SCHEMA 1
#define RA_STORE_MAX_DTC 16

struct ra_stored_result {
	uint8_t mode;              /* the routine that produced it (ra_routine_mode) */
	enum ra_verdict_status verdict; /* PASS, FAIL or INCONCLUSIVE, stored as the enum's number (0, 1, 2) */
	uint8_t detail;            /* ra_detail */
	double pitch_deg, roll_deg, pitch_sigma_deg, roll_sigma_deg;
	double tolerance_deg;
	double calib[6];           /* p in m, θ in rad */
	double cov6[36];
	unsigned n_poses, n_ground;
	int64_t time;              /* unix seconds */
	char correction[200];
	enum ra_result_validity validity; /* CURRENT or PREVIOUS */
	/* the RCS curve step 2 fitted, c0 (dBm²) and c2 (dBm²/deg²), then its
	 * azimuth and quartic terms c_φ, c4 (0 unless step 2 kept them), for
	 * the live adjustment; has_curve false in a file without "rcs_curve",
	 * the terms 0 in one without "rcs_curve_terms" */
	bool has_curve;
	double curve[4];
	/* the yaw against the thrust line (job/yaw.h), when the layout has a
	 * radial velocity: its verdict (INCONCLUSIVE when the drive could not
	 * give it; "yaw" in result.json), and the angle and σ when measured */
	bool has_yaw, yaw_measured;  /* the angles 0 unless yaw_measured */
	enum ra_verdict_status yaw_status;
	double yaw_deg, yaw_sigma_deg;
};

/* JSON text of r into buf; its length, or -ENOSPC. */
int ra_store_format_result(const struct ra_stored_result *r, char *buf, size_t cap);
/* Parse and check a result.json text. 0, or -EINVAL with the reason. */
int ra_store_parse_result(const char *json, struct ra_stored_result *r, char *err, size_t errlen);

/* dir/result.json. Read: -ENOENT when there is none. */
int ra_store_write_result(const char *dir, const struct ra_stored_result *r, char *err, size_t errlen);
int ra_store_read_result(const char *dir, struct ra_stored_result *r, char *err, size_t errlen);

/* dir/dtc.json: n status bytes. Read: -ENOENT when there is none. */
int ra_store_write_dtc(const char *dir, const uint8_t *status, size_t n, char *err, size_t errlen);
int ra_store_read_dtc(const char *dir, uint8_t *status, size_t n, char *err, size_t errlen);
int ra_store_parse_dtc(const char *json, uint8_t *status, size_t n, char *err, size_t errlen);

#endif
