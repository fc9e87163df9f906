/* The two calibration steps and the baselines, each an LM over one model. */
#include "radalign/calib.h"
#include "radalign/rotation.h"

#include <errno.h>
#include <math.h>
#include <string.h>

static const char *const calib_names[RA_NCALIB] = {
	"p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x", "range_offset"};
static const char *const step2_names[RA_NSTEP2] = {"p_z", "theta_y", "theta_x", "c0", "c2"};

const char *ra_calib_name(unsigned i) { return i < RA_NCALIB ? calib_names[i] : "?"; }
const char *ra_step2_name(unsigned i) { return i < RA_NSTEP2 ? step2_names[i] : "?"; }

double ra_reflector_rcs_dbsm(double edge_m, double frequency_hz)
{
	double lambda = 299792458.0 / frequency_hz;
	double l2 = edge_m * edge_m;
	return 10.0 * log10(M_PI * l2 * l2 / (3.0 * lambda * lambda));
}

double ra_curve_c2_init(double vfov_deg)
{
	double edge = 0.5 * vfov_deg;
	return -3.0 / (edge * edge);
}

void ra_calib_options_default(struct ra_calib_options *o)
{
	memset(o, 0, sizeof *o);
	o->noise.range_sigma = 0.0;
	o->noise.azimuth_sigma = 0.0;
	o->noise.rcs_sigma = 0.0;
	o->c0_init = ra_reflector_rcs_dbsm(0.32, 24e9);
	o->c2_init = ra_curve_c2_init(12.0);
	ra_lm_options_default(&o->lm);
}

/* The angles as a reader expects them (θz, θx in (−180°, 180°], θy in
 * [−90°, 90°]): the same rotation, only written canonically (a fit that
 * started far off can end at θy 537°). A model that holds θz fixed (step 2
 * keeps step 1's) only has its free angles wrapped, since turning to the
 * other branch would move θz; ra_final_calibration makes the combination
 * canonical. Angles already canonical are left bit for bit. */
static void canonical_angles(const struct ra_model *m, double *calib)
{
	bool is_free[RA_NFULL] = {0};
	for (unsigned i = 0; i < m->n_free; i++)
		is_free[m->map[i]] = true;
	if (is_free[RA_TZ] && is_free[RA_TY] && is_free[RA_TX]) {
		ra_euler_canonical(calib + RA_TZ);
		return;
	}
	for (unsigned k = RA_TZ; k <= RA_TX; k++)
		if (is_free[k])
			calib[k] = ra_angle_wrap(calib[k]);
}

/* Fill the result from a finished LM run over model m. */
static void finish(const struct ra_model *m, const struct ra_lm_summary *s,
		   const uint32_t *mult, struct ra_step_result *out)
{
	out->status = s->status;
	out->stop = s->stop;
	out->iterations = s->iterations;
	out->n_params = m->n_free;
	memcpy(out->calib, m->full, sizeof out->calib);
	canonical_angles(m, out->calib);
	out->curve[0] = m->full[RA_FULL_C0];
	out->curve[1] = m->full[RA_FULL_C2];
	out->cost = s->final_cost;
	out->n_used = s->used_items;

	/* RMS of the plain (unwhitened) residual, in the model's own unit */
	double sum = 0.0;
	size_t cnt = 0;
	for (size_t i = 0; i < m->n; i++) {
		uint32_t w = mult ? mult[i] : 1;
		if (!w)
			continue;
		const struct ra_corr *c = &m->corr[i];
		double e;
		if (m->kind == RA_MODEL_RCS) {
			double xr[3];
			ra_transform_point_rot(&m->rot, m->full, c->x, xr);
			double psi = ra_elevation_deg(xr);
			e = c->rcs_dbsm - (m->full[RA_FULL_C2] * psi * psi + m->full[RA_FULL_C0]);
		} else {
			e = ra_reprojection_error(&m->rot, m->full, c);
		}
		sum += w * e * e;
		cnt += w;
	}
	out->rms = cnt ? sqrt(sum / (double)cnt) : NAN;
}

static int run(enum ra_model_kind kind, const struct ra_corr *corr, size_t n,
	       const uint32_t *mult, const struct ra_calib_options *o, bool weighted,
	       const double *full, const unsigned *free_idx, unsigned n_free,
	       struct ra_step_result *out)
{
	struct ra_model m;
	struct ra_lm_problem p;
	struct ra_lm_summary s;
	double x[RA_LM_MAX_PARAMS];
	int rc = ra_model_init(&m, kind, corr, n, full, free_idx, n_free);
	if (rc)
		return rc;
	m.weighted = weighted;
	m.noise = o->noise;
	ra_model_problem(&m, mult, &p);
	ra_model_get_x(&m, x);
	rc = ra_lm_solve(&p, &o->lm, x, &s);
	if (rc)
		return rc;
	ra_model_set_x(&m, x);
	finish(&m, &s, mult, out);
	return 0;
}

static size_t count_used(size_t n, const uint32_t *mult)
{
	size_t k = 0;
	for (size_t i = 0; i < n; i++)
		k += mult ? (mult[i] != 0) : 1;
	return k;
}

int ra_step1_solve(const struct ra_corr *corr, size_t n, const uint32_t *mult,
		   const struct ra_calib_options *o, const double *init,
		   struct ra_step_result *out)
{
	static const unsigned free6[] = {RA_PX, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX, RA_DR};
	double full[RA_NFULL] = {0};
	if (!corr || !o || !init || !out)
		return -EINVAL;
	unsigned np = o->range_offset ? 7 : 6;
	/* 2 residuals per distinct point: at least ceil(np/2) of them */
	if (2 * count_used(n, mult) < np)
		return -ENODATA;
	memcpy(full, init, sizeof(double) * RA_NCALIB);
	if (!o->range_offset)
		full[RA_DR] = init[RA_DR];
	full[RA_FULL_C0] = o->c0_init;
	full[RA_FULL_C2] = o->c2_init;
	return run(RA_MODEL_POINT_CIRCLE, corr, n, mult, o, o->weighted, full, free6, np, out);
}

int ra_step2_solve(const struct ra_corr *corr, size_t n, const uint32_t *mult,
		   const struct ra_calib_options *o, const struct ra_step_result *step1,
		   struct ra_step_result *out)
{
	static const unsigned free5[] = {RA_PZ, RA_TY, RA_TX, RA_FULL_C0, RA_FULL_C2};
	double full[RA_NFULL];
	if (!corr || !o || !step1 || !out)
		return -EINVAL;
	if (count_used(n, mult) < RA_NSTEP2)
		return -ENODATA;
	memcpy(full, step1->calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = o->c0_init;
	full[RA_FULL_C2] = o->c2_init;
	return run(RA_MODEL_RCS, corr, n, mult, o, o->weighted, full, free5, RA_NSTEP2, out);
}

int ra_baseline_2d(const struct ra_corr *corr, size_t n, const struct ra_calib_options *o,
		   const double *init, struct ra_step_result *out)
{
	static const unsigned free3[] = {RA_PX, RA_PY, RA_TZ};
	double full[RA_NFULL] = {0};
	if (!corr || !o || !init || !out)
		return -EINVAL;
	if (n < 2)
		return -ENODATA;
	memcpy(full, init, sizeof(double) * RA_NCALIB);
	return run(RA_MODEL_PLANAR, corr, n, NULL, o, o->weighted, full, free3, 3, out);
}

int ra_baseline_man(const struct ra_corr *corr, size_t n, double rcs_threshold,
		    const struct ra_calib_options *o, const double *init,
		    uint32_t *sel, struct ra_step_result *out)
{
	static const unsigned free6[] = {RA_PX, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX};
	double full[RA_NFULL] = {0};
	if (!corr || !o || !init || !sel || !out)
		return -EINVAL;
	/* the selection is a 0/1 multiplicity, so the data is not copied */
	size_t k = 0;
	for (size_t i = 0; i < n; i++) {
		sel[i] = corr[i].rcs_dbsm >= rcs_threshold;
		k += sel[i];
	}
	if (k < 3)
		return -ENODATA;
	memcpy(full, init, sizeof(double) * RA_NCALIB);
	full[RA_DR] = 0.0;
	return run(RA_MODEL_POINT_POINT, corr, n, sel, o, false, full, free6, 6, out);
}
