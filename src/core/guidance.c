/* SPDX-License-Identifier: Apache-2.0 */
/* Live guidance: after each accepted group, how identifiable the
 * calibration is with what has been collected, and where the target should
 * go next. The FIM is taken at the rough calibration; the step-2 bound uses
 * the assumed RCS curve. Once the two steps are solved on what was
 * collected, at their estimate and of their model: with select_model the
 * extensions the data kept (Δr, k_φ, c_φ, c4), as radalign check fits them. */
#include "radalign/calib.h"
#include "radalign/fim.h"
#include "radalign/linalg.h"
#include "radalign/misalign.h"
#include "radalign/model.h"
#include "radalign/register.h"
#include "radalign/two_step.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "util/units.h"

void ra_guidance_opts_default(struct ra_guidance_opts *o)
{
	o->goal_theta_y_deg = 0.05;
	o->range_sigma_m = 0.05;
	o->rcs_sigma_db = 0.7;
	o->c0_dbsm = ra_reflector_rcs_dbsm(0.32, 24e9);
	o->c2 = ra_curve_c2_init(12.0);
	o->goal_sigma_deg = 0.1;
	o->range_min_m = 2.0, o->range_max_m = 7.0;
	o->azimuth_max_deg = 40.0;
	o->height_min_m = 0.15, o->height_max_m = 2.0;
	o->lidar_elevation_max_deg = 12.0;
	/* −9 dB: ±10° for the default curve, the rests the sessions keep above the floor */
	o->rcs_drop_max_db = 9.0;
	o->select_model = false;
	o->range_offset = o->azimuth_scale = o->rcs_azimuth = o->rcs_psi4 = false;
	o->k_phi = o->c_phi = o->c4 = 0.0;
}

static void hint(struct ra_guidance *g, const char *fmt, double a)
{
	if (g->n_hints < 4)
		snprintf(g->hints[g->n_hints++], sizeof g->hints[0], fmt, a);
}

static void fim_opts(const struct ra_guidance_opts *o, int step, struct ra_fim_options *fo)
{
	/* weighted by each correspondence's own (group-averaged) variances,
	 * the options' noise where an item has none */
	ra_fim_options_default(fo);
	fo->step = step;
	fo->range_offset = step == 1 && o->range_offset;
	fo->azimuth_scale = step == 1 && o->azimuth_scale;
	fo->rcs_azimuth = step == 2 && o->rcs_azimuth;
	fo->rcs_psi4 = step == 2 && o->rcs_psi4;
	fo->weighted = true;
	fo->noise.range_sigma = o->range_sigma_m;
	fo->noise.azimuth_sigma = o->range_sigma_m / 5.0; /* the same at 5 m */
	fo->noise.rcs_sigma = o->rcs_sigma_db;
	fo->sigma = o->range_sigma_m;
}

/* The information in the FIMs' order: step 1 over the six calibration
 * parameters (then Δr, k_φ when fitted), step 2 over p_z, θy, θx, c0, c2
 * (then c_φ, c4). The FIM is a sum over the items, so a candidate pose's
 * adds to what was collected; the judged σ come from the inverse of the
 * whole, so the extensions' uncertainty is in them. */
struct info {
	double f1[RA_FIM_MAX * RA_FIM_MAX], f2[RA_FIM_MAX * RA_FIM_MAX];
	unsigned n1, n2, idx2[RA_FIM_MAX];
};

/* The information of c[0..n) at full; with g, also the step-wise CRLB of
 * the angles from the same two FIMs (rank, condition, θ's bounds). */
static int info_of(const struct ra_corr *c, size_t n, const double *full, const struct ra_guidance_opts *o,
		   struct info *in, struct ra_guidance *g)
{
	struct ra_fim_options fo;
	struct ra_fim f;
	unsigned idx[RA_FIM_MAX];
	memset(in, 0, sizeof *in);
	in->n1 = ra_model_pc_free(o->range_offset, o->azimuth_scale, idx);
	in->n2 = ra_model_rcs_free(o->rcs_azimuth, o->rcs_psi4, in->idx2);
	if (g)
		g->n_params1 = in->n1;
	if (!n)
		return 0;
	fim_opts(o, 1, &fo);
	int rc1 = ra_fim_compute(c, n, NULL, full, &fo, &f);
	if (!rc1) {
		memcpy(in->f1, f.F, sizeof(double) * f.n_params * f.n_params);
		if (g) {
			g->rank = f.rank;
			g->condition = f.condition;
			for (int k = 0; k < 3; k++)
				g->crlb_deg[k] = f.crlb_sigma[RA_TZ + k] / RA_DEG;
		}
	}
	fim_opts(o, 2, &fo);
	int rc2 = ra_fim_compute(c, n, NULL, full, &fo, &f);
	if (g)
		g->crlb_step2_theta_y_deg = !rc2 && f.invertible ? f.crlb_sigma[1] / RA_DEG : INFINITY;
	if (!rc2)
		memcpy(in->f2, f.F, sizeof(double) * f.n_params * f.n_params);
	return rc1 ? rc1 : rc2;
}

/* The floor's upward normal in the LiDAR frame and the LiDAR's height above it. */
static void floor_of(const struct ra_ground_obs *floor, double *up, double *h)
{
	double u[3] = {0, 0, 1}, len = 0;
	if (floor) {
		for (int k = 0; k < 3; k++)
			u[k] = floor->n[k], len += u[k] * u[k];
		len = sqrt(len);
	}
	if (!(len > 0.5) || !isfinite(len)) {
		up[0] = up[1] = 0, up[2] = 1, *h = 0;
		return;
	}
	for (int k = 0; k < 3; k++)
		up[k] = u[k] / len;
	*h = isfinite(floor->height) ? floor->height : 0;
}

/* σ of pitch and roll from the information (prior: added to the diagonal
 * first, 0 for none) as the verdict propagates them without a bootstrap:
 * p_x, p_y, θz from step 1, p_z, θy, θx from step 2. */
/* The information with a prior of prior·(1 m, 1°, 1 dB, 0.01 dB/deg²)⁻² on
 * the diagonal (Δr 1 m, k_φ 1, c_φ as c2, c4 1 dB). */
static void with_prior(const struct info *in, double prior, double *a1, double *a2)
{
	unsigned n1 = in->n1, n2 = in->n2;
	memcpy(a1, in->f1, sizeof(double) * n1 * n1);
	memcpy(a2, in->f2, sizeof(double) * n2 * n2);
	for (unsigned k = 0; k < n1; k++)
		a1[k * (n1 + 1)] += prior * (k >= 3 && k < 6 ? 1.0 / (RA_DEG * RA_DEG) : 1.0);
	for (unsigned k = 0; k < n2; k++) {
		unsigned q = in->idx2[k];
		a2[k * (n2 + 1)] += prior * (q == RA_TY || q == RA_TX ? 1.0 / (RA_DEG * RA_DEG)
					     : q == RA_FULL_C2 || q == RA_FULL_CPHI ? 1e4 : 1.0);
	}
}

/* log det of both steps' information under the prior: the D-optimal score
 * while a step is not identifiable yet (−INFINITY when not positive). */
static double log_det(const struct info *in, double prior)
{
	double a1[RA_FIM_MAX * RA_FIM_MAX], a2[RA_FIM_MAX * RA_FIM_MAX], s = 0;
	with_prior(in, prior, a1, a2);
	if (ra_la_cholesky(a1, in->n1) || ra_la_cholesky(a2, in->n2))
		return -INFINITY;
	for (unsigned k = 0; k < in->n1; k++)
		s += 2.0 * log(a1[k * (in->n1 + 1)]);
	for (unsigned k = 0; k < in->n2; k++)
		s += 2.0 * log(a2[k * (in->n2 + 1)]);
	return s;
}

static int judged(const struct info *in, const double *calib, const double *up, double prior, double *sp, double *sr)
{
	double a1[RA_FIM_MAX * RA_FIM_MAX], a2[RA_FIM_MAX * RA_FIM_MAX], cov6[36] = {0};
	double c1[RA_FIM_MAX * RA_FIM_MAX], c2[RA_FIM_MAX * RA_FIM_MAX];
	unsigned n1 = in->n1, n2 = in->n2;
	with_prior(in, prior, a1, a2);
	*sp = *sr = INFINITY;
	if (ra_la_spd_inverse(a1, n1, c1) || ra_la_spd_inverse(a2, n2, c2))
		return -EDOM;
	/* the FIMs' first six and first three are p, θ and p_z, θy, θx */
	const unsigned strong[3] = {RA_PX, RA_PY, RA_TZ}, weak[3] = {RA_PZ, RA_TY, RA_TX};
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++) {
			cov6[strong[a] * 6 + strong[b]] = c1[strong[a] * n1 + strong[b]];
			cov6[weak[a] * 6 + weak[b]] = c2[a * n2 + b];
		}
	struct ra_misalign m;
	if (ra_misalign_compute(up, NULL, calib, cov6, &m))
		return -EDOM;
	/* beyond 90° the bound says nothing (a near-singular step): -EDOM, with
	 * the values kept for ranking candidates under the prior */
	*sp = m.pitch_sigma / RA_DEG, *sr = m.roll_sigma / RA_DEG;
	return m.pitch_sigma < M_PI / 2 && m.roll_sigma < M_PI / 2 ? 0 : -EDOM;
}

static void full_of(const double *calib, const struct ra_guidance_opts *o, double *full)
{
	memset(full, 0, sizeof(double) * RA_NFULL);
	memcpy(full, calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = o->c0_dbsm;
	full[RA_FULL_C2] = o->c2;
	full[RA_FULL_CPHI] = o->c_phi;
	full[RA_FULL_C4] = o->c4;
	full[RA_FULL_KPHI] = o->k_phi;
}

int ra_guidance_sigma(const struct ra_corr *c, size_t n, const double *calib, const struct ra_guidance_opts *o,
		      const struct ra_ground_obs *floor, double *pitch_sigma_deg, double *roll_sigma_deg)
{
	double full[RA_NFULL], up[3], h;
	struct info in;
	*pitch_sigma_deg = *roll_sigma_deg = INFINITY;
	full_of(calib, o, full);
	floor_of(floor, up, &h);
	int rc = info_of(c, n, full, o, &in, NULL);
	if (!rc)
		rc = judged(&in, calib, up, 0.0, pitch_sigma_deg, roll_sigma_deg);
	if (rc)
		*pitch_sigma_deg = *roll_sigma_deg = INFINITY;
	return rc;
}

/* The pose's reflector in the LiDAR frame: from the radar's foot on the
 * floor, along the radar's boresight turned by the azimuth within the
 * floor, at the height above it. */
static void pose_point(const struct ra_guidance_pose *p, const double *calib, const double *up, double h, double *x)
{
	struct ra_rot rot;
	ra_rot_build(calib[RA_TZ], calib[RA_TY], calib[RA_TX], &rot);
	double o[3] = {0}, fwd[3] = {0}, left[3];
	/* x_r = R·x_s + p: the radar's origin is −Rᵀp, its boresight Rᵀ·e_x */
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++)
			o[a] -= rot.r[b * 3 + a] * calib[RA_PX + b];
	for (int a = 0; a < 3; a++)
		fwd[a] = rot.r[a];
	double fu = fwd[0] * up[0] + fwd[1] * up[1] + fwd[2] * up[2], len = 0;
	for (int a = 0; a < 3; a++)
		fwd[a] -= fu * up[a], len += fwd[a] * fwd[a];
	len = sqrt(len);
	for (int a = 0; a < 3; a++)
		fwd[a] /= len;
	left[0] = up[1] * fwd[2] - up[2] * fwd[1];
	left[1] = up[2] * fwd[0] - up[0] * fwd[2];
	left[2] = up[0] * fwd[1] - up[1] * fwd[0];
	/* the floor is up·x + h = 0: the radar's foot, then the height */
	double above = o[0] * up[0] + o[1] * up[1] + o[2] * up[2] + h;
	double ca = cos(p->azimuth_deg * RA_DEG), sa = sin(p->azimuth_deg * RA_DEG);
	for (int a = 0; a < 3; a++)
		x[a] = o[a] + (p->height_m - above) * up[a] + p->range_m * (ca * fwd[a] + sa * left[a]);
}

void ra_guidance_pose_corr(const struct ra_guidance_pose *p, const double *calib, const struct ra_guidance_opts *o,
			   const struct ra_ground_obs *floor, const struct ra_corr *c, size_t n, struct ra_corr *out)
{
	double up[3], h, xr[3];
	floor_of(floor, up, &h);
	memset(out, 0, sizeof *out);
	pose_point(p, calib, up, h, out->x);
	ra_transform_point(calib, out->x, xr);
	out->range_m = sqrt(xr[0] * xr[0] + xr[1] * xr[1] + xr[2] * xr[2]) + (o->range_offset ? calib[RA_DR] : 0.0);
	out->azimuth_rad = atan2(xr[1], xr[0]) * (1.0 + o->k_phi);
	double el = ra_elevation_deg(xr), phi = out->azimuth_rad / RA_DEG, q = el / RA_C4_REF_DEG;
	out->rcs_dbsm = o->c0_dbsm + o->c2 * el * el + o->c_phi * phi * phi + o->c4 * q * q * q * q;
	out->sensor = n ? c[0].sensor : RA_SENSOR_LIDAR;
	/* a rest like the nearest one collected: its variances and its point's */
	size_t best = n;
	for (size_t i = 0; i < n; i++)
		if (best == n || fabs(c[i].range_m - out->range_m) < fabs(c[best].range_m - out->range_m))
			best = i;
	if (best < n) {
		out->range_var = c[best].range_var, out->azimuth_var = c[best].azimuth_var;
		out->rcs_var = c[best].rcs_var;
		memcpy(out->x_cov, c[best].x_cov, sizeof out->x_cov);
	}
}

/* The poses are predicted at the rough calibration, which may be a few
 * degrees off: a candidate keeps this margin to the limits (2° of elevation
 * move the RCS by ≈ 3 dB at 10° off the beam's axis, more with roll at wide azimuths). */
#define GUARD_DEG 2.0
#define GUARD_DB 5.0

/* Seen by the LiDAR and detected well by the radar, with the margin. */
static bool usable(const struct ra_corr *pc, const struct ra_guidance_opts *o)
{
	double hz = sqrt(pc->x[0] * pc->x[0] + pc->x[1] * pc->x[1]);
	return hz > 1.0 && fabs(atan2(pc->x[2], hz)) <= (o->lidar_elevation_max_deg - GUARD_DEG) * RA_DEG &&
	       pc->rcs_dbsm >= o->c0_dbsm - (o->rcs_drop_max_db - GUARD_DB);
}

/* The greedy choice over a grid of the workspace: while a step is not
 * identifiable, the pose that most raises the information's determinant
 * (D-optimal, under a weak prior); then the one whose information, added to
 * what was collected, leaves the least σ_pitch² + σ_roll² (A-optimal on the
 * judged quantities). */
static double score(const struct info *add, const double *calib, const double *up, bool d_optimal, double *sp,
		    double *sr)
{
	if (judged(add, calib, up, 0.0, sp, sr))
		*sp = *sr = INFINITY;
	if (d_optimal)
		return -log_det(add, 1e-6);
	return isfinite(*sp) ? *sp * *sp + *sr * *sr : INFINITY;
}

static void next_pose(const struct ra_corr *c, size_t n, const double *calib, const struct ra_guidance_opts *o,
		      const struct ra_ground_obs *floor, const struct info *have, struct ra_guidance *g)
{
	enum { NR = 6, NA = 9, NH = 7 };
	double full[RA_NFULL], up[3], h, best = INFINITY;
	bool d_optimal = !isfinite(g->pitch_sigma_deg);
	full_of(calib, o, full);
	floor_of(floor, up, &h);
	for (int i = 0; i < NR; i++)
		for (int j = 0; j < NA; j++)
			for (int k = 0; k < NH; k++) {
				struct ra_guidance_pose p = {
					o->range_min_m + (o->range_max_m - o->range_min_m) * i / (NR - 1),
					o->azimuth_max_deg * (2.0 * j / (NA - 1) - 1.0),
					o->height_min_m + (o->height_max_m - o->height_min_m) * k / (NH - 1)};
				struct ra_corr pc;
				struct info add;
				ra_guidance_pose_corr(&p, calib, o, floor, c, n, &pc);
				if (!usable(&pc, o) || info_of(&pc, 1, full, o, &add, NULL))
					continue;
				g->candidates++;
				for (unsigned a = 0; a < have->n1 * have->n1; a++)
					add.f1[a] += have->f1[a];
				for (unsigned a = 0; a < have->n2 * have->n2; a++)
					add.f2[a] += have->f2[a];
				double sp, sr, v = score(&add, calib, up, d_optimal, &sp, &sr);
				if (!(v < best))
					continue;
				best = v;
				g->have_next = true;
				g->next = p;
				g->next_pitch_sigma_deg = sp, g->next_roll_sigma_deg = sr;
			}
}

/* coverage of the radar's view, at the rough calibration */
static void coverage_hints(const struct ra_corr *c, size_t n, const double *calib, struct ra_guidance *g)
{
	double el_min = INFINITY, el_max = -INFINITY, az_min = INFINITY, az_max = -INFINITY, r_min = INFINITY,
	       r_max = -INFINITY;
	for (size_t i = 0; i < n; i++) {
		double xr[3];
		ra_transform_point(calib, c[i].x, xr);
		double el = ra_elevation_deg(xr), az = atan2(xr[1], xr[0]) / RA_DEG, rr = sqrt(xr[0] * xr[0] + xr[1] * xr[1] + xr[2] * xr[2]);
		el_min = fmin(el_min, el), el_max = fmax(el_max, el);
		az_min = fmin(az_min, az), az_max = fmax(az_max, az);
		r_min = fmin(r_min, rr), r_max = fmax(r_max, rr);
	}
	if (el_max < 1.0)
		hint(g, "no points above the radar plane: raise the target (above %.1f deg elevation)", 2.0);
	if (el_min > -1.0)
		hint(g, "no points below the radar plane: lower the target (below %.1f deg elevation)", -2.0);
	if (az_min > -20.0)
		hint(g, "nothing beyond %.0f deg to the right: move the target to the radar's right side", 20.0);
	if (az_max < 20.0)
		hint(g, "nothing beyond %.0f deg to the left: move the target to the radar's left side", 20.0);
	if (r_max - r_min < 2.0)
		hint(g, "all poses within 2 m of range: spread them between %.0f and 7 m", 2.0);
}

/* The two steps with their extensions by the data (o->select_model), as
 * radalign check runs them (ra_two_step's tests; no robust weights: they
 * change the weights, not the model): the model kept goes into fitted. */
static bool fitted_model(const struct ra_corr *c, size_t n, const double *rough, const struct ra_calib_options *co,
			 struct ra_step_result *s1, struct ra_step_result *s2, struct ra_guidance_opts *fitted)
{
	struct ra_two_step_opts t;
	struct ra_two_step_result r;
	ra_two_step_opts_default(&t);
	t.calib = *co;
	memcpy(t.init, rough, sizeof t.init);
	t.multi_start = false;
	t.fim = false;
	t.rcs_select = t.range_select = true;
	if (ra_two_step(c, n, &t, &r) || r.s1.status != RA_LM_CONVERGED || r.s2.status != RA_LM_CONVERGED)
		return false;
	*s1 = r.s1, *s2 = r.s2;
	fitted->range_offset = r.range_offset, fitted->azimuth_scale = r.azimuth_scale;
	fitted->rcs_azimuth = r.rcs_azimuth, fitted->rcs_psi4 = r.rcs_psi4;
	fitted->k_phi = r.s1.azimuth_scale, fitted->c_phi = r.s2.curve[2], fitted->c4 = r.s2.curve[3];
	return true;
}

/* Once both steps are identifiable at the rough calibration, the two steps
 * solved on what was collected (weighted, from the rough calibration): the
 * next poses are predicted, and the bounds taken, at that estimate and its
 * fitted RCS curve, the model the check will fit. A solve that fails or
 * lands far off keeps the rough calibration. */
static bool current_estimate(const struct ra_corr *c, size_t n, const double *rough, const struct ra_guidance_opts *o,
			     double *calib, struct ra_guidance_opts *fitted)
{
	struct ra_calib_options co;
	struct ra_step_result s1, s2;
	ra_calib_options_default(&co);
	co.weighted = true;
	co.noise.range_sigma = o->range_sigma_m;
	co.noise.azimuth_sigma = o->range_sigma_m / 5.0;
	co.noise.rcs_sigma = o->rcs_sigma_db;
	co.c0_init = o->c0_dbsm, co.c2_init = o->c2;
	*fitted = *o;
	if (o->select_model) {
		if (!fitted_model(c, n, rough, &co, &s1, &s2, fitted))
			return false;
	} else if (ra_step1_solve(c, n, NULL, &co, rough, &s1) || s1.status != RA_LM_CONVERGED ||
		   ra_step2_solve(c, n, NULL, &co, &s1, &s2) || s2.status != RA_LM_CONVERGED) {
		return false;
	}
	for (int k = RA_TZ; k <= RA_TX; k++)
		if (!(fabs(s2.calib[k] - rough[k]) < 10.0 * RA_DEG))
			return false;
	if (!(s2.curve[1] < 0) || !isfinite(s2.curve[0]))
		return false;
	memcpy(calib, s2.calib, sizeof(double) * RA_NCALIB);
	fitted->c0_dbsm = s2.curve[0], fitted->c2 = s2.curve[1];
	return true;
}

void ra_guidance_compute(const struct ra_corr *c, size_t n, const double *rough, const struct ra_guidance_opts *o_in,
			 const struct ra_ground_obs *floor, struct ra_guidance *g)
{
	double full[RA_NFULL], up[3], h, calib[RA_NCALIB];
	struct ra_guidance_opts fitted;
	const struct ra_guidance_opts *o = o_in;
	struct info have;
	memcpy(calib, rough, sizeof calib);
	memset(g, 0, sizeof *g);
	g->n = (unsigned)n;
	g->goal_theta_y_deg = o->goal_theta_y_deg;
	g->goal_sigma_deg = o->goal_sigma_deg;
	g->floor_known = floor != NULL;
	g->pitch_sigma_deg = g->roll_sigma_deg = g->crlb_step2_theta_y_deg = INFINITY;
	g->next_pitch_sigma_deg = g->next_roll_sigma_deg = INFINITY;
	full_of(calib, o, full);
	floor_of(floor, up, &h);
	if (n >= 6 && ra_guidance_sigma(c, n, rough, o, floor, &g->pitch_sigma_deg, &g->roll_sigma_deg) == 0 &&
	    current_estimate(c, n, rough, o, calib, &fitted)) {
		g->estimated = true;
		o = &fitted;
		full_of(calib, o, full);
	}
	memcpy(g->calib, calib, sizeof calib);
	g->c0_dbsm = o->c0_dbsm, g->c2 = o->c2;
	g->range_offset = o->range_offset, g->azimuth_scale = o->azimuth_scale;
	g->rcs_azimuth = o->rcs_azimuth, g->rcs_psi4 = o->rcs_psi4;
	g->k_phi = o->k_phi, g->c_phi = o->c_phi, g->c4 = o->c4;
	if (n == 0)
		hint(g, "no target pose accepted yet: place the target %.0f m in front of the radar and keep it still", 4);
	else
		coverage_hints(c, n, calib, g);
	/* one pair of FIMs for the step-wise bounds and the judged σ */
	if (info_of(c, n, full, o, &have, g) || judged(&have, calib, up, 0.0, &g->pitch_sigma_deg, &g->roll_sigma_deg))
		g->pitch_sigma_deg = g->roll_sigma_deg = INFINITY;
	double worst = fmax(g->pitch_sigma_deg, g->roll_sigma_deg);
	if (isfinite(worst) && worst > 0) {
		double ratio = worst / o->goal_sigma_deg;
		/* information grows with the poses: σ ∝ 1/√N */
		g->enough = ratio <= 1.0;
		g->progress = g->enough ? 1.0 : 1.0 / (ratio * ratio);
		g->more_poses = g->enough ? 0 : (unsigned)ceil(n * (ratio * ratio - 1.0));
	}
	if (!g->enough)
		next_pose(c, n, calib, o, floor, &have, g);
	if (n && g->rank < g->n_params1) {
		char f[120];
		snprintf(f, sizeof f, "not yet identifiable (FIM rank %%.0f of %u): add poses at other heights and azimuths",
			 g->n_params1);
		hint(g, f, g->rank);
	}
}

void ra_guidance_pose_text(const struct ra_guidance_pose *p, bool floor_known, char *buf, size_t len)
{
	char az[32];
	if (fabs(p->azimuth_deg) < 0.5)
		snprintf(az, sizeof az, "straight ahead");
	else
		snprintf(az, sizeof az, "%.0f deg %s", fabs(p->azimuth_deg), p->azimuth_deg > 0 ? "left" : "right");
	snprintf(buf, len, "target at %.1f m, %s, reflector at %.2f m %s", p->range_m, az, p->height_m,
		 floor_known ? "above the floor" : "above the LiDAR");
}
