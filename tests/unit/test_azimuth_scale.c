/* SPDX-License-Identifier: Apache-2.0 */
/* Step 1's azimuth scale error k_φ chosen by the data (issue #21): a radar
 * that reports (1 + k)·azimuth makes the Δr test keep a range offset it
 * does not have (a forward shift of p with Δr mimics the scale, and moves
 * the elevations step 2 sees: the pitch off by about σ/2 at 2 % in
 * test_physics_bias). range_select then also tests k_φ, keeps it, and drops Δr again when
 * beside k_φ the data no longer ask for it; the FIM is the fitted model's.
 * A real range bias keeps Δr and not k_φ; on the paper's own model neither
 * is kept but rarely (the 1 % test) and the answer is then bit for bit the
 * one without the tests. */
#include "harness.h"
#include "simcorr.h"

#include "radalign/calib.h"
#include "radalign/fim.h"
#include "radalign/two_step.h"
#include "util/rng.h"
#include "util/units.h"

#include <string.h>

enum { N = 120 };

/* Correspondences with stated variances, the azimuth reported with the
 * scale error, the range with a bias. */
static void data(struct ra_corr *c, double scale, double range_bias, uint64_t seed, struct sim_opts *so)
{
	struct ra_rng rng;
	sim_default(so);
	so->range_sigma = 0.01;
	so->az_sigma_deg = 0.1;
	so->rcs_sigma = 0.3;
	so->set_variances = true;
	ra_rng_seed(&rng, seed);
	sim_generate(so, &rng, c, N);
	for (size_t i = 0; i < N; i++) {
		c[i].azimuth_rad *= 1.0 + scale;
		c[i].range_m += range_bias;
	}
}

static void opts(struct ra_two_step_opts *o, const struct sim_opts *so, bool select)
{
	ra_two_step_opts_default(o);
	o->calib.weighted = true;
	o->calib.c0_init = so->c0;
	memcpy(o->init, so->truth, sizeof o->init);
	o->range_select = select;
}

/* The error of what step 2 refines (θy, θx: the pitch and roll), degrees. */
static double angle_err(const struct ra_two_step_result *r, const struct sim_opts *so)
{
	return fmax(fabs(r->calib[RA_TY] - so->truth[RA_TY]), fabs(r->calib[RA_TX] - so->truth[RA_TX])) / RA_DEG;
}

static bool fim1_is_fitted(const struct ra_fim *f, bool range, bool scale)
{
	unsigned want = 6 + range + scale;
	bool ok = f->n_params == want && isfinite(f->crlb_sigma[want - 1]);
	if (scale)
		ok = ok && f->index[want - 1] == RA_FULL_KPHI && !strcmp(ra_fim_param_name(f, want - 1), "k_phi");
	if (range)
		ok = ok && f->index[6] == RA_DR;
	return ok;
}

static void test_scale(void)
{
	const double k = 0.02;
	double with = 0, floor = 0;
	int kept = 0, dr = 0, runs = 10;
	for (int s = 0; s < runs; s++) {
		struct ra_corr c[N];
		struct sim_opts so;
		struct ra_two_step_opts o;
		static struct ra_two_step_result m, a;
		data(c, 0.0, 0.0, 200 + s, &so);
		opts(&o, &so, false);
		CHECK(ra_two_step(c, N, &o, &m) == 0, "in model, seed %d", s);
		floor += angle_err(&m, &so) / runs;
		data(c, k, 0.0, 200 + s, &so);
		opts(&o, &so, true);
		CHECK(ra_two_step(c, N, &o, &a) == 0, "by the data, seed %d", s);
		with += angle_err(&a, &so) / runs;
		kept += a.azimuth_scale;
		dr += a.range_offset;
		CHECK(fim1_is_fitted(&a.f1, a.range_offset, a.azimuth_scale), "step 1's FIM is the fitted model's, seed %d",
		      s);
		if (!a.azimuth_scale)
			continue;
		CHECK(a.scale_lr_p < RA_RCS_SELECT_P, "k_phi's test, seed %d", s);
		double sk = a.f1.crlb_sigma[a.f1.n_params - 1];
		CHECK(fabs(a.s1.azimuth_scale - k) < 4 * sk, "k_phi %.4f vs %.4f +- %.2g", a.s1.azimuth_scale, k, sk);
		CHECK(a.s1.chi2 / a.s1.dof < 1.5, "step 1 chi2/dof %.2f with k_phi", a.s1.chi2 / a.s1.dof);
	}
	CHECK(kept >= runs - 1, "k_phi kept in %d of %d", kept, runs);
	CHECK(dr <= 2, "delta r kept beside k_phi in %d of %d", dr, runs);
	CHECK(with < 1.1 * floor, "the angles' error: %.4f deg with k_phi, %.4f on the paper's model", with, floor);
}

static void test_range_bias(void)
{
	int scale = 0, dr = 0, runs = 10;
	for (int s = 0; s < runs; s++) {
		struct ra_corr c[N];
		struct sim_opts so;
		struct ra_two_step_opts o;
		static struct ra_two_step_result a;
		data(c, 0.0, 0.1, 400 + s, &so);
		opts(&o, &so, true);
		CHECK(ra_two_step(c, N, &o, &a) == 0, "range bias, seed %d", s);
		dr += a.range_offset;
		scale += a.azimuth_scale;
		CHECK(!a.range_offset || fabs(a.calib[RA_DR] - 0.1) < 0.02, "delta r %.4f", a.calib[RA_DR]);
	}
	CHECK(dr == runs && scale <= 1, "a range bias: delta r kept in %d, k_phi in %d of %d", dr, scale, runs);
}

static void test_in_model(void)
{
	int kept = 0, runs = 40;
	for (int s = 0; s < runs; s++) {
		struct ra_corr c[N];
		struct sim_opts so;
		struct ra_two_step_opts o;
		static struct ra_two_step_result p, a;
		data(c, 0.0, 0.0, 600 + s, &so);
		opts(&o, &so, false);
		ra_two_step(c, N, &o, &p);
		opts(&o, &so, true);
		CHECK(ra_two_step(c, N, &o, &a) == 0, "in model, seed %d", s);
		CHECK(!isnan(a.range_lr_p) && (a.range_offset || !isnan(a.scale_lr_p)), "the tests ran, seed %d", s);
		kept += a.azimuth_scale;
		if (!a.azimuth_scale && !a.range_offset)
			CHECK(memcmp(a.calib, p.calib, sizeof a.calib) == 0 && a.f1.n_params == 6 &&
			      memcmp(a.f1.crlb, p.f1.crlb, sizeof a.f1.crlb) == 0 && a.s1.azimuth_scale == 0.0,
			      "the paper's fit and CRLB, bit for bit, seed %d", s);
	}
	CHECK(kept <= 3, "k_phi kept in %d of %d in-model sessions (1%% test)", kept, runs);
}

/* Step 1's Jacobian with Δr and k_φ free and non-zero against central
 * differences (the per-item model: no specialised pass has k_φ). */
static void test_jacobian(void)
{
	struct ra_corr c[N];
	struct sim_opts so;
	data(c, 0.02, 0.05, 9, &so);
	unsigned idx[8];
	unsigned nf = ra_model_pc_free(true, true, idx);
	CHECK(nf == 8 && idx[6] == RA_DR && idx[7] == RA_FULL_KPHI, "step 1's free set with both");
	double full[RA_NFULL] = {0};
	memcpy(full, so.truth, sizeof so.truth);
	full[RA_DR] = 0.05, full[RA_FULL_KPHI] = 0.02;
	for (int w = 0; w < 2; w++) {
		struct ra_model m;
		struct ra_lm_problem p;
		double x[8], J[2 * 8], r0[2], rp[2], rm[2], worst = 0;
		CHECK(ra_model_init(&m, RA_MODEL_POINT_CIRCLE, c, N, full, idx, nf) == 0, "init");
		m.weighted = w;
		ra_model_problem(&m, NULL, &p);
		CHECK(p.pass == NULL, "no specialised pass with k_phi");
		ra_model_get_x(&m, x);
		for (size_t it = 0; it < 30; it++) {
			p.prepare(p.ctx, x);
			CHECK(p.eval(p.ctx, it, x, r0, J) == 0, "eval");
			for (unsigned j = 0; j < nf; j++) {
				double h = 1e-7, xp[8], xm[8];
				memcpy(xp, x, sizeof x);
				memcpy(xm, x, sizeof x);
				xp[j] += h, xm[j] -= h;
				p.prepare(p.ctx, xp);
				p.eval(p.ctx, it, xp, rp, NULL);
				p.prepare(p.ctx, xm);
				p.eval(p.ctx, it, xm, rm, NULL);
				for (int d = 0; d < 2; d++)
					worst = fmax(worst, fabs((rp[d] - rm[d]) / (2 * h) - J[d * nf + j]) /
								    (1.0 + fabs(J[d * nf + j])));
			}
		}
		p.prepare(p.ctx, x);
		CHECK(worst < 1e-5, "weighted %d: Jacobian vs finite differences %g", w, worst);
	}
}

int main(void)
{
	test_jacobian();
	test_scale();
	test_range_bias();
	test_in_model();
	return t_finish();
}
