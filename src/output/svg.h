/* SPDX-License-Identifier: Apache-2.0 */
/* Plain SVG plots for report.html (private to the output wing): a
 * histogram and a scatter, each a <figure> with its axes, legend and
 * labels, appended to a caller's growing text buffer. No script and no
 * external file, so a page holding them opens offline in any browser. */
#ifndef RADALIGN_OUTPUT_SVG_H
#define RADALIGN_OUTPUT_SVG_H

#include <stdbool.h>
#include <stddef.h>

/* A text buffer that grows by doubling; start it zeroed, free(p) after.
 * oom is set when a write could not grow it (that write is dropped): the
 * caller checks it once at the end instead of after every write. */
struct ra_svg_buf {
	char *p;
	size_t n, cap;
	int oom;
};

/* printf onto the end of b. */
void ra_svg_printf(struct ra_svg_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Axis ticks at 1-2-5 numbers: the step is 1, 2 or 5 times a power of ten,
 * the smallest of those giving at most max_ticks ticks inside [lo, hi]
 * (swapped when lo > hi; a zero-width or non-finite range gives the one
 * value, or none). Writes up to cap ticks (multiples of the step, exact
 * zero where zero is one) and *decimals, the digits after the point that
 * print the step exactly. Returns the number written. */
#define RA_SVG_MAX_TICKS 16
int ra_svg_nice_ticks(double lo, double hi, int max_ticks, double *ticks, int cap, int *decimals);

/* One set of values: x (and y, for a scatter) n long; non-finite values
 * are skipped. color is an SVG colour ("#1f77b4", at most 7 characters for
 * a scatter), label its line in the legend. */
struct ra_svg_series {
	const double *x, *y;
	size_t n;
	const char *color, *label;
};

/* A histogram of up to 8 series on one axis, the bars of a bin side by
 * side. robust: the axis spans the median ± 5 robust σ of all the values
 * (within their min and max), those beyond counted at its edges
 * ("1 run below -0.60°"); what names one value ("run"), unit follows the
 * edge's number. */
struct ra_svg_hist {
	const char *title, *xlabel;
	int bins; /* at most 64 */
	bool robust;
	const char *what, *unit;
};
void ra_svg_histogram(struct ra_svg_buf *b, const struct ra_svg_hist *h, const struct ra_svg_series *s, int ns);

/* A scatter of ns series. curves: ncurves triples (c0, c2, c4), the curve
 * y = c0 + c2·x² + c4·x⁴ drawn in series k's colour (NULL: none). color_by: a value
 * per point of series 0 coloured on a blue-to-red ramp, its range in the
 * legend followed by color_unit (NULL: the series' colour). box: a
 * rectangle x0 x1 y0 y1 drawn dashed and kept in view (NULL: none). */
struct ra_svg_scatter {
	const char *title, *xlabel, *ylabel;
	const double *curves;
	int ncurves;
	const double *color_by;
	const char *color_unit;
	const double *box;
};
void ra_svg_scatter(struct ra_svg_buf *b, const struct ra_svg_scatter *p, const struct ra_svg_series *s, int ns);

#endif
