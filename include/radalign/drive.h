/* SPDX-License-Identifier: Apache-2.0 */
/* Finding the drive in the data (the job's, for radalign check and the
 * daemon alike). After the target poses the vehicle stands, then drives; the
 * ground is averaged over the drive only. A revolution moved when the static
 * scene changed (ra_ground_obs.change: the share of the range image's cells
 * whose range moved against the revolution RA_SCENE_LAG before); the drive is
 * the first stretch of moving revolutions, no standing gap in it longer than
 * gap_s, that lasts min_drive_s, and it must reach that length within wait_s
 * of the collection's end (the daemon waits no longer). Its window runs from
 * the stretch's first moving revolution to its last one, drive_s at most.
 *
 * Fed one revolution at a time in time order (ra_drive_feed), the finder
 * decides from the revolutions so far only: the daemon feeds it as the drive
 * comes in and stops when ra_drive_over says so; radalign check feeds it the
 * whole recording and gets the same window. */
#ifndef RADALIGN_DRIVE_H
#define RADALIGN_DRIVE_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/ground.h"

struct ra_drive_opts {
	double min_drive_s;    /* the shortest drive (daemon.min_drive_s, 10 s; half of drive_s when that is shorter) */
	double min_change;     /* a revolution moved: this share of the scene changed (0.10) */
	double gap_s;          /* a standing stretch this long ends the drive (1.5 s) */
	double min_spread_deg; /* the drive's normals must spread at least this much (0.05°) */
	double wait_s;         /* the drive must be found this long after the poses at the latest
				* (daemon.drive_wait_s, 120 s) */
};

void ra_drive_opts_default(struct ra_drive_opts *o);

struct ra_drive {
	struct ra_drive_opts o;
	double after;          /* the collection's end: revolutions before it are the poses' */
	double drive_s;        /* the window's length at most */
	unsigned revs;         /* revolutions after the poses looked at */
	unsigned moving;       /* of them, those that moved */
	double first, last;    /* the open stretch's first and last moving revolution (NAN: none) */
	bool found;            /* a stretch lasted min_drive_s: from, to are the window */
	bool closed;           /* ... and has ended (a gap longer than gap_s) */
	double from, to;
};

/* Ready to look for the drive after time `after` (epoch s) for at most
 * drive_s (INFINITY: to the end of data). */
void ra_drive_init(struct ra_drive *d, const struct ra_drive_opts *o, double after, double drive_s);

/* One revolution, in time order. Revolutions before `after`, past the
 * window, or past the wait (after + wait_s without a drive) are ignored. */
void ra_drive_feed(struct ra_drive *d, const struct ra_ground_obs *g);

/* The data up to t_now settle the window: the drive was found and its
 * drive_s are over, or none was found within after + wait_s. */
bool ra_drive_over(const struct ra_drive *d, double t_now);

/* The normals' spread (RMS angle about their mean, degrees) over the
 * revolutions in [from, to] that did not show the target; NAN for none. */
double ra_drive_spread_deg(const struct ra_ground_obs *g, size_t n, double from, double to);

#endif
