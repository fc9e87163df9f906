/* SPDX-License-Identifier: Apache-2.0 */
/* radalign check's files as one set: DIR/correspondences.csv, report.html
 * and report.json, each carrying the run's id, so a reader can never take
 * two runs' files for one.
 *
 * Why stale files are removed first rather than a new directory renamed
 * into place: --out is the user's directory (it may be ".", or hold other
 * files); replacing it whole would take those with it, and renaming a
 * directory over a non-empty one is not atomic on Linux without
 * renameat2(RENAME_EXCHANGE) and a recursive delete after. Removing only
 * our three names, in a fixed order, gives the same guarantee:
 *
 *   1. ra_run_set_begin: remove report.json (the marker of a finished run)
 *      first, then report.html and correspondences.csv, fsync the directory;
 *   2. correspondences.csv (written once registration is done);
 *   3. report.html;
 *   4. report.json last: the commit.
 *
 * Each file is written with ra_write_atomic (the old or the new content,
 * never a mix). So at any moment, killed or not: report.json present means
 * the run finished, and the other files beside it with its run id are the
 * same run's; report.json absent means no run finished there since the last
 * began (what files remain are leftovers, not a result). An old report.json
 * never stands beside a new run's file. */
#ifndef RADALIGN_OUTPUT_RUN_SET_H
#define RADALIGN_OUTPUT_RUN_SET_H

#include <stddef.h>

#define RA_RUN_ID_LEN 32 /* hex digits: 128 random bits */

/* A fresh run id: 128 bits from getrandom(2) (else /dev/urandom), in lower
 * hex, NUL-terminated. 0, or -errno with err. */
int ra_run_id_new(char id[RA_RUN_ID_LEN + 1], char *err, size_t errlen);

/* Step 1 above: the previous run's files gone from dir (absent is fine),
 * report.json first, and the removals durable. 0, or -errno with err (a
 * file that cannot be removed: the run must not write its set). */
int ra_run_set_begin(const char *dir, char *err, size_t errlen);

#endif
