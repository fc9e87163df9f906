/* SPDX-License-Identifier: Apache-2.0 */
/* report.json's calibration.fit and registration.start: see report_parts.h.
 * Presentation of what the job found (ra_check_calibrate's fit_findings,
 * ra_reg_starts); nothing is computed. */
#include "output/report.h"
#include "output/report_parts.h"

#include <cjson/cJSON.h>
#include <math.h>

static cJSON *num_or_null(double v) { return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull(); }

static cJSON *step_fit(const struct ra_step_result *s)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddItemToObject(o, "chi2", num_or_null(s->chi2));
	cJSON_AddItemToObject(o, "dof", num_or_null(s->dof));
	cJSON_AddItemToObject(o, "p_value", num_or_null(s->p_value));
	cJSON_AddBoolToObject(o, "poor_fit", s->poor_fit);
	return o;
}

cJSON *ra_report_fit_json(const struct ra_check_result *r)
{
	cJSON *o = cJSON_CreateObject(), *rows = cJSON_CreateArray(), *st = cJSON_CreateObject();
	cJSON_AddItemToObject(o, "step1", step_fit(&r->s1));
	cJSON_AddItemToObject(o, "step2", step_fit(&r->s2));
	cJSON_AddNumberToObject(o, "poor_fit_p", RA_POOR_FIT_P);
	cJSON_AddNumberToObject(o, "poor_fit_chi2_per_dof", RA_POOR_FIT_RATIO);
	if (r->fit_reason[0])
		cJSON_AddStringToObject(o, "poor_fit_reason", r->fit_reason);
	else
		cJSON_AddNullToObject(o, "poor_fit_reason");
	for (size_t k = 0; k < r->n_rejected; k++)
		cJSON_AddItemToArray(rows, cJSON_CreateNumber((double)(r->rejected[k] + 1)));
	cJSON_AddItemToObject(o, "rejected_rows", rows);
	cJSON_AddNumberToObject(st, "tried", r->starts);
	cJSON_AddNumberToObject(st, "won", r->start);
	cJSON_AddNumberToObject(st, "theta_z_deg", r->start_tz * 180.0 / M_PI);
	cJSON_AddItemToObject(o, "start", st);
	return o;
}

cJSON *ra_report_start_json(const struct ra_reg_start *s)
{
	cJSON *o = cJSON_CreateObject(), *p = cJSON_CreateArray();
	cJSON_AddNumberToObject(o, "tried", s->tried);
	cJSON_AddNumberToObject(o, "won", s->won);
	cJSON_AddNumberToObject(o, "theta_z_deg", s->theta_z * 180.0 / M_PI);
	cJSON_AddNumberToObject(o, "configured_theta_z_deg", s->configured_theta_z * 180.0 / M_PI);
	for (unsigned k = 0; k < s->tried && k < RA_REG_STARTS; k++)
		cJSON_AddItemToArray(p, cJSON_CreateNumber((double)s->poses[k]));
	cJSON_AddItemToObject(o, "poses", p);
	if (s->won)
		cJSON_AddStringToObject(o, "warning", s->note);
	else
		cJSON_AddNullToObject(o, "warning");
	return o;
}

/* registration.start: what ra_reg_starts did (a report without one was
 * registered once, from the configured start: the core's). */
cJSON *ra_report_reg_start_json(const struct ra_check_result *r)
{
	struct ra_reg_start once;
	const struct ra_reg_start *s = r->reg_start;
	if (!s) {
		if (!r->core)
			return NULL;
		ra_reg_start_once(r->core, &once);
		s = &once;
	}
	return ra_report_start_json(s);
}
