/* SPDX-License-Identifier: Apache-2.0 */
#include "simcorr.h"

#include "radalign/calib.h"
#include "radalign/rotation.h"

#include <math.h>
#include <string.h>

#define DEG (M_PI / 180.0)

void sim_default(struct sim_opts *o)
{
	memset(o, 0, sizeof *o);
	o->r_min = 2.0;
	o->r_max = 7.0;
	o->az_max_deg = 45.0;
	o->el_min_deg = -10.0;
	o->el_max_deg = 10.0;
	const double t[RA_NCALIB] = {-0.050, -0.134, 0.204, -2.21 * DEG, 4.81 * DEG, -0.81 * DEG, 0.0};
	memcpy(o->truth, t, sizeof t);
	o->c0 = 18.0;
	o->c2 = -0.08;
}

void sim_point(const double *truth, double r, double az_deg, double el_deg, double *xs)
{
	struct ra_rot rot;
	double xr[3] = {r * cos(el_deg * DEG) * cos(az_deg * DEG), r * cos(el_deg * DEG) * sin(az_deg * DEG),
			r * sin(el_deg * DEG)};
	ra_rot_build(truth[RA_TZ], truth[RA_TY], truth[RA_TX], &rot);
	for (int k = 0; k < 3; k++)
		xr[k] -= truth[RA_PX + k];
	ra_mat3_apply_t(rot.r, xr, xs);
}

void sim_generate(const struct sim_opts *o, struct ra_rng *rng, struct ra_corr *out, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		struct ra_corr *c = &out[i];
		double r = o->r_min + (o->r_max - o->r_min) * ra_rng_uniform(rng);
		double az = o->az_max_deg * (2.0 * ra_rng_uniform(rng) - 1.0);
		double el = o->el_min_deg + (o->el_max_deg - o->el_min_deg) * ra_rng_uniform(rng);
		memset(c, 0, sizeof *c);
		sim_point(o->truth, r, az, el, c->x);
		c->range_m = r + o->truth[RA_DR] + o->range_sigma * ra_rng_normal(rng);
		c->azimuth_rad = (az + o->az_sigma_deg * ra_rng_normal(rng)) * DEG;
		c->rcs_dbsm = o->c2 * el * el + o->c0 + o->rcs_sigma * ra_rng_normal(rng);
		if (o->set_variances) {
			c->range_var = o->range_sigma * o->range_sigma;
			c->azimuth_var = (o->az_sigma_deg * DEG) * (o->az_sigma_deg * DEG);
			c->rcs_var = o->rcs_sigma * o->rcs_sigma;
		}
		c->sensor = RA_SENSOR_LIDAR;
	}
}
