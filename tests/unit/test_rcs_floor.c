/* SPDX-License-Identifier: Apache-2.0 */
/* The RCS of rests near the radar's detection floor (rcs_floor.h): the
 * inverse Mills ratio, the truncated-normal mean, and the correction of
 * synthetic rests whose weak readings the radar never reported. */
#include "harness.h"
#include "radalign/rcs_floor.h"
#include "radalign/register.h"
#include "util/rng.h"

#include <string.h>

#define NREST 600
#define NCLEAR 12
#define CYCLES 50

static struct ra_corr corr[NREST + NCLEAR];
static struct ra_reg_group groups[NREST + NCLEAR];
static double truth[NREST + NCLEAR];

/* one rest of CYCLES cycles: readings N(mu, sd²) reported above floor
 * (and 3% lost at random, as the simulator's radar does) */
static void rest(struct ra_rng *rng, size_t i, double mu, double sd, double floor)
{
	double s = 0, s2 = 0;
	unsigned n = 0;
	for (int k = 0; k < CYCLES; k++) {
		double x = mu + sd * ra_rng_normal(rng);
		if (x < floor || ra_rng_uniform(rng) > 0.97)
			continue;
		s += x, s2 += x * x, n++;
	}
	struct ra_reg_group *g = &groups[i];
	memset(g, 0, sizeof *g);
	truth[i] = mu;
	g->pairs = n;
	if (n < 8) { /* the registrar turns these away: too few pairs */
		g->status = RA_GROUP_TOO_FEW_PAIRS;
		g->corr_index = -1;
		return;
	}
	g->status = RA_GROUP_ACCEPTED;
	g->rcs_mean = s / n;
	g->rcs_sd = sqrt(fmax(0, (s2 - n * g->rcs_mean * g->rcs_mean) / (n - 1)));
	g->corr_index = (int)i;
	corr[i].rcs_dbsm = g->rcs_mean;
	corr[i].rcs_var = g->rcs_sd * g->rcs_sd / n;
}

int main(void)
{
	/* λ(0) = φ(0)/½; far below the floor nothing is lost; far above, λ ≈ α */
	CHECK_NEAR(ra_mills_ratio(0), 0.79788456080286536, 1e-12, "lambda(0)");
	CHECK_NEAR(ra_mills_ratio(-40), 0, 1e-300, "lambda(-40)");
	CHECK_NEAR(ra_mills_ratio(1), 1.5251352761609812, 1e-10, "lambda(1)");
	CHECK_NEAR(ra_mills_ratio(40), 40.024968847207264, 1e-10, "lambda(40)");
	CHECK_NEAR(ra_mills_ratio(25 - 1e-9), 25.039873012057563, 1e-8, "lambda(25)");
	CHECK_NEAR(ra_mills_ratio(25 - 1e-9), ra_mills_ratio(25 + 1e-9), 1e-8, "lambda continuous at 25");

	/* the mean seen above the floor, inverted */
	const double tau = 4.0, sd = 0.7;
	for (double mu = tau - 1.5 * sd; mu <= tau + 5 * sd; mu += 0.25 * sd) {
		double seen = mu + sd * ra_mills_ratio((tau - mu) / sd), share;
		double back = ra_truncated_normal_mean(seen, sd, tau, &share);
		CHECK_NEAR(back, mu, 1e-6, "mu from its truncated mean");
		CHECK(share > 0 && share <= 1, "information share %g", share);
	}
	double share;
	CHECK(ra_truncated_normal_mean(tau, sd, tau, &share) <= tau - 15 * sd, "a mean on the floor: the lowest mu");
	CHECK(share < 0.01, "and next to no information: %g", share);

	/* synthetic rests: most near the floor, a few well above it */
	struct ra_rng rng;
	ra_rng_seed(&rng, 20261214);
	for (size_t i = 0; i < NREST; i++)
		rest(&rng, i, tau - 0.5 * sd + 3.5 * sd * (double)i / NREST, sd, tau);
	for (size_t i = NREST; i < NREST + NCLEAR; i++)
		rest(&rng, i, tau + 12 + i % 5, sd, tau);
	struct ra_corr seen[NREST + NCLEAR];
	memcpy(seen, corr, sizeof seen);
	struct ra_rcs_floor_result res;
	ra_rcs_floor_correct(corr, NREST + NCLEAR, groups, NREST + NCLEAR, tau, &res);
	printf("floor %.2f dBsm, sigma %.4f dB from %u rests, %u corrected, largest shift %.3f dB\n", res.floor_dbsm,
	       res.sigma_db, res.pooled, res.corrected, res.max_shift_db);
	CHECK(res.pooled >= NCLEAR, "pooled from the clear rests: %u", res.pooled);
	CHECK(fabs(res.sigma_db / sd - 1) < 0.05, "pooled sigma %.4f", res.sigma_db);
	CHECK(res.note[0] == 0, "no note: %s", res.note);
	double b_raw = 0, b_cor = 0, z2 = 0;
	unsigned n = 0, near = 0;
	for (size_t i = 0; i < NREST; i++) {
		if (groups[i].status != RA_GROUP_ACCEPTED)
			continue;
		n++;
		b_raw += seen[i].rcs_dbsm - truth[i];
		b_cor += corr[i].rcs_dbsm - truth[i];
		z2 += (corr[i].rcs_dbsm - truth[i]) * (corr[i].rcs_dbsm - truth[i]) / corr[i].rcs_var;
		CHECK(corr[i].rcs_dbsm <= seen[i].rcs_dbsm + 1e-12, "rest %zu moved up", i);
		if (truth[i] < tau + sd)
			near += groups[i].rcs_shift_db < 0 && corr[i].rcs_var > seen[i].rcs_var;
	}
	b_raw /= n, b_cor /= n;
	double zrms = sqrt(z2 / n);
	printf("%u near-floor rests: mean error %.4f dB as seen, %.4f dB corrected; RMS z %.3f\n", n, b_raw, b_cor, zrms);
	CHECK(n > 0.8 * NREST, "rests accepted: %u", n);
	CHECK(b_raw > 0.15, "the readings as seen are biased up: %.4f", b_raw);
	CHECK(fabs(b_cor) < 0.02, "corrected: %.4f dB", b_cor);
	CHECK(zrms > 0.85 && zrms < 1.2, "the corrected variances are honest: RMS z %.3f", zrms);
	CHECK(near > 0, "rests within 1 sigma of the floor moved down, their variance grew: %u", near);
	for (size_t i = NREST; i < NREST + NCLEAR; i++) {
		CHECK(corr[i].rcs_dbsm == seen[i].rcs_dbsm && corr[i].rcs_var == seen[i].rcs_var, "clear rest %zu untouched", i);
		CHECK(groups[i].rcs_shift_db == 0, "no shift on a clear rest");
	}

	/* too few rests to pool the noise, or no floor: nothing changes, a note says why */
	memcpy(corr, seen, sizeof seen);
	ra_rcs_floor_correct(corr, NREST, groups, NREST / 4, tau, &res);
	CHECK(res.corrected == 0 && res.note[0] && isnan(res.sigma_db), "nothing to pool from: %s", res.note);
	CHECK(memcmp(corr, seen, sizeof seen) == 0, "and nothing moved");
	ra_rcs_floor_correct(corr, NREST + NCLEAR, groups, NREST + NCLEAR, NAN, &res);
	CHECK(res.corrected == 0 && strstr(res.note, "floor"), "no floor: %s", res.note);
	CHECK(memcmp(corr, seen, sizeof seen) == 0, "and nothing moved");
	return t_finish();
}
