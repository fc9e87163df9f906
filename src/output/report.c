/* report.json and report.html. The plots are plain SVG drawn here: a
 * histogram, a scatter with an optional curve; no script, no external file,
 * so the report opens offline in any browser. */
#include "output/atomic_file.h"
#include "radalign/core.h"
#include "output/report.h"
#include "radalign/model.h"
#include "radalign/rcs_floor.h"
#include "radalign/version.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "util/units.h"

/* the rule of ra_bootstrap_reject, as the report states it */
#define BOOT_RULE "a converged run is rejected when any of its six final parameters lies more than outlier_k " \
		  "robust sigma (1.4826 x the median absolute deviation over the converged runs) from their median"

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
#define MT 34 /* top margin: the title, and a line for the values beyond the range */

struct series {
	const double *x, *y;
	size_t n;
	const char *color, *label;
};

static void axes(struct buf *b, const char *title, const char *xl, const char *yl, double x0, double x1, double y0,
		 double y1)
{
	out(b, "<figure><svg xmlns='http://www.w3.org/2000/svg' class='plot' width='%d' height='%d' viewBox='0 0 %d %d'>"
	       "<rect width='100%%' height='100%%' fill='white'/>"
	       "<text x='%d' y='14' font-size='13' font-family='sans-serif'>%s</text>"
	       "<line x1='%d' y1='%d' x2='%d' y2='%d' stroke='black'/><line x1='%d' y1='%d' x2='%d' y2='%d' stroke='black'/>",
	    W, H, W, H, ML, title, ML, H - MB, W - MR, H - MB, ML, MT, ML, H - MB);
	for (int i = 0; i <= 4; i++) {
		double xv = x0 + (x1 - x0) * i / 4, yv = y0 + (y1 - y0) * i / 4;
		int px = ML + (W - MR - ML) * i / 4, py = H - MB - (H - MB - MT) * i / 4;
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
static double sy(double v, double y0, double y1) { return H - MB - (H - MB - MT) * (v - y0) / (y1 - y0); }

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

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

/* The range a histogram is drawn over: the median ± HIST_K robust σ (1.4826 ×
 * the median absolute deviation) of the finite values, within their min and
 * max, so one run degrees away does not squeeze the rest into a bar or two;
 * what falls outside is counted at the edges. tmp: n doubles. */
#define HIST_K 5.0
static void robust_range(const double *v, size_t n, double *tmp, double *lo, double *hi)
{
	size_t m = 0;
	range_of(v, n, lo, hi);
	for (size_t i = 0; i < n; i++)
		if (isfinite(v[i]))
			tmp[m++] = v[i];
	if (m < 4)
		return;
	qsort(tmp, m, sizeof *tmp, cmp_double);
	double med = tmp[m / 2];
	for (size_t i = 0; i < m; i++)
		tmp[i] = fabs(tmp[i] - med);
	qsort(tmp, m, sizeof *tmp, cmp_double);
	double r = HIST_K * 1.4826 * tmp[m / 2];
	if (!(r > 0))
		return;
	*lo = fmax(*lo, med - r);
	*hi = fmin(*hi, med + r);
	if (*hi - *lo < 1e-12)
		range_of(v, n, lo, hi);
}

/* Histograms of several value sets on one axis, the bars of a bin side by
 * side (not drawn over each other). robust: over robust_range of all the
 * values, those beyond it counted at the edges ("1 run below -0.60 deg");
 * what names one value ("run"), unit follows a number at the edges. */
static void histogram(struct buf *b, const char *title, const char *xl, const struct series *s, int ns, int bins,
		      bool robust, const char *what, const char *unit)
{
	double lo = INFINITY, hi = -INFINITY;
	size_t total = 0;
	for (int k = 0; k < ns; k++) {
		double a, c;
		range_of(s[k].x, s[k].n, &a, &c);
		lo = fmin(lo, a), hi = fmax(hi, c);
		total += s[k].n;
	}
	if (robust && total) {
		/* all sets together, so they share the axis */
		double *all = malloc(sizeof(double) * total * 2);
		if (all) {
			size_t m = 0;
			for (int k = 0; k < ns; k++)
				for (size_t i = 0; i < s[k].n; i++)
					all[m++] = s[k].x[i];
			robust_range(all, m, all + total, &lo, &hi);
			free(all);
		}
	}
	int cnt[8][64] = {{0}}, top = 1;
	unsigned below = 0, above = 0;
	bins = bins > 64 ? 64 : bins;
	for (int k = 0; k < ns && k < 8; k++)
		for (size_t i = 0; i < s[k].n; i++) {
			double v = s[k].x[i];
			if (!isfinite(v))
				continue;
			if (v < lo) {
				below++;
				continue;
			}
			if (v > hi) {
				above++;
				continue;
			}
			int j = (int)((v - lo) / (hi - lo) * bins);
			j = j < 0 ? 0 : j >= bins ? bins - 1 : j;
			if (++cnt[k][j] > top)
				top = cnt[k][j];
		}
	top = (top + 3) / 4 * 4; /* four whole-number ticks */
	axes(b, title, xl, "count", lo, hi, 0, top);
	int nk = ns < 8 ? ns : 8;
	for (int k = 0; k < nk; k++) {
		for (int j = 0; j < bins; j++) {
			if (!cnt[k][j])
				continue;
			double x = sx(lo + (hi - lo) * j / bins, lo, hi), x2 = sx(lo + (hi - lo) * (j + 1) / bins, lo, hi);
			double w = (x2 - x) / nk, y = sy(cnt[k][j], 0, top);
			out(b, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='%s' fill-opacity='0.8'/>", x + w * k, y,
			    w, (H - MB) - y, s[k].color);
		}
		out(b, "<text x='%d' y='%d' font-size='11' fill='%s' font-family='sans-serif' text-anchor='end'>%s</text>",
		    W - MR, MT + 12 + 14 * k, s[k].color, s[k].label);
	}
	if (below)
		out(b, "<text class='beyond' data-side='below' data-count='%u' x='%d' y='%d' font-size='10' "
		       "font-family='sans-serif'>&#9664; %u %s%s below %.3g%s</text>",
		    below, ML, MT - 6, below, what, below == 1 ? "" : "s", lo, unit);
	if (above)
		out(b, "<text class='beyond' data-side='above' data-count='%u' x='%d' y='%d' font-size='10' "
		       "font-family='sans-serif' text-anchor='end'>%u %s%s beyond %.3g%s &#9654;</text>",
		    above, W - MR, MT - 6, above, what, above == 1 ? "" : "s", hi, unit);
	out(b, "</svg></figure>\n");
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
		out(b, "<text x='%d' y='%d' font-size='11' fill='%s' font-family='sans-serif' text-anchor='end'>%s</text>",
		    W - MR, MT + 12 + 14 * k, s[k].color, s[k].label);
	}
	if (color_by) {
		char lo_c[8], hi_c[8];
		ramp(0, lo_c), ramp(1, hi_c);
		out(b, "<text x='%d' y='%d' font-size='10' font-family='sans-serif' text-anchor='end'><tspan fill='%s'>&#9679; "
		       "%.1f</tspan> <tspan fill='%s'>&#9679; %.1f dBm&#178;</tspan></text>", W - MR, MT + 12 + 14 * ns, lo_c, c0,
		    hi_c, c1);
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
	out(b, "</svg></figure>\n");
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
		double sc = k >= 3 ? 1 / RA_DEG : 1;
		cJSON_AddNumberToObject(p, "value", c[k] * sc);
		if (sigma && isfinite(sigma[k]))
			cJSON_AddNumberToObject(p, "sigma", sigma[k] * sc);
		cJSON_AddStringToObject(p, "unit", k >= 3 ? "deg" : "m");
		cJSON_AddItemToObject(o, n[k], p);
	}
	return o;
}

/* Each step's CRLB σ over the six parameters (NAN where step 2 does not refine one). */
static void step_sigmas(const struct ra_fim *f1, const struct ra_fim *f2, double *s1sig, double *s2sig)
{
	for (int k = 0; k < 6; k++)
		s1sig[k] = f1->crlb_sigma[k], s2sig[k] = NAN;
	s2sig[RA_PZ] = f2->crlb_sigma[0], s2sig[RA_TY] = f2->crlb_sigma[1], s2sig[RA_TX] = f2->crlb_sigma[2];
}

/* Both steps, the final calibration with sigma, the RCS curve and the fits'
 * status: report.json's `calibration` (and the camera's). */
static cJSON *steps_json(const struct ra_step_result *s1, const struct ra_step_result *s2, const struct ra_fim *f1,
			 const struct ra_fim *f2, const double *calib, const double *sigma, const char *source)
{
	double s1sig[6], s2sig[6];
	step_sigmas(f1, f2, s1sig, s2sig);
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

static const char *verdict_colour(enum ra_verdict_status st)
{
	return st == RA_VERDICT_PASS ? "#1a7f37" : st == RA_VERDICT_FAIL ? "#cf222e" : "#9a6700";
}

/* One row of the verdict's table: pitch and roll with σ, and the verdict. */
static void method_row(struct buf *b, const char *id, const char *name, const struct ra_verdict *v, const char *mark)
{
	out(b, "<tr data-method='%s'><th>%s</th><td>%+.2f&deg; &plusmn; %.2f&deg;%s</td><td>%+.2f&deg; &plusmn; "
	       "%.2f&deg;%s</td><td style='color:%s;font-weight:bold'>%s</td></tr>",
	    id, name, v->pitch_deg, v->pitch_sigma_deg, mark, v->roll_deg, v->roll_sigma_deg, mark,
	    verdict_colour(v->status), ra_verdict_name(v->status));
}

/* A parameter of a FIM in HTML ("&theta;y") and its unit scale. */
static const char *fim_param_html(const struct ra_fim *f, unsigned k, double *scale, const char **unit)
{
	static const char *const html[RA_NCALIB] = {"p_x", "p_y", "p_z", "&theta;z", "&theta;y", "&theta;x", "&Delta;r"};
	unsigned q = f->index[k];
	bool angle = q >= RA_TZ && q <= RA_TX;
	*scale = angle ? 1 / RA_DEG : 1;
	*unit = angle ? "&deg;" : q == RA_FULL_C0 ? " dBm&sup2;" : q == RA_FULL_C2 ? " dBm&sup2;/deg&sup2;" : " m";
	return q < RA_NCALIB ? html[q] : q == RA_FULL_C0 ? "c0" : "c2";
}

/* The step-2 CRLB σ of calibration parameter q, or NaN when step 2 does not refine it. */
static double step2_sigma(const struct ra_fim *f2, unsigned q)
{
	for (unsigned k = 0; k < f2->n_params; k++)
		if (f2->index[k] == q)
			return f2->crlb_sigma[k];
	return NAN;
}

/* Poorly observed: a step-1 CRLB σ of at least POOR_FRACTION of the limit
 * ra_ident_verdict uses (0.25 m, 5°: so 0.025 m, 0.5°), or, rank-deficient,
 * a share of the null space (as the verdict's message names them). */
#define POOR_FRACTION 0.1
#define LIMIT_M 0.25
#define LIMIT_DEG 5.0
static bool poorly_observed(const struct ra_fim *f, unsigned k, double *fraction)
{
	unsigned q = f->index[k];
	bool angle = q >= RA_TZ && q <= RA_TX;
	double s = f->crlb_sigma[k];
	*fraction = angle ? s / RA_DEG / LIMIT_DEG : s / LIMIT_M;
	if (f->rank < f->n_params)
		return f->null_weight[k] > 0.05;
	return !isfinite(s) || *fraction >= POOR_FRACTION;
}

/* The identifiability verdict, near the top: rank, condition and the
 * parameters the data observe poorly, with their CRLB σ before and after
 * step 2. */
static void ident_box(struct buf *b, const struct ra_check_result *r)
{
	const struct ra_fim *f = &r->f1;
	const char *cls = r->id1 == RA_IDENT_OK ? "identifiable" : r->id1 == RA_IDENT_WEAK ? "weak" : "none";
	out(b, "<div class='box fim fim-%s' id='fim'><p><b class='t'>Identifiability: %s</b> &mdash; step-1 FIM rank "
	       "<span class='rank'>%u</span> of %u, condition number <span class='cond'>%.3g</span>",
	    cls, ra_ident_name(r->id1), f->rank, f->n_params, f->condition);
	if (r->f2.n_params)
		out(b, "; step 2 (RCS): rank %u of %u, condition number %.3g", r->f2.rank, r->f2.n_params, r->f2.condition);
	out(b, ".</p><p>Poorly observed by step 1 (%s):",
	    f->rank < f->n_params ? "in the FIM's null space" : "CRLB &sigma; of at least 0.025 m or 0.5&deg;");
	unsigned listed = 0;
	for (unsigned k = 0; k < f->n_params; k++) {
		double frac, sc;
		if (!poorly_observed(f, k, &frac))
			continue;
		const char *unit, *name = fim_param_html(f, k, &sc, &unit);
		double s2 = step2_sigma(&r->f2, f->index[k]);
		out(b, "%s <span class='poor'>%s</span> (&sigma; %.3g%s", listed ? "," : "", name, f->crlb_sigma[k] * sc, unit);
		if (isfinite(s2))
			out(b, ", %.3g%s after step 2", s2 * sc, unit);
		out(b, ")");
		listed++;
	}
	if (!listed)
		out(b, " none");
	out(b, ".</p><p>%s</p></div>\n", r->ident_msg);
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
		cJSON_AddItemToObject(o, "calibration",
				      steps_json(&c->s1, &c->s2, &c->f1, &c->f2, c->calib, c->sigma, "crlb"));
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
		double sc = i >= 3 ? 1 / RA_DEG : 1;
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
	double s1sig[6], s2sig[6];
	step_sigmas(&r->f1, &r->f2, s1sig, s2sig);
	cJSON *cal = steps_json(&r->s1, &r->s2, &r->f1, &r->f2, r->calib, sig, r->boot.used ? "bootstrap" : "crlb");
	cJSON_AddItemToObject(root, "calibration", cal);
	cJSON *idn = cJSON_CreateObject();
	cJSON_AddStringToObject(idn, "verdict", ra_ident_name(r->id1));
	cJSON_AddStringToObject(idn, "message", r->ident_msg);
	cJSON_AddNumberToObject(idn, "rank", r->f1.rank);
	cJSON_AddNumberToObject(idn, "condition_number", isfinite(r->f1.condition) ? r->f1.condition : -1);
	cJSON_AddNumberToObject(idn, "n_params", r->f1.n_params);
	/* the step-1 parameters ident_box calls poorly observed */
	cJSON *poor = cJSON_AddArrayToObject(idn, "poorly_observed");
	for (unsigned k = 0; k < r->f1.n_params; k++) {
		double frac;
		if (!poorly_observed(&r->f1, k, &frac))
			continue;
		cJSON *p = cJSON_CreateObject();
		unsigned q = r->f1.index[k];
		double sc = q >= RA_TZ && q <= RA_TX ? 1 / RA_DEG : 1, s2 = step2_sigma(&r->f2, q);
		cJSON_AddStringToObject(p, "parameter", ra_fim_param_name(&r->f1, k));
		if (isfinite(r->f1.crlb_sigma[k]))
			cJSON_AddNumberToObject(p, "crlb_sigma", r->f1.crlb_sigma[k] * sc);
		if (isfinite(s2))
			cJSON_AddNumberToObject(p, "crlb_sigma_step2", s2 * sc);
		cJSON_AddStringToObject(p, "unit", sc != 1 ? "deg" : "m");
		cJSON_AddItemToArray(poor, p);
	}
	cJSON *id2 = cJSON_CreateObject();
	cJSON_AddNumberToObject(id2, "rank", r->f2.rank);
	cJSON_AddNumberToObject(id2, "n_params", r->f2.n_params);
	cJSON_AddNumberToObject(id2, "condition_number", isfinite(r->f2.condition) ? r->f2.condition : -1);
	cJSON_AddItemToObject(idn, "step2", id2);
	cJSON_AddItemToObject(root, "identifiability", idn);
	cJSON *bt = cJSON_CreateObject();
	cJSON_AddNumberToObject(bt, "runs", r->boot.runs);
	cJSON_AddNumberToObject(bt, "used", r->boot.used);
	cJSON_AddNumberToObject(bt, "failed", r->boot.failed);
	cJSON_AddNumberToObject(bt, "rejected", r->boot.rejected);
	cJSON_AddNumberToObject(bt, "outlier_k", RA_BOOT_OUTLIER_K);
	cJSON_AddStringToObject(bt, "outlier_rule", BOOT_RULE);
	cJSON *rj = cJSON_AddArrayToObject(bt, "rejected_runs");
	for (unsigned i = 0; r->boot_rejected && i < r->boot.runs; i++)
		if (r->boot_rejected[i])
			cJSON_AddItemToArray(rj, cJSON_CreateNumber(i));
	/* what the verdict's σ would have been with the rejected runs kept */
	cJSON *wo = cJSON_CreateObject();
	cJSON_AddNumberToObject(wo, "pitch_sigma_deg", r->mis_all.pitch_sigma / RA_DEG);
	cJSON_AddNumberToObject(wo, "roll_sigma_deg", r->mis_all.roll_sigma / RA_DEG);
	cJSON_AddItemToObject(bt, "with_rejected", wo);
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
	if (r->core)
		cJSON_AddItemToObject(root, "rcs_floor", ra_report_rcs_floor_json(&r->core->reg.floor));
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
	out(&b, "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>radalign report</title>"
		"<style>body{font-family:sans-serif;max-width:900px;margin:2em auto;padding:0 1em;color:#222}"
		"table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
		"th{background:#f3f3f3}.v{font-size:2em;font-weight:bold;color:%s;margin:0.2em 0}"
		".box{border:1px solid #ccc;border-left:6px solid #888;padding:0.4em 1em;margin:1em 0}"
		".box p{margin:0.4em 0}.verdict{border-left-color:%s}"
		".fim-identifiable{border-left-color:#1a7f37}.fim-weak{border-left-color:#9a6700}"
		".fim-none{border-left-color:#cf222e}.fim b.t{font-size:1.15em}"
		".note{color:#555;font-size:small}#methods th{text-align:left}"
		".figs{display:flex;flex-wrap:wrap;gap:12px}.figs figure{margin:0;flex:1 1 360px;max-width:420px;min-width:0}"
		"svg.plot{display:block;width:100%%;max-width:420px;height:auto}"
		".beyond{fill:#8a4b00}</style></head><body>\n",
	    verdict_colour(v->status), verdict_colour(v->status));
	out(&b, "<h1>Radar alignment check</h1>");

	/* the verdict, with the MAN baseline's beside it */
	out(&b, "<div class='box verdict' id='verdict'><p class='v'>%s</p>", ra_verdict_name(v->status));
	out(&b, "<p>Pitch <b>%+.2f&deg; &plusmn; %.2f&deg;</b>, roll <b>%+.2f&deg; &plusmn; %.2f&deg;</b> against a tolerance "
		"of &plusmn;%.1f&deg; (decided at %.0f&sigma;). %s</p><p>Correction: %s.</p>",
	    v->pitch_deg, v->pitch_sigma_deg, v->roll_deg, v->roll_sigma_deg, v->tolerance_deg, v->k_sigma, v->advice,
	    v->correction);
	out(&b, "<table id='methods'><tr><th>method</th><th>pitch</th><th>roll</th><th>verdict</th></tr>");
	method_row(&b, "rcs", "RCS method (this check)", v, "");
	if (r->man_rc == 0)
		method_row(&b, "man", "MAN baseline", &r->verdict_man, "*");
	else
		out(&b, "<tr data-method='man'><th>MAN baseline</th><td colspan='3'>not run: fewer than 3 correspondences at "
			"the RCS maximum</td></tr>");
	out(&b, "</table><p class='note'>MAN baseline: the paper's 2D comparison, only the correspondences near the RCS "
		"maximum, put at zero elevation, six parameters point to point.%s</p></div>\n",
	    r->man_rc == 0 ? " * Its &sigma; is the ground's alone: the MAN calibration's own uncertainty is not "
			     "estimated, so its verdict is more confident than it should be." : "");

	ident_box(&b, r);

	out(&b, "<h2>Calibration (LiDAR in the radar frame)</h2><table id='calibration'><tr><th></th><th>step 1</th>"
		"<th>&sigma; (CRLB)</th><th>step 2</th><th>&sigma; (CRLB)</th><th>final</th><th>&sigma; (%s)</th></tr>",
	    r->boot.used ? "bootstrap" : "CRLB");
	static const char *const names[6] = {"p_x [m]", "p_y [m]", "p_z [m]", "&theta;z [&deg;]", "&theta;y [&deg;]",
					     "&theta;x [&deg;]"};
	for (int k = 0; k < 6; k++) {
		double sc = k >= 3 ? 1 / RA_DEG : 1;
		bool weak = k == RA_PZ || k == RA_TY || k == RA_TX;
		out(&b, "<tr><th>%s</th><td>%.4f</td><td>%.4f</td>", names[k], r->s1.calib[k] * sc, s1sig[k] * sc);
		if (weak)
			out(&b, "<td>%.4f</td><td>%.4f</td>", r->s2.calib[k] * sc, s2sig[k] * sc);
		else
			out(&b, "<td>&ndash;</td><td>&ndash;</td>");
		out(&b, "<td>%.4f</td><td>%.4f</td></tr>", r->calib[k] * sc, sig[k] * sc);
	}
	out(&b, "</table><p>RCS curve after step 2: %.2f dBm&sup2; %+.4f dBm&sup2;/deg&sup2; &middot; &psi;&sup2;. "
		"%zu correspondences.</p>", r->s2.curve[0], r->s2.curve[1], r->n);
	if (r->boot.runs)
		out(&b, "<p id='bootstrap'>Bootstrap: %u runs, %u used for the &sigma;; %u did not converge, %u rejected as "
			"outliers (a run with any of its six final parameters more than %.0f robust &sigma; from the median of "
			"the runs; robust &sigma; = 1.4826 &times; the median absolute deviation). With the rejected runs kept "
			"the verdict's &sigma; would be pitch %.2f&deg;, roll %.2f&deg;.</p>",
		    r->boot.runs, r->boot.used, r->boot.failed, r->boot.rejected, RA_BOOT_OUTLIER_K,
		    r->mis_all.pitch_sigma / RA_DEG, r->mis_all.roll_sigma / RA_DEG);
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
		az[i] = atan2(xr[1], xr[0]) / RA_DEG;
		rcs[i] = r->corr[i].rcs_dbsm;
	}
	if (e1) {
		out(&b, "<h2>Figures</h2><div class='figs'>");
		struct series h[3] = {{e1, NULL, n, "#1f77b4", "step 1"}, {e2, NULL, n, "#d62728", "step 2"},
				      {e3, NULL, n, "#2ca02c", "2D baseline"}};
		histogram(&b, "Reprojection error", "error [m]", h, 3, 20, true, "correspondence", " m");
		struct series sc[2] = {{el1, rcs, n, "#1f77b4", "after step 1"}, {el2, rcs, n, "#d62728", "after step 2"}};
		/* after step 1: the curve fitted to the step-1 elevations; after step 2: the one step 2 estimated */
		double curves[4] = {0, 0, r->s2.curve[0], r->s2.curve[1]};
		fit_curve(el1, rcs, n, &curves[0], &curves[1]);
		scatter(&b, "RCS against elevation", "elevation [deg]", "RCS [dBm&#178;]", sc, 2, curves, 2);
		struct series fov[1] = {{az, elr, n, "#555555", "by RCS; dashed: nominal FoV"}};
		double azmax = r->core ? r->core->cfg.reg.azimuth_max_rad / RA_DEG : 45;
		double box[4] = {-azmax, azmax, -6, 6};
		scatter2(&b, "Target positions in the radar's view", "azimuth [deg]", "elevation [deg]", fov, 1, NULL, 0, rcs,
			 box);
		if (r->samples && r->boot.runs) {
			size_t m = r->boot.runs;
			double *ty1 = calloc(2 * m, sizeof(double)), *ty2 = ty1 ? ty1 + m : NULL;
			for (size_t i = 0; ty1 && i < m; i++) {
				ty1[i] = r->samples[i * RA_BOOT_SAMPLE_LEN + RA_TY] / RA_DEG;
				ty2[i] = r->samples[i * RA_BOOT_SAMPLE_LEN + RA_NCALIB + RA_S2_TY] / RA_DEG;
			}
			if (ty1) {
				struct series bs[1] = {{ty1, NULL, m, "#1f77b4", "theta_y, step 1"}};
				histogram(&b, "Bootstrap: theta_y after step 1", "theta_y [deg]", bs, 1, 30, true, "run", "&#176;");
				struct series bs2[1] = {{ty2, NULL, m, "#d62728", "theta_y, step 2"}};
				histogram(&b, "Bootstrap: theta_y after step 2", "theta_y [deg]", bs2, 1, 30, true, "run", "&#176;");
			}
			free(ty1);
		}
		out(&b, "</div>");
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
