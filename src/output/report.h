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

/* Both files into dir, each written atomically, report.html first and
 * report.json last (the run set's commit: output/run_set.h). With
 * r->outcome saying the run stopped short: the reason, what was seen and
 * what to do next instead of a verdict. -errno and err. */
int ra_report_write(const struct ra_check_result *r, const char *dir, char *err, size_t errlen);

#endif
