/* SPDX-License-Identifier: Apache-2.0 */
/* VeloView's calibration XML (a boost_serialization archive). Only the
 * elements the decoder needs are looked up, by name, inside each <px>
 * element of <points_>: a full XML parser would add a dependency for a file
 * whose layout boost fixes. Lengths in the file are centimetres. The
 * parser takes a buffer; reading the file is drivers/velodyne_calib_file.c
 * (sensor/ does no I/O). */
#include "radalign/velodyne.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct ctx {
	const char *buf, *name;
	char *err;
	size_t errlen;
};

static int fail(const struct ctx *x, const char *at, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

static int fail(const struct ctx *x, const char *at, const char *fmt, ...)
{
	if (x->err && x->errlen) {
		unsigned line = 1;
		for (const char *p = x->buf; at && p < at; p++)
			line += *p == '\n';
		int k = at ? snprintf(x->err, x->errlen, "%s:%u: ", x->name, line)
			   : snprintf(x->err, x->errlen, "%s: ", x->name);
		if (k >= 0 && (size_t)k < x->errlen) {
			va_list ap;
			va_start(ap, fmt);
			vsnprintf(x->err + k, x->errlen - (size_t)k, fmt, ap);
			va_end(ap);
		}
	}
	return -EINVAL;
}

static const char *find(const char *p, const char *end, const char *lit)
{
	size_t n = strlen(lit);
	if (p >= end || (size_t)(end - p) < n)
		return NULL;
	return memmem(p, (size_t)(end - p), lit, n);
}

/* The text of <tag>...</tag> inside [p, end): 1 found, 0 absent. */
static int element(const char *p, const char *end, const char *tag, const char **v, size_t *len)
{
	char open[48], close[48];
	snprintf(open, sizeof open, "<%s>", tag);
	snprintf(close, sizeof close, "</%s>", tag);
	const char *a = find(p, end, open);
	if (!a)
		return 0;
	a += strlen(open);
	const char *b = find(a, end, close);
	if (!b)
		return 0;
	while (a < b && (*a == ' ' || *a == '\t' || *a == '\n' || *a == '\r'))
		a++;
	while (b > a && (b[-1] == ' ' || b[-1] == '\t' || b[-1] == '\n' || b[-1] == '\r'))
		b--;
	*v = a;
	*len = (size_t)(b - a);
	return 1;
}

/* A number element; absent gives def (or an error when required). */
static int number(const struct ctx *x, const char *p, const char *end, const char *tag, bool required,
		  double def, double *out)
{
	const char *v;
	size_t len;
	char tmp[64], *stop;
	if (!element(p, end, tag, &v, &len)) {
		if (required)
			return fail(x, p, "<%s> missing", tag);
		*out = def;
		return 0;
	}
	if (len == 0 || len >= sizeof tmp)
		return fail(x, v, "<%s>: not a number", tag);
	memcpy(tmp, v, len);
	tmp[len] = 0;
	*out = strtod(tmp, &stop);
	if (*stop || !isfinite(*out))
		return fail(x, v, "<%s>: not a number: '%s'", tag, tmp);
	return 0;
}

int ra_velo_calib_parse_xml(const char *buf, size_t len, const char *name,
			    struct ra_velo_calib *c, char *err, size_t errlen)
{
	struct ctx x = {buf, name ? name : "calibration", err, errlen};
	const char *end = buf + len;
	bool seen[RA_VELO_MAX_LASERS] = {false};
	unsigned top = 0;
	double lsb_cm;
	int rc;

	if (err && errlen)
		err[0] = 0;
	memset(c, 0, sizeof *c);
	const char *pts = find(buf, end, "<points_");
	const char *pts_end = pts ? find(pts, end, "</points_>") : NULL;
	if (!pts_end)
		return fail(&x, NULL, "no <points_> element: not a VeloView calibration file");
	/* distLSB_ belongs to the DB, before the laser list */
	if ((rc = number(&x, buf, pts, "distLSB_", false, 0.2, &lsb_cm)))
		return rc;
	if (!(lsb_cm > 0 && lsb_cm <= 100))
		return fail(&x, NULL, "<distLSB_> %g cm out of range", lsb_cm);
	c->dist_lsb_m = lsb_cm / 100;

	for (const char *p = find(pts, pts_end, "<px"); p; p = find(p, pts_end, "<px")) {
		const char *q = find(p, pts_end, "</px>");
		if (!q)
			return fail(&x, p, "<px> not closed");
		double id, vals[9];
		static const char *const tags[9] = {
			"vertCorrection_", "rotCorrection_", "distCorrection_", "distCorrectionX_",
			"distCorrectionY_", "vertOffsetCorrection_", "horizOffsetCorrection_",
			"focalDistance_", "focalSlope_"};
		if ((rc = number(&x, p, q, "id_", true, 0, &id)))
			return rc;
		if (id != floor(id) || id < 0 || id > 1000)
			return fail(&x, p, "<id_> %g is not a laser number", id);
		for (int t = 0; t < 9; t++)
			if ((rc = number(&x, p, q, tags[t], t == 0, 0, &vals[t])))
				return rc;
		p = q;
		if (id >= RA_VELO_MAX_LASERS)
			continue; /* HDL-64 slots: zero in the HDL-32 and VLP-16 files */
		unsigned k = (unsigned)id;
		if (seen[k])
			return fail(&x, q, "laser %u listed twice", k);
		if (fabs(vals[0]) > 90)
			return fail(&x, q, "laser %u: vertCorrection_ %g out of range", k, vals[0]);
		seen[k] = true;
		if (k + 1 > top)
			top = k + 1;
		struct ra_velo_laser_calib *l = &c->laser[k];
		l->vert_deg = vals[0];
		l->rot_deg = vals[1];
		l->dist_m = vals[2] / 100;
		l->dist_x_m = vals[3] / 100;
		l->dist_y_m = vals[4] / 100;
		l->vert_offset_m = vals[5] / 100;
		l->horiz_offset_m = vals[6] / 100;
		l->focal_distance_m = vals[7] / 100;
		l->focal_slope = vals[8];
	}
	if (top == 0)
		return fail(&x, NULL, "no laser entries (<px> with <id_> below 32)");
	for (unsigned k = 0; k < top; k++)
		if (!seen[k])
			return fail(&x, NULL, "laser %u missing (ids 0..%u must all be listed)", k, top - 1);
	c->n_lasers = top;
	return 0;
}
