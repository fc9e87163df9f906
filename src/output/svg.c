/* SPDX-License-Identifier: Apache-2.0 */
/* The SVG plots of report.html: every figure W × H pixels, the plot area
 * inside margins that leave room for the tick labels, the title and a line
 * for the values a histogram leaves beyond its range. */
#include "output/svg.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "util/sort.h"

#define W 420
#define H 260
#define ML 50
#define MB 36
#define MR 28 /* right margin: the last x tick label is centred on the axis end */
#define MT 34 /* top margin: the title, and a line for the values beyond the range */

void ra_svg_printf(struct ra_svg_buf *b, const char *fmt, ...)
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

#define out ra_svg_printf

int ra_svg_nice_ticks(double lo, double hi, int max_ticks, double *ticks, int cap, int *decimals)
{
	*decimals = 0;
	if (!isfinite(lo) || !isfinite(hi) || cap < 1 || max_ticks < 1)
		return 0;
	if (lo > hi) {
		double t = lo;
		lo = hi, hi = t;
	}
	double span = hi - lo;
	if (!(span > 1e-12 * fmax(1.0, fmax(fabs(lo), fabs(hi))))) {
		ticks[0] = lo;
		double a = fabs(lo);
		*decimals = a > 0 && a < 1 ? (int)ceil(-log10(a)) + 2 : 0;
		return 1;
	}
	/* the classic choice: from the power of ten at or below span / max_ticks
	 * up, the first of 1, 2, 5 times it whose ticks fit; should that leave a
	 * single tick (a step wider than the range's own multiples), the finer
	 * step before it, a few ticks over max_ticks rather than an axis with
	 * one number */
	static const double mant[3] = {1, 2, 5};
	double p = pow(10, floor(log10(span / max_ticks))), step = 0, finer = 0;
	for (int d = 0; d < 3 && !step; d++, p *= 10)
		for (int i = 0; i < 3 && !step; i++) {
			double st = mant[i] * p;
			double cnt = floor(hi / st + 1e-9) - ceil(lo / st - 1e-9) + 1;
			if (cnt <= max_ticks)
				step = cnt < 2 && finer ? finer : st;
			finer = st;
		}
	double e = floor(log10(step) + 1e-9);
	*decimals = e < 0 ? (int)-e : 0;
	int n = 0;
	for (double k = ceil(lo / step - 1e-9); k <= floor(hi / step + 1e-9) && n < cap; k++) {
		double v = k * step;
		ticks[n++] = fabs(v) < step * 1e-9 ? 0.0 : v;
	}
	return n;
}

/* One axis' tick labels at 1-2-5 numbers: along x (under the axis) or y. */
static void ticks(struct ra_svg_buf *b, bool x_axis, double v0, double v1, int max_ticks)
{
	double t[RA_SVG_MAX_TICKS];
	int dec, n = ra_svg_nice_ticks(v0, v1, max_ticks, t, RA_SVG_MAX_TICKS, &dec);
	for (int i = 0; i < n; i++) {
		double f = (t[i] - v0) / (v1 - v0);
		if (x_axis) {
			double px = ML + (W - MR - ML) * f;
			out(b, "<line x1='%.1f' y1='%d' x2='%.1f' y2='%d' stroke='black'/>"
			       "<text class='tick tx' x='%.1f' y='%d' font-size='10' text-anchor='middle' "
			       "font-family='sans-serif'>%.*f</text>",
			    px, H - MB, px, H - MB + 3, px, H - MB + 13, dec, t[i]);
		} else {
			double py = H - MB - (H - MB - MT) * f;
			out(b, "<line x1='%d' y1='%.1f' x2='%d' y2='%.1f' stroke='black'/>"
			       "<text class='tick ty' x='%d' y='%.1f' font-size='10' text-anchor='end' "
			       "font-family='sans-serif'>%.*f</text>",
			    ML - 3, py, ML, py, ML - 4, py + 3, dec, t[i]);
		}
	}
}

/* The figure's frame: the title, both axes with their ticks, the labels. */
static void axes(struct ra_svg_buf *b, const char *title, const char *xl, const char *yl, double x0, double x1,
		 double y0, double y1)
{
	out(b, "<figure><svg xmlns='http://www.w3.org/2000/svg' class='plot' width='%d' height='%d' viewBox='0 0 %d %d'>"
	       "<rect width='100%%' height='100%%' fill='white'/>"
	       "<text x='%d' y='14' font-size='13' font-family='sans-serif'>%s</text>"
	       "<line x1='%d' y1='%d' x2='%d' y2='%d' stroke='black'/><line x1='%d' y1='%d' x2='%d' y2='%d' stroke='black'/>",
	    W, H, W, H, ML, title, ML, H - MB, W - MR, H - MB, ML, MT, ML, H - MB);
	ticks(b, true, x0, x1, 6);
	ticks(b, false, y0, y1, 5);
	out(b, "<text x='%d' y='%d' font-size='11' text-anchor='middle' font-family='sans-serif'>%s</text>", (ML + W) / 2,
	    H - 6, xl);
	out(b, "<text x='12' y='%d' font-size='11' font-family='sans-serif' transform='rotate(-90 12 %d)' "
	       "text-anchor='middle'>%s</text>", H / 2, H / 2, yl);
}

/* Series k's line of the legend, top right. */
static void legend(struct ra_svg_buf *b, int k, const struct ra_svg_series *s)
{
	out(b, "<text x='%d' y='%d' font-size='11' fill='%s' font-family='sans-serif' text-anchor='end'>%s</text>",
	    W - MR, MT + 12 + 14 * k, s->color, s->label);
}

static double sx(double v, double x0, double x1) { return ML + (W - MR - ML) * (v - x0) / (x1 - x0); }
static double sy(double v, double y0, double y1) { return H - MB - (H - MB - MT) * (v - y0) / (y1 - y0); }

/* The finite values' min and max, widened to a unit when there is no span. */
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

/* The range a histogram is drawn over: the median ± HIST_K robust σ (1.4826 ×
 * the median absolute deviation) of the finite values, within their min and
 * max, so one run degrees away does not squeeze the rest into a bar or two;
 * what falls outside is counted at the edges. This is presentation only: the
 * axis of a figure, never a result (the job's σ come from its own rule,
 * ra_bootstrap_reject). tmp: n doubles. */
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
	qsort(tmp, m, sizeof *tmp, ra_cmp_double);
	double med = tmp[m / 2];
	for (size_t i = 0; i < m; i++)
		tmp[i] = fabs(tmp[i] - med);
	qsort(tmp, m, sizeof *tmp, ra_cmp_double);
	double r = HIST_K * 1.4826 * tmp[m / 2];
	if (!(r > 0))
		return;
	*lo = fmax(*lo, med - r);
	*hi = fmin(*hi, med + r);
	if (*hi - *lo < 1e-12)
		range_of(v, n, lo, hi);
}

/* A histogram's axis: over all the series, robust or their whole range. */
static void hist_range(const struct ra_svg_series *s, int ns, bool robust, double *lo, double *hi)
{
	size_t total = 0;
	*lo = INFINITY, *hi = -INFINITY;
	for (int k = 0; k < ns; k++) {
		double a, c;
		range_of(s[k].x, s[k].n, &a, &c);
		*lo = fmin(*lo, a), *hi = fmax(*hi, c);
		total += s[k].n;
	}
	if (!robust || !total)
		return;
	/* all sets together, so they share the axis */
	double *all = malloc(sizeof(double) * total * 2);
	if (!all)
		return;
	size_t m = 0;
	for (int k = 0; k < ns; k++)
		for (size_t i = 0; i < s[k].n; i++)
			all[m++] = s[k].x[i];
	robust_range(all, m, all + total, lo, hi);
	free(all);
}

#define HIST_MAX_SERIES 8
#define HIST_MAX_BINS 64

struct hist_counts {
	int cnt[HIST_MAX_SERIES][HIST_MAX_BINS];
	int top; /* the tallest bar */
	unsigned below, above;
};

/* Each series' values into bins over [lo, hi]; those outside counted apart. */
static void hist_count(const struct ra_svg_series *s, int ns, int bins, double lo, double hi, struct hist_counts *c)
{
	for (int k = 0; k < ns && k < HIST_MAX_SERIES; k++)
		for (size_t i = 0; i < s[k].n; i++) {
			double v = s[k].x[i];
			if (!isfinite(v))
				continue;
			if (v < lo) {
				c->below++;
				continue;
			}
			if (v > hi) {
				c->above++;
				continue;
			}
			int j = (int)((v - lo) / (hi - lo) * bins);
			j = j < 0 ? 0 : j >= bins ? bins - 1 : j;
			if (++c->cnt[k][j] > c->top)
				c->top = c->cnt[k][j];
		}
}

/* The counts left beyond the axis, at its two ends above the plot. */
static void hist_beyond(struct ra_svg_buf *b, const struct ra_svg_hist *h, const struct hist_counts *c, double lo,
			double hi)
{
	if (c->below)
		out(b, "<text class='beyond' data-side='below' data-count='%u' x='%d' y='%d' font-size='10' "
		       "font-family='sans-serif'>&#9664; %u %s%s below %.3g%s</text>",
		    c->below, ML, MT - 6, c->below, h->what, c->below == 1 ? "" : "s", lo, h->unit);
	if (c->above)
		out(b, "<text class='beyond' data-side='above' data-count='%u' x='%d' y='%d' font-size='10' "
		       "font-family='sans-serif' text-anchor='end'>%u %s%s beyond %.3g%s &#9654;</text>",
		    c->above, W - MR, MT - 6, c->above, h->what, c->above == 1 ? "" : "s", hi, h->unit);
}

void ra_svg_histogram(struct ra_svg_buf *b, const struct ra_svg_hist *h, const struct ra_svg_series *s, int ns)
{
	double lo, hi;
	hist_range(s, ns, h->robust, &lo, &hi);
	struct hist_counts c = {.top = 1};
	int bins = h->bins > HIST_MAX_BINS ? HIST_MAX_BINS : h->bins;
	hist_count(s, ns, bins, lo, hi, &c);
	/* the count axis up to a 1-2-5 step above the tallest bar, whole numbers */
	double t[RA_SVG_MAX_TICKS];
	int dec, nt = ra_svg_nice_ticks(0, c.top < 4 ? 4 : c.top, 5, t, RA_SVG_MAX_TICKS, &dec);
	double stp = nt > 1 ? t[1] - t[0] : 1;
	int top = (int)(ceil((c.top < 4 ? 4 : c.top) / stp - 1e-9) * stp + 0.5);
	axes(b, h->title, h->xlabel, "count", lo, hi, 0, top);
	int nk = ns < HIST_MAX_SERIES ? ns : HIST_MAX_SERIES;
	for (int k = 0; k < nk; k++) {
		for (int j = 0; j < bins; j++) {
			if (!c.cnt[k][j])
				continue;
			double x = sx(lo + (hi - lo) * j / bins, lo, hi), x2 = sx(lo + (hi - lo) * (j + 1) / bins, lo, hi);
			double w = (x2 - x) / nk, y = sy(c.cnt[k][j], 0, top);
			out(b, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='%s' fill-opacity='0.8'/>", x + w * k, y,
			    w, (H - MB) - y, s[k].color);
		}
		legend(b, k, &s[k]);
	}
	hist_beyond(b, h, &c, lo, hi);
	out(b, "</svg></figure>\n");
}

/* A blue-to-red ramp for a value in [0, 1]. */
static void ramp(double f, char col[8])
{
	f = f < 0 ? 0 : f > 1 ? 1 : f;
	snprintf(col, 8, "#%02x%02x%02x", (int)(40 + 200 * f), (int)(60 + 60 * (1 - fabs(2 * f - 1))), (int)(220 - 190 * f));
}

/* The view of a scatter: every series and the box, with a margin so no
 * point sits on an axis. v: x0 x1 y0 y1. */
static void scatter_view(const struct ra_svg_scatter *p, const struct ra_svg_series *s, int ns, double v[4])
{
	double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
	for (int k = 0; k < ns; k++) {
		double a, c;
		range_of(s[k].x, s[k].n, &a, &c);
		x0 = fmin(x0, a), x1 = fmax(x1, c);
		range_of(s[k].y, s[k].n, &a, &c);
		y0 = fmin(y0, a), y1 = fmax(y1, c);
	}
	const double *box = p->box;
	if (box) {
		x0 = fmin(x0, box[0]), x1 = fmax(x1, box[1]), y0 = fmin(y0, box[2]), y1 = fmax(y1, box[3]);
	}
	double mx = 0.04 * (x1 - x0), my = 0.04 * (y1 - y0);
	v[0] = x0 - mx, v[1] = x1 + mx, v[2] = y0 - my, v[3] = y1 + my;
}

/* The points of every series and their legend; series 0 by color_by when given. */
static void scatter_points(struct ra_svg_buf *b, const struct ra_svg_scatter *p, const struct ra_svg_series *s, int ns,
			   const double v[4])
{
	double c0 = INFINITY, c1 = -INFINITY;
	if (p->color_by)
		range_of(p->color_by, s[0].n, &c0, &c1);
	for (int k = 0; k < ns; k++) {
		for (size_t i = 0; i < s[k].n; i++) {
			if (!isfinite(s[k].x[i]) || !isfinite(s[k].y[i]))
				continue;
			char col[8];
			snprintf(col, sizeof col, "%s", s[k].color);
			if (p->color_by && k == 0 && isfinite(p->color_by[i]))
				ramp((p->color_by[i] - c0) / (c1 - c0), col);
			out(b, "<circle cx='%.1f' cy='%.1f' r='2.4' fill='%s' fill-opacity='0.8'/>", sx(s[k].x[i], v[0], v[1]),
			    sy(s[k].y[i], v[2], v[3]), col);
		}
		legend(b, k, &s[k]);
	}
	if (p->color_by) {
		char lo_c[8], hi_c[8];
		ramp(0, lo_c), ramp(1, hi_c);
		out(b, "<text x='%d' y='%d' font-size='10' font-family='sans-serif' text-anchor='end'><tspan fill='%s'>&#9679; "
		       "%.1f</tspan> <tspan fill='%s'>&#9679; %.1f %s</tspan></text>", W - MR, MT + 12 + 14 * ns, lo_c, c0,
		    hi_c, c1, p->color_unit);
	}
}

/* The curves c0 + c2·x² + c4·x⁴, in the series' colours, where they are in view. */
static void scatter_curves(struct ra_svg_buf *b, const struct ra_svg_scatter *p, const struct ra_svg_series *s, int ns,
			   const double v[4])
{
	for (int k = 0; k < p->ncurves && k < ns; k++) {
		out(b, "<polyline fill='none' stroke='%s' stroke-width='1.5' points='", s[k].color);
		for (int i = 0; i <= 40; i++) {
			const double *c = p->curves + 3 * k;
			double x = v[0] + (v[1] - v[0]) * i / 40, x2 = x * x, y = c[2] * x2 * x2 + c[1] * x * x + c[0];
			if (y >= v[2] && y <= v[3])
				out(b, "%.1f,%.1f ", sx(x, v[0], v[1]), sy(y, v[2], v[3]));
		}
		out(b, "'/>");
	}
}

void ra_svg_scatter(struct ra_svg_buf *b, const struct ra_svg_scatter *p, const struct ra_svg_series *s, int ns)
{
	double v[4];
	scatter_view(p, s, ns, v);
	axes(b, p->title, p->xlabel, p->ylabel, v[0], v[1], v[2], v[3]);
	const double *box = p->box;
	if (box)
		out(b, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='none' stroke='#555' stroke-dasharray='4 3'/>",
		    sx(box[0], v[0], v[1]), sy(box[3], v[2], v[3]), sx(box[1], v[0], v[1]) - sx(box[0], v[0], v[1]),
		    sy(box[2], v[2], v[3]) - sy(box[3], v[2], v[3]));
	scatter_points(b, p, s, ns, v);
	scatter_curves(b, p, s, ns, v);
	out(b, "</svg></figure>\n");
}
