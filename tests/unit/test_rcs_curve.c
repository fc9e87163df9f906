/* SPDX-License-Identifier: Apache-2.0 */
/* Step 2's RCS curve chosen by the data (issue #21): with an antenna whose
 * gain falls with azimuth the paper's curve c2·ψ² + c0 leaves θy, θx off
 * and its χ² high; rcs_select keeps the azimuth term c_φ·φ², recovers c_φ
 * and the angles, and the FIM and CRLB are those of the six-parameter fit.
 * On the paper's own model the test keeps the term rarely (about its 1%
 * level) and the angles do not move when it does not. */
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
static void data(struct ra_corr *c, double cphi, uint64_t seed, struct sim_opts *so)
{
	struct ra_rng rng;
	sim_default(so);
	so->range_sigma = 0.03;
	so->az_sigma_deg = 0.4;
	so->rcs_sigma = 0.6;
	so->set_variances = true;
	ra_rng_seed(&rng, seed);
	sim_generate(so, &rng, c, N);
	for (size_t i = 0; i < N; i++) {
		double phi = c[i].azimuth_rad / RA_DEG;
		c[i].rcs_dbsm += cphi * phi * phi;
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

static void test_in_model(void)
{
	int kept = 0, runs = 40;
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
		kept += a.rcs_azimuth;
		if (!a.rcs_azimuth)
			CHECK(memcmp(a.calib, p.calib, sizeof a.calib) == 0 && a.f2.n_params == RA_NSTEP2,
			      "the paper's fit, bit for bit, seed %d", s);
	}
	CHECK(kept <= 3, "the term kept in %d of %d in-model sessions (1%% test)", kept, runs);
}

int main(void)
{
	test_azimuth_gain();
	test_in_model();
	return t_finish();
}
