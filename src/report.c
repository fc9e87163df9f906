/* report.json and report.html. The plots are plain SVG drawn here: a
 * histogram, a scatter with an optional curve; no script, no external file,
 * so the report opens offline in any browser. */
#include "radalign/atomic_file.h"
#include "radalign/core.h"
#include "radalign/report.h"
#include "radalign/model.h"
#include "radalign/version.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define DEG (M_PI / 180.0)

struct buf {
	char *p;
	size_t n, cap;
	int oom;
};

static void out(struct buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void out(struct buf *b, const char *fmt, ...)
{
	va_list ap;
	for (;;) {
		va_start(ap, fmt);
		int k = vsnprintf(b->p ? b->p + b->n : NULL, b->p ? b->cap - b->n : 0, fmt, ap);
		va_end(ap);
		if (k < 0)
			return;
		if (b->p && b->n + (size_t)k < b->cap) {
			b->n += (size_t)k;
			return;
		}
		size_t cap = b->cap ? b->cap * 2 : 1 << 16;
		while (cap < b->n + (size_t)k + 1)
			cap *= 2;
		char *q = realloc(b->p, cap);
		if (!q) {
			b->oom = 1;
			return;
		}
		b->p = q;
		b->cap = cap;
	}
}

#define W 420
#define H 260
#define ML 50
#define MB 36
#define MR 28 /* right margin: the last x tick label is centred on the axis end */

struct series {
	const double *x, *y;
	size_t n;
	const char *color, *label;
};

static void axes(struct buf *b, const char *title, const char *xl, const char *yl, double x0, double x1, double y0,
		 double y1)
{
	out(b, "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' viewBox='0 0 %d %d'>"
	       "<rect width='100%%' height='100%%' fill='white'/>"
	       "<text x='%d' y='14' font-size='13' font-family='sans-serif'>%s</text>"
	       "<line x1='%d' y1='%d' x2='%d' y2='%d' stroke='black'/><line x1='%d' y1='%d' x2='%d' y2='%d' stroke='black'/>",
	    W, H, W, H, ML, title, ML, H - MB, W - MR, H - MB, ML, 20, ML, H - MB);
	for (int i = 0; i <= 4; i++) {
		double xv = x0 + (x1 - x0) * i / 4, yv = y0 + (y1 - y0) * i / 4;
		int px = ML + (W - MR - ML) * i / 4, py = H - MB - (H - MB - 20) * i / 4;
		out(b, "<text x='%d' y='%d' font-size='10' text-anchor='middle' font-family='sans-serif'>%.3g</text>", px,
		    H - MB + 13, xv);
		out(b, "<text x='%d' y='%d' font-size='10' text-anchor='end' font-family='sans-serif'>%.3g</text>", ML - 3, py + 3,
		    yv);
	}
	out(b, "<text x='%d' y='%d' font-size='11' text-anchor='middle' font-family='sans-serif'>%s</text>", (ML + W) / 2,
	    H - 6, xl);
	out(b, "<text x='12' y='%d' font-size='11' font-family='sans-serif' transform='rotate(-90 12 %d)' "
	       "text-anchor='middle'>%s</text>", H / 2, H / 2, yl);
}

static double sx(double v, double x0, double x1) { return ML + (W - MR - ML) * (v - x0) / (x1 - x0); }
static double sy(double v, double y0, double y1) { return H - MB - (H - MB - 20) * (v - y0) / (y1 - y0); }

static void range_of(const double *v, size_t n, double *lo, double *hi)
{
	*lo = INFINITY, *hi = -INFINITY;
	for (size_t i = 0; i < n; i++)
		if (isfinite(v[i]))
			*lo = fmin(*lo, v[i]), *hi = fmax(*hi, v[i]);
	if (!isfinite(*lo))
		*lo = 0, *hi = 1;
	if (*hi - *lo < 1e-12)
		*lo -= 0.5, *hi += 0.5;
}

/* Overlaid histograms of several value sets on one axis. */
static void histogram(struct buf *b, const char *title, const char *xl, const struct series *s, int ns, int bins)
{
	double lo = INFINITY, hi = -INFINITY;
	for (int k = 0; k < ns; k++) {
		double a, c;
		range_of(s[k].x, s[k].n, &a, &c);
		lo = fmin(lo, a), hi = fmax(hi, c);
	}
	int cnt[8][64] = {{0}}, top = 1;
	for (int k = 0; k < ns && k < 8; k++)
		for (size_t i = 0; i < s[k].n; i++) {
			if (!isfinite(s[k].x[i]))
				continue;
			int j = (int)((s[k].x[i] - lo) / (hi - lo) * bins);
			j = j < 0 ? 0 : j >= bins ? bins - 1 : j;
			if (++cnt[k][j] > top)
				top = cnt[k][j];
		}
	top = (top + 3) / 4 * 4; /* four whole-number ticks */
	axes(b, title, xl, "count", lo, hi, 0, top);
	for (int k = 0; k < ns && k < 8; k++) {
		for (int j = 0; j < bins; j++) {
			if (!cnt[k][j])
				continue;
			double x = sx(lo + (hi - lo) * j / bins, lo, hi), x2 = sx(lo + (hi - lo) * (j + 1) / bins, lo, hi);
			double y = sy(cnt[k][j], 0, top);
			out(b, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='%s' fill-opacity='0.45'/>", x, y,
			    x2 - x, (H - MB) - y, s[k].color);
		}
		out(b, "<text x='%d' y='%d' font-size='11' fill='%s' font-family='sans-serif'>%s</text>", W - 150, 30 + 14 * k,
		    s[k].color, s[k].label);
	}
	out(b, "</svg>\n");
}

/* A blue-to-red ramp for a value in [0, 1]. */
static void ramp(double f, char out_[8])
{
	f = f < 0 ? 0 : f > 1 ? 1 : f;
	snprintf(out_, 8, "#%02x%02x%02x", (int)(40 + 200 * f), (int)(60 + 60 * (1 - fabs(2 * f - 1))), (int)(220 - 190 * f));
}

/* color_by: a value per point of series 0 coloured on a ramp (NULL: the
 * series' colour); box: a rectangle x0 x1 y0 y1 drawn dashed and kept in view. */
static void scatter2(struct buf *b, const char *title, const char *xl, const char *yl, const struct series *s, int ns,
		     const double *curve, int ncurves, const double *color_by, const double *box)
{
	double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
	for (int k = 0; k < ns; k++) {
		double a, c;
		range_of(s[k].x, s[k].n, &a, &c);
		x0 = fmin(x0, a), x1 = fmax(x1, c);
		range_of(s[k].y, s[k].n, &a, &c);
		y0 = fmin(y0, a), y1 = fmax(y1, c);
	}
	if (box) {
		x0 = fmin(x0, box[0]), x1 = fmax(x1, box[1]), y0 = fmin(y0, box[2]), y1 = fmax(y1, box[3]);
	}
	/* a margin so no point sits on an axis */
	double mx = 0.04 * (x1 - x0), my = 0.04 * (y1 - y0);
	x0 -= mx, x1 += mx, y0 -= my, y1 += my;
	axes(b, title, xl, yl, x0, x1, y0, y1);
	if (box)
		out(b, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='none' stroke='#555' stroke-dasharray='4 3'/>",
		    sx(box[0], x0, x1), sy(box[3], y0, y1), sx(box[1], x0, x1) - sx(box[0], x0, x1),
		    sy(box[2], y0, y1) - sy(box[3], y0, y1));
	double c0 = INFINITY, c1 = -INFINITY;
	if (color_by)
		range_of(color_by, s[0].n, &c0, &c1);
	for (int k = 0; k < ns; k++) {
		for (size_t i = 0; i < s[k].n; i++) {
			if (!isfinite(s[k].x[i]) || !isfinite(s[k].y[i]))
				continue;
			char col[8];
			snprintf(col, sizeof col, "%s", s[k].color);
			if (color_by && k == 0 && isfinite(color_by[i]))
				ramp((color_by[i] - c0) / (c1 - c0), col);
			out(b, "<circle cx='%.1f' cy='%.1f' r='2.4' fill='%s' fill-opacity='0.8'/>", sx(s[k].x[i], x0, x1),
			    sy(s[k].y[i], y0, y1), col);
		}
		out(b, "<text x='%d' y='%d' font-size='11' fill='%s' font-family='sans-serif'>%s</text>", W - 160, 30 + 14 * k,
		    s[k].color, s[k].label);
	}
	if (color_by) {
		char lo_c[8], hi_c[8];
		ramp(0, lo_c), ramp(1, hi_c);
		out(b, "<text x='%d' y='44' font-size='10' font-family='sans-serif'><tspan fill='%s'>&#9679; %.1f</tspan> "
		       "<tspan fill='%s'>&#9679; %.1f dBm&#178;</tspan></text>", W - 160, lo_c, c0, hi_c, c1);
	}
	/* curves c2·x² + c0, in the series' colours */
	for (int k = 0; k < ncurves && k < ns; k++) {
		out(b, "<polyline fill='none' stroke='%s' stroke-width='1.5' points='", s[k].color);
		for (int i = 0; i <= 40; i++) {
			double x = x0 + (x1 - x0) * i / 40, y = curve[2 * k + 1] * x * x + curve[2 * k];
			if (y >= y0 && y <= y1)
				out(b, "%.1f,%.1f ", sx(x, x0, x1), sy(y, y0, y1));
		}
		out(b, "'/>");
	}
	out(b, "</svg>\n");
}

static void scatter(struct buf *b, const char *title, const char *xl, const char *yl, const struct series *s, int ns,
		    const double *curve, int ncurves)
{
	scatter2(b, title, xl, yl, s, ns, curve, ncurves, NULL, NULL);
}

/* Least squares y = c0 + c2·x² (the RCS curve's form) over finite pairs. */
static void fit_curve(const double *x, const double *y, size_t n, double *c0, double *c2)
{
	double s1 = 0, su = 0, suu = 0, sy_ = 0, suy = 0;
	for (size_t i = 0; i < n; i++) {
		if (!isfinite(x[i]) || !isfinite(y[i]))
			continue;
		double u = x[i] * x[i];
		s1 += 1, su += u, suu += u * u, sy_ += y[i], suy += u * y[i];
	}
	double det = s1 * suu - su * su;
	if (s1 < 2 || fabs(det) < 1e-12) {
		*c0 = s1 ? sy_ / s1 : 0, *c2 = 0;
		return;
	}
	*c2 = (s1 * suy - su * sy_) / det;
	*c0 = (sy_ - *c2 * su) / s1;
}

static cJSON *calib_json(const double *c, const double *sigma)
{
	static const char *const n[6] = {"p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x"};
	cJSON *o = cJSON_CreateObject();
	for (int k = 0; k < 6; k++) {
		cJSON *p = cJSON_CreateObject();
		double sc = k >= 3 ? 1 / DEG : 1;
		cJSON_AddNumberToObject(p, "value", c[k] * sc);
		if (sigma && isfinite(sigma[k]))
			cJSON_AddNumberToObject(p, "sigma", sigma[k] * sc);
		cJSON_AddStringToObject(p, "unit", k >= 3 ? "deg" : "m");
		cJSON_AddItemToObject(o, n[k], p);
	}
	return o;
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

static const char *camera_status(const struct ra_camera_result *c)
{
	return c->rc == 0 ? "solved" : c->rc == -ENODATA ? "too_few_poses" : c->rc == -EDOM ? "not_converged" : "no_camera";
}

/* The camera section: its frames and groups from the core, its calibration. */
static cJSON *camera_json(const struct ra_check_result *r)
{
	const struct ra_camera_result *c = &r->cam;
	cJSON *o = cJSON_CreateObject();
	cJSON_AddStringToObject(o, "status", camera_status(c));
	if (c->rc)
		cJSON_AddStringToObject(o, "message", c->message);
	const struct ra_core *k = r->core;
	if (k && k->camera) {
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
	cJSON_AddNumberToObject(o, "poses", (double)c->n);
	if (c->rc == 0) {
		double s1sig[6], s2sig[6] = {NAN, NAN, NAN, NAN, NAN, NAN};
		for (int i = 0; i < 6; i++)
			s1sig[i] = c->f1.crlb_sigma[i];
		s2sig[RA_PZ] = c->f2.crlb_sigma[0], s2sig[RA_TY] = c->f2.crlb_sigma[1], s2sig[RA_TX] = c->f2.crlb_sigma[2];
		cJSON *cal = cJSON_CreateObject();
		cJSON_AddItemToObject(cal, "step1", calib_json(c->s1.calib, s1sig));
		cJSON_AddItemToObject(cal, "step2", calib_json(c->s2.calib, s2sig));
		cJSON_AddItemToObject(cal, "final", calib_json(c->calib, c->sigma));
		cJSON_AddNumberToObject(cal, "rcs_c0_dbsm", c->s2.curve[0]);
		cJSON_AddNumberToObject(cal, "rcs_c2_dbsm_per_deg2", c->s2.curve[1]);
		cJSON_AddStringToObject(cal, "step1_status", ra_lm_status_name(c->s1.status));
		cJSON_AddStringToObject(cal, "step2_status", ra_lm_status_name(c->s2.status));
		cJSON_AddNumberToObject(cal, "step1_rms_m", c->s1.rms);
		cJSON_AddNumberToObject(cal, "step2_rms_dbsm", c->s2.rms);
		cJSON_AddStringToObject(cal, "sigma_source", "crlb");
		cJSON_AddItemToObject(o, "calibration", cal);
		cJSON *idn = cJSON_CreateObject();
		cJSON_AddStringToObject(idn, "verdict", ra_ident_name(c->id1));
		cJSON_AddStringToObject(idn, "message", c->ident_msg);
		cJSON_AddNumberToObject(idn, "rank", c->f1.rank);
		cJSON_AddNumberToObject(idn, "condition_number", isfinite(c->f1.condition) ? c->f1.condition : -1);
		cJSON_AddItemToObject(o, "identifiability", idn);
	}
	return o;
}

/* The camera's short section of the HTML. */
static void camera_html(struct buf *b, const struct ra_check_result *r)
{
	const struct ra_camera_result *c = &r->cam;
	const struct ra_core *k = r->core;
	out(b, "<h2>Camera (in the radar frame)</h2>");
	if (k && k->camera)
		out(b, "<p>%lu frames, the target found in %lu; %llu rest groups, %zu accepted as camera poses; radar "
			"cycles paired up to %.3f s from a frame.</p>", k->cam_stats.frames, k->cam_stats.found,
		    (unsigned long long)k->cam_reg.stats.groups, c->n, k->cam_reg.stats.max_offset_s);
	if (c->rc) {
		out(b, "<p>Not calibrated: ");
		for (const char *q = c->message; *q; q++) /* the message is ours, but keep the page well formed */
			out(b, "%s", *q == '<' ? "&lt;" : *q == '>' ? "&gt;" : *q == '&' ? "&amp;" : (char[2]){*q, 0});
		out(b, "</p>");
		return;
	}
	static const char *const names[6] = {"p_x [m]", "p_y [m]", "p_z [m]", "&theta;z [&deg;]", "&theta;y [&deg;]",
					     "&theta;x [&deg;]"};
	out(b, "<table><tr><th></th><th>final</th><th>&sigma; (CRLB)</th></tr>");
	for (int i = 0; i < 6; i++) {
		double sc = i >= 3 ? 1 / DEG : 1;
		out(b, "<tr><th>%s</th><td>%.4f</td><td>%.4f</td></tr>", names[i], c->calib[i] * sc, c->sigma[i] * sc);
	}
	out(b, "</table><p>p_x, p_y, &theta;z from step 1, p_z, &theta;y, &theta;x from step 2. Identifiability: %s. "
		"The verdict above uses the LiDAR only.</p>", c->ident_msg);
}

int ra_report_write(const struct ra_check_result *r, const char *dir, char *err, size_t errlen)
{
	/* the final σ of each parameter: bootstrap when run, else the CRLB of its step */
	double sig[6];
	for (int k = 0; k < 6; k++)
		sig[k] = sqrt(r->cov6[k * 7]);

	cJSON *root = cJSON_CreateObject();
	cJSON_AddNumberToObject(root, "schema_version", 1);
	cJSON_AddStringToObject(root, "program", "radalign check");
	cJSON_AddStringToObject(root, "version", RA_VERSION);
	cJSON *in = cJSON_CreateObject();
	cJSON_AddStringToObject(in, "config", r->config);
	cJSON_AddStringToObject(in, "can", r->can);
	cJSON_AddStringToObject(in, "lidar", r->lidar);
	if (r->cam.present && r->camera)
		cJSON_AddStringToObject(in, "camera", r->camera);
	cJSON_AddItemToObject(root, "inputs", in);
	cJSON_AddItemToObject(root, "verdict", verdict_json(&r->verdict));
	if (r->man_rc == 0)
		cJSON_AddItemToObject(root, "verdict_man_baseline", verdict_json(&r->verdict_man));
	cJSON *cal = cJSON_CreateObject();
	double s1sig[6], s2sig[6] = {NAN, NAN, NAN, NAN, NAN, NAN};
	for (int k = 0; k < 6; k++)
		s1sig[k] = r->f1.crlb_sigma[k];
	s2sig[RA_PZ] = r->f2.crlb_sigma[0], s2sig[RA_TY] = r->f2.crlb_sigma[1], s2sig[RA_TX] = r->f2.crlb_sigma[2];
	cJSON_AddItemToObject(cal, "step1", calib_json(r->s1.calib, s1sig));
	cJSON_AddItemToObject(cal, "step2", calib_json(r->s2.calib, s2sig));
	cJSON_AddItemToObject(cal, "final", calib_json(r->calib, sig));
	cJSON_AddNumberToObject(cal, "rcs_c0_dbsm", r->s2.curve[0]);
	cJSON_AddNumberToObject(cal, "rcs_c2_dbsm_per_deg2", r->s2.curve[1]);
	cJSON_AddStringToObject(cal, "step1_status", ra_lm_status_name(r->s1.status));
	cJSON_AddStringToObject(cal, "step2_status", ra_lm_status_name(r->s2.status));
	cJSON_AddNumberToObject(cal, "step1_rms_m", r->s1.rms);
	cJSON_AddNumberToObject(cal, "step2_rms_dbsm", r->s2.rms);
	cJSON_AddStringToObject(cal, "sigma_source", r->boot.used ? "bootstrap" : "crlb");
	cJSON_AddItemToObject(root, "calibration", cal);
	cJSON *idn = cJSON_CreateObject();
	cJSON_AddStringToObject(idn, "verdict", ra_ident_name(r->id1));
	cJSON_AddStringToObject(idn, "message", r->ident_msg);
	cJSON_AddNumberToObject(idn, "rank", r->f1.rank);
	cJSON_AddNumberToObject(idn, "condition_number", isfinite(r->f1.condition) ? r->f1.condition : -1);
	cJSON_AddItemToObject(root, "identifiability", idn);
	cJSON *bt = cJSON_CreateObject();
	cJSON_AddNumberToObject(bt, "runs", r->boot.runs);
	cJSON_AddNumberToObject(bt, "used", r->boot.used);
	cJSON_AddItemToObject(root, "bootstrap", bt);
	cJSON *gd = cJSON_CreateObject();
	cJSON_AddNumberToObject(gd, "revolutions", r->ground.total);
	cJSON_AddNumberToObject(gd, "used", r->ground.used);
	cJSON_AddNumberToObject(gd, "outliers", r->ground.outliers);
	cJSON_AddNumberToObject(gd, "low_share", r->ground.low_share);
	cJSON_AddNumberToObject(gd, "drive_from", r->drive_from);
	cJSON_AddItemToObject(gd, "normal_lidar", cJSON_CreateDoubleArray(r->ground.n, 3));
	cJSON_AddItemToObject(gd, "normal_radar", cJSON_CreateDoubleArray(r->mis.n_radar, 3));
	cJSON_AddNumberToObject(gd, "spread_deg", r->ground.spread_deg);
	cJSON_AddItemToObject(root, "ground", gd);
	cJSON_AddNumberToObject(root, "correspondences", (double)r->n);
	if (r->cam.present)
		cJSON_AddItemToObject(root, "camera", camera_json(r));
	char *js = cJSON_Print(root);
	cJSON_Delete(root);
	if (!js) {
		snprintf(err, errlen, "out of memory");
		return -ENOMEM;
	}
	int rc = ra_write_atomic(dir, "report.json", js, strlen(js), err, errlen);
	free(js);
	if (rc)
		return rc;

	/* the HTML */
	struct buf b = {0};
	const struct ra_verdict *v = &r->verdict;
	const char *col = v->status == RA_VERDICT_PASS ? "#1a7f37" : v->status == RA_VERDICT_FAIL ? "#cf222e" : "#9a6700";
	out(&b, "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>radalign report</title>"
		"<style>body{font-family:sans-serif;max-width:900px;margin:2em auto;color:#222}"
		"table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
		"th{background:#f3f3f3}.v{font-size:2em;font-weight:bold;color:%s}svg{margin:4px}</style></head><body>\n",
	    col);
	out(&b, "<h1>Radar alignment check</h1><p class='v'>%s</p>", ra_verdict_name(v->status));
	out(&b, "<p>Pitch <b>%+.2f&deg; &plusmn; %.2f&deg;</b>, roll <b>%+.2f&deg; &plusmn; %.2f&deg;</b> against a tolerance "
		"of &plusmn;%.1f&deg; (decided at %.0f&sigma;). %s.</p><p>Correction: %s.</p>",
	    v->pitch_deg, v->pitch_sigma_deg, v->roll_deg, v->roll_sigma_deg, v->tolerance_deg, v->k_sigma, v->advice,
	    v->correction);
	if (r->man_rc == 0)
		out(&b, "<p>MAN baseline (RCS-maximum correspondences at zero elevation): pitch %+.2f&deg;, roll %+.2f&deg; "
			"&mdash; %s.</p>", r->verdict_man.pitch_deg, r->verdict_man.roll_deg, ra_verdict_name(r->verdict_man.status));
	out(&b, "<h2>Calibration (LiDAR in the radar frame)</h2><table><tr><th></th><th>step 1</th><th>&sigma; (CRLB)</th>"
		"<th>step 2</th><th>&sigma; (CRLB)</th><th>final</th><th>&sigma; (%s)</th></tr>",
	    r->boot.used ? "bootstrap" : "CRLB");
	static const char *const names[6] = {"p_x [m]", "p_y [m]", "p_z [m]", "&theta;z [&deg;]", "&theta;y [&deg;]",
					     "&theta;x [&deg;]"};
	for (int k = 0; k < 6; k++) {
		double sc = k >= 3 ? 1 / DEG : 1;
		bool weak = k == RA_PZ || k == RA_TY || k == RA_TX;
		out(&b, "<tr><th>%s</th><td>%.4f</td><td>%.4f</td>", names[k], r->s1.calib[k] * sc, s1sig[k] * sc);
		if (weak)
			out(&b, "<td>%.4f</td><td>%.4f</td>", r->s2.calib[k] * sc, s2sig[k] * sc);
		else
			out(&b, "<td>&ndash;</td><td>&ndash;</td>");
		out(&b, "<td>%.4f</td><td>%.4f</td></tr>", r->calib[k] * sc, sig[k] * sc);
	}
	out(&b, "</table><p>RCS curve after step 2: %.2f dBm&sup2; %+.4f dBm&sup2;/deg&sup2; &middot; &psi;&sup2;. "
		"%zu correspondences. Identifiability: %s</p>", r->s2.curve[0], r->s2.curve[1], r->n, r->ident_msg);
	out(&b, "<p>Ground: %u of %u drive revolutions used (%u outliers, %u with too little ground), spread %.2f&deg;.</p>",
	    r->ground.used, r->ground.total, r->ground.outliers, r->ground.low_share, r->ground.spread_deg);

	if (r->cam.present)
		camera_html(&b, r);

	/* reprojection errors per correspondence, the two steps and the 2D baseline */
	size_t n = r->n;
	double *e1 = calloc(n * 8 + 1, sizeof(double)), *e2 = e1 + n, *e3 = e2 + n, *el1 = e3 + n, *el2 = el1 + n,
	       *rcs = el2 + n, *az = rcs + n, *elr = az + n;
	struct ra_rot r1, r2, r3;
	ra_rot_build(r->s1.calib[RA_TZ], r->s1.calib[RA_TY], r->s1.calib[RA_TX], &r1);
	ra_rot_build(r->calib[RA_TZ], r->calib[RA_TY], r->calib[RA_TX], &r2);
	ra_rot_build(r->b2d.calib[RA_TZ], r->b2d.calib[RA_TY], r->b2d.calib[RA_TX], &r3);
	for (size_t i = 0; e1 && i < n; i++) {
		double xr[3];
		e1[i] = ra_reprojection_error(&r1, r->s1.calib, &r->corr[i]);
		e2[i] = ra_reprojection_error(&r2, r->calib, &r->corr[i]);
		e3[i] = ra_reprojection_error(&r3, r->b2d.calib, &r->corr[i]);
		ra_transform_point_rot(&r1, r->s1.calib, r->corr[i].x, xr);
		el1[i] = ra_elevation_deg(xr);
		ra_transform_point_rot(&r2, r->calib, r->corr[i].x, xr);
		el2[i] = ra_elevation_deg(xr);
		elr[i] = el2[i];
		az[i] = atan2(xr[1], xr[0]) / DEG;
		rcs[i] = r->corr[i].rcs_dbsm;
	}
	if (e1) {
		out(&b, "<h2>Figures</h2>");
		struct series h[3] = {{e1, NULL, n, "#1f77b4", "step 1"}, {e2, NULL, n, "#d62728", "step 2"},
				      {e3, NULL, n, "#2ca02c", "2D baseline"}};
		histogram(&b, "Reprojection error", "error [m]", h, 3, 20);
		struct series sc[2] = {{el1, rcs, n, "#1f77b4", "after step 1"}, {el2, rcs, n, "#d62728", "after step 2"}};
		/* after step 1: the curve fitted to the step-1 elevations; after step 2: the one step 2 estimated */
		double curves[4] = {0, 0, r->s2.curve[0], r->s2.curve[1]};
		fit_curve(el1, rcs, n, &curves[0], &curves[1]);
		scatter(&b, "RCS against elevation", "elevation [deg]", "RCS [dBm&#178;]", sc, 2, curves, 2);
		struct series fov[1] = {{az, elr, n, "#555555", "by RCS; dashed: nominal FoV"}};
		double azmax = r->core ? r->core->cfg.reg.azimuth_max_rad / DEG : 45;
		double box[4] = {-azmax, azmax, -6, 6};
		scatter2(&b, "Target positions in the radar's view", "azimuth [deg]", "elevation [deg]", fov, 1, NULL, 0, rcs,
			 box);
		if (r->samples && r->boot.runs) {
			size_t m = r->boot.runs;
			double *ty1 = calloc(2 * m, sizeof(double)), *ty2 = ty1 ? ty1 + m : NULL;
			for (size_t i = 0; ty1 && i < m; i++) {
				ty1[i] = r->samples[i * RA_BOOT_SAMPLE_LEN + RA_TY] / DEG;
				ty2[i] = r->samples[i * RA_BOOT_SAMPLE_LEN + RA_NCALIB + RA_S2_TY] / DEG;
			}
			if (ty1) {
				struct series bs[1] = {{ty1, NULL, m, "#1f77b4", "theta_y, step 1"}};
				histogram(&b, "Bootstrap: theta_y after step 1", "theta_y [deg]", bs, 1, 30);
				struct series bs2[1] = {{ty2, NULL, m, "#d62728", "theta_y, step 2"}};
				histogram(&b, "Bootstrap: theta_y after step 2", "theta_y [deg]", bs2, 1, 30);
			}
			free(ty1);
		}
	}
	free(e1);
	out(&b, "<p style='color:#666;font-size:small'>radalign %s &middot; %s &middot; %s</p></body></html>\n", RA_VERSION,
	    r->can, r->lidar);
	if (b.oom) {
		free(b.p);
		snprintf(err, errlen, "out of memory");
		return -ENOMEM;
	}
	rc = ra_write_atomic(dir, "report.html", b.p, b.n, err, errlen);
	free(b.p);
	return rc;
}
