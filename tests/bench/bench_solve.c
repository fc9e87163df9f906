/* SPDX-License-Identifier: Apache-2.0 */
/* Benchmarks of the estimator (make bench; never pass/fail):
 *  - one two-step solve with N = 334 correspondences, unweighted (the
 *    paper's setting) and weighted (radalign check's),
 *  - a 1000-run bootstrap,
 *  - each against the per-item path in the same process (the model's eval
 *    once per item, every derivative, the azimuth's cos and sin in every
 *    pass: the solver before issue #20, kept as ra_calib_options.per_item),
 *    their time ratio and largest parameter difference,
 *  - the same two-step problem with Ceres Solver in the same process.
 * The machine is shared, so each solve is timed alone (CLOCK_MONOTONIC),
 * the paths interleaved, and the minimum (what the code costs) and the
 * median (what a run saw) reported. `bench_solve quick` times fewer. */
#include "simcorr.h"

#include "radalign/bootstrap.h"
#include "radalign/calib.h"

#include <math.h>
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
static struct ra_corr_const consts[N];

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

struct stat2 {
	double min, med;
};

static struct stat2 summary(double *v, int n)
{
	qsort(v, (size_t)n, sizeof *v, cmp);
	return (struct stat2){v[0], v[n / 2]};
}

static const double init[RA_NCALIB] = {0};

/* One two-step solve: its final calibration and curve in out[9]. */
static void two_step(const struct ra_calib_options *o, struct ra_step_result *s1, struct ra_step_result *s2,
		     double *out)
{
	if (ra_step1_solve(corr, N, NULL, o, init, s1) || s1->status != RA_LM_CONVERGED ||
	    ra_step2_solve(corr, N, NULL, o, s1, s2) || s2->status != RA_LM_CONVERGED) {
		fprintf(stderr, "bench: radalign solve failed\n");
		exit(1);
	}
	ra_final_calibration(s1, s2, out);
	out[7] = s2->curve[0];
	out[8] = s2->curve[1];
}

static double maxdiff(const double *a, const double *b, int n)
{
	double d = 0;
	for (int k = 0; k < n; k++)
		d = fmax(d, fabs(a[k] - b[k]));
	return d;
}

enum { PATHS = 3 }; /* the passes with the constants, without them, the per-item path */
static const char *const path_name[PATHS] = {"passes, constants once per solve", "passes, no constants scratch",
					     "per-item path (the solver before)"};

static void set_path(struct ra_calib_options *o, int path)
{
	o->consts = path == 0 ? consts : NULL;
	o->per_item = path == 2;
}

/* The two-step solve on each path, interleaved, reps times each. */
static void bench_two_step(const char *what, const struct ra_calib_options *base, int reps, struct stat2 *st,
			   double *diff)
{
	double *t[PATHS], res[PATHS][9];
	struct ra_step_result s1, s2;
	for (int p = 0; p < PATHS; p++)
		t[p] = malloc(sizeof(double) * (size_t)reps);
	if (!t[0] || !t[1] || !t[2])
		exit(1);
	for (int r = 0; r < reps; r++)
		for (int p = 0; p < PATHS; p++) {
			struct ra_calib_options o = *base;
			set_path(&o, p);
			double t0 = now();
			two_step(&o, &s1, &s2, res[p]);
			t[p][r] = now() - t0;
		}
	*diff = fmax(maxdiff(res[0], res[2], 9), maxdiff(res[1], res[2], 9));
	printf("  two-step solve, %s (step 1: %u iterations, step 2: %u)\n", what, s1.iterations, s2.iterations);
	for (int p = 0; p < PATHS; p++) {
		st[p] = summary(t[p], reps);
		printf("    %-36s min %7.1f us  median %7.1f us\n", path_name[p], st[p].min * 1e6, st[p].med * 1e6);
		free(t[p]);
	}
	printf("    ratio to the per-item path          min %7.3f     median %7.3f     (largest parameter difference %.2e)\n",
	       st[0].min / st[2].min, st[0].med / st[2].med, *diff);
}

/* The 1000-run bootstrap with the constants and on the per-item path, interleaved. */
static void bench_bootstrap(const struct ra_calib_options *base, int reps, struct stat2 *st, double *diff)
{
	double t[2][16], res[2][2 * RA_NCALIB + 36];
	struct ra_step_result s1, s2;
	struct ra_bootstrap_result br;
	double fin[9];
	two_step(base, &s1, &s2, fin);
	for (int r = 0; r < reps; r++)
		for (int p = 0; p < 2; p++) {
			struct ra_calib_options o = *base;
			set_path(&o, p ? 2 : 0);
			double t0 = now();
			if (ra_bootstrap(corr, N, &o, &s1, &s2, 1000, 1, mult, NULL, &br) || br.used < 990) {
				fprintf(stderr, "bench: bootstrap failed\n");
				exit(1);
			}
			t[p][r] = now() - t0;
			for (int k = 0; k < RA_NCALIB; k++) {
				res[p][k] = br.step1[k].mean;
				res[p][RA_NCALIB + k] = sqrt(br.step1[k].var);
			}
			for (int k = 0; k < 36; k++)
				res[p][2 * RA_NCALIB + k] = br.cov6[k];
		}
	*diff = maxdiff(res[0], res[1], 2 * RA_NCALIB + 36);
	st[0] = summary(t[0], reps);
	st[1] = summary(t[1], reps);
	printf("  1000-run bootstrap (%u used, %u failed)\n", br.used, br.failed);
	printf("    %-36s min %7.3f s   median %7.3f s\n", path_name[0], st[0].min, st[0].med);
	printf("    %-36s min %7.3f s   median %7.3f s\n", path_name[2], st[1].min, st[1].med);
	printf("    ratio to the per-item path          min %7.3f     median %7.3f     (largest mean/sigma/cov difference %.2e)\n",
	       st[0].min / st[1].min, st[0].med / st[1].med, *diff);
}

int main(int argc, char **argv)
{
	bool quick = argc > 1 && strcmp(argv[1], "quick") == 0;
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	so.range_sigma = 0.05;
	so.az_sigma_deg = 0.5;
	so.rcs_sigma = 0.7;
	so.set_variances = true; /* read by the weighted solve only */
	ra_rng_seed(&rng, 2019);
	sim_generate(&so, &rng, corr, N);
	struct ra_calib_options opt, wopt;
	ra_calib_options_default(&opt);
	wopt = opt;
	wopt.weighted = true;

	printf("radalign bench: N = %d correspondences (2-7 m, +-45 deg, -10..10 deg; noise 0.05 m, 0.5 deg, 0.7 dB)\n", N);
	struct stat2 st[PATHS], wst[PATHS], bst[2];
	double d_solve, d_wsolve, d_boot;
	bench_two_step("unweighted", &opt, quick ? 200 : 2000, st, &d_solve);
	bench_two_step("weighted", &wopt, quick ? 100 : 1000, wst, &d_wsolve);

	/* Ceres: batches of 10, the median and minimum of 15 */
	enum { REPS = 15, BATCH = 10 };
	double t_ce[REPS], cal[RA_NCALIB], curve[2], fin[9];
	struct ra_step_result s1, s2;
	for (int r = 0; r < REPS; r++) {
		double t0 = now();
		for (int k = 0; k < BATCH; k++)
			if (bench_ceres_two_step(corr, N, init, opt.c0_init, opt.c2_init, cal, curve)) {
				fprintf(stderr, "bench: Ceres failed\n");
				return 1;
			}
		t_ce[r] = (now() - t0) / BATCH;
	}
	struct stat2 ce = summary(t_ce, REPS);
	two_step(&opt, &s1, &s2, fin);
	double dce = fmax(maxdiff(fin, cal, 6), maxdiff(fin + 7, curve, 2));
	printf("  two-step solve, Ceres 2.1 (autodiff, DENSE_QR, problem built per solve)\n");
	printf("    %-36s min %7.1f us  median %7.1f us\n", "Ceres", ce.min * 1e6, ce.med * 1e6);
	printf("    ratio radalign/Ceres                min %7.3f     median %7.3f     (largest parameter difference %.2e)\n",
	       st[0].min / ce.min, st[0].med / ce.med, dce);

	bench_bootstrap(&opt, quick ? 3 : 7, bst, &d_boot);
	printf("  targets: solve <= 150 us, bootstrap <= 0.15 s, parameters equal to the per-item path's within 1e-10: "
	       "solve %s, bootstrap %s, equal %s\n",
	       st[0].min <= 150e-6 ? "met" : "NOT met", bst[0].min <= 0.15 ? "met" : "NOT met",
	       fmax(fmax(d_solve, d_wsolve), d_boot) <= 1e-10 ? "yes" : "NO");
	return 0;
}
