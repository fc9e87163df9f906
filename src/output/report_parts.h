/* SPDX-License-Identifier: Apache-2.0 */
/* The parts of the workshop report (private to the output wing): report.c
 * (the entry points, and what both files read off the job's result),
 * report_json.c (report.json) and report_html.c (report.html, its plots
 * from svg.h). Nothing here estimates: σ and the verdict are the job's,
 * from struct ra_check_result. */
#ifndef RADALIGN_OUTPUT_REPORT_PARTS_H
#define RADALIGN_OUTPUT_REPORT_PARTS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/check.h"

/* the rule of ra_bootstrap_reject, as the report states it */
#define RA_REPORT_BOOT_RULE                                                                                          \
	"a converged run is rejected when any of its six final parameters lies more than outlier_k "                 \
	"robust sigma (1.4826 x the median absolute deviation over the converged runs) from their median"

/* The final σ of each calibration parameter: the square roots of the
 * diagonal of the job's covariance r->cov6 (bootstrap when run, else the
 * CRLB of each parameter's step). */
void ra_report_final_sigma(const struct ra_check_result *r, double sig[6]);

/* Each step's CRLB σ over the six parameters, from the job's FIMs (NAN
 * where step 2 does not refine one). */
void ra_report_step_sigmas(const struct ra_fim *f1, const struct ra_fim *f2, double s1sig[6], double s2sig[6]);

/* The step-2 CRLB σ of calibration parameter q, or NaN when step 2 does not refine it. */
double ra_report_step2_sigma(const struct ra_fim *f2, unsigned q);

/* Whether step-1 parameter k is poorly observed, as both files list it;
 * fraction: its σ over the identifiability limit. */
bool ra_report_poorly_observed(const struct ra_fim *f, unsigned k, double *fraction);

/* The header's time of the check, UTC ("2026-03-01T09:30:00Z") and local
 * with its offset ("2026-03-01 10:30:00 +0100"); "" when not known. */
void ra_report_times(int64_t t, char utc[32], char local[48]);

/* A header field, or NULL when the caller gave none (NULL or ""). */
const char *ra_report_field(const char *s);

/* Whether the run reached a verdict (no outcome given, or one without a
 * reason): else the report states why it stopped and what it saw. */
bool ra_report_has_verdict(const struct ra_check_result *r);

/* report.json's calibration.fit: each step's χ² test, the poor fit that
 * made the verdict INCONCLUSIVE (or null), the rows step 1's outlier test
 * left out (numbered from 1 as correspondences.csv's data rows) and the
 * start that won (report_fit.c). */
struct cJSON *ra_report_fit_json(const struct ra_check_result *r);

/* report.json's registration.start: the starts tried (reg_starts.h), the
 * one won, its θz and the configured one (deg), the poses of each, the
 * warning (or null); NULL when the run never read its recordings. */
struct cJSON *ra_report_reg_start_json(const struct ra_check_result *r);

/* report.json's `yaw` and report.html's yaw box with its figure (report_yaw.c). */
struct cJSON *ra_report_yaw_json(const struct ra_yaw_result *y);
struct ra_svg_buf;
void ra_report_yaw_html(struct ra_svg_buf *b, const struct ra_yaw_result *y);

/* dir/report.json and dir/report.html, each written atomically. -errno and err. */
int ra_report_write_json(const struct ra_check_result *r, const char *dir, char *err, size_t errlen);
int ra_report_write_html(const struct ra_check_result *r, const char *dir, char *err, size_t errlen);

#endif
