/* The workshop report: report.json (schema_version 2, with its header; the camera section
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

/* Both files into dir, each written atomically. -errno and err. */
int ra_report_write(const struct ra_check_result *r, const char *dir, char *err, size_t errlen);

#endif
