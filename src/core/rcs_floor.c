/* SPDX-License-Identifier: Apache-2.0 */
/* The RCS of a rest group seen above the radar's detection floor (see
 * rcs_floor.h). */
#include "radalign/rcs_floor.h"
#include "radalign/register.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Rests at least this many σ above the floor lose nothing to it (a share
 * of 3e-5 of the readings): they give the pooled σ and are left as they are. */
#define CLEAR_SIGMAS 4.0
#define MIN_POOLED 3

double ra_mills_ratio(double a)
{
	/* 1 − Φ(α) = erfc(α/√2)/2 stays representable up to α ≈ 37; beyond
	 * 25 the asymptotic series α + 1/α − 2/α³ + 10/α⁵ − 74/α⁷ is good to
	 * 1e-11 */
	if (a > 25.0) {
		double u = 1.0 / (a * a);
		return a + (1.0 - u * (2.0 - u * (10.0 - 74.0 * u))) / a;
	}
	double sf = 0.5 * erfc(a / M_SQRT2);
	return exp(-0.5 * a * a) / sqrt(2.0 * M_PI) / sf;
}

static double info_share(double a)
{
	double l = ra_mills_ratio(a);
	double s = 1.0 - l * (l - a);
	return s > 1e-6 ? s : 1e-6;
}

double ra_truncated_normal_mean(double xbar, double sigma, double floor_dbsm, double *share)
{
	/* g(μ) = μ + σλ((τ − μ)/σ), the mean seen, rises with μ: bisection
	 * between floor − 16σ (g ≈ τ) and x̄ (g > x̄) */
	double lo = floor_dbsm - 16.0 * sigma, hi = xbar;
	if (!(hi > lo))
		hi = lo;
	for (int i = 0; i < 200 && hi - lo > 1e-9 * sigma; i++) {
		double mu = 0.5 * (lo + hi);
		if (mu + sigma * ra_mills_ratio((floor_dbsm - mu) / sigma) > xbar)
			hi = mu;
		else
			lo = mu;
	}
	double mu = 0.5 * (lo + hi);
	if (share)
		*share = info_share((floor_dbsm - mu) / sigma);
	return mu;
}

void ra_rcs_floor_correct(struct ra_corr *corr, size_t n, struct ra_reg_group *groups, size_t ng,
			  double floor_dbsm, struct ra_rcs_floor_result *res)
{
	memset(res, 0, sizeof *res);
	res->floor_dbsm = floor_dbsm;
	res->sigma_db = NAN;
	if (!isfinite(floor_dbsm)) {
		snprintf(res->note, sizeof res->note, "no detection floor");
		return;
	}
	double num = 0, den = 0;
	for (size_t i = 0; i < ng; i++) {
		const struct ra_reg_group *g = &groups[i];
		if (g->status != RA_GROUP_ACCEPTED || g->pairs < 2 || !(g->rcs_sd > 0))
			continue;
		if (g->rcs_mean - floor_dbsm > CLEAR_SIGMAS * g->rcs_sd) {
			num += (g->pairs - 1.0) * g->rcs_sd * g->rcs_sd;
			den += g->pairs - 1.0;
			res->pooled++;
		}
	}
	if (res->pooled < MIN_POOLED) {
		snprintf(res->note, sizeof res->note, "%u rests well above the floor (%d needed to pool the RCS noise)",
			 res->pooled, MIN_POOLED);
		return;
	}
	double sigma = sqrt(num / den);
	res->sigma_db = sigma;
	for (size_t i = 0; i < ng; i++) {
		struct ra_reg_group *g = &groups[i];
		g->rcs_shift_db = 0;
		if (g->status != RA_GROUP_ACCEPTED || g->corr_index < 0 || (size_t)g->corr_index >= n || !g->pairs)
			continue;
		if (g->rcs_mean - floor_dbsm > CLEAR_SIGMAS * sigma)
			continue;
		double share;
		double mu = ra_truncated_normal_mean(g->rcs_mean, sigma, floor_dbsm, &share);
		struct ra_corr *c = &corr[g->corr_index];
		c->rcs_dbsm = mu;
		c->rcs_var = sigma * sigma / (g->pairs * share);
		g->rcs_shift_db = mu - g->rcs_mean;
		res->corrected++;
		if (g->rcs_shift_db < res->max_shift_db)
			res->max_shift_db = g->rcs_shift_db;
	}
}
