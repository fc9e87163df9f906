/* SPDX-License-Identifier: Apache-2.0 */
/* report.json (schema_version 3: the run id and `result`, a short run's reason and `seen`; 2: the header, the MAN
 * baseline without a verdict; the camera section is additive): the
 * job's result as it came out of struct ra_check_result, in the units of
 * the report (degrees, metres). */
#include "output/atomic_file.h"
#include "output/report.h"
#include "output/report_parts.h"
#include "radalign/rcs_floor.h"
#include "radalign/version.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/units.h"

/* Six parameters with their unit, σ where known (angles in degrees). */
static cJSON *calib_json(const double *c, const double *sigma)
{
	static const char *const n[6] = {"p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x"};
	cJSON *o = cJSON_CreateObject();
	for (int k = 0; k < 6; k++) {
		cJSON *p = cJSON_CreateObject();
		double sc = k >= 3 ? 1 / RA_DEG : 1;
		cJSON_AddNumberToObject(p, "value", c[k] * sc);
		if (sigma && isfinite(sigma[k]))
			cJSON_AddNumberToObject(p, "sigma", sigma[k] * sc);
		cJSON_AddStringToObject(p, "unit", k >= 3 ? "deg" : "m");
		cJSON_AddItemToObject(o, n[k], p);
	}
	return o;
}

/* Both steps, the final calibration with sigma, the RCS curve and the fits'
 * status: report.json's `calibration` (and the camera's). */
static cJSON *steps_json(const struct ra_step_result *s1, const struct ra_step_result *s2, const struct ra_fim *f1,
			 const struct ra_fim *f2, const double *calib, const double *sigma, const char *source)
{
	double s1sig[6], s2sig[6];
	ra_report_step_sigmas(f1, f2, s1sig, s2sig);
	cJSON *cal = cJSON_CreateObject();
	cJSON_AddItemToObject(cal, "step1", calib_json(s1->calib, s1sig));
	cJSON_AddItemToObject(cal, "step2", calib_json(s2->calib, s2sig));
	cJSON_AddItemToObject(cal, "final", calib_json(calib, sigma));
	cJSON_AddNumberToObject(cal, "rcs_c0_dbsm", s2->curve[0]);
	cJSON_AddNumberToObject(cal, "rcs_c2_dbsm_per_deg2", s2->curve[1]);
	cJSON_AddStringToObject(cal, "step1_status", ra_lm_status_name(s1->status));
	cJSON_AddStringToObject(cal, "step2_status", ra_lm_status_name(s2->status));
	cJSON_AddNumberToObject(cal, "step1_rms_m", s1->rms);
	cJSON_AddNumberToObject(cal, "step2_rms_dbsm", s2->rms);
	cJSON_AddStringToObject(cal, "sigma_source", source);
	return cal;
}

static cJSON *verdict_json(const struct ra_verdict *v)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddStringToObject(o, "status", ra_verdict_name(v->status));
	cJSON_AddNumberToObject(o, "pitch_deg", v->pitch_deg);
	cJSON_AddNumberToObject(o, "roll_deg", v->roll_deg);
	cJSON_AddNumberToObject(o, "pitch_sigma_deg", v->pitch_sigma_deg);
	cJSON_AddNumberToObject(o, "roll_sigma_deg", v->roll_sigma_deg);
	cJSON_AddNumberToObject(o, "tolerance_deg", v->tolerance_deg);
	cJSON_AddNumberToObject(o, "k_sigma", v->k_sigma);
	cJSON_AddStringToObject(o, "correction", v->correction);
	cJSON_AddStringToObject(o, "advice", v->advice);
	return o;
}

cJSON *ra_report_rcs_floor_json(const struct ra_rcs_floor_result *f)
{
	cJSON *o = cJSON_CreateObject();
	if (!o)
		return NULL;
	if (isfinite(f->floor_dbsm))
		cJSON_AddNumberToObject(o, "floor_dbsm", f->floor_dbsm);
	else
		cJSON_AddNullToObject(o, "floor_dbsm");
	if (isfinite(f->sigma_db))
		cJSON_AddNumberToObject(o, "sigma_db", f->sigma_db);
	else
		cJSON_AddNullToObject(o, "sigma_db");
	cJSON_AddNumberToObject(o, "pooled_from", f->pooled);
	cJSON_AddNumberToObject(o, "corrected", f->corrected);
	cJSON_AddNumberToObject(o, "max_shift_db", f->max_shift_db);
	if (f->note[0])
		cJSON_AddStringToObject(o, "note", f->note);
	return o;
}

/* An identifiability object's common head: the verdict, its message, the
 * step-1 FIM's rank and condition number (-1 when infinite). */
static cJSON *ident_head(enum ra_ident id, const char *msg, const struct ra_fim *f1)
{
	cJSON *idn = cJSON_CreateObject();
	cJSON_AddStringToObject(idn, "verdict", ra_ident_name(id));
	cJSON_AddStringToObject(idn, "message", msg);
	cJSON_AddNumberToObject(idn, "rank", f1->rank);
	cJSON_AddNumberToObject(idn, "condition_number", isfinite(f1->condition) ? f1->condition : -1);
	return idn;
}

static const char *camera_status(const struct ra_camera_result *c)
{
	return c->rc == 0 ? "solved" : c->rc == -ENODATA ? "too_few_poses" : c->rc == -EDOM ? "not_converged" : "no_camera";
}

/* The camera's frames and rest groups, as the core counted them. The
 * means are the core's sums over its counts (presentation of its tallies). */
static void camera_core_json(cJSON *o, const struct ra_core *k)
{
	const struct ra_core_camera_stats *st = &k->cam_stats;
	cJSON *fr = cJSON_CreateObject(), *by = cJSON_CreateObject();
	cJSON_AddNumberToObject(fr, "total", st->frames);
	cJSON_AddNumberToObject(fr, "found", st->found);
	for (int i = 0; i < RA_CAM_NSTATUS; i++)
		cJSON_AddNumberToObject(by, ra_cam_frame_status_name(i), st->status[i]);
	cJSON_AddItemToObject(fr, "by_status", by);
	unsigned long det = st->frames - st->status[RA_CAM_UNREADABLE] - st->status[RA_CAM_WRONG_SIZE];
	cJSON_AddNumberToObject(fr, "detect_ms_mean", det ? st->detect_ms_sum / det : 0);
	cJSON_AddNumberToObject(fr, "detect_ms_max", st->detect_ms_max);
	cJSON_AddNumberToObject(fr, "period_s", st->frame_dt_s);
	cJSON_AddItemToObject(o, "frames", fr);
	const struct ra_reg_stats *rs = &k->cam_reg.stats;
	cJSON_AddNumberToObject(o, "groups", (double)rs->groups);
	cJSON_AddNumberToObject(o, "accepted", (double)rs->accepted);
	cJSON_AddNumberToObject(o, "pairs", (double)rs->pairs);
	cJSON_AddNumberToObject(o, "time_offset_max_s", rs->max_offset_s);
	cJSON_AddNumberToObject(o, "time_offset_mean_s", rs->pairs ? rs->sum_offset_s / rs->pairs : 0);
}

/* The camera section: its frames and groups from the core, its calibration. */
static cJSON *camera_json(const struct ra_check_result *r)
{
	const struct ra_camera_result *c = &r->cam;
	cJSON *o = cJSON_CreateObject();
	cJSON_AddStringToObject(o, "status", camera_status(c));
	if (c->rc)
		cJSON_AddStringToObject(o, "message", c->message);
	if (r->core && r->core->camera)
		camera_core_json(o, r->core);
	cJSON_AddNumberToObject(o, "poses", (double)c->n);
	if (c->rc == 0) {
		cJSON_AddItemToObject(o, "calibration",
				      steps_json(&c->s1, &c->s2, &c->f1, &c->f2, c->calib, c->sigma, "crlb"));
		cJSON_AddItemToObject(o, "identifiability", ident_head(c->id1, c->ident_msg, &c->f1));
	}
	return o;
}

static cJSON *inputs_json(const struct ra_check_result *r)
{
	cJSON *in = cJSON_CreateObject();
	cJSON_AddStringToObject(in, "config", r->config);
	cJSON_AddStringToObject(in, "can", r->can);
	cJSON_AddStringToObject(in, "lidar", r->lidar);
	if (r->cam.present && r->camera)
		cJSON_AddStringToObject(in, "camera", r->camera);
	ra_report_inputs_add(in, r->core);
	return in;
}

/* The step-1 parameters ident_box calls poorly observed, with their CRLB σ
 * before and after step 2. */
static cJSON *poorly_observed_json(const struct ra_check_result *r)
{
	cJSON *poor = cJSON_CreateArray();
	for (unsigned k = 0; k < r->f1.n_params; k++) {
		double frac;
		if (!ra_report_poorly_observed(&r->f1, k, &frac))
			continue;
		cJSON *p = cJSON_CreateObject();
		unsigned q = r->f1.index[k];
		double sc = q >= RA_TZ && q <= RA_TX ? 1 / RA_DEG : 1, s2 = ra_report_step2_sigma(&r->f2, q);
		cJSON_AddStringToObject(p, "parameter", ra_fim_param_name(&r->f1, k));
		if (isfinite(r->f1.crlb_sigma[k]))
			cJSON_AddNumberToObject(p, "crlb_sigma", r->f1.crlb_sigma[k] * sc);
		if (isfinite(s2))
			cJSON_AddNumberToObject(p, "crlb_sigma_step2", s2 * sc);
		cJSON_AddStringToObject(p, "unit", sc != 1 ? "deg" : "m");
		cJSON_AddItemToArray(poor, p);
	}
	return poor;
}

static cJSON *ident_json(const struct ra_check_result *r)
{
	cJSON *idn = ident_head(r->id1, r->ident_msg, &r->f1);
	cJSON_AddNumberToObject(idn, "n_params", r->f1.n_params);
	cJSON_AddItemToObject(idn, "poorly_observed", poorly_observed_json(r));
	cJSON *id2 = cJSON_CreateObject();
	cJSON_AddNumberToObject(id2, "rank", r->f2.rank);
	cJSON_AddNumberToObject(id2, "n_params", r->f2.n_params);
	cJSON_AddNumberToObject(id2, "condition_number", isfinite(r->f2.condition) ? r->f2.condition : -1);
	cJSON_AddItemToObject(idn, "step2", id2);
	return idn;
}

static cJSON *bootstrap_json(const struct ra_check_result *r)
{
	cJSON *bt = cJSON_CreateObject();
	cJSON_AddNumberToObject(bt, "runs", r->boot.runs);
	cJSON_AddNumberToObject(bt, "used", r->boot.used);
	cJSON_AddNumberToObject(bt, "failed", r->boot.failed);
	cJSON_AddNumberToObject(bt, "rejected", r->boot.rejected);
	cJSON_AddNumberToObject(bt, "outlier_k", RA_BOOT_OUTLIER_K);
	cJSON_AddStringToObject(bt, "outlier_rule", RA_REPORT_BOOT_RULE);
	cJSON *rj = cJSON_AddArrayToObject(bt, "rejected_runs");
	for (unsigned i = 0; r->boot_rejected && i < r->boot.runs; i++)
		if (r->boot_rejected[i])
			cJSON_AddItemToArray(rj, cJSON_CreateNumber(i));
	/* what the verdict's σ would have been with the rejected runs kept */
	cJSON *wo = cJSON_CreateObject();
	cJSON_AddNumberToObject(wo, "pitch_sigma_deg", r->mis_all.pitch_sigma / RA_DEG);
	cJSON_AddNumberToObject(wo, "roll_sigma_deg", r->mis_all.roll_sigma / RA_DEG);
	cJSON_AddItemToObject(bt, "with_rejected", wo);
	return bt;
}

/* A number, or null when not known (NaN, infinite). */
static void add_num(cJSON *o, const char *key, double v)
{
	if (isfinite(v))
		cJSON_AddNumberToObject(o, key, v);
	else
		cJSON_AddNullToObject(o, key);
}

/* How the drive was found, with the evidence (the job's numbers). */
static cJSON *drive_json(const struct ra_check_drive *d)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddBoolToObject(o, "found_from_data", d->from_data);
	add_num(o, "search_from", d->after);
	cJSON_AddNumberToObject(o, "revolutions_after_poses", d->revolutions);
	cJSON_AddNumberToObject(o, "moving_revolutions", d->moving);
	add_num(o, "normal_spread_deg", d->spread_deg);
	add_num(o, "scene_change_moving", d->change_moving);
	add_num(o, "scene_change_standing", d->change_standing);
	add_num(o, "min_drive_s", d->opts.min_drive_s);
	add_num(o, "min_scene_change", d->opts.min_change);
	add_num(o, "min_spread_deg", d->opts.min_spread_deg);
	add_num(o, "wait_s", d->opts.wait_s);
	return o;
}

static cJSON *ground_json(const struct ra_check_result *r)
{
	cJSON *gd = cJSON_CreateObject();
	cJSON_AddNumberToObject(gd, "revolutions", r->ground.total);
	cJSON_AddNumberToObject(gd, "used", r->ground.used);
	cJSON_AddNumberToObject(gd, "outliers", r->ground.outliers);
	cJSON_AddNumberToObject(gd, "low_share", r->ground.low_share);
	cJSON_AddNumberToObject(gd, "drive_from", r->drive_from);
	if (isfinite(r->drive_to))
		cJSON_AddNumberToObject(gd, "drive_to", r->drive_to);
	cJSON_AddItemToObject(gd, "normal_lidar", cJSON_CreateDoubleArray(r->ground.n, 3));
	cJSON_AddItemToObject(gd, "normal_radar", cJSON_CreateDoubleArray(r->mis.n_radar, 3));
	cJSON_AddNumberToObject(gd, "spread_deg", r->ground.spread_deg);
	cJSON_AddItemToObject(gd, "drive", drive_json(&r->drive));
	return gd;
}

/* A string, or null when not known. */
static void add_field(cJSON *o, const char *key, const char *v)
{
	if (ra_report_field(v))
		cJSON_AddStringToObject(o, key, v);
	else
		cJSON_AddNullToObject(o, key);
}

/* Who, what and when, as the workshop files it (schema 2). */
static cJSON *header_json(const struct ra_check_result *r)
{
	const struct ra_check_header *h = &r->header;
	char utc[32], local[48];
	ra_report_times(h->time_s, utc, local);
	cJSON *o = cJSON_CreateObject();
	add_field(o, "time_utc", utc);
	add_field(o, "time_local", local);
	add_field(o, "vehicle", h->vehicle);
	add_field(o, "radar_part", h->radar_part);
	add_field(o, "radar_serial", h->radar_serial);
	add_field(o, "operator", h->operator_name);
	cJSON_AddStringToObject(o, "software_version", RA_VERSION);
	add_field(o, "config", r->config);
	add_field(o, "config_sha256", h->config_sha256);
	return o;
}

/* The MAN baseline: the paper's comparison, not a second verdict, so no
 * status word and no σ (its calibration's own uncertainty is not estimated). */
static cJSON *baseline_man_json(const struct ra_check_result *r)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddNumberToObject(o, "pitch_deg", r->verdict_man.pitch_deg);
	cJSON_AddNumberToObject(o, "roll_deg", r->verdict_man.roll_deg);
	cJSON_AddStringToObject(o, "note", "for comparison only, not a verdict; no sigma: the MAN baseline has none");
	return o;
}

/* What the run saw, a short run too: the job's counts (ra_check_seen). */
static cJSON *seen_json(const struct ra_check_seen *s)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddNumberToObject(o, "target_poses", (double)s->poses);
	cJSON_AddNumberToObject(o, "revolutions", (double)s->revolutions);
	cJSON_AddNumberToObject(o, "revolutions_with_target", (double)s->targets_found);
	cJSON_AddNumberToObject(o, "radar_cycles", (double)s->radar_cycles);
	cJSON_AddNumberToObject(o, "lidar_packets", (double)s->lidar_packets);
	cJSON_AddNumberToObject(o, "drive_revolutions", (double)s->drive_revolutions);
	add_num(o, "drive_from", s->drive_from);
	add_num(o, "range_min_m", s->range_min_m);
	add_num(o, "range_max_m", s->range_max_m);
	add_num(o, "azimuth_min_deg", s->azimuth_min_deg);
	add_num(o, "azimuth_max_deg", s->azimuth_max_deg);
	return o;
}

/* Step 2's curve as the data chose it (issue #21): the azimuth term's
 * coefficient when kept, and the test between the two nested fits; the
 * quartic elevation term and its test only when kept (a report without
 * it stays as it was). */
static cJSON *rcs_curve_json(const struct ra_check_result *r)
{
	static const char *const model[2][2] = {{"c0 + c2*psi^2", "c0 + c2*psi^2 + c4*(psi/10)^4"},
						 {"c0 + c2*psi^2 + c_phi*phi^2", "c0 + c2*psi^2 + c_phi*phi^2 + c4*(psi/10)^4"}};
	cJSON *o = cJSON_CreateObject();
	cJSON_AddStringToObject(o, "model", model[r->rcs_azimuth][r->rcs_psi4]);
	if (r->rcs_azimuth)
		cJSON_AddNumberToObject(o, "c_phi_dbsm_per_deg2", r->s2.curve[2]);
	if (r->rcs_psi4) {
		cJSON_AddNumberToObject(o, "c4_db_at_10deg", r->s2.curve[3]);
		cJSON_AddNumberToObject(o, "c4_delta_chi2", r->psi4_lr_chi2);
		cJSON_AddNumberToObject(o, "c4_p_value", r->psi4_lr_p);
	}
	if (!isnan(r->rcs_lr_p)) {
		cJSON_AddNumberToObject(o, "delta_chi2", r->rcs_lr_chi2);
		cJSON_AddNumberToObject(o, "p_value", r->rcs_lr_p);
		cJSON_AddNumberToObject(o, "aic_paper", r->rcs_aic[0]);
		cJSON_AddNumberToObject(o, "aic_azimuth", r->rcs_aic[1]);
	}
	cJSON_AddBoolToObject(o, "robust_weights", r->rcs_robust);
	if (r->rcs_robust) {
		cJSON_AddNumberToObject(o, "extra_variance_db2", r->rcs_tau2);
		cJSON_AddNumberToObject(o, "rests_downweighted", (double)r->rcs_downweighted);
	}
	return o;
}

/* The verdict and everything it came from. */
static void verdict_parts(cJSON *root, const struct ra_check_result *r)
{
	double sig[6];
	ra_report_final_sigma(r, sig);
	cJSON_AddItemToObject(root, "verdict", verdict_json(&r->verdict));
	if (r->man_rc == 0)
		cJSON_AddItemToObject(root, "baseline_man", baseline_man_json(r));
	cJSON_AddItemToObject(root, "calibration", steps_json(&r->s1, &r->s2, &r->f1, &r->f2, r->calib, sig,
							      r->boot.used ? "bootstrap" : "crlb"));
	cJSON_AddItemToObject(cJSON_GetObjectItem(root, "calibration"), "fit", ra_report_fit_json(r));
	cJSON_AddItemToObject(cJSON_GetObjectItem(root, "calibration"), "rcs_curve", rcs_curve_json(r));
	if (r->azimuth_scale) { /* only when the data kept it: a report without it stays as it was */
		cJSON *k = cJSON_CreateObject();
		cJSON_AddNumberToObject(k, "k_phi", r->s1.azimuth_scale);
		cJSON_AddNumberToObject(k, "p_value", r->scale_lr_p);
		cJSON_AddItemToObject(cJSON_GetObjectItem(root, "calibration"), "azimuth_scale", k);
	}
	cJSON_AddItemToObject(root, "identifiability", ident_json(r));
	cJSON_AddItemToObject(root, "bootstrap", bootstrap_json(r));
	cJSON_AddItemToObject(root, "ground", ground_json(r));
	cJSON_AddItemToObject(root, "yaw", ra_report_yaw_json(&r->yaw));
}

/* A run that stopped short: no `verdict` at all (a reader looking for one
 * finds none), the reason where it would be, and what to do next. */
static void stopped_parts(cJSON *root, const struct ra_check_outcome *o)
{
	cJSON_AddStringToObject(root, "reason", ra_check_fail_name(o->stopped));
	cJSON_AddStringToObject(root, "message", o->message);
	cJSON_AddStringToObject(root, "next_step", ra_check_fail_next(o->stopped));
}

static cJSON *report_json(const struct ra_check_result *r)
{
	bool verdict = ra_report_has_verdict(r);
	cJSON *root = cJSON_CreateObject();
	/* 2: `header` added; verdict_man_baseline (a verdict object, with a
	 * status) replaced by baseline_man (pitch and roll only). 3: `run_id`,
	 * `result` ("verdict", or "none": a run that stopped short, with
	 * `reason`, `message`, `next_step` and no `verdict`), `seen` */
	cJSON_AddNumberToObject(root, "schema_version", 3);
	cJSON_AddStringToObject(root, "program", r->header.program ? r->header.program : "radalign check");
	cJSON_AddStringToObject(root, "version", RA_VERSION);
	add_field(root, "run_id", r->header.run_id);
	cJSON_AddStringToObject(root, "result", verdict ? "verdict" : "none");
	cJSON_AddItemToObject(root, "header", header_json(r));
	cJSON_AddItemToObject(root, "inputs", inputs_json(r));
	if (verdict)
		verdict_parts(root, r);
	else
		stopped_parts(root, r->outcome);
	if (r->outcome)
		cJSON_AddItemToObject(root, "seen", seen_json(&r->outcome->seen));
	cJSON *start = ra_report_reg_start_json(r);
	if (start)
		cJSON_AddItemToObject(cJSON_AddObjectToObject(root, "registration"), "start", start);
	cJSON_AddNumberToObject(root, "correspondences", (double)r->n);
	if (r->core)
		cJSON_AddItemToObject(root, "rcs_floor", ra_report_rcs_floor_json(&r->core->reg.floor));
	if (r->cam.present)
		cJSON_AddItemToObject(root, "camera", camera_json(r));
	return root;
}

int ra_report_write_json(const struct ra_check_result *r, const char *dir, char *err, size_t errlen)
{
	cJSON *root = report_json(r);
	char *js = cJSON_Print(root);
	cJSON_Delete(root);
	if (!js) {
		snprintf(err, errlen, "out of memory");
		return -ENOMEM;
	}
	int rc = ra_write_atomic(dir, "report.json", js, strlen(js), err, errlen);
	free(js);
	return rc;
}
