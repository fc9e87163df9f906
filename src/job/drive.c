/* SPDX-License-Identifier: Apache-2.0 */
/* Finding the drive in the data (radalign/drive.h). */
#include "radalign/drive.h"

#include <math.h>

#include "util/units.h"

void ra_drive_opts_default(struct ra_drive_opts *o)
{
	o->min_drive_s = 10.0;
	o->min_change = 0.10;
	o->gap_s = 1.5;
	o->min_spread_deg = 0.05;
	o->wait_s = 120.0;
}

void ra_drive_init(struct ra_drive *d, const struct ra_drive_opts *o, double after, double drive_s)
{
	d->o = *o;
	/* a window shorter than min_drive_s (daemon.drive_s is): half of it */
	d->o.min_drive_s = fmin(o->min_drive_s, 0.5 * drive_s);
	d->after = after;
	d->drive_s = drive_s;
	d->revs = d->moving = 0;
	d->first = d->last = NAN;
	d->found = d->closed = false;
	d->from = d->to = NAN;
}

/* The revolution at t is one the finder still looks at. */
static bool in_view(const struct ra_drive *d, double t)
{
	if (t < d->after)
		return false;
	if (d->found)
		return t < d->from + d->drive_s;
	return t < d->after + d->o.wait_s;
}

void ra_drive_feed(struct ra_drive *d, const struct ra_ground_obs *g)
{
	if (!in_view(d, g->t))
		return;
	d->revs++;
	/* NAN (no evidence yet) is standing */
	if (!(g->change >= d->o.min_change))
		return;
	d->moving++;
	if (d->closed)
		return; /* the drive is over; a later stretch is another one */
	if (isnan(d->last) || g->t - d->last > d->o.gap_s) {
		if (d->found) {
			d->closed = true;
			return;
		}
		d->first = g->t;
	}
	d->last = g->t;
	if (!d->found && d->last - d->first >= d->o.min_drive_s) {
		d->found = true;
		d->from = d->first;
	}
	if (d->found)
		d->to = d->last;
}

bool ra_drive_over(const struct ra_drive *d, double t_now)
{
	return d->found ? t_now >= d->from + d->drive_s : t_now >= d->after + d->o.wait_s;
}

/* The revolution's normal in double, re-normalised (a float's unit vector
 * is off by 1e-7, as much as the spread of a standing vehicle's normals). */
static void unit(const struct ra_ground_obs *g, double *u)
{
	double l = sqrt((double)g->n[0] * g->n[0] + (double)g->n[1] * g->n[1] + (double)g->n[2] * g->n[2]);
	for (int k = 0; k < 3; k++)
		u[k] = l > 0 ? g->n[k] / l : 0;
}

double ra_drive_spread_deg(const struct ra_ground_obs *g, size_t n, double from, double to)
{
	double s[3] = {0, 0, 0}, u[3];
	size_t m = 0;
	for (size_t i = 0; i < n; i++) {
		if (g[i].t < from || g[i].t > to || g[i].target)
			continue;
		unit(&g[i], u);
		for (int k = 0; k < 3; k++)
			s[k] += u[k];
		m++;
	}
	double l = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
	if (!m || !(l > 0))
		return NAN;
	/* the RMS angle about the mean direction (|u − mean|² is the angle² for small angles) */
	double ss = 0;
	for (size_t i = 0; i < n; i++) {
		if (g[i].t < from || g[i].t > to || g[i].target)
			continue;
		unit(&g[i], u);
		for (int k = 0; k < 3; k++)
			ss += (u[k] - s[k] / l) * (u[k] - s[k] / l);
	}
	return sqrt(ss / (double)m) / RA_DEG;
}
