/* SPDX-License-Identifier: Apache-2.0 */
/* The workshop report: report.json (schema_version 3: the run id, `result`, `seen`; with its header; the camera section
 * is additive) and a self-contained
 * report.html whose SVG plots radalign draws itself. */
#ifndef RADALIGN_REPORT_H
#define RADALIGN_REPORT_H

#include <stdbool.h>
#include <stdio.h>

#include "radalign/check.h"

struct cJSON;
struct ra_rcs_floor_result;

/* How the RCS was corrected for the radar's detection floor, as a JSON
 * object (registration.json's and report.json's `rcs_floor`); NULL when
 * out of memory. */
struct cJSON *ra_report_rcs_floor_json(const struct ra_rcs_floor_result *f);

struct ra_reg_start;
/* The registration's start (reg_starts.h) as a JSON object: tried, won,
 * theta_z_deg, configured_theta_z_deg, the poses of each start tried and
 * the warning (or null): report.json's and registration.json's `start`. */
struct cJSON *ra_report_start_json(const struct ra_reg_start *s);

/* report.json's `inputs`: what the readers saw of the recordings (the
 * core's and the sources' counters), the limits and the warnings, added to
 * in (report_inputs.c; registration.json's too). */
struct ra_core;
void ra_report_inputs_add(struct cJSON *in, const struct ra_core *c);
/* report.html's warnings for degraded input (none: nothing written). */
struct ra_svg_buf;
void ra_report_inputs_html(struct ra_svg_buf *b, const struct ra_core *c);

/* Both files into dir, each written atomically, report.html first and
 * report.json last (the run set's commit: output/run_set.h). With
 * r->outcome saying the run stopped short: the reason, what was seen and
 * what to do next instead of a verdict. -errno and err. */
int ra_report_write(const struct ra_check_result *r, const char *dir, char *err, size_t errlen);

#endif
