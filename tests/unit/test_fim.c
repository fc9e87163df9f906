/* SPDX-License-Identifier: Apache-2.0 */
/* Identifiability against the paper's section 5.1 (Tables 1 and 2). */
#include "harness.h"
#include "simcorr.h"

#include "radalign/calib.h"
#include "radalign/fim.h"
#include "radalign/linalg.h"
#include "util/rng.h"

#include <errno.h>
#include <string.h>

#define DEG (M_PI / 180.0)
#define SIGMA2 6.25e-4

static void point(const double *truth, double r, double az, double el, struct ra_corr *c)
{
	memset(c, 0, sizeof *c);
	sim_point(truth, r, az, el, c->x);
	c->range_m = r;
	c->azimuth_rad = az * DEG;
	c->rcs_dbsm = 18.0;
}

static void fim_of(const struct ra_corr *c, size_t n, uint32_t s, const double *full,
		   enum ra_translation tr, struct ra_fim *f)
{
	uint32_t mult[300];
	struct ra_fim_options o;
	for (size_t i = 0; i < n; i++)
		mult[i] = s;
	ra_fim_options_default(&o);
	o.sigma = sqrt(SIGMA2);
	o.translation = tr;
	CHECK(ra_fim_compute(c, n, mult, full, &o, f) == 0, "fim computes");
}

static void print_sv(const char *name, const struct ra_fim *f)
{
	printf("%-7s rank %u  sv", name, f->rank);
	for (unsigned k = 0; k < f->n_params; k++)
		printf(" %.3g", f->sv[k]);
	printf("  kappa %.3g\n", f->condition);
}

static void test_table1(void)
{
	double id[RA_NFULL] = {0};
	struct ra_corr c[300];
	struct ra_fim f;
	char msg[512];

	/* D_3CP: three coplanar points at zero elevation, S = 100 */
	const double az3[] = {-45, 0, 45};
	for (int i = 0; i < 3; i++)
		point(id, 5, az3[i], 0, &c[i]);
	fim_of(c, 3, 100, id, RA_TRANSLATION_RADAR, &f);
	print_sv("D_3CP", &f);
	CHECK(f.rank < 6, "D_3CP rank %u", f.rank);
	CHECK(!f.invertible && isinf(f.crlb_sigma[RA_PZ]), "no CRLB");
	CHECK_NEAR(f.sv[0] / 1.17e7, 1.0, 0.1, "D_3CP largest singular value vs Table 1");
	CHECK(ra_ident_verdict(&f, c, 3, id, NULL, msg, sizeof msg) == RA_IDENT_NONE, "verdict");
	CHECK(strstr(msg, "at least 4") != NULL, "message: %s", msg);
	printf("  %s\n", msg);

	/* D_4CP */
	const double az4[] = {-45, -15, 15, 45};
	for (int i = 0; i < 4; i++)
		point(id, 5, az4[i], 0, &c[i]);
	fim_of(c, 4, 75, id, RA_TRANSLATION_RADAR, &f);
	print_sv("D_4CP", &f);
	CHECK(f.rank < 6, "D_4CP rank %u", f.rank);
	CHECK(ra_ident_verdict(&f, c, 4, id, NULL, msg, sizeof msg) == RA_IDENT_NONE, "verdict");
	CHECK(strstr(msg, "radar plane") && strstr(msg, "raise or lower the target"), "message: %s", msg);
	CHECK(strstr(msg, "p_z, theta_y, theta_x unresolved") != NULL, "names the weak parameters: %s", msg);
	printf("  %s\n", msg);

	/* D_4nCP: two above, two below the radar plane */
	const double az4n[] = {-45, -45, 45, 45}, el4n[] = {-5, 5, -5, 5};
	for (int i = 0; i < 4; i++)
		point(id, 5, az4n[i], el4n[i], &c[i]);
	fim_of(c, 4, 75, id, RA_TRANSLATION_RADAR, &f);
	print_sv("D_4nCP", &f);
	CHECK(f.rank == 6 && f.invertible, "D_4nCP rank %u", f.rank);
	CHECK(f.condition < 1e5, "D_4nCP condition %g (Table 1: 3.19e3)", f.condition);
	CHECK(ra_ident_verdict(&f, c, 4, id, NULL, msg, sizeof msg) != RA_IDENT_NONE, "verdict: %s", msg);

	/* D_FoV: 300 points, r 4–5 m, ±45°, ±5° */
	struct ra_rng rng;
	ra_rng_seed(&rng, 1);
	for (int i = 0; i < 300; i++)
		point(id, 4 + ra_rng_uniform(&rng), -45 + 90 * ra_rng_uniform(&rng), -5 + 10 * ra_rng_uniform(&rng), &c[i]);
	fim_of(c, 300, 1, id, RA_TRANSLATION_RADAR, &f);
	print_sv("D_FoV", &f);
	CHECK(f.rank == 6 && f.invertible, "D_FoV rank %u", f.rank);
	CHECK_NEAR(f.sv[0] / 1.01e7, 1.0, 0.1, "D_FoV largest singular value vs Table 1");
	CHECK(ra_ident_verdict(&f, c, 300, id, NULL, msg, sizeof msg) == RA_IDENT_OK, "verdict: %s", msg);

	/* CRLB is the inverse */
	double prod[36];
	ra_la_matmul(f.F, f.crlb, 6, prod);
	double e = 0;
	for (int i = 0; i < 36; i++)
		e = fmax(e, fabs(prod[i] - (i % 7 == 0)));
	CHECK(e < 1e-8, "F·CRLB = I, error %g", e);
	for (int k = 0; k < 6; k++)
		CHECK_NEAR(f.crlb_sigma[k], sqrt(f.crlb[k * 7]), 1e-15, "crlb sigma");

	/* weighted with equal radial and tangential noise equals unweighted */
	struct ra_fim_options o;
	struct ra_fim fw;
	ra_fim_options_default(&o);
	o.weighted = true;
	for (int i = 0; i < 300; i++) {
		c[i].range_var = SIGMA2;
		c[i].azimuth_var = SIGMA2 / (c[i].range_m * c[i].range_m);
	}
	CHECK(ra_fim_compute(c, 300, NULL, id, &o, &fw) == 0, "weighted fim");
	double d = 0;
	for (int i = 0; i < 36; i++)
		d = fmax(d, fabs(fw.F[i] - f.F[i]) / f.sv[0]);
	CHECK(d < 1e-12, "weighted isotropic = unweighted, diff %g", d);
}

/* Table 2: the diagonal over D_rPs0 / D_sPr0 / D_rPs45 / D_sPr45, averaged over draws. */
static void test_table2(void)
{
	/* Table order θz, θy, θx, p_x, p_y, p_z → our order p_x, p_y, p_z, θz, θy, θx */
	const double rps0[6] = {4.79e5, 4.80e5, 4.81e3, 1.37e7, 5.81e4, 8.28e4};
	const double rps45[6] = {4.78e5, 4.81e5, 4.74e3, 1.37e7, 5.28e4, 6.87e6};
	const double spr45[6] = {2.41e5, 4.81e5, 2.41e5, 1.37e7, 5.28e4, 6.87e6};
	const int draws = 40;
	double avg[4][6] = {{0}};
	struct ra_corr c[300];
	struct ra_rng rng;
	ra_rng_seed(&rng, 2019);
	for (int d = 0; d < draws; d++) {
		double el[300], az[300], r[300];
		for (int i = 0; i < 300; i++) {
			r[i] = 2 + 6 * ra_rng_uniform(&rng);
			az[i] = -75 + 150 * ra_rng_uniform(&rng);
			el[i] = -10 + 20 * ra_rng_uniform(&rng);
		}
		for (int pitch = 0; pitch < 2; pitch++) {
			double truth[RA_NFULL] = {0};
			truth[RA_TY] = pitch ? 45 * DEG : 0;
			for (int i = 0; i < 300; i++)
				point(truth, r[i], az[i], el[i], &c[i]);
			for (int tr = 0; tr < 2; tr++) {
				struct ra_fim f;
				fim_of(c, 300, 1, truth, tr ? RA_TRANSLATION_SENSOR : RA_TRANSLATION_RADAR, &f);
				for (int k = 0; k < 6; k++)
					avg[pitch * 2 + tr][k] += f.diag[k] / draws;
			}
		}
	}
	const char *names[6] = {"p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x"};
	const char *rows[4] = {"D_rPs0", "D_sPr0", "D_rPs45", "D_sPr45"};
	const double *want[4] = {rps0, rps0, rps45, spr45};
	for (int row = 0; row < 4; row++) {
		printf("%-8s", rows[row]);
		for (int k = 0; k < 6; k++) {
			printf(" %s %.3g (paper %.3g)", names[k], avg[row][k], want[row][k]);
			CHECK(fabs(avg[row][k] / want[row][k] - 1) <= 0.10, "%s %s: %.4g vs Table 2 %.4g", rows[row],
			      names[k], avg[row][k], want[row][k]);
		}
		printf("\n");
	}
	/* at 45° pitch the radar-in-sensor parametrisation halves p_x's information
	 * and raises p_z's to match */
	CHECK(fabs(avg[3][0] / avg[2][0] - 0.5) < 0.02, "p_x halves: %g", avg[3][0] / avg[2][0]);
	CHECK(fabs(avg[3][2] / avg[3][0] - 1.0) < 0.05, "p_z matches p_x: %g", avg[3][2] / avg[3][0]);
}

static void test_step2_fim(void)
{
	struct sim_opts so;
	struct ra_rng rng;
	struct ra_corr c[200];
	struct ra_fim_options o;
	struct ra_fim f;
	sim_default(&so);
	ra_rng_seed(&rng, 8);
	sim_generate(&so, &rng, c, 200);
	double full[RA_NFULL];
	memcpy(full, so.truth, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = so.c0;
	full[RA_FULL_C2] = so.c2;
	ra_fim_options_default(&o);
	o.step = 2;
	o.sigma = 0.5;
	CHECK(ra_fim_compute(c, 200, NULL, full, &o, &f) == 0, "step 2 fim");
	CHECK(f.n_params == 5 && f.rank == 5, "step 2 rank %u", f.rank);
	CHECK(!strcmp(ra_fim_param_name(&f, 3), "c0") && !strcmp(ra_fim_param_name(&f, 4), "c2"), "names");
	/* c0 information is N/σ² exactly: ∂σ̂/∂c0 = 1 */
	CHECK_NEAR(f.diag[3], 200 / 0.25, 1e-6, "c0 information");
	o.translation = RA_TRANSLATION_SENSOR;
	CHECK(ra_fim_compute(c, 200, NULL, full, &o, &f) == -ENOTSUP, "sensor translation is step 1 only");
	/* all points at one elevation: the curve and the angles are confounded */
	so.el_min_deg = so.el_max_deg = 3.0;
	sim_generate(&so, &rng, c, 200);
	o.translation = RA_TRANSLATION_RADAR;
	CHECK(ra_fim_compute(c, 200, NULL, full, &o, &f) == 0, "fim");
	CHECK(f.rank < 5, "one elevation: step 2 rank %u", f.rank);
}

int main(void)
{
	test_table1();
	test_table2();
	test_step2_fim();
	return t_finish();
}
