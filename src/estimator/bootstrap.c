/* SPDX-License-Identifier: Apache-2.0 */
/* Resampling is done with multiplicities (how often each correspondence is
 * drawn) so no data is copied; the mean and (co)variance are accumulated with
 * Welford's update so nothing but the caller's scratch is needed. */
#include "radalign/bootstrap.h"
#include "radalign/rotation.h"
#include "estimator/calib_priv.h"
#include "util/rng.h"
#include "util/sort.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void ra_final_calibration(const struct ra_step_result *s1, const struct ra_step_result *s2,
			  double *calib)
{
	memcpy(calib, s1->calib, sizeof(double) * RA_NCALIB);
	if (s2) {
		calib[RA_PZ] = s2->calib[RA_PZ];
		calib[RA_TY] = s2->calib[RA_TY];
		calib[RA_TX] = s2->calib[RA_TX];
	}
	ra_euler_canonical(calib + RA_TZ);
}

/* An angle of a resample as the one of the 2π-turns nearest the estimate's:
 * every run's angles are canonical, so near ±180° two runs a hair apart
 * would be a turn apart and the spread would be a turn. Unchanged (bit for
 * bit) when it is within π already. */
static double near_ref(double a, double ref)
{
	double d = a - ref;
	if (d > M_PI || d < -M_PI)
		return a - 2 * M_PI * round(d / (2 * M_PI));
	return a;
}

static void angles_near(double *calib, const double *ref)
{
	for (unsigned k = RA_TZ; k <= RA_TX; k++)
		calib[k] = near_ref(calib[k], ref[k]);
}

/* The runs' running means and sums of squared deviations (Welford): step 1's
 * calibration, step 2's parameters, and the final six with their covariance. */
struct boot_acc {
	double m1[RA_NCALIB], q1[RA_NCALIB];
	double m2[RA_NSTEP2], q2[RA_NSTEP2];
	double m6[6], c6[36];
};

/* One resampled run, steps 1 and 2 from the full-data estimates: true when
 * both converged. */
static bool one_run(const struct ra_corr *corr, size_t n, const uint32_t *mult, const struct ra_calib_options *o,
		    const struct ra_step_result *step1, const struct ra_step_result *step2, struct ra_step_result *r1,
		    struct ra_step_result *r2)
{
	int rc = ra_step1_solve_filled(corr, n, mult, o, step1->calib, r1);
	bool ok = rc == 0 && r1->status == RA_LM_CONVERGED;
	if (ok && step2) {
		/* step 2 starts from its own full-data curve, like its estimate */
		struct ra_calib_options o2 = *o;
		o2.c0_init = step2->curve[0];
		o2.c2_init = step2->curve[1];
		struct ra_step_result s1 = *r1;
		s1.calib[RA_PZ] = step2->calib[RA_PZ];
		s1.calib[RA_TY] = step2->calib[RA_TY];
		s1.calib[RA_TX] = step2->calib[RA_TX];
		rc = ra_step2_solve_filled(corr, n, mult, &o2, &s1, r2);
		ok = rc == 0 && r2->status == RA_LM_CONVERGED;
	}
	return ok;
}

/* The used-th run into the sums: its step-1 calibration c1, step-2
 * parameters s2v (NULL without step 2) and final six fin. */
static void acc_add(struct boot_acc *a, unsigned used, const double *c1, const double *s2v, const double *fin)
{
	double inv = 1.0 / used, d6[6];
	for (unsigned k = 0; k < RA_NCALIB; k++) {
		double d = c1[k] - a->m1[k];
		a->m1[k] += d * inv;
		a->q1[k] += d * (c1[k] - a->m1[k]);
	}
	for (unsigned k = 0; s2v && k < RA_NSTEP2; k++) {
		double d = s2v[k] - a->m2[k];
		a->m2[k] += d * inv;
		a->q2[k] += d * (s2v[k] - a->m2[k]);
	}
	for (unsigned k = 0; k < 6; k++) {
		d6[k] = fin[k] - a->m6[k];
		a->m6[k] += d6[k] * inv;
	}
	for (unsigned i = 0; i < 6; i++)
		for (unsigned j = 0; j < 6; j++)
			a->c6[i * 6 + j] += d6[i] * (fin[j] - a->m6[j]);
}

/* A run's step-2 parameters in the sample row's order. */
static void step2_values(const struct ra_step_result *r2, double *s2v)
{
	s2v[RA_S2_PZ] = r2->calib[RA_PZ];
	s2v[RA_S2_TY] = r2->calib[RA_TY];
	s2v[RA_S2_TX] = r2->calib[RA_TX];
	s2v[RA_S2_C0] = r2->curve[0];
	s2v[RA_S2_C2] = r2->curve[1];
}

/* The statistics from the sums. */
static void finish(struct boot_acc *a, bool has2, struct ra_bootstrap_result *out)
{
	double den = out->used > 1 ? (double)(out->used - 1) : NAN;
	/* the means canonical again (runs near ±180° can average past it) */
	for (unsigned k = RA_TZ; k <= RA_TX; k++)
		a->m1[k] = ra_angle_wrap(a->m1[k]);
	a->m2[RA_S2_TY] = ra_angle_wrap(a->m2[RA_S2_TY]);
	a->m2[RA_S2_TX] = ra_angle_wrap(a->m2[RA_S2_TX]);
	for (unsigned k = 0; k < RA_NCALIB; k++) {
		out->step1[k].mean = out->used ? a->m1[k] : NAN;
		out->step1[k].var = a->q1[k] / den;
	}
	for (unsigned k = 0; k < RA_NSTEP2; k++) {
		out->step2[k].mean = has2 && out->used ? a->m2[k] : NAN;
		out->step2[k].var = has2 ? a->q2[k] / den : NAN;
	}
	for (unsigned k = 0; k < 36; k++)
		out->cov6[k] = a->c6[k] / den;
}

int ra_bootstrap(const struct ra_corr *corr, size_t n, const struct ra_calib_options *o,
		 const struct ra_step_result *step1, const struct ra_step_result *step2,
		 unsigned runs, uint64_t seed, uint32_t *mult, double *samples,
		 struct ra_bootstrap_result *out)
{
	struct ra_rng rng;
	struct boot_acc acc;

	if (!corr || !o || !step1 || !mult || !out || n == 0 || runs == 0)
		return -EINVAL;
	memset(&acc, 0, sizeof acc);
	memset(out, 0, sizeof *out);
	out->runs = runs;
	ra_rng_seed(&rng, seed);
	double ref6[RA_NCALIB];
	ra_final_calibration(step1, step2, ref6);
	/* the runs differ only in multiplicities: the constants once for all */
	ra_calib_consts_fill(corr, n, o);

	for (unsigned run = 0; run < runs; run++) {
		if (o->cancel && atomic_load_explicit(o->cancel, memory_order_relaxed))
			return -ECANCELED; /* out holds the runs so far, not their statistics */
		struct ra_step_result r1, r2;
		double *row = samples ? samples + (size_t)run * RA_BOOT_SAMPLE_LEN : NULL;
		memset(mult, 0, sizeof(uint32_t) * n);
		for (size_t k = 0; k < n; k++)
			mult[ra_rng_below(&rng, n)]++;
		if (!one_run(corr, n, mult, o, step1, step2, &r1, &r2)) {
			out->failed++;
			for (unsigned k = 0; row && k < RA_BOOT_SAMPLE_LEN; k++)
				row[k] = NAN;
			continue;
		}
		out->used++;
		angles_near(r1.calib, step1->calib);
		if (step2)
			angles_near(r2.calib, step2->calib);
		double s2v[RA_NSTEP2] = {0}, fin[RA_NCALIB];
		if (step2)
			step2_values(&r2, s2v);
		ra_final_calibration(&r1, step2 ? &r2 : NULL, fin);
		angles_near(fin, ref6);
		acc_add(&acc, out->used, r1.calib, step2 ? s2v : NULL, fin);
		if (row) {
			memcpy(row, r1.calib, sizeof(double) * RA_NCALIB);
			memcpy(row + RA_NCALIB, s2v, sizeof s2v);
		}
	}
	finish(&acc, step2 != NULL, out);
	return 0;
}

static double median_of(double *v, size_t n)
{
	qsort(v, n, sizeof *v, ra_cmp_double); /* v holds no NaN: finite runs only */
	return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* The final six of a sample row, in the order of cov6 (as ra_final_calibration). */
static void final_of_row(const double *row, bool has2, double *fin)
{
	for (unsigned k = 0; k < 6; k++)
		fin[k] = row[k];
	if (!has2)
		return;
	fin[RA_PZ] = row[RA_NCALIB + RA_S2_PZ];
	fin[RA_TY] = row[RA_NCALIB + RA_S2_TY];
	fin[RA_TX] = row[RA_NCALIB + RA_S2_TX];
}

/* Each of the final six's median over the finite runs and the limit
 * k·1.4826·MAD about it (infinite with fewer than 3 runs or no spread). */
static void robust_limits(const double *samples, unsigned runs, bool has2, double k, double *scratch, double *med,
			  double *lim)
{
	for (unsigned p = 0; p < 6; p++) {
		size_t m = 0;
		for (unsigned run = 0; run < runs; run++) {
			double fin[6];
			final_of_row(samples + (size_t)run * RA_BOOT_SAMPLE_LEN, has2, fin);
			if (isfinite(fin[p]))
				scratch[m++] = fin[p];
		}
		if (m < 3) {
			lim[p] = INFINITY;
			med[p] = 0;
			continue;
		}
		med[p] = median_of(scratch, m);
		for (size_t i = 0; i < m; i++)
			scratch[i] = fabs(scratch[i] - med[p]);
		double mad = median_of(scratch, m);
		lim[p] = mad > 0 ? k * 1.4826 * mad : INFINITY;
	}
}

int ra_bootstrap_reject(const double *samples, double k, unsigned char *rejected, double *scratch,
			struct ra_bootstrap_result *out)
{
	if (!samples || !scratch || !out || !(k > 0))
		return -EINVAL;
	unsigned runs = out->runs;
	/* ra_bootstrap leaves step 2's means NaN when it ran step 1 only */
	bool has2 = isfinite(out->step2[RA_S2_TY].mean);
	double med[6], lim[6];
	robust_limits(samples, runs, has2, k, scratch, med, lim);

	/* again over the runs kept: the same Welford updates as ra_bootstrap */
	struct boot_acc acc;
	memset(&acc, 0, sizeof acc);
	unsigned used = 0, nrej = 0;
	for (unsigned run = 0; run < runs; run++) {
		const double *row = samples + (size_t)run * RA_BOOT_SAMPLE_LEN;
		double fin[6];
		final_of_row(row, has2, fin);
		bool failed = !isfinite(row[RA_TY]), out_ = false;
		for (unsigned p = 0; p < 6 && !failed; p++)
			out_ = out_ || fabs(fin[p] - med[p]) > lim[p];
		if (rejected)
			rejected[run] = out_;
		if (failed)
			continue;
		if (out_) {
			nrej++;
			continue;
		}
		acc_add(&acc, ++used, row, row + RA_NCALIB, fin);
	}
	out->used = used;
	out->rejected = nrej;
	finish(&acc, has2, out);
	return (int)nrej;
}
