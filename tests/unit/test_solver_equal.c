/* SPDX-License-Identifier: Apache-2.0 */
/* The estimator's results against a frozen copy of what the solver gave
 * before its fast passes (issue #20): varied cases (seeds, both steps, the
 * weighted fit with and without the 3D points' covariance, Δr, the curve's
 * azimuth term, robust RCS weights, multiplicities, the two-step pipeline
 * with every selection, the FIMs, a bootstrap) solved now and compared value
 * by value with tests/data/solver/reference.txt, parameters to 1e-10.
 * `test_solver_equal --write FILE` writes that file (it was written by the
 * solver of commit c1d1d74, before the change). Every case runs three
 * ways: the specialised passes without and with the constants scratch
 * (ra_calib_options.consts) and the per-item path (per_item). Then each
 * pass against the loop over eval directly: the same JᵀJ, Jᵀr and cost bit
 * for bit at random estimates, and the same errors. */
#include "harness.h"
#include "simcorr.h"

#include "radalign/bootstrap.h"
#include "radalign/calib.h"
#include "radalign/model.h"
#include "radalign/two_step.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)
#define FIXTURE "tests/data/solver/reference.txt"
#define MAXV 160
#define MAXN 200

/* One case's outcome: integers (statuses, counts) compared exactly, values to 1e-10 (relative above 1). */
struct rec {
	char name[64];
	int ni, nv;
	long iv[16];
	double v[MAXV];
};

static FILE *out_file;
static FILE *ref_file;
static double worst_diff;
/* how the cases are solved: 0 passes, 1 passes with the constants scratch, 2 per item */
static int mode;
static struct ra_corr_const consts[MAXN];

static void set_mode(struct ra_calib_options *o)
{
	o->consts = mode == 1 ? consts : NULL;
	o->per_item = mode == 2;
}

static void put_i(struct rec *r, long v) { r->iv[r->ni++] = v; }
static void put_v(struct rec *r, const double *v, int n)
{
	for (int k = 0; k < n; k++)
		r->v[r->nv++] = v[k];
}

static void put_step(struct rec *r, int rc, const struct ra_step_result *s)
{
	put_i(r, rc);
	if (rc)
		return;
	put_i(r, s->status);
	put_i(r, s->iterations);
	put_i(r, (long)s->n_used);
	put_v(r, s->calib, RA_NCALIB);
	put_v(r, s->curve, 3);
	double more[3] = {s->cost, s->rms, s->chi2};
	put_v(r, more, 3);
}

static int read_rec(struct rec *r)
{
	char line[8192];
	if (!fgets(line, sizeof line, ref_file))
		return -ENOENT;
	char *p = line, *e;
	int n;
	if (sscanf(p, "%63s %d %d%n", r->name, &r->ni, &r->nv, &n) != 3 || r->ni > 16 || r->nv > MAXV)
		return -EINVAL;
	p += n;
	for (int k = 0; k < r->ni; k++, p = e)
		r->iv[k] = strtol(p, &e, 10);
	for (int k = 0; k < r->nv; k++, p = e)
		r->v[k] = strtod(p, &e);
	return 0;
}

/* Write the record, or compare it with the next one of the fixture. */
static void emit(const struct rec *r)
{
	if (out_file) {
		fprintf(out_file, "%s %d %d", r->name, r->ni, r->nv);
		for (int k = 0; k < r->ni; k++)
			fprintf(out_file, " %ld", r->iv[k]);
		for (int k = 0; k < r->nv; k++)
			fprintf(out_file, " %a", r->v[k]);
		fputc('\n', out_file);
		return;
	}
	struct rec f;
	if (read_rec(&f)) {
		CHECK(0, "%s: missing from the fixture", r->name);
		return;
	}
	CHECK(strcmp(f.name, r->name) == 0 && f.ni == r->ni && f.nv == r->nv, "%s: the fixture has %s (%d, %d) not (%d, %d)",
	      r->name, f.name, f.ni, f.nv, r->ni, r->nv);
	if (strcmp(f.name, r->name) || f.ni != r->ni || f.nv != r->nv)
		return;
	for (int k = 0; k < r->ni; k++)
		CHECK(f.iv[k] == r->iv[k], "%s: integer %d: %ld, before %ld", r->name, k, r->iv[k], f.iv[k]);
	for (int k = 0; k < r->nv; k++) {
		double a = r->v[k], b = f.v[k];
		if (isnan(a) && isnan(b))
			continue;
		double d = fabs(a - b) / fmax(1.0, fabs(b));
		if (isfinite(d) && d > worst_diff)
			worst_diff = d;
		CHECK(d <= 1e-10 || a == b, "%s: value %d: %.17g, before %.17g", r->name, k, a, b);
	}
}

/* A session with noise; knobs for the variants below. */
struct scen {
	uint64_t seed;
	size_t n;
	bool variances, xcov, rcs_azimuth_effect, nulls;
	double dr;
};

static void make(const struct scen *s, struct ra_corr *c)
{
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	so.range_sigma = 0.04;
	so.az_sigma_deg = 0.4;
	so.rcs_sigma = 0.6;
	so.set_variances = s->variances;
	so.truth[RA_DR] = s->dr;
	ra_rng_seed(&rng, s->seed);
	sim_generate(&so, &rng, c, s->n);
	for (size_t i = 0; i < s->n; i++) {
		double phi = c[i].azimuth_rad / DEG;
		if (s->rcs_azimuth_effect)
			c[i].rcs_dbsm -= 0.0015 * phi * phi; /* a gain falling with azimuth */
		if (s->nulls && i % 17 == 3)
			c[i].rcs_dbsm -= 9.0; /* a floor-multipath null */
		if (s->xcov && i % 3 != 0) {
			/* a camera-like covariance, deeper along x */
			const double cv[9] = {4e-4, 1e-5, 0, 1e-5, 1e-4, 2e-6, 0, 2e-6, 9e-5};
			memcpy(c[i].x_cov, cv, sizeof cv);
		}
	}
}

static void steps_case(const char *name, const struct scen *s, const struct ra_calib_options *o, const double *init,
		       bool resample)
{
	struct ra_corr c[MAXN];
	uint32_t mult[MAXN];
	struct ra_step_result s1, s2;
	struct rec r = {0};
	make(s, c);
	struct ra_calib_options om = *o;
	set_mode(&om);
	o = &om;
	if (resample) {
		struct ra_rng rng;
		ra_rng_seed(&rng, s->seed + 100);
		memset(mult, 0, sizeof mult);
		for (size_t k = 0; k < s->n; k++)
			mult[ra_rng_below(&rng, s->n)]++;
	}
	snprintf(r.name, sizeof r.name, "%s/%llu", name, (unsigned long long)s->seed);
	int rc = ra_step1_solve(c, s->n, resample ? mult : NULL, o, init, &s1);
	put_step(&r, rc, &s1);
	if (!rc) {
		rc = ra_step2_solve(c, s->n, resample ? mult : NULL, o, &s1, &s2);
		put_step(&r, rc, &s2);
	}
	emit(&r);
}

/* ra_two_step as radalign check runs it (calibration.model auto, paper or azimuth) */
static void pipeline_case(const char *name, const struct scen *s, int model, bool boot)
{
	struct ra_corr c[MAXN];
	uint32_t mult[MAXN];
	double extra[MAXN];
	static struct ra_two_step_result t;
	struct ra_two_step_opts o;
	struct rec r = {0};
	make(s, c);
	ra_two_step_opts_default(&o);
	o.calib.weighted = true;
	o.mult = mult;
	o.reject_outliers = true;
	o.rcs_select = model == 0;
	o.range_select = model == 0;
	o.rcs_extra = extra;
	o.calib.rcs_azimuth = model == 2;
	set_mode(&o.calib);
	snprintf(r.name, sizeof r.name, "%s/%llu", name, (unsigned long long)s->seed);
	int rc = ra_two_step(c, s->n, &o, &t);
	put_i(&r, rc);
	put_i(&r, (long)t.n_rejected);
	put_i(&r, t.rcs_azimuth);
	put_i(&r, t.range_offset);
	put_i(&r, t.rcs_robust);
	put_i(&r, t.s1.status);
	put_i(&r, t.s2.status);
	put_v(&r, t.calib, RA_NCALIB);
	put_v(&r, t.s2.curve, 3);
	double more[4] = {t.s1.cost, t.s2.cost, t.rcs_lr_p, t.range_lr_p};
	put_v(&r, more, 4);
	put_v(&r, t.sigma_1, 7);
	put_v(&r, t.sigma_2, 6);
	put_v(&r, t.f1.diag, 7);
	put_v(&r, t.f2.diag, 6);
	if (boot && rc == 0) {
		struct ra_bootstrap_result b;
		struct ra_calib_options bo = o.calib;
		bo.rcs_azimuth = t.rcs_azimuth;
		bo.range_offset = t.range_offset;
		bo.rcs_extra_var = t.rcs_robust ? extra : NULL;
		rc = ra_bootstrap(c, s->n, &bo, &t.s1, &t.s2, 12, s->seed, mult, NULL, &b);
		put_i(&r, rc);
		put_i(&r, b.used);
		for (int k = 0; k < RA_NCALIB; k++)
			put_v(&r, &b.step1[k].mean, 2);
		for (int k = 0; k < RA_NSTEP2; k++)
			put_v(&r, &b.step2[k].mean, 2);
		for (int k = 0; k < 6; k++)
			put_v(&r, &b.cov6[k * 7], 1);
	}
	emit(&r);
}

static void all_cases(void)
{
	for (uint64_t seed = 1; seed <= 3; seed++) {
		struct scen s = {.seed = seed, .n = 60 + 40 * seed};
		struct ra_calib_options o;
		double init[RA_NCALIB] = {0};
		ra_calib_options_default(&o);
		steps_case("unweighted", &s, &o, init, false);
		steps_case("unweighted-mult", &s, &o, init, true);
		double far[RA_NCALIB] = {0.2, -0.1, 0.1, 0.4, -0.05, 0.05, 0};
		steps_case("unweighted-far", &s, &o, far, false);
		o.range_offset = true;
		s.dr = 0.06;
		steps_case("range-offset", &s, &o, init, false);
		o.range_offset = false;
		s.dr = 0;
		s.variances = true;
		o.weighted = true;
		steps_case("weighted", &s, &o, init, false);
		steps_case("weighted-mult", &s, &o, init, true);
		o.range_offset = true;
		s.dr = 0.04;
		steps_case("weighted-range-offset", &s, &o, init, true);
		o.range_offset = false;
		s.dr = 0;
		s.xcov = true;
		steps_case("weighted-xcov", &s, &o, init, false);
		s.xcov = false;
		/* noise given by the options, not the items */
		s.variances = false;
		o.noise = (struct ra_noise){0.04, 0.4 * DEG, 0.6};
		steps_case("weighted-noise", &s, &o, init, false);
		s.variances = true;
		o.noise = (struct ra_noise){0};
		s.rcs_azimuth_effect = true;
		o.rcs_azimuth = true;
		steps_case("rcs-azimuth", &s, &o, init, false);
		o.weighted = false;
		steps_case("rcs-azimuth-unweighted", &s, &o, init, false);
		o.weighted = true;
		o.rcs_azimuth = false;
		double extra[MAXN];
		for (size_t i = 0; i < MAXN; i++)
			extra[i] = (i % 5) * 0.3;
		o.rcs_extra_var = extra;
		steps_case("rcs-extra-var", &s, &o, init, true);

		struct scen p = {.seed = seed, .n = 90 + 30 * seed, .variances = true};
		pipeline_case("model-paper", &p, 1, false);
		pipeline_case("model-auto", &p, 0, seed == 1);
		p.rcs_azimuth_effect = true;
		p.nulls = true;
		p.dr = 0.05;
		pipeline_case("model-auto-effects", &p, 0, seed == 2);
		pipeline_case("model-azimuth", &p, 2, false);
		p.xcov = true;
		pipeline_case("model-auto-xcov", &p, 0, false);
	}
}

/* The normal equations of m at its estimate by the model's pass (with the
 * constants table k, or NULL) and by the loop over eval. */
static int both_sums(struct ra_model *m, const uint32_t *mult, struct ra_corr_const *k, bool want_j, double *A,
		     double *g, double *cost, double *A2, double *g2, double *cost2, int *rc2)
{
	struct ra_lm_problem p;
	double x[RA_LM_MAX_PARAMS];
	ra_model_problem(m, mult, &p);
	ra_model_get_x(m, x);
	if (!p.pass)
		return -ENOSYS;
	if (k)
		ra_corr_consts_fill(m->corr, m->n, m->kind, m->weighted, &m->noise, m->rcs_extra_var, k);
	m->consts = k;
	int rc = ra_lm_normal_equations(&p, x, want_j ? A : NULL, want_j ? g : NULL, cost);
	m->consts = NULL;
	p.pass = NULL;
	*rc2 = ra_lm_normal_equations(&p, x, want_j ? A2 : NULL, want_j ? g2 : NULL, cost2);
	return rc;
}

static void test_pass_vs_eval(void)
{
	static const unsigned pc[] = {RA_PX, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX, RA_DR};
	static const unsigned rcs[] = {RA_PZ, RA_TY, RA_TX, RA_FULL_C0, RA_FULL_C2, RA_FULL_CPHI};
	struct ra_corr c[MAXN];
	uint32_t mult[MAXN];
	double extra[MAXN];
	struct ra_rng rng;
	unsigned compared = 0;
	ra_rng_seed(&rng, 77);
	for (int trial = 0; trial < 48; trial++) {
		struct scen sc = {.seed = 500 + trial, .n = 37 + trial, .variances = trial % 3 != 0, .xcov = trial % 4 == 1};
		make(&sc, c);
		for (size_t i = 0; i < sc.n; i++) {
			mult[i] = (uint32_t)ra_rng_below(&rng, 3);
			extra[i] = ra_rng_uniform(&rng);
		}
		double full[RA_NFULL];
		for (int k = 0; k < RA_NFULL; k++)
			full[k] = 0.2 * (ra_rng_uniform(&rng) - 0.5);
		full[RA_FULL_C0] = 18.0;
		full[RA_FULL_C2] = -0.08;
		for (int kind = 0; kind < 2; kind++)
			for (unsigned extra_p = 0; extra_p < 2; extra_p++)
				for (int variant = 0; variant < 8; variant++) {
					struct ra_model m;
					bool weighted = variant & 1, use_mult = variant & 2, table = variant & 4;
					unsigned nf = (kind ? 5 : 6) + extra_p;
					ra_model_init(&m, kind ? RA_MODEL_RCS : RA_MODEL_POINT_CIRCLE, c, sc.n, full,
						      kind ? rcs : pc, nf);
					m.weighted = weighted;
					m.noise = (struct ra_noise){0.04, 0.4 * DEG, 0.6};
					m.rcs_extra_var = kind && trial % 2 ? extra : NULL;
					double A[64], g[8], cost, A2[64], g2[8], cost2;
					int rc2, rc = both_sums(&m, use_mult ? mult : NULL, table ? consts : NULL, trial % 5 != 4,
								A, g, &cost, A2, g2, &cost2, &rc2);
					CHECK(rc == rc2, "trial %d kind %d np %u variant %d: rc %d vs %d", trial, kind, nf, variant,
					      rc, rc2);
					if (rc || rc2)
						continue;
					bool same = memcmp(&cost, &cost2, sizeof cost) == 0;
					if (trial % 5 != 4)
						same = same && memcmp(A, A2, sizeof(double) * nf * nf) == 0 &&
						       memcmp(g, g2, sizeof(double) * nf) == 0;
					CHECK(same, "trial %d kind %d np %u variant %d: the pass's sums are not eval's bit for bit",
					      trial, kind, nf, variant);
					compared++;
				}
	}
	CHECK(compared > 600, "only %u comparisons", compared);
}

/* An item the model cannot evaluate (on the radar's axis: ρ = 0; a
 * variance that is not positive) fails the pass as it fails eval, unless
 * its multiplicity leaves it out. */
static void test_pass_errors(void)
{
	static const unsigned pc[] = {RA_PX, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX};
	static const unsigned rcs[] = {RA_PZ, RA_TY, RA_TX, RA_FULL_C0, RA_FULL_C2};
	struct ra_corr c[40];
	uint32_t mult[40];
	struct scen sc = {.seed = 9, .n = 40, .variances = true};
	for (int bad = 0; bad < 2; bad++)
		for (int kind = 0; kind < 2; kind++)
			for (int at = 0; at < 3; at++) {
				size_t idx = at == 0 ? 0 : at == 1 ? 17 : 39;
				make(&sc, c);
				if (bad == 0) {
					c[idx].x[0] = c[idx].x[1] = 0.0; /* on the axis at the identity */
				} else {
					c[idx].range_var = c[idx].azimuth_var = c[idx].rcs_var = -1.0;
				}
				double full[RA_NFULL] = {0, 0, 0, 0, 0, 0, 0, 18.0, -0.08, 0};
				struct ra_model m;
				ra_model_init(&m, kind ? RA_MODEL_RCS : RA_MODEL_POINT_CIRCLE, c, sc.n, full, kind ? rcs : pc,
					      kind ? 5 : 6);
				m.weighted = bad == 1;
				double A[64], g[8], cost, A2[64], g2[8], cost2;
				int rc2, rc = both_sums(&m, NULL, consts, true, A, g, &cost, A2, g2, &cost2, &rc2);
				CHECK(rc == rc2 && rc == (bad ? -EINVAL : -EDOM), "bad %d kind %d at %zu: %d vs eval's %d", bad,
				      kind, idx, rc, rc2);
				for (size_t i = 0; i < sc.n; i++)
					mult[i] = i != idx;
				rc = both_sums(&m, mult, NULL, true, A, g, &cost, A2, g2, &cost2, &rc2);
				size_t nn = kind ? 25 : 36;
				CHECK(rc == 0 && rc2 == 0 && memcmp(A, A2, sizeof(double) * nn) == 0,
				      "bad %d kind %d at %zu left out: %d, %d", bad, kind, idx, rc, rc2);
			}
}

int main(int argc, char **argv)
{
	if (argc == 3 && strcmp(argv[1], "--write") == 0) {
		out_file = fopen(argv[2], "w");
		if (!out_file)
			return 2;
		all_cases();
		return fclose(out_file) ? 2 : 0;
	}
	ref_file = fopen(FIXTURE, "r");
	CHECK(ref_file != NULL, "open %s", FIXTURE);
	for (mode = 0; ref_file && mode < 3; mode++) {
		rewind(ref_file);
		worst_diff = 0;
		all_cases();
		struct rec extra;
		CHECK(read_rec(&extra) == -ENOENT, "the fixture has more cases than the test");
		printf("%s: largest difference from the frozen results %.3g\n",
		       mode == 0 ? "passes" : mode == 1 ? "passes with the constants" : "per item", worst_diff);
	}
	if (ref_file)
		fclose(ref_file);
	test_pass_vs_eval();
	test_pass_errors();
	return t_finish();
}
