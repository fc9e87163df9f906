/* SPDX-License-Identifier: Apache-2.0 */
/* The report's yaw section (report.json's `yaw`, report.html's "Yaw"):
 * the job's numbers (job/yaw.c) as they are, nothing recomputed. */
#include "output/report_parts.h"
#include "output/svg.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define out ra_svg_printf

static void num(cJSON *o, const char *key, double v)
{
	if (isfinite(v))
		cJSON_AddNumberToObject(o, key, v);
	else
		cJSON_AddNullToObject(o, key);
}

/* A yaw's or a path's reason: its code and message, or null when it has none. */
static void reason_json(cJSON *o, const char *code, const char *message)
{
	if (code && code[0]) {
		cJSON_AddStringToObject(o, "reason", code);
		cJSON_AddStringToObject(o, "message", message);
	} else {
		cJSON_AddNullToObject(o, "reason");
	}
}

/* The drive's four quarters' yaw, null where a quarter had too little. */
static void segments_json(cJSON *o, const double *seg_deg)
{
	cJSON *seg = cJSON_AddArrayToObject(o, "segment_yaw_deg");
	for (int k = 0; k < RA_YAW_SEGMENTS; k++)
		cJSON_AddItemToArray(seg, isfinite(seg_deg[k]) ? cJSON_CreateNumber(seg_deg[k]) : cJSON_CreateNull());
}

static void path_json(cJSON *o, const struct ra_yaw_path *p)
{
	cJSON_AddBoolToObject(o, "attempted", p->attempted);
	cJSON_AddBoolToObject(o, "measured", p->measured);
	reason_json(o, p->reason_code, p->reason);
	num(o, "yaw_deg", p->yaw_deg);
	num(o, "sigma_deg", p->sigma_deg);
}

/* The LiDAR path: its outcome and the scan matching's numbers. */
static cJSON *lidar_json(const struct ra_yaw_result *y)
{
	const struct ra_yaw_lidar *l = &y->lid;
	cJSON *o = cJSON_CreateObject();
	path_json(o, &y->lidar);
	cJSON_AddNumberToObject(o, "keyframes", (double)l->keyframes);
	cJSON_AddNumberToObject(o, "pairs", (double)l->pairs);
	cJSON_AddNumberToObject(o, "used", (double)l->used);
	cJSON_AddNumberToObject(o, "rejected", (double)l->rejected);
	cJSON_AddNumberToObject(o, "failed", (double)l->failed);
	num(o, "direction_deg", l->direction_deg);
	num(o, "direction_sigma_deg", l->direction_sigma_deg);
	num(o, "scatter_sigma_deg", l->scatter_sigma_deg);
	num(o, "calibration_sigma_deg", l->calib_sigma_deg);
	num(o, "speed_mps", l->speed_mps);
	num(o, "distance_m", l->distance_m);
	num(o, "duration_s", l->duration_s);
	num(o, "lateral_rms_m", l->lateral_rms_m);
	num(o, "heading_change_deg", l->heading_change_deg);
	num(o, "turn_deg_per_m", l->turn_deg_per_m);
	cJSON_AddNumberToObject(o, "turn_stretches", l->turn_stretches);
	num(o, "segment_shift_deg", l->segment_shift_deg);
	segments_json(o, l->segment_yaw_deg);
	cJSON_AddStringToObject(o, "model", "planar point-to-line ICP between keyframes every 5 revolutions, points "
				"0.25-2.5 m above the ground plane in 0.2 m cells; direction from the summed translations, "
				"sigma from their lateral scatter (+) the floor (+) the calibration's angles");
	return o;
}

/* Both paths, their difference and their combination. */
static void paths_json(cJSON *o, const struct ra_yaw_result *y)
{
	cJSON_AddStringToObject(o, "judged", y->judged ? y->judged : "");
	cJSON *r = cJSON_AddObjectToObject(o, "radar");
	path_json(r, &y->radar);
	num(r, "azimuth_plane_yaw_deg", y->radar_azimuth_yaw_deg);
	num(r, "projected_yaw_deg", y->radar_projected_yaw_deg);
	num(r, "tilt_correction_deg", y->radar_tilt_correction_deg);
	num(r, "tilt_sigma_deg", y->radar_tilt_sigma_deg);
	num(r, "world_height_m", y->radar_world_height_m);
	num(r, "world_height_sigma_m", y->radar_world_height_sigma_m);
	if (isfinite(y->radar_azimuth_yaw_deg))
		cJSON_AddStringToObject(r, "tilt_model", "the azimuth plane's psi taken to the ground plane with the "
					"calibration's ground normal, then corrected for the elevations the 2D radar does not "
					"measure: a static world world_height_m above the radar (the prior 0 +- 0.5 m with, "
					"for a radar pitched 1 deg or more, the range rates' constant, about -1.5*v*pitch*sin(elevation)); "
					"tilt_sigma_deg, in sigma_deg, is the change for that height +- its sigma");
	cJSON_AddItemToObject(o, "lidar", lidar_json(y));
	num(o, "difference_deg", y->difference_deg);
	num(o, "difference_sigma_deg", y->difference_sigma_deg);
	cJSON *c = cJSON_AddObjectToObject(o, "combined");
	num(c, "yaw_deg", y->combined_yaw_deg);
	num(c, "sigma_deg", y->combined_sigma_deg);
	cJSON_AddStringToObject(c, "method", "inverse-variance weighted mean of the radar and LiDAR paths");
}

cJSON *ra_report_yaw_json(const struct ra_yaw_result *y)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddBoolToObject(o, "measured", y->measured);
	cJSON_AddStringToObject(o, "status", y->status == RA_VERDICT_NONE ? "not_measured" : ra_verdict_name(y->status));
	cJSON_AddStringToObject(o, "reference", "thrust line");
	reason_json(o, y->reason_code, y->reason);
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
	if (y->straightness_source)
		cJSON_AddStringToObject(d, "straightness_source", y->straightness_source);
	else
		cJSON_AddNullToObject(d, "straightness_source");
	num(d, "curve_bias_deg", y->curve_bias_deg);
	num(d, "max_curve_bias_deg", y->max_curve_bias_deg);
	num(d, "segment_shift_deg", y->segment_shift_deg);
	segments_json(d, y->segment_yaw_deg);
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
	paths_json(o, y);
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

static void path_row(struct ra_svg_buf *b, const char *who, const struct ra_yaw_path *p, const char *what)
{
	if (p->measured)
		out(b, "<tr><td>%s</td><td>%+.3f&deg;</td><td>%.3f&deg;</td><td>%s</td></tr>", who, p->yaw_deg, p->sigma_deg,
		    what);
	else
		out(b, "<tr><td>%s</td><td colspan='2'>not measured</td><td>%s</td></tr>", who, p->reason);
}

/* The two paths side by side, their difference and what was judged. */
static void paths_html(struct ra_svg_buf *b, const struct ra_yaw_result *y)
{
	char w[200];
	const struct ra_yaw_lidar *l = &y->lid;
	out(b, "<table id='yaw-paths'><tr><th>path</th><th>yaw</th><th>&sigma;</th><th>on</th></tr>");
	if (isfinite(y->radar_tilt_sigma_deg) && y->radar_tilt_sigma_deg >= 0.0005)
		snprintf(w, sizeof w, "%zu static detections (on the radar's azimuth plane %+.3f&deg;; the tilt's "
			 "unmeasured elevations %+.3f&deg;, &sigma; %.3f&deg; of it)", y->used, y->radar_azimuth_yaw_deg,
			 y->radar_tilt_correction_deg, y->radar_tilt_sigma_deg);
	else
		snprintf(w, sizeof w, "%zu static detections (on the radar's azimuth plane %+.3f&deg;)", y->used,
			 y->radar_azimuth_yaw_deg);
	path_row(b, "radar Doppler", &y->radar, w);
	snprintf(w, sizeof w, "%zu of %zu keyframe pairs over %.0f m; direction &sigma; %.3f&deg;, calibration's %.3f&deg;",
		 l->used, l->pairs, l->distance_m, l->direction_sigma_deg, l->calib_sigma_deg);
	path_row(b, "LiDAR motion", &y->lidar, w);
	if (isfinite(y->difference_deg))
		out(b, "<tr><td>LiDAR &minus; radar</td><td>%+.3f&deg;</td><td>%.3f&deg;</td><td>%s</td></tr>",
		    y->difference_deg, y->difference_sigma_deg,
		    y->reason_code && !strcmp(y->reason_code, "paths_disagree") ? "disagree" : "agree");
	if (isfinite(y->combined_yaw_deg))
		out(b, "<tr><td>combined</td><td>%+.3f&deg;</td><td>%.3f&deg;</td><td>inverse-variance mean</td></tr>",
		    y->combined_yaw_deg, y->combined_sigma_deg);
	out(b, "</table><p>Judged: %s.</p>", y->judged && y->judged[0] ? y->judged : "none");
}

void ra_report_yaw_html(struct ra_svg_buf *b, const struct ra_yaw_result *y)
{
	out(b, "<div class='box' id='yaw'><h2>Yaw against the thrust line (radar Doppler, LiDAR motion)</h2>");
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
	paths_html(b, y);
	out(b, "</div>\n");
	if (y->n_fig) {
		out(b, "<div class='figs'>");
		yaw_figure(b, y);
		out(b, "</div>");
	}
}
