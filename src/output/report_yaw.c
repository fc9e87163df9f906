/* SPDX-License-Identifier: Apache-2.0 */
/* The report's yaw section (report.json's `yaw`, report.html's "Yaw"):
 * the job's numbers (job/yaw.c) as they are, nothing recomputed. */
#include "output/report_parts.h"
#include "output/svg.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>

#define out ra_svg_printf

static void num(cJSON *o, const char *key, double v)
{
	if (isfinite(v))
		cJSON_AddNumberToObject(o, key, v);
	else
		cJSON_AddNullToObject(o, key);
}

cJSON *ra_report_yaw_json(const struct ra_yaw_result *y)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddBoolToObject(o, "measured", y->measured);
	cJSON_AddStringToObject(o, "status", y->status == RA_VERDICT_NONE ? "not_measured" : ra_verdict_name(y->status));
	cJSON_AddStringToObject(o, "reference", "thrust line");
	if (y->reason_code && y->reason_code[0]) {
		cJSON_AddStringToObject(o, "reason", y->reason_code);
		cJSON_AddStringToObject(o, "message", y->reason);
	} else {
		cJSON_AddNullToObject(o, "reason");
	}
	num(o, "yaw_deg", y->yaw_deg);
	num(o, "yaw_sigma_deg", y->sigma_deg);
	num(o, "crlb_sigma_deg", y->crlb_sigma_deg);
	num(o, "tolerance_deg", y->tolerance_deg);
	num(o, "k_sigma", y->k_sigma);
	if (y->measured)
		cJSON_AddStringToObject(o, "correction", y->correction);
	if (y->advice[0])
		cJSON_AddStringToObject(o, "advice", y->advice);
	cJSON *d = cJSON_AddObjectToObject(o, "drive");
	num(d, "from", y->from);
	num(d, "to", y->to);
	num(d, "duration_s", y->duration_s);
	num(d, "speed_mps", y->speed_mps);
	num(d, "speed_sigma_mps", y->speed_sigma_mps);
	num(d, "distance_m", y->distance_m);
	num(d, "turn_deg_per_m", y->turn_deg_per_m);
	num(d, "heading_change_deg", y->heading_change_deg);
	cJSON_AddNumberToObject(d, "turn_stretches", y->turn_stretches);
	num(d, "segment_shift_deg", y->segment_shift_deg);
	cJSON *seg = cJSON_AddArrayToObject(d, "segment_yaw_deg");
	for (int k = 0; k < RA_YAW_SEGMENTS; k++)
		cJSON_AddItemToArray(seg, isfinite(y->segment_yaw_deg[k]) ? cJSON_CreateNumber(y->segment_yaw_deg[k])
									   : cJSON_CreateNull());
	cJSON *f = cJSON_AddObjectToObject(o, "fit");
	cJSON_AddNumberToObject(f, "detections", (double)y->detections);
	cJSON_AddNumberToObject(f, "used", (double)y->used);
	cJSON_AddNumberToObject(f, "rejected", (double)y->rejected);
	cJSON_AddNumberToObject(f, "dropped", (double)y->dropped);
	num(f, "rms_mps", y->rms_mps);
	num(f, "chi2", y->chi2);
	num(f, "range_rate_sigma_mps", y->rr_sigma_mps);
	num(f, "azimuth_sigma_deg", y->az_sigma_deg);
	cJSON_AddStringToObject(f, "model", "v_r = -v cos(azimuth + yaw), RANSAC then weighted LM, CRLB sigma");
	return o;
}

/* v_r against azimuth: the static detections, the rejected ones and the fit. */
static void yaw_figure(struct ra_svg_buf *b, const struct ra_yaw_result *y)
{
	size_t n = y->n_fig, nc = 141;
	double *buf = malloc(sizeof(double) * (4 * n + 2 * nc));
	if (!buf || !n) {
		free(buf);
		return;
	}
	double *xi = buf, *yi = buf + n, *xo = buf + 2 * n, *yo = buf + 3 * n, *xc = buf + 4 * n, *yc = xc + nc;
	size_t ni = 0, no = 0;
	for (size_t i = 0; i < n; i++) {
		if (y->fig_in[i])
			xi[ni] = y->fig_az[i], yi[ni++] = y->fig_rr[i];
		else
			xo[no] = y->fig_az[i], yo[no++] = y->fig_rr[i];
	}
	size_t m = 0;
	for (size_t k = 0; k < nc && isfinite(y->yaw_deg); k++, m++) {
		xc[m] = -70.0 + 140.0 * (double)k / (double)(nc - 1);
		yc[m] = -y->speed_mps * cos((xc[m] + y->yaw_deg) * M_PI / 180.0);
	}
	struct ra_svg_series s[3] = {{xi, yi, ni, "#1f77b4", "static (used)"},
				     {xo, yo, no, "#d62728", "rejected (moving, ghosts)"},
				     {xc, yc, m, "#000000", "fit"}};
	ra_svg_scatter(b, &(struct ra_svg_scatter){.title = "Yaw: radial velocity against azimuth during the drive",
						   .xlabel = "azimuth [deg]", .ylabel = "range rate [m/s]"},
		       s, m ? 3 : 2);
	free(buf);
}

void ra_report_yaw_html(struct ra_svg_buf *b, const struct ra_yaw_result *y)
{
	out(b, "<div class='box' id='yaw'><h2>Yaw against the thrust line (radar Doppler)</h2>");
	if (y->measured)
		out(b, "<p><b>%s</b>: yaw <b>%+.2f&deg; &plusmn; %.2f&deg;</b> against a tolerance of &plusmn;%.1f&deg; (decided at "
		       "%.0f&sigma;). %s</p><p id='yaw-correction'>Correction: %s.</p>",
		    ra_verdict_name(y->status), y->yaw_deg, y->sigma_deg, y->tolerance_deg, y->k_sigma, y->advice,
		    y->correction);
	else
		out(b, "<p><b>%s</b>: %s. %s</p>", y->status == RA_VERDICT_NONE ? "NOT MEASURED" : "INCONCLUSIVE", y->reason,
		    y->advice);
	if (y->detections)
		out(b, "<p>Drive: %.1f s, %.2f m/s, %.0f m; turn %.2f&deg;/m (LiDAR, %u stretches), quarters' largest departure "
		       "%.2f&deg;. Fit: %zu detections, %zu static used, %zu rejected, RMS %.3f m/s (noise model %.3f m/s, "
		       "%.2f&deg;).</p>",
		    y->duration_s, y->speed_mps, y->distance_m, y->turn_deg_per_m, y->turn_stretches, y->segment_shift_deg,
		    y->detections, y->used, y->rejected, y->rms_mps, y->rr_sigma_mps, y->az_sigma_deg);
	out(b, "</div>\n");
	if (y->n_fig) {
		out(b, "<div class='figs'>");
		yaw_figure(b, y);
		out(b, "</div>");
	}
}
