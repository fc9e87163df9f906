/* SPDX-License-Identifier: Apache-2.0 */
/* See state_store.h. The files are small JSON documents, formatted by hand
 * (no allocation when writing) and read back with cJSON. */
#include "output/state_store.h"
#include "output/atomic_file.h"
#include "util/file.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

struct out {
	char *p;
	size_t n, cap;
	bool full;
};

static void put(struct out *o, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	int w = vsnprintf(o->p + o->n, o->cap - o->n, fmt, ap);
	va_end(ap);
	if (w < 0 || (size_t)w >= o->cap - o->n)
		o->full = true;
	else
		o->n += (size_t)w;
}

/* a JSON string with the characters JSON needs escaped */
static void put_str(struct out *o, const char *s)
{
	put(o, "\"");
	for (; *s && !o->full; s++) {
		unsigned char c = (unsigned char)*s;
		if (c == '"' || c == '\\')
			put(o, "\\%c", c);
		else if (c < 0x20)
			put(o, "\\u%04x", c);
		else
			put(o, "%c", c);
	}
	put(o, "\"");
}

int ra_store_format_result(const struct ra_stored_result *r, char *buf, size_t cap)
{
	struct out o = {buf, 0, cap, false};
	put(&o, "{\"schema_version\": %d, \"mode\": %u, \"verdict\": %u, \"detail\": %u,\n", RA_STORE_SCHEMA, r->mode,
	    (unsigned)r->verdict, r->detail);
	put(&o, " \"pitch_deg\": %.17g, \"roll_deg\": %.17g, \"pitch_sigma_deg\": %.17g, \"roll_sigma_deg\": %.17g,\n",
	    r->pitch_deg, r->roll_deg, r->pitch_sigma_deg, r->roll_sigma_deg);
	put(&o, " \"tolerance_deg\": %.17g, \"n_poses\": %u, \"n_ground\": %u, \"time\": %lld,\n \"correction\": ",
	    r->tolerance_deg, r->n_poses, r->n_ground, (long long)r->time);
	put_str(&o, r->correction);
	put(&o, ",\n \"calibration\": [");
	for (int k = 0; k < 6; k++)
		put(&o, "%s%.17g", k ? ", " : "", r->calib[k]);
	put(&o, "],\n \"covariance\": [");
	for (int k = 0; k < 36; k++)
		put(&o, "%s%.17g", k ? ", " : "", r->cov6[k]);
	/* a current result is written as older versions wrote it, byte for
	 * byte (they knew no other state); only "previous" needs the key */
	put(&o, "]");
	if (r->has_curve)
		put(&o, ",\n \"rcs_curve\": [%.17g, %.17g]", r->curve[0], r->curve[1]);
	if (r->has_curve && (r->curve[2] != 0 || r->curve[3] != 0)) /* the paper's curve: the file as before */
		put(&o, ",\n \"rcs_curve_terms\": [%.17g, %.17g]", r->curve[2], r->curve[3]);
	if (r->has_yaw && r->yaw_measured)
		put(&o, ",\n \"yaw\": {\"status\": %d, \"yaw_deg\": %.17g, \"sigma_deg\": %.17g}", (int)r->yaw_status,
		    r->yaw_deg, r->yaw_sigma_deg);
	else if (r->has_yaw)
		put(&o, ",\n \"yaw\": {\"status\": %d}", (int)r->yaw_status);
	put(&o, "%s}\n", r->validity == RA_RESULT_PREVIOUS ? ",\n \"validity\": \"previous\"" : "");
	return o.full ? -ENOSPC : (int)o.n;
}

static int number(const cJSON *root, const char *key, double lo, double hi, double *v, char *err, size_t errlen);

/* "yaw": absent in the files of older versions and for a layout without a
 * radial velocity; {"status"} alone when the drive could not give it */
static int yaw_of(const cJSON *root, struct ra_stored_result *r, char *err, size_t errlen)
{
	const cJSON *y = cJSON_GetObjectItemCaseSensitive(root, "yaw");
	r->has_yaw = r->yaw_measured = false;
	r->yaw_status = RA_VERDICT_PASS;
	r->yaw_deg = r->yaw_sigma_deg = 0; /* as a result in memory without them */
	if (!y)
		return 0;
	double st;
	int rc = cJSON_IsObject(y) ? number(y, "status", RA_VERDICT_PASS, RA_VERDICT_INCONCLUSIVE, &st, err, errlen) : -EINVAL;
	if (rc) {
		snprintf(err, errlen, "yaw: expected an object with a status 0, 1 or 2");
		return -EINVAL;
	}
	r->has_yaw = true;
	r->yaw_status = (enum ra_verdict_status)st;
	if (!cJSON_GetObjectItemCaseSensitive(y, "yaw_deg"))
		return 0;
	r->yaw_measured = true;
	if ((rc = number(y, "yaw_deg", -180, 180, &r->yaw_deg, err, errlen)) ||
	    (rc = number(y, "sigma_deg", 0, 180, &r->yaw_sigma_deg, err, errlen)))
		return rc;
	return 0;
}

static int number(const cJSON *root, const char *key, double lo, double hi, double *v, char *err, size_t errlen)
{
	const cJSON *j = cJSON_GetObjectItemCaseSensitive(root, key);
	if (!cJSON_IsNumber(j) || !(j->valuedouble >= lo && j->valuedouble <= hi)) {
		snprintf(err, errlen, "%s: %s", key, j ? "out of range or not a number" : "missing");
		return -EINVAL;
	}
	*v = j->valuedouble;
	return 0;
}

static int array(const cJSON *root, const char *key, double *v, int n, double lim, char *err, size_t errlen)
{
	const cJSON *a = cJSON_GetObjectItemCaseSensitive(root, key);
	if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) != n) {
		snprintf(err, errlen, "%s: expected an array of %d numbers", key, n);
		return -EINVAL;
	}
	int k = 0;
	for (const cJSON *e = a->child; e; e = e->next, k++) {
		if (!cJSON_IsNumber(e) || !(fabs(e->valuedouble) <= lim)) {
			snprintf(err, errlen, "%s[%d]: out of range or not a number", key, k);
			return -EINVAL;
		}
		v[k] = e->valuedouble;
	}
	return 0;
}

/* "validity": absent (a file of an older version, which knew no other
 * state) is current */
static int validity(const cJSON *root, enum ra_result_validity *v, char *err, size_t errlen)
{
	const cJSON *j = cJSON_GetObjectItemCaseSensitive(root, "validity");
	if (!j || (cJSON_IsString(j) && !strcmp(j->valuestring, "current"))) {
		*v = RA_RESULT_CURRENT;
		return 0;
	}
	if (cJSON_IsString(j) && !strcmp(j->valuestring, "previous")) {
		*v = RA_RESULT_PREVIOUS;
		return 0;
	}
	snprintf(err, errlen, "validity: expected \"current\" or \"previous\"");
	return -EINVAL;
}

int ra_store_parse_result(const char *json, struct ra_stored_result *r, char *err, size_t errlen)
{
	memset(r, 0, sizeof *r);
	cJSON *root = cJSON_Parse(json);
	if (!cJSON_IsObject(root)) {
		cJSON_Delete(root);
		snprintf(err, errlen, "not a JSON object");
		return -EINVAL;
	}
	double v[9];
	int rc = number(root, "schema_version", RA_STORE_SCHEMA, RA_STORE_SCHEMA, &v[0], err, errlen);
	if (!rc)
		rc = number(root, "mode", 0, 255, &v[1], err, errlen);
	if (!rc)
		rc = number(root, "verdict", RA_VERDICT_PASS, RA_VERDICT_INCONCLUSIVE, &v[2], err, errlen);
	if (!rc)
		rc = number(root, "detail", 0, 255, &v[3], err, errlen);
	if (!rc)
		rc = number(root, "pitch_deg", -180, 180, &r->pitch_deg, err, errlen);
	if (!rc)
		rc = number(root, "roll_deg", -180, 180, &r->roll_deg, err, errlen);
	if (!rc)
		rc = number(root, "pitch_sigma_deg", 0, 180, &r->pitch_sigma_deg, err, errlen);
	if (!rc)
		rc = number(root, "roll_sigma_deg", 0, 180, &r->roll_sigma_deg, err, errlen);
	if (!rc)
		rc = number(root, "tolerance_deg", 0, 45, &r->tolerance_deg, err, errlen);
	if (!rc)
		rc = number(root, "n_poses", 0, 1e6, &v[4], err, errlen);
	if (!rc)
		rc = number(root, "n_ground", 0, 1e9, &v[5], err, errlen);
	if (!rc)
		rc = number(root, "time", 0, 1e11, &v[6], err, errlen);
	if (!rc)
		rc = array(root, "calibration", r->calib, 6, 1e3, err, errlen);
	if (!rc)
		rc = array(root, "covariance", r->cov6, 36, 1e6, err, errlen);
	if (!rc) {
		const cJSON *c = cJSON_GetObjectItemCaseSensitive(root, "correction");
		if (!cJSON_IsString(c) || strlen(c->valuestring) >= sizeof r->correction) {
			snprintf(err, errlen, "correction: expected a string of under %zu bytes", sizeof r->correction);
			rc = -EINVAL;
		} else {
			strcpy(r->correction, c->valuestring);
		}
	}
	if (!rc)
		rc = validity(root, &r->validity, err, errlen);
	if (!rc)
		rc = yaw_of(root, r, err, errlen);
	/* "rcs_curve": absent in the files of older versions */
	r->has_curve = false;
	if (!rc && cJSON_GetObjectItemCaseSensitive(root, "rcs_curve")) {
		rc = array(root, "rcs_curve", r->curve, 2, 1e3, err, errlen);
		r->has_curve = rc == 0;
	}
	/* "rcs_curve_terms" [c_phi, c4]: absent for the paper's curve and in older files */
	if (!rc && r->has_curve && cJSON_GetObjectItemCaseSensitive(root, "rcs_curve_terms"))
		rc = array(root, "rcs_curve_terms", r->curve + 2, 2, 1e3, err, errlen);
	cJSON_Delete(root);
	if (rc)
		return rc;
	r->mode = (uint8_t)v[1], r->verdict = (enum ra_verdict_status)v[2], r->detail = (uint8_t)v[3];
	r->n_poses = (unsigned)v[4], r->n_ground = (unsigned)v[5], r->time = (int64_t)v[6];
	return 0;
}

int ra_store_write_result(const char *dir, const struct ra_stored_result *r, char *err, size_t errlen)
{
	char buf[8192];
	int n = ra_store_format_result(r, buf, sizeof buf);
	if (n < 0) {
		snprintf(err, errlen, "result.json: the result does not fit %zu bytes", sizeof buf);
		return n;
	}
	return ra_write_atomic(dir, "result.json", buf, (size_t)n, err, errlen);
}

static int read_in(const char *dir, const char *name, char *buf, size_t cap, char *err, size_t errlen)
{
	char path[4096];
	snprintf(path, sizeof path, "%s/%s", dir, name);
	long n = ra_read_file_flags(path, buf, cap, RA_READ_REGULAR, err, errlen);
	return n < 0 ? (int)n : 0;
}

int ra_store_read_result(const char *dir, struct ra_stored_result *r, char *err, size_t errlen)
{
	char buf[16384], e[200];
	int rc = read_in(dir, "result.json", buf, sizeof buf, err, errlen);
	if (rc)
		return rc;
	rc = ra_store_parse_result(buf, r, e, sizeof e);
	if (rc)
		snprintf(err, errlen, "%.300s/result.json: %s", dir, e);
	return rc;
}

int ra_store_write_dtc(const char *dir, const uint8_t *status, size_t n, char *err, size_t errlen)
{
	char buf[512];
	struct out o = {buf, 0, sizeof buf, false};
	put(&o, "{\"schema_version\": %d, \"status\": [", RA_STORE_SCHEMA);
	for (size_t k = 0; k < n && k < RA_STORE_MAX_DTC; k++)
		put(&o, "%s%u", k ? ", " : "", status[k]);
	put(&o, "]}\n");
	return ra_write_atomic(dir, "dtc.json", buf, o.n, err, errlen);
}

int ra_store_parse_dtc(const char *json, uint8_t *status, size_t n, char *err, size_t errlen)
{
	cJSON *root = cJSON_Parse(json);
	double ver, v[RA_STORE_MAX_DTC];
	int rc = -EINVAL;
	if (!cJSON_IsObject(root))
		snprintf(err, errlen, "not a JSON object");
	else if (!(rc = number(root, "schema_version", RA_STORE_SCHEMA, RA_STORE_SCHEMA, &ver, err, errlen)) &&
		 n <= RA_STORE_MAX_DTC && !(rc = array(root, "status", v, (int)n, 255, err, errlen))) {
		for (size_t k = 0; k < n; k++) {
			if (v[k] < 0 || v[k] != floor(v[k])) {
				snprintf(err, errlen, "status[%zu]: not a status byte", k);
				rc = -EINVAL;
				break;
			}
			status[k] = (uint8_t)v[k];
		}
	}
	cJSON_Delete(root);
	return rc;
}

int ra_store_read_dtc(const char *dir, uint8_t *status, size_t n, char *err, size_t errlen)
{
	char buf[1024], e[200];
	int rc = read_in(dir, "dtc.json", buf, sizeof buf, err, errlen);
	if (rc)
		return rc;
	rc = ra_store_parse_dtc(buf, status, n, e, sizeof e);
	if (rc)
		snprintf(err, errlen, "%.300s/dtc.json: %s", dir, e);
	return rc;
}
