/* SPDX-License-Identifier: Apache-2.0 */
/* Benchmarks of the estimator (make bench; never pass/fail):
 *  - one two-step solve with N = 334 correspondences,
 *  - a 1000-run bootstrap,
 *  - the same two-step problem with Ceres Solver in the same process: the
 *    time ratio and the largest parameter difference.
 * Times are the median of repeated batches (CLOCK_MONOTONIC). */
#include "simcorr.h"

#include "radalign/bootstrap.h"
#include "radalign/calib.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define DEG (M_PI / 180.0)

int bench_ceres_two_step(const struct ra_corr *c, size_t n, const double *init, double c0, double c2,
			 double *calib, double *curve);

enum { N = 334 };
static struct ra_corr corr[N];
static uint32_t mult[N];

static double now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return t.tv_sec + t.tv_nsec * 1e-9;
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
	qsort(v, (size_t)n, sizeof *v, cmp);
	return v[n / 2];
}

static const double init[RA_NCALIB] = {0};
static struct ra_calib_options opt;
static struct ra_step_result s1, s2;

static void radalign_two_step(void)
{
	if (ra_step1_solve(corr, N, NULL, &opt, init, &s1) || s1.status != RA_LM_CONVERGED ||
	    ra_step2_solve(corr, N, NULL, &opt, &s1, &s2) || s2.status != RA_LM_CONVERGED) {
		fprintf(stderr, "bench: radalign solve failed\n");
		exit(1);
	}
}

int main(void)
{
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	so.range_sigma = 0.05;
	so.az_sigma_deg = 0.5;
	so.rcs_sigma = 0.7;
	ra_rng_seed(&rng, 2019);
	sim_generate(&so, &rng, corr, N);
	ra_calib_options_default(&opt);

	/* two-step solve: batches of 200 solves, median of 15 batches */
	enum { BATCH = 200, REPS = 15 };
	double t_ra[REPS], t_ce[REPS], t_boot[5];
	for (int r = 0; r < REPS; r++) {
		double t0 = now();
		for (int k = 0; k < BATCH; k++)
			radalign_two_step();
		t_ra[r] = (now() - t0) / BATCH;
	}
	double ra_solve = median(t_ra, REPS);

	double cal[RA_NCALIB], curve[2];
	for (int r = 0; r < REPS; r++) {
		double t0 = now();
		for (int k = 0; k < BATCH / 10; k++)
			if (bench_ceres_two_step(corr, N, init, opt.c0_init, opt.c2_init, cal, curve)) {
				fprintf(stderr, "bench: Ceres failed\n");
				return 1;
			}
		t_ce[r] = (now() - t0) / (BATCH / 10);
	}
	double ce_solve = median(t_ce, REPS);

	double fin[RA_NCALIB], maxdiff = 0;
	ra_final_calibration(&s1, &s2, fin);
	for (int k = 0; k < 6; k++)
		maxdiff = fmax(maxdiff, fabs(fin[k] - cal[k]));
	maxdiff = fmax(maxdiff, fmax(fabs(s2.curve[0] - curve[0]), fabs(s2.curve[1] - curve[1])));

	struct ra_bootstrap_result br;
	for (int r = 0; r < 5; r++) {
		double t0 = now();
		if (ra_bootstrap(corr, N, &opt, &s1, &s2, 1000, 1, mult, NULL, &br) || br.used < 990) {
			fprintf(stderr, "bench: bootstrap failed\n");
			return 1;
		}
		t_boot[r] = now() - t0;
	}
	double boot = median(t_boot, 5);

	printf("radalign bench: N = %d correspondences (2-7 m, +-45 deg, -10..10 deg; noise 0.05 m, 0.5 deg, 0.7 dB)\n", N);
	printf("  two-step solve (radalign)      %9.1f us   (step 1: %u iterations, step 2: %u)\n", ra_solve * 1e6,
	       s1.iterations, s2.iterations);
	printf("  two-step solve (Ceres 2.1)     %9.1f us   (autodiff, DENSE_QR, problem built per solve)\n",
	       ce_solve * 1e6);
	printf("  ratio radalign/Ceres           %9.3f      (%.1fx faster)\n", ra_solve / ce_solve, ce_solve / ra_solve);
	printf("  largest parameter difference   %9.2e   (m, rad, dBsm, dBsm/deg^2)\n", maxdiff);
	printf("  1000-run bootstrap             %9.3f s    (%u used, %u failed)\n", boot, br.used, br.failed);
	printf("  targets: solve <= 1 ms, bootstrap <= 0.5 s, >= 3x faster than Ceres, parameters equal to 1e-8\n");
	return 0;
}
