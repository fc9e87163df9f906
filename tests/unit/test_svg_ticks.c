/* SPDX-License-Identifier: Apache-2.0 */
/* The report's axis ticks at 1-2-5 numbers (ra_svg_nice_ticks): ranges
 * across decades, negative ranges, a reversed and a zero-width range; each
 * tick a whole multiple of a step of 1, 2 or 5 times a power of ten, inside
 * the range, no more than asked for (or, where that would leave a single
 * tick, the next finer step's). The ranges of the issue: the
 * report's old labels 0.00239 ... 0.0614 m and -48.6 / -24.3 deg. */
#include "harness.h"

#include "output/svg.h"

#include <math.h>
#include <stdlib.h>

static bool one_two_five(double step)
{
	double e = floor(log10(step) + 1e-9), m = step / pow(10, e);
	return fabs(m - 1) < 1e-6 || fabs(m - 2) < 1e-6 || fabs(m - 5) < 1e-6;
}

static void range(double lo, double hi, int max, int min_n)
{
	double t[RA_SVG_MAX_TICKS];
	int dec, n = ra_svg_nice_ticks(lo, hi, max, t, RA_SVG_MAX_TICKS, &dec);
	/* at most max, or (when the step that fits would leave one tick) the
	 * finer step's few more */
	CHECK(n >= min_n && n <= 3 * max, "[%g, %g]: %d ticks (want %d..%d)", lo, hi, n, min_n, max);
	if (n < 2)
		return;
	double step = t[1] - t[0], a = fmin(lo, hi), b = fmax(lo, hi);
	CHECK(one_two_five(step), "[%g, %g]: step %g is not 1, 2 or 5 times a power of ten", lo, hi, step);
	bool ok = true;
	for (int i = 0; i < n; i++) {
		double k = t[i] / step;
		ok = ok && fabs(k - round(k)) < 1e-6 && t[i] >= a - 1e-9 * step && t[i] <= b + 1e-9 * step;
		ok = ok && (i == 0 || fabs(t[i] - t[i - 1] - step) < 1e-9 * step);
	}
	CHECK(ok, "[%g, %g]: ticks %g .. %g are multiples of %g inside the range", lo, hi, t[0], t[n - 1], step);
	/* printed with the decimals given, the step reads exactly */
	char s[64];
	snprintf(s, sizeof s, "%.*f", dec, step);
	CHECK(fabs(atof(s) - step) < 1e-9 * step, "[%g, %g]: step %g printed %s", lo, hi, step, s);
}

int main(void)
{
	double t[RA_SVG_MAX_TICKS];
	int dec, n;
	/* the report's old reprojection-error axis: now 0.01 m steps */
	n = ra_svg_nice_ticks(0.00239, 0.0614, 6, t, RA_SVG_MAX_TICKS, &dec);
	CHECK(n == 6 && fabs(t[0] - 0.01) < 1e-12 && fabs(t[5] - 0.06) < 1e-12 && dec == 2,
	      "0.00239..0.0614: %d ticks %g..%g, %d decimals", n, t[0], n ? t[n - 1] : NAN, dec);
	/* a negative range: -48.6 .. -24.3 deg in steps of 5 */
	n = ra_svg_nice_ticks(-48.6, -24.3, 6, t, RA_SVG_MAX_TICKS, &dec);
	CHECK(n == 5 && t[0] == -45 && t[4] == -25 && dec == 0, "-48.6..-24.3: %d ticks %g..%g", n, t[0],
	      n ? t[n - 1] : NAN);
	/* across zero: zero itself, not -0 or 1e-17 */
	n = ra_svg_nice_ticks(-0.3, 0.7, 6, t, RA_SVG_MAX_TICKS, &dec);
	bool zero = false;
	for (int i = 0; i < n; i++)
		zero = zero || (t[i] == 0 && !signbit(t[i]));
	CHECK(zero && dec == 1, "-0.3..0.7 has an exact 0 tick (%d ticks, %d decimals)", n, dec);
	/* reversed: the same as forward */
	double u[RA_SVG_MAX_TICKS];
	int dec2, n2 = ra_svg_nice_ticks(0.7, -0.3, 6, u, RA_SVG_MAX_TICKS, &dec2);
	CHECK(n2 == n && dec2 == dec && u[0] == t[0], "a reversed range gives the same ticks");
	/* a zero-width range: its one value */
	n = ra_svg_nice_ticks(2.5, 2.5, 6, t, RA_SVG_MAX_TICKS, &dec);
	CHECK(n == 1 && t[0] == 2.5, "zero width: %d ticks", n);
	n = ra_svg_nice_ticks(0, 0, 6, t, RA_SVG_MAX_TICKS, &dec);
	CHECK(n == 1 && t[0] == 0, "zero width at 0: %d ticks", n);
	n = ra_svg_nice_ticks(NAN, 1, 6, t, RA_SVG_MAX_TICKS, &dec);
	CHECK(n == 0, "a NaN end: no ticks (%d)", n);
	/* whole decades, tiny and huge, negative, wide and narrow, off zero */
	static const double r[][2] = {{0, 1},       {0, 10},        {0, 7},         {1e-6, 9e-6}, {1e5, 3.2e7},
				      {-1, 1},      {-1e-3, -2e-4}, {-90, 90},      {0, 4},       {0, 5},
				      {0, 37},      {-0.6, 0.6},    {123.4, 123.5}, {-3e9, 4e9},  {0.011, 0.4}};
	for (size_t i = 0; i < sizeof r / sizeof r[0]; i++)
		for (int max = 3; max <= 8; max++)
			range(r[i][0], r[i][1], max, 2);
	/* the axes' own maxima (5 and 6 ticks) are kept over ranges of every size */
	for (double lo = -7.3; lo < 7; lo += 1.1)
		for (double w = 0.013; w < 400; w *= 1.7)
			for (int max = 5; max <= 6; max++) {
				n = ra_svg_nice_ticks(lo, lo + w, max, t, RA_SVG_MAX_TICKS, &dec);
				if (n < 2 || n > max)
					CHECK(0, "[%g, %g] max %d: %d ticks", lo, lo + w, max, n);
			}
	/* integer counts from [0, 4] up stay whole */
	for (int top = 4; top < 400; top += 7) {
		n = ra_svg_nice_ticks(0, top, 5, t, RA_SVG_MAX_TICKS, &dec);
		CHECK(dec == 0 && n >= 2, "[0, %d]: whole-number ticks (%d decimals)", top, dec);
	}
	return t_finish();
}
