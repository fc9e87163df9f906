/* SPDX-License-Identifier: Apache-2.0 */
/* The routines' reports in the state directory: each routine that ends
 * with a verdict or stops short with a reason leaves report.json and
 * report.html (radalign check's writer, output/report.h) in
 *
 *   STATE_DIR/reports/routine-YYYYMMDDTHHMMSSZ/     (its start, UTC)
 *
 * (a second routine started in the same second: "-02", "-03", ...). The
 * directory is written whole under a temporary name (.tmp-routine-...) and
 * renamed into place, so a reader sees a complete pair or nothing; then the
 * oldest beyond the last `keep` are removed. The core worker writes them
 * (never the event loop); the loop only reads the latest, by name. */
#ifndef RADALIGN_DAEMON_REPORTS_H
#define RADALIGN_DAEMON_REPORTS_H

#include <stddef.h>
#include <stdint.h>

#include "radalign/check.h"

#define RA_REPORTS_DIR "reports"
#define RA_REPORT_NAME_MAX 40 /* "routine-20250101T120000Z-99" and a NUL fit */

/* r's report into a new routine directory named by `started` (epoch s);
 * *name gets the directory's name. 0, or -errno with err (nothing left
 * behind). */
int ra_reports_write(const char *state_dir, int64_t started, const struct ra_check_result *r,
		     char name[RA_REPORT_NAME_MAX], char *err, size_t errlen);

/* All but the newest `keep` routine directories removed (keep 0: all).
 * The count removed, or -errno with err. */
int ra_reports_prune(const char *state_dir, unsigned keep, char *err, size_t errlen);

/* The newest routine directory's name into name ("" when there is none);
 * 0, or -errno (no reports directory: 0 with ""). */
int ra_reports_latest(const char *state_dir, char name[RA_REPORT_NAME_MAX]);

/* The temporaries a crash left (.tmp-routine-*), removed; under the
 * daemon's lock only. The count, or -errno. */
int ra_reports_sweep(const char *state_dir);

#endif
