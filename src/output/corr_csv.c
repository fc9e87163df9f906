/* SPDX-License-Identifier: Apache-2.0 */
/* CSV is read whole, then parsed field by field with strict number checks:
 * a correspondence file is small, and a precise message beats a partial read. */
#include "radalign/corr_csv.h"
#include "radalign/linalg.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum col {
	COL_RANGE, COL_AZIMUTH, COL_RCS, COL_X, COL_Y, COL_Z,
	COL_RANGE_VAR, COL_AZIMUTH_VAR, COL_RCS_VAR,
	/* the position's covariance: its six distinct entries, all or none */
	COL_XX, COL_XY, COL_XZ, COL_YY, COL_YZ, COL_ZZ,
	COL_SENSOR,
	NCOL, N_REQUIRED = COL_RANGE_VAR
};

static const char *const col_names[NCOL] = {
	"range_m", "azimuth_deg", "rcs_dbsm", "x_m", "y_m", "z_m",
	"range_var_m2", "azimuth_var_deg2", "rcs_var_dbsm2",
	"cov_xx_m2", "cov_xy_m2", "cov_xz_m2", "cov_yy_m2", "cov_yz_m2", "cov_zz_m2", "sensor"};

/* row-major 3×3 index of each covariance column */
static const int cov_at[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};

#define MAX_FIELDS 64
#define MAX_FIELD_LEN 63

struct span {
	const char *p;
	size_t len;
};

void ra_corr_set_free(struct ra_corr_set *s)
{
	free(s->items);
	memset(s, 0, sizeof *s);
}

static struct span trim(const char *p, size_t len)
{
	while (len && (*p == ' ' || *p == '\t')) {
		p++;
		len--;
	}
	while (len && (p[len - 1] == ' ' || p[len - 1] == '\t' || p[len - 1] == '\r'))
		len--;
	return (struct span){p, len};
}

/* Split a line on commas; returns the field count or -E2BIG. */
static int split(struct span line, struct span *f)
{
	int n = 0;
	const char *p = line.p, *end = line.p + line.len;
	for (;;) {
		const char *c = memchr(p, ',', (size_t)(end - p));
		const char *stop = c ? c : end;
		if (n == MAX_FIELDS)
			return -E2BIG;
		f[n++] = trim(p, (size_t)(stop - p));
		if (!c)
			return n;
		p = c + 1;
	}
}

static int span_is(struct span s, const char *lit)
{
	return strlen(lit) == s.len && memcmp(s.p, lit, s.len) == 0;
}

static void quote(struct span s, char *buf, size_t size)
{
	size_t k = s.len < size - 1 ? s.len : size - 1;
	if (k > 40)
		k = 40;
	for (size_t i = 0; i < k; i++)
		buf[i] = (s.p[i] >= 32 && s.p[i] < 127) ? s.p[i] : '?';
	buf[k] = 0;
	if (k < s.len && k >= 3)
		memcpy(buf + k - 3, "...", 3);
}

static int number(struct span s, double *v, const char **why)
{
	char tmp[MAX_FIELD_LEN + 1];
	char *end;
	if (s.len == 0) {
		*why = "empty";
		return -EINVAL;
	}
	if (s.len > MAX_FIELD_LEN) {
		*why = "too long for a number";
		return -EINVAL;
	}
	memcpy(tmp, s.p, s.len);
	tmp[s.len] = 0;
	errno = 0;
	*v = strtod(tmp, &end);
	if (end != tmp + s.len || end == tmp) {
		*why = "not a number";
		return -EINVAL;
	}
	if (isnan(*v)) {
		*why = "NaN is not allowed";
		return -EINVAL;
	}
	if (!isfinite(*v) || errno == ERANGE) {
		*why = "out of range";
		return -ERANGE;
	}
	return 0;
}

/* One parse: where it is (for the messages) and what the header said. */
struct parser {
	const char *name;
	size_t lineno;
	char *err;
	size_t errlen;
	int colpos[NCOL], nheader;
	struct ra_corr_set *out;
};

/* "NAME:LINE: message" into the error; rc. */
static int fail(struct parser *ps, int rc, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int fail(struct parser *ps, int rc, const char *fmt, ...)
{
	int n = snprintf(ps->err, ps->errlen, "%s:%zu: ", ps->name, ps->lineno);
	if (n >= 0 && (size_t)n < ps->errlen) {
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(ps->err + n, ps->errlen - (size_t)n, fmt, ap);
		va_end(ap);
	}
	return rc;
}

/* The header line: where each known column is. */
static int parse_header(struct parser *ps, const struct span *fields, int nf)
{
	int *colpos = ps->colpos;
	for (int i = 0; i < nf; i++)
		for (int c = 0; c < NCOL; c++)
			if (span_is(fields[i], col_names[c])) {
				if (colpos[c] >= 0)
					return fail(ps, -EINVAL, "column '%s' appears twice in the header", col_names[c]);
				colpos[c] = i;
			}
	for (int c = 0; c < N_REQUIRED; c++)
		if (colpos[c] < 0)
			return fail(ps, -EINVAL,
				    "missing column '%s' in the header (need range_m,azimuth_deg,rcs_dbsm,x_m,y_m,z_m)",
				    col_names[c]);
	ps->nheader = nf;
	ps->out->has_range_var = colpos[COL_RANGE_VAR] >= 0;
	ps->out->has_azimuth_var = colpos[COL_AZIMUTH_VAR] >= 0;
	ps->out->has_rcs_var = colpos[COL_RCS_VAR] >= 0;
	int ncov = 0;
	for (int c = COL_XX; c <= COL_ZZ; c++)
		ncov += colpos[c] >= 0;
	/* a partial covariance is a mistake, not a diagonal: refuse it */
	if (ncov != 0 && ncov != 6)
		for (int c = COL_XX; c <= COL_ZZ; c++)
			if (colpos[c] < 0)
				return fail(ps, -EINVAL,
					    "missing column '%s': the position covariance takes all six of "
					    "cov_xx_m2,cov_xy_m2,cov_xz_m2,cov_yy_m2,cov_yz_m2,cov_zz_m2",
					    col_names[c]);
	ps->out->has_x_cov = ncov == 6;
	return 0;
}

/* A row's numbers into v, each checked against its column's range. */
static int row_numbers(struct parser *ps, const struct span *fields, double *v)
{
	char q[48];
	for (int k = 0; k < COL_SENSOR; k++) {
		const char *why;
		if (ps->colpos[k] < 0)
			continue;
		struct span s = fields[ps->colpos[k]];
		if (number(s, &v[k], &why)) {
			quote(s, q, sizeof q);
			return fail(ps, -EINVAL, "field '%s': %s: '%s'", col_names[k], why, q);
		}
	}
	if (!(v[COL_RANGE] > 0))
		return fail(ps, -EINVAL, "field 'range_m': must be positive, got %g", v[COL_RANGE]);
	if (v[COL_AZIMUTH] <= -180.0 || v[COL_AZIMUTH] > 180.0)
		return fail(ps, -EINVAL, "field 'azimuth_deg': must be in (-180, 180], got %g", v[COL_AZIMUTH]);
	for (int k = COL_RANGE_VAR; k <= COL_RCS_VAR; k++)
		if (v[k] < 0)
			return fail(ps, -EINVAL, "field '%s': a variance cannot be negative, got %g", col_names[k], v[k]);
	return 0;
}

/* One data row into c. */
static int parse_row(struct parser *ps, const struct span *fields, struct ra_corr *c)
{
	double v[NCOL] = {0};
	char q[48];
	int rc = row_numbers(ps, fields, v);
	if (rc)
		return rc;
	memset(c, 0, sizeof *c);
	for (int k = COL_XX; k <= COL_ZZ; k++) {
		int a = cov_at[k - COL_XX][0], b = cov_at[k - COL_XX][1];
		c->x_cov[a * 3 + b] = c->x_cov[b * 3 + a] = v[k];
	}
	/* positive semi-definite (up to rounding of the printed values), or
	 * the effective variance could come out negative */
	if (ps->out->has_x_cov) {
		double ev[3];
		if (ra_la_sym_eigen(c->x_cov, 3, ev, NULL) || ev[2] < -1e-6 * fmax(ev[0], 0.0) - 1e-15)
			return fail(ps, -EINVAL, "the position covariance (cov_*_m2) is not positive semi-definite");
	}
	if (ps->colpos[COL_SENSOR] >= 0) {
		struct span s = fields[ps->colpos[COL_SENSOR]];
		if (span_is(s, "lidar"))
			c->sensor = RA_SENSOR_LIDAR;
		else if (span_is(s, "camera"))
			c->sensor = RA_SENSOR_CAMERA;
		else {
			quote(s, q, sizeof q);
			return fail(ps, -EINVAL, "field 'sensor': must be 'lidar' or 'camera', got '%s'", q);
		}
	}
	c->range_m = v[COL_RANGE];
	c->azimuth_rad = v[COL_AZIMUTH] * (M_PI / 180.0);
	c->rcs_dbsm = v[COL_RCS];
	c->x[0] = v[COL_X];
	c->x[1] = v[COL_Y];
	c->x[2] = v[COL_Z];
	c->range_var = v[COL_RANGE_VAR];
	c->azimuth_var = v[COL_AZIMUTH_VAR] * (M_PI / 180.0) * (M_PI / 180.0);
	c->rcs_var = v[COL_RCS_VAR];
	return 0;
}

/* c at the end of out, growing it by doubling. */
static int append(struct parser *ps, const struct ra_corr *c)
{
	struct ra_corr_set *out = ps->out;
	if (out->n == out->cap) {
		size_t cap = out->cap ? 2 * out->cap : 256;
		struct ra_corr *items = realloc(out->items, cap * sizeof *items);
		if (!items)
			return fail(ps, -ENOMEM, "out of memory");
		out->items = items;
		out->cap = cap;
	}
	out->items[out->n++] = *c;
	return 0;
}

/* One line: a comment, the header or a row. */
static int parse_line(struct parser *ps, struct span line)
{
	struct span fields[MAX_FIELDS];
	if (memchr(line.p, 0, line.len))
		return fail(ps, -EINVAL, "NUL byte in line");
	if (line.len == 0 || line.p[0] == '#')
		return 0;
	int nf = split(line, fields);
	if (nf < 0)
		return fail(ps, -E2BIG, "more than %d fields", MAX_FIELDS);
	if (ps->nheader < 0)
		return parse_header(ps, fields, nf);
	if (nf != ps->nheader)
		return fail(ps, -EINVAL, "expected %d fields as in the header, found %d", ps->nheader, nf);
	struct ra_corr c;
	int rc = parse_row(ps, fields, &c);
	return rc ? rc : append(ps, &c);
}

int ra_corr_parse(const char *buf, size_t len, const char *name, struct ra_corr_set *out,
		  char *err, size_t errlen)
{
	struct parser ps = {.name = name, .err = err, .errlen = errlen, .nheader = -1, .out = out};
	const char *p = buf, *end = buf + len;
	memset(out, 0, sizeof *out);
	for (int c = 0; c < NCOL; c++)
		ps.colpos[c] = -1;
	while (p < end) {
		const char *nl = memchr(p, '\n', (size_t)(end - p));
		const char *stop = nl ? nl : end;
		struct span line = trim(p, (size_t)(stop - p));
		p = nl ? nl + 1 : end;
		ps.lineno++;
		int rc = parse_line(&ps, line);
		if (rc) {
			ra_corr_set_free(out);
			return rc;
		}
	}
	if (ps.nheader < 0) {
		snprintf(err, errlen, "%s: empty file: no header line (need range_m,azimuth_deg,rcs_dbsm,x_m,y_m,z_m)", name);
		ra_corr_set_free(out);
		return -ENODATA;
	}
	return 0;
}

int ra_corr_read_file(const char *path, struct ra_corr_set *out, char *err, size_t errlen)
{
	FILE *f = fopen(path, "rb");
	char *buf = NULL;
	size_t len = 0, cap = 0;
	int rc;

	memset(out, 0, sizeof *out);
	if (!f) {
		rc = -errno;
		snprintf(err, errlen, "%s: cannot open: %s", path, strerror(-rc));
		return rc;
	}
	for (;;) {
		if (len == cap) {
			size_t ncap = cap ? 2 * cap : 65536;
			char *nb = realloc(buf, ncap);
			if (!nb) {
				free(buf);
				fclose(f);
				snprintf(err, errlen, "%s: out of memory", path);
				return -ENOMEM;
			}
			buf = nb;
			cap = ncap;
		}
		size_t got = fread(buf + len, 1, cap - len, f);
		len += got;
		if (got == 0)
			break;
	}
	if (ferror(f)) {
		rc = -EIO;
		snprintf(err, errlen, "%s: read error", path);
		free(buf);
		fclose(f);
		return rc;
	}
	fclose(f);
	rc = ra_corr_parse(buf, len, path, out, err, errlen);
	free(buf);
	return rc;
}

int ra_corr_csv_rows(char *buf, size_t *used, size_t cap, const struct ra_corr *c, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		const struct ra_corr *k = &c[i];
		if (*used >= cap)
			return -ENOSPC;
		/* %.9g: the solve on the file must reproduce the fit in memory */
		int w = snprintf(buf + *used, cap - *used,
				 "%.6f,%.6f,%.4f,%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%s\n", k->range_m,
				 k->azimuth_rad * (180.0 / M_PI), k->rcs_dbsm, k->x[0], k->x[1], k->x[2], k->range_var,
				 k->azimuth_var * (180.0 / M_PI) * (180.0 / M_PI), k->rcs_var, k->x_cov[0], k->x_cov[1],
				 k->x_cov[2], k->x_cov[4], k->x_cov[5], k->x_cov[8],
				 k->sensor == RA_SENSOR_CAMERA ? "camera" : "lidar");
		if (w < 0 || (size_t)w >= cap - *used)
			return -ENOSPC;
		*used += (size_t)w;
	}
	return 0;
}
