/* SPDX-License-Identifier: Apache-2.0 */
/* The main job's estimation half: see check.h. */
#include "radalign/check.h"
#include "radalign/bootstrap.h"
#include "radalign/drive.h"
#include "radalign/two_step.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/units.h"
#include "util/sort.h"

void ra_check_opts_default(struct ra_check_opts *o)
{
	o->tolerance_deg = 1.0;
	o->k_sigma = 2.0;
	o->bootstrap = 200;
	o->seed = 1;
	o->drive_from = NAN;
	o->drive_s = INFINITY;
	o->drive_after = NAN;
	ra_drive_opts_default(&o->drive);
	o->min_poses = 7;
	o->cancel = NULL;
}

static bool canceled(const struct ra_check_opts *o)
{
	return o->cancel && atomic_load(o->cancel);
}

static int fail(enum ra_check_fail *why, enum ra_check_fail w, int rc)
{
	if (why)
		*why = w;
	return rc;
}

/* The job's policy for the two steps (ra_two_step): weighted by the groups'
 * variances, c0 from the configured reflector at 24 GHz, and a step that did
 * not converge stops the job. The steps' results go to s1, s2 always (the
 * error message names their status); the calibration, the FIMs and the
 * step-1 verdict only on success. o is left as the bootstrap and the
 * baselines need it (o->calib). 0, or -EDOM when a step failed. */
static int both_steps(const struct ra_corr *corr, size_t n, const struct ra_config *cfg, const double *init,
		      struct ra_two_step_opts *o, struct ra_two_step_result *t, struct ra_step_result *s1,
		      struct ra_step_result *s2, double *calib, struct ra_fim *f1, struct ra_fim *f2, enum ra_ident *id1,
		      char *msg, size_t msglen)
{
	uint32_t *mult = o->mult;
	double *extra = o->rcs_extra;
	ra_two_step_opts_default(o);
	o->calib.weighted = true;
	o->calib.c0_init = ra_reflector_rcs_dbsm(cfg->target.reflector_edge_m, 24e9);
	memcpy(o->init, init, sizeof o->init);
	o->require_convergence = true;
	/* a pose paired with the wrong radar cluster is possible: the outlier
	 * test, where the caller gave its scratch (n entries) */
	o->mult = mult;
	o->reject_outliers = mult != NULL;
	/* a radar whose gain falls with azimuth: the curve's azimuth term when
	 * the data ask for it (issue #21), and the bootstrap then fits it too */
	o->rcs_select = cfg->rcs_curve != RA_RCS_CURVE_PAPER;
	o->rcs_extra = extra;
	o->range_select = cfg->rcs_curve != RA_RCS_CURVE_PAPER;
	o->calib.rcs_azimuth = cfg->rcs_curve == RA_RCS_CURVE_AZIMUTH;
	int rc = ra_two_step(corr, n, o, t);
	o->calib.rcs_azimuth = t->rcs_azimuth;
	o->calib.rcs_psi4 = t->rcs_psi4;
	o->calib.azimuth_scale = o->calib.azimuth_scale || t->azimuth_scale;
	o->calib.range_offset = o->calib.range_offset || t->range_offset;
	/* the bootstrap weighs each rest as step 2 ended (its robust weights) */
	o->calib.rcs_extra_var = t->rcs_robust ? extra : NULL;
	*s1 = t->s1;
	*s2 = t->s2;
	if (rc == -EDOM || t->step_rc[0] || t->step_rc[1])
		return -EDOM;
	/* a FIM that could not be computed leaves what it did and its verdict,
	 * as the job always had it */
	memcpy(calib, t->calib, sizeof t->calib);
	*f1 = t->f1;
	*f2 = t->f2;
	/* the calibration's verdict: step 1's (rank; p_x, p_y, θz) and, for the
	 * parameters step 2 refines, step 2's */
	bool s2_worse = t->id1 == RA_IDENT_OK && t->id2 != RA_IDENT_OK;
	*id1 = s2_worse ? t->id2 : t->id1;
	snprintf(msg, msglen, "%s", s2_worse ? t->msg2 : t->msg1);
	return 0;
}

/* What the two steps said beyond the calibration: the rows the outlier
 * test left out (and corr without them, for the bootstrap and the
 * baselines), the start that won, a poor fit as the verdict's reason. */
static int fit_findings(const struct ra_two_step_result *t, const uint32_t *mult, struct ra_check_result *r)
{
	r->start = t->start;
	r->starts = t->starts;
	r->start_tz = t->start_tz;
	r->rcs_azimuth = t->rcs_azimuth;
	r->rcs_lr_chi2 = t->rcs_lr_chi2;
	r->rcs_lr_p = t->rcs_lr_p;
	memcpy(r->rcs_aic, t->rcs_aic, sizeof r->rcs_aic);
	r->rcs_psi4 = t->rcs_psi4;
	r->psi4_lr_chi2 = t->psi4_lr_chi2;
	r->psi4_lr_p = t->psi4_lr_p;
	r->azimuth_scale = t->azimuth_scale;
	r->scale_lr_p = t->scale_lr_p;
	r->rcs_robust = t->rcs_robust;
	r->rcs_tau2 = t->rcs_tau2;
	r->rcs_downweighted = t->rcs_downweighted;
	r->n_rejected = t->n_rejected;
	memcpy(r->rejected, t->rejected, sizeof r->rejected);
	const struct ra_step_result *p = t->s1.poor_fit ? &t->s1 : t->s2.poor_fit ? &t->s2 : NULL;
	if (p)
		snprintf(r->fit_reason, sizeof r->fit_reason,
			 "step %d of the calibration fits poorly: chi2 %.4g for %.0f degrees of freedom (p %.2g)",
			 p == &t->s1 ? 1 : 2, p->chi2, p->dof, p->p_value);
	if (!t->n_rejected)
		return 0;
	r->kept = malloc(sizeof *r->kept * (r->n - t->n_rejected));
	if (!r->kept)
		return -ENOMEM;
	size_t k = 0;
	for (size_t i = 0; i < r->n; i++)
		if (mult[i]) {
			r->rcs_extra[k] = r->rcs_extra[i]; /* k ≤ i: in place, as the bootstrap indexes kept */
			r->kept[k++] = r->corr[i];
		}
	return 0;
}

/* The bootstrap of the calibration on the kept rows kc (kn of them), its
 * outlying runs left out by the stated rule: 0, or fail()'s return. */
static int bootstrap(struct ra_check_result *r, const struct ra_check_opts *opt, const struct ra_corr *kc, size_t kn,
		     struct ra_calib_options *co, enum ra_check_fail *why, char *err, size_t errlen)
{
	r->samples = calloc((size_t)opt->bootstrap * RA_BOOT_SAMPLE_LEN, sizeof(double));
	if (!r->samples) {
		snprintf(err, errlen, "no memory for %u bootstrap runs", opt->bootstrap);
		return fail(why, RA_CHECK_NO_MEMORY, -ENOMEM);
	}
	co->cancel = opt->cancel;
	if (ra_bootstrap(kc, kn, co, &r->s1, &r->s2, opt->bootstrap, opt->seed, r->scratch, r->samples, &r->boot) ==
	    -ECANCELED) {
		snprintf(err, errlen, "the solve was canceled during the bootstrap");
		return fail(why, RA_CHECK_CANCELED, -ECANCELED);
	}
	r->boot_all = r->boot;
	/* runs degrees away from the rest (resamples that lost the poses pinning an
	 * angle) would set the σ of the verdict: left out by a stated rule, counted */
	r->boot_rejected = calloc(opt->bootstrap, 1);
	double *scratch = calloc(opt->bootstrap, sizeof(double));
	if (!r->boot_rejected || !scratch) {
		free(scratch);
		snprintf(err, errlen, "no memory for %u bootstrap runs", opt->bootstrap);
		return fail(why, RA_CHECK_NO_MEMORY, -ENOMEM);
	}
	ra_bootstrap_reject(r->samples, RA_BOOT_OUTLIER_K, r->boot_rejected, scratch, &r->boot);
	free(scratch);
	return 0;
}

/* The calibration's covariance: the bootstrap's when more than 10 runs
 * counted, else each step's CRLB (step 1: p_x, p_y, θz; step 2: p_z, θy, θx). */
static void covariance(struct ra_check_result *r)
{
	if (r->boot.used > 10) {
		memcpy(r->cov6, r->boot.cov6, sizeof r->cov6);
		return;
	}
	const unsigned strong[3] = {RA_PX, RA_PY, RA_TZ}, weak[3] = {RA_PZ, RA_TY, RA_TX};
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++) {
			r->cov6[strong[a] * 6 + strong[b]] = r->f1.crlb[strong[a] * r->f1.n_params + strong[b]];
			r->cov6[weak[a] * 6 + weak[b]] = r->f2.crlb[a * r->f2.n_params + b];
		}
}

int ra_check_calibrate(const struct ra_core *core, const struct ra_config *cfg, const struct ra_check_opts *opt,
		       struct ra_check_result *r, enum ra_check_fail *why, char *err, size_t errlen)
{
	memset(r, 0, sizeof *r);
	r->core = core;
	r->corr = core->corr;
	r->n = core->reg.n_out;
	r->drive_from = NAN;
	r->drive_to = NAN;
	if (r->n < opt->min_poses) {
		/* the inputs first: a wrong layout or port is not the target's fault */
		if (ra_inputs_diagnose(core, err, errlen))
			return fail(why, RA_CHECK_BAD_INPUT, -ENODATA);
		snprintf(err, errlen, "only %zu target poses were registered (at least %u are needed): is the target in view "
				      "of both sensors, and the rough calibration close enough?", r->n, opt->min_poses);
		return fail(why, RA_CHECK_TOO_FEW_POSES, -ENODATA);
	}

	/* the outlier test's rows, the bootstrap's multiplicities, then the
	 * MAN baseline's selection: the result's own, so two checks can run at once */
	r->scratch = calloc(r->n ? r->n : 1, sizeof *r->scratch);
	r->rcs_extra = calloc(r->n ? r->n : 1, sizeof *r->rcs_extra);
	struct ra_two_step_result *t = malloc(sizeof *t);
	if (!r->scratch || !r->rcs_extra || !t) {
		free(t);
		snprintf(err, errlen, "no memory for the scratch of %zu target poses", r->n);
		return fail(why, RA_CHECK_NO_MEMORY, -ENOMEM);
	}
	struct ra_two_step_opts o = {.mult = r->scratch, .rcs_extra = r->rcs_extra};
	int rc = both_steps(r->corr, r->n, cfg, cfg->reg.init, &o, t, &r->s1, &r->s2, r->calib, &r->f1, &r->f2, &r->id1,
			    r->ident_msg, sizeof r->ident_msg);
	int frc = rc ? 0 : fit_findings(t, r->scratch, r);
	free(t);
	if (rc) {
		snprintf(err, errlen, "the calibration did not converge (step 1 %s, step 2 %s)",
			 ra_lm_status_name(r->s1.status), ra_lm_status_name(r->s2.status));
		return fail(why, RA_CHECK_NOT_CONVERGED, -EDOM);
	}
	if (frc) {
		snprintf(err, errlen, "no memory for the %zu target poses kept", r->n - r->n_rejected);
		return fail(why, RA_CHECK_NO_MEMORY, -ENOMEM);
	}
	/* a calibration with a direction the poses do not pin (FIM rank short)
	 * has no angle to judge: no result, in radalign check and radalignd alike
	 * (a weak one goes on: its σ makes the verdict INCONCLUSIVE where it must) */
	if (r->id1 == RA_IDENT_NONE) {
		snprintf(err, errlen, "%s", r->ident_msg);
		return fail(why, RA_CHECK_NOT_IDENTIFIABLE, -EDOM);
	}
	/* the bootstrap and the baselines without the rows left out */
	const struct ra_corr *kc = r->kept ? r->kept : r->corr;
	size_t kn = r->n - r->n_rejected;

	if (canceled(opt)) {
		snprintf(err, errlen, "the solve was canceled");
		return fail(why, RA_CHECK_CANCELED, -ECANCELED);
	}
	/* the calibration's covariance: bootstrap, or the CRLB of each step */
	if (opt->bootstrap && (rc = bootstrap(r, opt, kc, kn, &o.calib, why, err, errlen)))
		return rc;
	covariance(r);
	/* the baselines */
	ra_baseline_2d(kc, kn, &o.calib, cfg->reg.init, &r->b2d);
	r->man_rc = ra_baseline_man(kc, kn, o.calib.c0_init - 2.5, &o.calib, cfg->reg.init, r->scratch, &r->man);
	return fail(why, RA_CHECK_OK, 0);
}

/* Each bootstrap run's pitch and roll against the ground: the run's final
 * calibration (step-1 p_x, p_y, θz, step-2 p_z, θy, θx) with the drive's
 * normal, the same formula as the verdict's. The figures of the verdict's
 * quantities draw these; the σ of the verdict stays the propagated one. */
static int boot_pitch_roll(struct ra_check_result *r)
{
	free(r->boot_pitch_roll);
	r->boot_pitch_roll = NULL;
	if (!r->samples || !r->boot.runs)
		return 0;
	r->boot_pitch_roll = malloc(sizeof(double) * 2 * r->boot.runs);
	if (!r->boot_pitch_roll)
		return -ENOMEM;
	for (unsigned i = 0; i < r->boot.runs; i++) {
		const double *row = r->samples + (size_t)i * RA_BOOT_SAMPLE_LEN;
		double c[RA_NCALIB];
		memcpy(c, row, sizeof c);
		c[RA_PZ] = row[RA_NCALIB + RA_S2_PZ];
		c[RA_TY] = row[RA_NCALIB + RA_S2_TY];
		c[RA_TX] = row[RA_NCALIB + RA_S2_TX];
		struct ra_misalign m;
		bool ok = isfinite(c[RA_TZ]) && isfinite(c[RA_TY]) && isfinite(c[RA_TX]) &&
			  ra_misalign_compute(r->ground.n, NULL, c, NULL, &m) == 0;
		r->boot_pitch_roll[2 * i] = ok ? m.pitch_rad : NAN;
		r->boot_pitch_roll[2 * i + 1] = ok ? m.roll_rad : NAN;
	}
	return 0;
}

/* Every revolution's ground normal as the radar's pitch and roll through
 * the final calibration: the figure of the drive (how the normal moved,
 * and where the window was). */
static int drive_pitch_roll(const struct ra_core *core, struct ra_check_result *r)
{
	free(r->drive_pitch_roll);
	r->drive_pitch_roll = NULL;
	r->n_drive = 0;
	if (!core->n_ground)
		return 0;
	r->drive_pitch_roll = malloc(sizeof(double) * 2 * core->n_ground);
	if (!r->drive_pitch_roll)
		return -ENOMEM;
	for (size_t i = 0; i < core->n_ground; i++) {
		const struct ra_ground_obs *g = &core->ground[i];
		double nv[3] = {g->n[0], g->n[1], g->n[2]};
		struct ra_misalign m;
		bool ok = ra_misalign_compute(nv, NULL, r->calib, NULL, &m) == 0;
		r->drive_pitch_roll[2 * i] = ok ? m.pitch_rad : NAN;
		r->drive_pitch_roll[2 * i + 1] = ok ? m.roll_rad : NAN;
	}
	r->n_drive = core->n_ground;
	return 0;
}

/* Input degraded beyond a limit (RA_INPUT_MAX_*) makes the verdict
 * INCONCLUSIVE, with the first such reason kept for the report. */
static void degraded_input(const struct ra_core *core, struct ra_check_result *r)
{
	struct ra_input_warning w[RA_INPUT_MAX_WARNINGS];
	size_t n = ra_inputs_warnings(core, w, RA_INPUT_MAX_WARNINGS);
	r->input_reason[0] = 0;
	for (size_t i = 0; i < n; i++)
		if (w[i].beyond_limit) {
			snprintf(r->input_reason, sizeof r->input_reason, "%s", w[i].text);
			break;
		}
	if (!r->input_reason[0])
		return;
	r->verdict.status = RA_VERDICT_INCONCLUSIVE;
	snprintf(r->verdict.advice, sizeof r->verdict.advice,
		 "The recordings are degraded beyond their limits (see the report's inputs): record the session again.");
}

/* A calibration the χ² test rejects (a wrong minimum, a mispaired pose
 * the outlier test could not take out, noise far beyond the stated) makes
 * the verdict INCONCLUSIVE, as degraded input does. */
static void poor_fit(struct ra_check_result *r)
{
	if (!r->fit_reason[0])
		return;
	r->verdict.status = RA_VERDICT_INCONCLUSIVE;
	snprintf(r->verdict.advice, sizeof r->verdict.advice,
		 "The calibration fits its poses poorly (its chi2 test): check the rough calibration and the target, "
		 "and record the session again.");
}

enum ra_exit_status ra_check_exit_status(enum ra_check_fail why, enum ra_verdict_status v)
{
	switch (why) {
	case RA_CHECK_OK:
		return v == RA_VERDICT_PASS		  ? RA_EXIT_OK
		       : v == RA_VERDICT_FAIL	  ? RA_EXIT_FAIL
		       : v == RA_VERDICT_INCONCLUSIVE ? RA_EXIT_INCONCLUSIVE
						  : RA_EXIT_NO_RESULT;
	case RA_CHECK_BAD_INPUT:
		return RA_EXIT_USAGE;
	default:
		/* too few poses, no convergence, no ground or drive, not
		 * identifiable, no memory, canceled: no result */
		return RA_EXIT_NO_RESULT;
	}
}

/* The median scene change of the revolutions in [from, to) that moved
 * (moving) or stood; NAN when there are none. buf: n doubles. */
static double change_median(const struct ra_ground_obs *g, size_t n, double from, double to, double min_change,
			    bool moving, double *buf)
{
	size_t m = 0;
	for (size_t i = 0; i < n; i++)
		if (g[i].t >= from && g[i].t < to && !isnan(g[i].change) && (g[i].change >= min_change) == moving)
			buf[m++] = g[i].change;
	if (!m)
		return NAN;
	qsort(buf, m, sizeof *buf, ra_cmp_double);
	return buf[m / 2];
}

/* The evidence's numbers for the report: the window's (or, without one,
 * every revolution's after the poses) spread and the median changes. */
static void drive_evidence(const struct ra_core *core, const struct ra_drive *d, struct ra_check_drive *e)
{
	const struct ra_ground_obs *g = core->ground;
	size_t n = core->n_ground;
	double end = d->found ? d->from + d->drive_s : d->after + d->o.wait_s;
	e->revolutions = d->revs;
	e->moving = d->moving;
	e->spread_deg = d->found ? ra_drive_spread_deg(g, n, d->from, d->to) : ra_drive_spread_deg(g, n, d->after, end);
	double *buf = malloc(sizeof(double) * (n ? n : 1));
	e->change_moving = e->change_standing = NAN;
	if (!buf)
		return; /* the numbers only: the window stands */
	if (d->found)
		e->change_moving = change_median(g, n, d->from, nextafter(d->to, INFINITY), d->o.min_change, true, buf);
	e->change_standing = change_median(g, n, d->after, end, d->o.min_change, false, buf);
	free(buf);
}

/* The drive finder over every revolution after the collection's end (or
 * opt->drive_after): the one search ra_check_ground and ra_check_seen share. */
static double search_drive(const struct ra_core *core, const struct ra_check_opts *opt, struct ra_drive *d)
{
	double after = isfinite(opt->drive_after) ? opt->drive_after : ra_core_collect_end(core);
	ra_drive_init(d, &opt->drive, after, opt->drive_s);
	for (size_t i = 0; i < core->n_ground; i++)
		ra_drive_feed(d, &core->ground[i]);
	return after;
}

/* The drive from the data (drive.h) into r->drive_from, r->drive_to and
 * r->drive; -ENODATA with the numbers in err when there is none. */
static int find_drive(const struct ra_core *core, const struct ra_check_opts *opt, struct ra_check_result *r,
		      char *err, size_t errlen)
{
	struct ra_drive d;
	double after = search_drive(core, opt, &d);
	struct ra_check_drive *e = &r->drive;
	e->from_data = true;
	e->after = after;
	e->opts = d.o; /* as the finder held it (min_drive_s at most half the window) */
	drive_evidence(core, &d, e);
	r->drive_from = d.found ? d.from : NAN;
	r->drive_to = d.found ? d.to : NAN;
	if (!d.found) {
		char spread[48];
		if (isnan(e->spread_deg))
			snprintf(spread, sizeof spread, "no ground normals");
		else
			snprintf(spread, sizeof spread, "normal spread %.3f deg", e->spread_deg);
		snprintf(err, errlen, "no drive found: %u revolutions after the target poses, %u moving (scene change at least "
			 "%.0f %%), %s; a drive is %.0f s of motion within %.0f s of the last pose", e->revolutions, e->moving,
			 100 * d.o.min_change, spread, d.o.min_drive_s, d.o.wait_s);
		return -ENODATA;
	}
	if (!(e->spread_deg >= opt->drive.min_spread_deg)) {
		snprintf(err, errlen, "no drive found: %u revolutions after the target poses, %u moving (%.1f s from %.1f s "
			 "after the last pose), normal spread %.3f deg over them (a drive's normals spread at least %.2f deg)",
			 e->revolutions, e->moving, d.to - d.from, d.from - after, e->spread_deg, d.o.min_spread_deg);
		return -ENODATA;
	}
	return 0;
}

int ra_check_ground(const struct ra_core *core, const struct ra_check_opts *opt, struct ra_check_result *r,
		    enum ra_check_fail *why, char *err, size_t errlen)
{
	memset(&r->drive, 0, sizeof r->drive);
	/* no verdict until one is decided below (a stop leaves none behind) */
	memset(&r->verdict, 0, sizeof r->verdict);
	r->verdict.status = RA_VERDICT_NONE;
	size_t n = 0;
	if (isfinite(opt->drive_from)) {
		/* the window given: from there for drive_s, the revolutions in time order */
		r->drive_from = opt->drive_from;
		while (n < core->n_ground && core->ground[n].t < r->drive_from + opt->drive_s)
			n++;
		r->drive_to = n ? core->ground[n - 1].t : NAN;
		r->drive.after = r->drive_from;
		r->drive.opts = opt->drive;
		r->drive.spread_deg = ra_drive_spread_deg(core->ground, n, r->drive_from, INFINITY);
		r->drive.change_moving = r->drive.change_standing = NAN;
	} else {
		if (find_drive(core, opt, r, err, errlen)) {
			(void)drive_pitch_roll(core, r); /* what was seen, for the report of the stop */
			return fail(why, RA_CHECK_NO_DRIVE, -ENODATA);
		}
		while (n < core->n_ground && core->ground[n].t <= r->drive_to)
			n++;
	}
	struct ra_ground_opts go;
	ra_ground_opts_default(&go);
	r->ground_rc = ra_ground_average(core->ground, n, r->drive_from, &go, &r->ground);
	if (r->ground_rc) {
		snprintf(err, errlen, "no usable ground plane in the drive from %.1f to %.1f", r->drive_from, r->drive_to);
		return fail(why, RA_CHECK_NO_GROUND, -ENODATA);
	}
	ra_misalign_compute(r->ground.n, r->ground.cov, r->calib, r->cov6, &r->mis);
	if (r->boot_all.used > 10)
		ra_misalign_compute(r->ground.n, r->ground.cov, r->calib, r->boot_all.cov6, &r->mis_all);
	else
		r->mis_all = r->mis;
	ra_verdict_decide(&r->mis, opt->tolerance_deg, opt->k_sigma, &r->verdict);
	poor_fit(r);
	degraded_input(core, r);
	/* the yaw over the same drive: the radar's own Doppler (the calibration's
	 * ground normal only takes it to the ground plane) and the LiDAR's motion
	 * through the calibration */
	const struct ra_yaw_calib yc = {r->calib, r->cov6, r->ground.n};
	if (ra_check_yaw(core, r->drive_from, r->drive_to, opt->k_sigma, &core->cfg.yaw, &yc, &r->yaw))
		return fail(why, RA_CHECK_NO_MEMORY, -ENOMEM);
	ra_yaw_join(&r->verdict, &r->yaw, core->cfg.yaw.required);
	if (r->man_rc == 0 && r->n) {
		ra_misalign_compute(r->ground.n, r->ground.cov, r->man.calib, NULL, &r->mis_man);
		ra_verdict_decide(&r->mis_man, opt->tolerance_deg, opt->k_sigma, &r->verdict_man);
	}
	/* the figures' data: without memory for them the verdict stands, the
	 * report leaves those figures out (the arrays stay NULL) */
	(void)boot_pitch_roll(r);
	(void)drive_pitch_roll(core, r);
	return fail(why, RA_CHECK_OK, 0);
}

bool ra_check_drive_over(const struct ra_core *core, struct ra_drive *d, size_t *next)
{
	for (; *next < core->n_ground; (*next)++)
		ra_drive_feed(d, &core->ground[*next]);
	return ra_drive_over(d, core->t_rev);
}

int ra_check_camera(const struct ra_core *core, const struct ra_config *cfg, const struct ra_check_opts *opt,
		    struct ra_check_result *r, char *err, size_t errlen)
{
	struct ra_camera_result *c = &r->cam;
	memset(c, 0, sizeof *c);
	c->present = true;
	if (!core->camera) {
		snprintf(c->message, sizeof c->message, "the session has no camera");
		c->rc = -EINVAL;
		goto out;
	}
	c->corr = core->cam_corr;
	c->n = core->cam_reg.n_out;
	if (c->n < opt->min_poses) {
		snprintf(c->message, sizeof c->message, "only %zu camera poses were registered (at least %u are needed): is "
			 "the pattern in the camera's view, and calibration.initial_camera close enough?", c->n, opt->min_poses);
		c->rc = -ENODATA;
		goto out;
	}
	struct ra_two_step_opts o = {.mult = NULL};
	struct ra_two_step_result *t = malloc(sizeof *t);
	if (!t) {
		snprintf(c->message, sizeof c->message, "no memory for the camera calibration");
		c->rc = -ENOMEM;
		goto out;
	}
	int rc = both_steps(c->corr, c->n, cfg, cfg->camera.initial, &o, t, &c->s1, &c->s2, c->calib, &c->f1, &c->f2,
			    &c->id1, c->ident_msg, sizeof c->ident_msg);
	free(t);
	if (rc) {
		snprintf(c->message, sizeof c->message, "the camera calibration did not converge (step 1 %s, step 2 %s)",
			 ra_lm_status_name(c->s1.status), ra_lm_status_name(c->s2.status));
		c->rc = -EDOM;
		goto out;
	}
	/* as the final calibration: p_x, p_y, θz from step 1, the rest from step 2 */
	for (int k = 0; k < 6; k++)
		c->sigma[k] = c->f1.crlb_sigma[k];
	c->sigma[RA_PZ] = c->f2.crlb_sigma[0], c->sigma[RA_TY] = c->f2.crlb_sigma[1], c->sigma[RA_TX] = c->f2.crlb_sigma[2];
out:
	if (c->rc)
		snprintf(err, errlen, "camera: %s", c->message);
	return c->rc;
}

void ra_check_result_free(struct ra_check_result *r)
{
	free(r->samples);
	r->samples = NULL;
	free(r->boot_rejected);
	r->boot_rejected = NULL;
	free(r->scratch);
	r->scratch = NULL;
	free(r->rcs_extra);
	r->rcs_extra = NULL;
	free(r->kept);
	r->kept = NULL;
	free(r->boot_pitch_roll);
	r->boot_pitch_roll = NULL;
	free(r->drive_pitch_roll);
	r->drive_pitch_roll = NULL;
	r->n_drive = 0;
}

/* One row per reason: report.json's name, and the technician's next step.
 * A reason without a row (added to the enum later) reads as "stopped". */
static const struct {
	enum ra_check_fail w;
	const char *name, *next;
} fail_rows[] = {
	{RA_CHECK_OK, "none", ""},
	{RA_CHECK_TOO_FEW_POSES, "too_few_poses",
	 "Place the target at more positions (several heights, both sides of the radar's view), hold it still at each, "
	 "and check that it is in view of both sensors and that calibration.initial is close enough."},
	{RA_CHECK_NOT_CONVERGED, "not_converged",
	 "Check calibration.initial (the rough radar <- LiDAR calibration) and the target's positions, then run the "
	 "check again; radalign solve on correspondences.csv shows the fit."},
	{RA_CHECK_NO_GROUND, "no_ground",
	 "Drive the vehicle on level, open ground after the target poses (or give --drive-from), with the road in the "
	 "LiDAR's view, then run the check again."},
	{RA_CHECK_BAD_INPUT, "bad_input",
	 "Fix the configuration or the recording named in the message, then run the check again."},
	{RA_CHECK_NO_MEMORY, "no_memory", "Free memory (or use fewer --bootstrap runs), then run the check again."},
	{RA_CHECK_CANCELED, "canceled", "The check was canceled before it finished: run it again."},
	{RA_CHECK_NO_DRIVE, "no_drive",
	 "Drive the vehicle straight on level ground for daemon.drive_s after the target poses, with the road in the "
	 "LiDAR's view, then run the check again."},
	{RA_CHECK_NOT_IDENTIFIABLE, "not_identifiable",
	 "Place the target at more heights and across the radar's view (radalign fim on correspondences.csv shows "
	 "which parameters are weak), then run the check again."},
};

static int fail_row(enum ra_check_fail w)
{
	for (size_t i = 0; i < sizeof fail_rows / sizeof fail_rows[0]; i++)
		if (fail_rows[i].w == w)
			return (int)i;
	return -1;
}

const char *ra_check_fail_name(enum ra_check_fail w)
{
	int i = fail_row(w);
	return i < 0 ? "stopped" : fail_rows[i].name;
}

const char *ra_check_fail_next(enum ra_check_fail w)
{
	int i = fail_row(w);
	return i < 0 ? "Read the message, correct what it names, then run the check again." : fail_rows[i].next;
}

void ra_check_seen(const struct ra_core *core, const struct ra_check_opts *o, struct ra_check_seen *s)
{
	memset(s, 0, sizeof *s);
	if (!core) {
		s->drive_from = s->range_min_m = s->range_max_m = s->azimuth_min_deg = s->azimuth_max_deg = NAN;
		return;
	}
	s->poses = core->reg.n_out;
	s->revolutions = core->stats.revolutions;
	s->targets_found = core->stats.targets_found;
	s->radar_cycles = core->stats.radar_cycles;
	s->lidar_packets = core->stats.lidar_packets;
	s->range_min_m = s->azimuth_min_deg = INFINITY;
	s->range_max_m = s->azimuth_max_deg = -INFINITY;
	for (size_t i = 0; i < s->poses; i++) {
		const struct ra_corr *c = &core->corr[i];
		s->range_min_m = fmin(s->range_min_m, c->range_m), s->range_max_m = fmax(s->range_max_m, c->range_m);
		s->azimuth_min_deg = fmin(s->azimuth_min_deg, c->azimuth_rad * RA_RAD2DEG);
		s->azimuth_max_deg = fmax(s->azimuth_max_deg, c->azimuth_rad * RA_RAD2DEG);
	}
	if (!s->poses)
		s->range_min_m = s->range_max_m = s->azimuth_min_deg = s->azimuth_max_deg = NAN;
	/* the window ra_check_ground takes: --drive-from's, drive_s long, or
	 * the drive found in the data (none: NAN and no revolutions) */
	double to;
	if (isfinite(o->drive_from)) {
		s->drive_from = o->drive_from;
		to = nextafter(o->drive_from + o->drive_s, -INFINITY);
	} else {
		struct ra_drive d;
		search_drive(core, o, &d);
		s->drive_from = d.found ? d.from : NAN;
		to = d.found ? d.to : NAN;
	}
	for (size_t i = 0; i < core->n_ground; i++)
		if (core->ground[i].t >= s->drive_from && core->ground[i].t <= to)
			s->drive_revolutions++;
}
