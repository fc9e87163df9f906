/* SPDX-License-Identifier: Apache-2.0 */
/* Step 2's RCS curve chosen by the data (issue #21): with an antenna whose
 * gain falls with azimuth the paper's curve c2·ψ² + c0 leaves θy, θx off
 * and its χ² high; rcs_select keeps the azimuth term c_φ·φ², recovers c_φ
 * and the angles, and the FIM and CRLB are those of the six-parameter fit.
 * With a sinc² (uniform aperture) elevation pattern the quartic term
 * c4·(ψ/10°)⁴ is kept the same way, and the FIM is then of the fitted
 * model (its c4 included). On the paper's own model the test keeps either
 * term rarely (about its 1% level) and the angles do not move, bit for
 * bit, when it keeps neither. */
#include "harness.h"
#include "simcorr.h"

#include "radalign/calib.h"
#include "radalign/fim.h"
#include "radalign/two_step.h"
#include "util/rng.h"
#include "util/units.h"

#include <string.h>

enum { N = 120 };

/* Correspondences with stated variances, the RCS with c_φ·φ² added
 * (φ the true azimuth in degrees, as the radar reports it). */
static void data_noise(struct ra_corr *c, double cphi, uint64_t seed, struct sim_opts *so, double rcs_sigma)
{
	struct ra_rng rng;
	sim_default(so);
	so->range_sigma = 0.03;
	so->az_sigma_deg = 0.4;
	so->rcs_sigma = rcs_sigma;
	so->set_variances = true;
	ra_rng_seed(&rng, seed);
	sim_generate(so, &rng, c, N);
	for (size_t i = 0; i < N; i++) {
		double phi = c[i].azimuth_rad / RA_DEG;
		c[i].rcs_dbsm += cphi * phi * phi;
	}
}

static void data(struct ra_corr *c, double cphi, uint64_t seed, struct sim_opts *so)
{
	data_noise(c, cphi, seed, so, 0.6);
}

/* a rest's mean RCS, as the registrar gives it (the 0.6 dB above is one
 * detection's): the pattern's shape is then seen */
#define SINC2_RCS_SIGMA 0.15

/* The same, with the elevation part of the RCS a uniform aperture's
 * two-way sinc⁴ of the same −3 dB width as c2 (as the simulator's
 * elevation_pattern "sinc2") in place of c2·ψ². */
static void data_sinc2(struct ra_corr *c, uint64_t seed, struct sim_opts *so)
{
	const double u3 = 1.0002518043451751; /* 40·log10(sin u / u) = −3 */
	data_noise(c, 0.0, seed, so, SINC2_RCS_SIGMA);
	double psi3 = sqrt(-3.0 / so->c2);
	for (size_t i = 0; i < N; i++) {
		double xr[3];
		ra_transform_point(so->truth, c[i].x, xr);
		double psi = ra_elevation_deg(xr), u = u3 * psi / psi3;
		double a = fabs(u) < 1e-9 ? 1.0 : fabs(sin(u) / u);
		c[i].rcs_dbsm += 40.0 * log10(a) - so->c2 * psi * psi;
	}
}

static void opts(struct ra_two_step_opts *o, const struct sim_opts *so, bool select)
{
	ra_two_step_opts_default(o);
	o->calib.weighted = true;
	o->calib.c0_init = so->c0;
	memcpy(o->init, so->truth, sizeof o->init);
	o->rcs_select = select;
}

static double angle_err(const struct ra_two_step_result *r, const struct sim_opts *so)
{
	return fmax(fabs(r->calib[RA_TY] - so->truth[RA_TY]), fabs(r->calib[RA_TX] - so->truth[RA_TX])) / RA_DEG;
}

static void test_azimuth_gain(void)
{
	/* −3 dB at ±75°, as the SRR 20X's horizontal field of view */
	const double cphi = -3.0 / (75.0 * 75.0);
	double worse = 0, better = 0, floor = 0;
	int kept = 0, runs = 10;
	for (int s = 0; s < runs; s++) {
		struct ra_corr c[N];
		struct sim_opts so;
		struct ra_two_step_opts o;
		static struct ra_two_step_result p, a, m;
		/* the noise's own share: the same draws without the term */
		data(c, 0.0, 100 + s, &so);
		opts(&o, &so, false);
		CHECK(ra_two_step(c, N, &o, &m) == 0, "in model, seed %d", s);
		floor += angle_err(&m, &so) / runs;
		data(c, cphi, 100 + s, &so);
		opts(&o, &so, false);
		CHECK(ra_two_step(c, N, &o, &p) == 0, "paper's curve, seed %d", s);
		opts(&o, &so, true);
		CHECK(ra_two_step(c, N, &o, &a) == 0, "by the data, seed %d", s);
		kept += a.rcs_azimuth;
		worse += angle_err(&p, &so) / runs;
		better += angle_err(&a, &so) / runs;
		if (!a.rcs_azimuth)
			continue;
		CHECK(a.rcs_lr_p < RA_RCS_SELECT_P && a.rcs_aic[1] < a.rcs_aic[0], "the test and AIC agree, seed %d", s);
		CHECK(fabs(a.s2.curve[2] - cphi) < 4 * a.f2.crlb_sigma[5], "c_phi %.3g vs %.3g +- %.2g", a.s2.curve[2],
		      cphi, a.f2.crlb_sigma[5]);
		CHECK(a.f2.n_params == RA_NSTEP2 + 1 && !strcmp(ra_fim_param_name(&a.f2, 5), "c_phi"),
		      "the FIM is the fitted model's");
		CHECK(a.s2.chi2 / a.s2.dof < 1.5, "chi2/dof %.2f with the term", a.s2.chi2 / a.s2.dof);
		CHECK(!p.rcs_azimuth && isnan(p.rcs_lr_p), "not tried without rcs_select");
	}
	CHECK(kept >= runs - 1, "the azimuth term kept in %d of %d", kept, runs);
	CHECK(better < 1.1 * floor && worse > 1.2 * floor, "the angles' error: %.4f deg with the term, %.4f without, "
	      "%.4f on the paper's model", better, worse, floor);
}

/* Whether the FIM's parameters are step 2's five, then c_φ and c4 as kept. */
static bool fim_is_fitted(const struct ra_fim *f, bool azimuth, bool psi4)
{
	unsigned want = RA_NSTEP2 + azimuth + psi4;
	bool ok = f->n_params == want && isfinite(f->crlb_sigma[want - 1]);
	if (azimuth)
		ok = ok && f->index[RA_NSTEP2] == RA_FULL_CPHI;
	if (psi4)
		ok = ok && f->index[want - 1] == RA_FULL_C4 && !strcmp(ra_fim_param_name(f, want - 1), "c4");
	return ok;
}

static void test_sinc2(void)
{
	double worse = 0, better = 0, floor = 0;
	int kept = 0, runs = 10;
	for (int s = 0; s < runs; s++) {
		struct ra_corr c[N];
		struct sim_opts so;
		struct ra_two_step_opts o;
		static struct ra_two_step_result p, a, m;
		data_noise(c, 0.0, 300 + s, &so, SINC2_RCS_SIGMA);
		opts(&o, &so, false);
		CHECK(ra_two_step(c, N, &o, &m) == 0, "in model, seed %d", s);
		floor += angle_err(&m, &so) / runs;
		data_sinc2(c, 300 + s, &so);
		opts(&o, &so, false);
		CHECK(ra_two_step(c, N, &o, &p) == 0, "paper's curve, seed %d", s);
		opts(&o, &so, true);
		CHECK(ra_two_step(c, N, &o, &a) == 0, "by the data, seed %d", s);
		CHECK(!p.rcs_psi4 && isnan(p.psi4_lr_p), "c4 not tried without rcs_select");
		kept += a.rcs_psi4;
		worse += angle_err(&p, &so) / runs;
		better += angle_err(&a, &so) / runs;
		CHECK(fim_is_fitted(&a.f2, a.rcs_azimuth, a.rcs_psi4), "the FIM is the fitted model's, seed %d", s);
		if (!a.rcs_psi4)
			continue;
		CHECK(a.psi4_lr_p < RA_RCS_SELECT_P && a.s2.curve[3] < 0, "c4 %.3g dB at 10 deg (p %.2g): the sinc's "
		      "main lobe falls faster than the parabola", a.s2.curve[3], a.psi4_lr_p);
		CHECK(a.s2.chi2 / a.s2.dof < 1.5, "chi2/dof %.2f with c4", a.s2.chi2 / a.s2.dof);
	}
	CHECK(kept >= runs - 1, "c4 kept in %d of %d", kept, runs);
	CHECK(better < 1.1 * floor && worse > 1.15 * better, "the angles' error: %.4f deg with c4, %.4f without, "
	      "%.4f on the paper's model", better, worse, floor);
}

/* Step 2's Jacobian with c_φ and c4 free and non-zero against central
 * differences (the per-item model, the one path a fit with c4 takes). */
static void test_c4_jacobian(void)
{
	struct ra_corr c[N];
	struct sim_opts so;
	data_sinc2(c, 7, &so);
	unsigned idx[RA_NSTEP2 + 2];
	unsigned nf = ra_model_rcs_free(true, true, idx);
	CHECK(nf == RA_NSTEP2 + 2 && idx[5] == RA_FULL_CPHI && idx[6] == RA_FULL_C4, "step 2's free set with both");
	double full[RA_NFULL] = {0};
	memcpy(full, so.truth, sizeof so.truth);
	full[RA_FULL_C0] = so.c0, full[RA_FULL_C2] = so.c2, full[RA_FULL_CPHI] = -5e-4, full[RA_FULL_C4] = -0.7;
	for (int w = 0; w < 2; w++) {
		struct ra_model m;
		struct ra_lm_problem p;
		double x[RA_NSTEP2 + 2], J[RA_NSTEP2 + 2], r0, rp, rm, worst = 0;
		CHECK(ra_model_init(&m, RA_MODEL_RCS, c, N, full, idx, nf) == 0, "init");
		m.weighted = w;
		ra_model_problem(&m, NULL, &p);
		CHECK(p.pass == NULL, "no specialised pass with c4");
		ra_model_get_x(&m, x);
		for (size_t it = 0; it < 30; it++) {
			p.prepare(p.ctx, x);
			CHECK(p.eval(p.ctx, it, x, &r0, J) == 0, "eval");
			for (unsigned j = 0; j < nf; j++) {
				double h = 1e-6, xp[RA_NSTEP2 + 2], xm[RA_NSTEP2 + 2];
				memcpy(xp, x, sizeof x);
				memcpy(xm, x, sizeof x);
				xp[j] += h, xm[j] -= h;
				p.prepare(p.ctx, xp);
				p.eval(p.ctx, it, xp, &rp, NULL);
				p.prepare(p.ctx, xm);
				p.eval(p.ctx, it, xm, &rm, NULL);
				worst = fmax(worst, fabs((rp - rm) / (2 * h) - J[j]) / (1.0 + fabs(J[j])));
			}
		}
		p.prepare(p.ctx, x);
		CHECK(worst < 1e-6, "weighted %d: Jacobian vs finite differences %g", w, worst);
	}
}

static void test_in_model(void)
{
	int kept = 0, kept4 = 0, runs = 40;
	for (int s = 0; s < runs; s++) {
		struct ra_corr c[N];
		struct sim_opts so;
		struct ra_two_step_opts o;
		static struct ra_two_step_result p, a;
		data(c, 0.0, 500 + s, &so);
		opts(&o, &so, false);
		ra_two_step(c, N, &o, &p);
		opts(&o, &so, true);
		CHECK(ra_two_step(c, N, &o, &a) == 0, "in model, seed %d", s);
		CHECK(!isnan(a.rcs_lr_p), "the test ran, seed %d", s);
		CHECK(!isnan(a.psi4_lr_p), "c4's test ran, seed %d", s);
		kept += a.rcs_azimuth;
		kept4 += a.rcs_psi4;
		if (!a.rcs_azimuth && !a.rcs_psi4)
			CHECK(memcmp(a.calib, p.calib, sizeof a.calib) == 0 && a.f2.n_params == RA_NSTEP2 &&
			      memcmp(a.f2.crlb, p.f2.crlb, sizeof a.f2.crlb) == 0,
			      "the paper's fit and CRLB, bit for bit, seed %d", s);
		CHECK(fim_is_fitted(&a.f2, a.rcs_azimuth, a.rcs_psi4), "the FIM is the fitted model's, seed %d", s);
	}
	CHECK(kept <= 3, "the term kept in %d of %d in-model sessions (1%% test)", kept, runs);
	CHECK(kept4 <= 3, "c4 kept in %d of %d in-model sessions (1%% test)", kept4, runs);
}

int main(void)
{
	test_azimuth_gain();
	test_sinc2();
	test_c4_jacobian();
	test_in_model();
	return t_finish();
}
