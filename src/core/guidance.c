/* SPDX-License-Identifier: Apache-2.0 */
/* Live guidance: after each accepted group, how identifiable the
 * calibration is with what has been collected, and where the target should
 * go next. The FIM is taken at the rough calibration; the step-2 bound uses
 * the assumed RCS curve. */
#include "radalign/calib.h"
#include "radalign/fim.h"
#include "radalign/register.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "util/units.h"

void ra_guidance_opts_default(struct ra_guidance_opts *o)
{
	o->goal_theta_y_deg = 0.05;
	o->range_sigma_m = 0.05;
	o->rcs_sigma_db = 0.7;
	o->c0_dbsm = ra_reflector_rcs_dbsm(0.32, 24e9);
	o->c2 = ra_curve_c2_init(12.0);
}

static void hint(struct ra_guidance *g, const char *fmt, double a)
{
	if (g->n_hints < 4)
		snprintf(g->hints[g->n_hints++], sizeof g->hints[0], fmt, a);
}

void ra_guidance_compute(const struct ra_corr *c, size_t n, const double *calib, const struct ra_guidance_opts *o,
			 struct ra_guidance *g)
{
	memset(g, 0, sizeof *g);
	g->n = (unsigned)n;
	g->goal_theta_y_deg = o->goal_theta_y_deg;
	double full[RA_NFULL] = {0};
	memcpy(full, calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = o->c0_dbsm;
	full[RA_FULL_C2] = o->c2;

	/* coverage of the radar's view, at the rough calibration */
	double el_min = INFINITY, el_max = -INFINITY, az_min = INFINITY, az_max = -INFINITY, r_min = INFINITY,
	       r_max = -INFINITY;
	for (size_t i = 0; i < n; i++) {
		double xr[3];
		ra_transform_point(calib, c[i].x, xr);
		double el = ra_elevation_deg(xr), az = atan2(xr[1], xr[0]) / RA_DEG, rr = sqrt(xr[0] * xr[0] + xr[1] * xr[1] + xr[2] * xr[2]);
		el_min = fmin(el_min, el), el_max = fmax(el_max, el);
		az_min = fmin(az_min, az), az_max = fmax(az_max, az);
		r_min = fmin(r_min, rr), r_max = fmax(r_max, rr);
	}
	if (n == 0) {
		hint(g, "no target pose accepted yet: place the target %.0f m in front of the radar and keep it still", 4);
		return;
	}
	if (el_max < 1.0)
		hint(g, "no points above the radar plane: raise the target (above %.1f deg elevation)", 2.0);
	if (el_min > -1.0)
		hint(g, "no points below the radar plane: lower the target (below %.1f deg elevation)", -2.0);
	if (az_min > -20.0)
		hint(g, "nothing left of %.0f deg azimuth: move the target to the radar's right side", -20.0);
	if (az_max < 20.0)
		hint(g, "nothing right of %.0f deg azimuth: move the target to the radar's left side", 20.0);
	if (r_max - r_min < 2.0)
		hint(g, "all poses within 2 m of range: spread them between %.0f and 7 m", 2.0);

	/* weighted by each correspondence's own (group-averaged) variances,
	 * the options' noise where an item has none */
	struct ra_fim_options fo;
	struct ra_fim f;
	ra_fim_options_default(&fo);
	fo.weighted = true;
	fo.noise.range_sigma = o->range_sigma_m;
	fo.noise.azimuth_sigma = o->range_sigma_m / 5.0; /* the same at 5 m */
	fo.noise.rcs_sigma = o->rcs_sigma_db;
	fo.sigma = o->range_sigma_m;
	if (ra_fim_compute(c, n, NULL, full, &fo, &f) == 0) {
		g->rank = f.rank;
		g->condition = f.condition;
		for (int k = 0; k < 3; k++)
			g->crlb_deg[k] = f.crlb_sigma[RA_TZ + k] / RA_DEG;
	}
	fo.step = 2;
	if (ra_fim_compute(c, n, NULL, full, &fo, &f) == 0 && f.invertible)
		g->crlb_step2_theta_y_deg = f.crlb_sigma[1] / RA_DEG;
	else
		g->crlb_step2_theta_y_deg = INFINITY;
	if (isfinite(g->crlb_step2_theta_y_deg) && g->crlb_step2_theta_y_deg > 0) {
		double ratio = g->crlb_step2_theta_y_deg / o->goal_theta_y_deg;
		/* information grows with the poses: σ ∝ 1/√N */
		g->progress = ratio <= 1.0 ? 1.0 : 1.0 / (ratio * ratio);
		g->more_poses = ratio <= 1.0 ? 0 : (unsigned)ceil(n * (ratio * ratio - 1.0));
	}
	if (g->rank < 6)
		hint(g, "not yet identifiable (FIM rank %.0f of 6): add poses at other heights and azimuths", g->rank);
}
