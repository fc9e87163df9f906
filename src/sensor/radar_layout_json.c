/* SPDX-License-Identifier: Apache-2.0 */
/* A radar layout from JSON (cJSON). Runs at configuration time, so it may
 * allocate; the decoder it feeds does not. Every error names the JSON path. */
#include "radalign/radar_layout.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct ctx {
	char *err;
	size_t len;
};

#define BAD(c, ...) (snprintf((c)->err, (c)->len, __VA_ARGS__), -EINVAL)

static int get_id(struct ctx *c, const cJSON *j, const char *path, uint32_t *id)
{
	double v;
	if (cJSON_IsNumber(j)) {
		v = j->valuedouble;
	} else if (cJSON_IsString(j)) {
		char *end;
		errno = 0;
		unsigned long u = strtoul(j->valuestring, &end, 0);
		if (*end || errno || end == j->valuestring)
			return BAD(c, "%s: not a CAN ID: '%s'", path, j->valuestring);
		v = (double)u;
	} else {
		return BAD(c, "%s: expected a CAN ID such as \"0x70B\"", path);
	}
	if (!(v >= 0 && v <= 0x7ff) || v != floor(v))
		return BAD(c, "%s: %g is not an 11-bit CAN ID", path, v);
	*id = (uint32_t)v;
	return 0;
}

static int get_signal(struct ctx *c, const cJSON *j, const char *path, struct ra_can_signal *s)
{
	if (!cJSON_IsString(j))
		return BAD(c, "%s: expected a signal such as \"15|13@0+ (0.2,-500)\"", path);
	if (ra_can_signal_parse(j->valuestring, s))
		return BAD(c, "%s: bad signal '%s' (want START|LEN@ORDER± (FACTOR,OFFSET), as in a DBC)", path,
			   j->valuestring);
	return 0;
}

static int field_index(const char *name)
{
	for (int f = 0; f < RA_NFIELDS; f++)
		if (!strcmp(ra_det_field_name(f), name))
			return f;
	return -1;
}

static int get_message(struct ctx *c, const cJSON *j, const char *path, struct ra_layout_msg *m, bool aux)
{
	char p[128];
	int rc;
	if (!cJSON_IsObject(j))
		return BAD(c, "%s: expected an object", path);
	for (const cJSON *k = j->child; k; k = k->next) {
		const char *allowed_det[] = {"id", "id_last", "key", "fields"};
		const char *allowed_aux[] = {"id", "key", "fields", "group", "slots", "stride", "slot_bits"};
		const char *const *allowed = aux ? allowed_aux : allowed_det;
		size_t na = aux ? 7 : 4, i;
		for (i = 0; i < na && strcmp(k->string, allowed[i]); i++)
			;
		if (i == na)
			return BAD(c, "%s.%s: unknown key", path, k->string);
	}
	snprintf(p, sizeof p, "%s.id", path);
	if ((rc = get_id(c, cJSON_GetObjectItemCaseSensitive(j, "id"), p, &m->id_first)))
		return rc;
	m->id_last = m->id_first;
	const cJSON *last = cJSON_GetObjectItemCaseSensitive(j, "id_last");
	snprintf(p, sizeof p, "%s.id_last", path);
	if (last && (rc = get_id(c, last, p, &m->id_last)))
		return rc;
	const cJSON *key = cJSON_GetObjectItemCaseSensitive(j, "key");
	snprintf(p, sizeof p, "%s.key", path);
	if (key && (rc = get_signal(c, key, p, &m->key)))
		return rc;
	const cJSON *fields = cJSON_GetObjectItemCaseSensitive(j, "fields");
	if (fields && !cJSON_IsObject(fields))
		return BAD(c, "%s.fields: expected an object of field: signal", path);
	for (const cJSON *f = fields ? fields->child : NULL; f; f = f->next) {
		int idx = field_index(f->string);
		snprintf(p, sizeof p, "%s.fields.%s", path, f->string);
		if (idx < 0)
			return BAD(c, "%s: unknown field (known: range, azimuth, x, y, rcs, range_rate, vx, vy, status, "
				      "quality, invalid)", p);
		if ((rc = get_signal(c, f, p, &m->field[idx])))
			return rc;
	}
	if (aux) {
		const cJSON *g = cJSON_GetObjectItemCaseSensitive(j, "group");
		if (g) {
			snprintf(p, sizeof p, "%s.group", path);
			if ((rc = get_signal(c, g, p, &m->group)))
				return rc;
			const char *names[3] = {"slots", "stride", "slot_bits"};
			uint8_t *dst[3] = {&m->slots, &m->stride, &m->slot_bits};
			for (int i = 0; i < 3; i++) {
				const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, names[i]);
				if (!cJSON_IsNumber(v) || v->valuedouble < 1 || v->valuedouble > 64 ||
				    v->valuedouble != floor(v->valuedouble))
					return BAD(c, "%s.%s: expected an integer 1..64 with a group", path, names[i]);
				*dst[i] = (uint8_t)v->valuedouble;
			}
		}
	}
	return 0;
}

static int choice(struct ctx *c, const cJSON *root, const char *key, const char *const *opts, int n, int dflt,
		  int *out)
{
	const cJSON *j = cJSON_GetObjectItemCaseSensitive(root, key);
	if (!j) {
		*out = dflt;
		return 0;
	}
	if (cJSON_IsString(j))
		for (int i = 0; i < n; i++)
			if (!strcmp(j->valuestring, opts[i])) {
				*out = i;
				return 0;
			}
	char list[96] = "";
	for (int i = 0; i < n; i++)
		snprintf(list + strlen(list), sizeof list - strlen(list), "%s'%s'", i ? " or " : "", opts[i]);
	return BAD(c, "%s: expected %s", key, list);
}

/* Every key of the layout object is one the format has (a typo is an error,
 * not a default silently taken). */
static int known_keys(struct ctx *c, const cJSON *root)
{
	static const char *const known[] = {"name", "sensor_id_stride", "coordinates", "azimuth_unit",
					    "azimuth_positive", "count_mode", "header", "detection", "aux",
					    "keep", "other_ids", "comment"};
	for (const cJSON *k = root->child; k; k = k->next) {
		size_t i;
		for (i = 0; i < sizeof known / sizeof known[0] && strcmp(k->string, known[i]); i++)
			;
		if (i == sizeof known / sizeof known[0])
			return BAD(c, "%s: unknown key", k->string);
	}
	return 0;
}

/* name, sensor_id_stride and the four choices. */
static int parse_top(struct ctx *c, const cJSON *root, struct ra_radar_layout *l)
{
	static const char *const coords[] = {"polar", "cartesian"}, *const units[] = {"deg", "rad"},
				  *const sides[] = {"left", "right"}, *const modes[] = {"header", "fixed"};
	int rc, v;
	const cJSON *name = cJSON_GetObjectItemCaseSensitive(root, "name");
	if (!cJSON_IsString(name) || !name->valuestring[0] || strlen(name->valuestring) >= RA_LAYOUT_NAME_MAX)
		return BAD(c, "name: expected a non-empty string of at most %d characters", RA_LAYOUT_NAME_MAX - 1);
	strcpy(l->name, name->valuestring);
	const cJSON *stride = cJSON_GetObjectItemCaseSensitive(root, "sensor_id_stride");
	if (stride) {
		if (!cJSON_IsNumber(stride) || stride->valuedouble < 0 || stride->valuedouble > 0x100)
			return BAD(c, "sensor_id_stride: expected 0..256");
		l->id_stride_per_sensor = (uint32_t)stride->valuedouble;
	}
	if ((rc = choice(c, root, "coordinates", coords, 2, 0, &v)))
		return rc;
	l->cartesian = v == 1;
	if ((rc = choice(c, root, "azimuth_unit", units, 2, 0, &v)))
		return rc;
	l->azimuth_scale = v ? 1.0 : M_PI / 180.0;
	if ((rc = choice(c, root, "azimuth_positive", sides, 2, 0, &v)))
		return rc;
	if (v)
		l->azimuth_scale = -l->azimuth_scale;
	if ((rc = choice(c, root, "count_mode", modes, 2, 0, &v)))
		return rc;
	l->count_mode = v ? RA_COUNT_FIXED : RA_COUNT_HEADER;
	return 0;
}

/* header: {id, count (a signal or a list of them), counter}. */
static int parse_header(struct ctx *c, const cJSON *root, struct ra_radar_layout *l)
{
	int rc;
	const cJSON *h = cJSON_GetObjectItemCaseSensitive(root, "header");
	if (!cJSON_IsObject(h))
		return BAD(c, "header: expected an object with id, count and counter");
	if ((rc = get_id(c, cJSON_GetObjectItemCaseSensitive(h, "id"), "header.id", &l->header_id)))
		return rc;
	const cJSON *cnt = cJSON_GetObjectItemCaseSensitive(h, "count");
	if (cnt) {
		if (cJSON_IsString(cnt)) {
			if ((rc = get_signal(c, cnt, "header.count", &l->count[0])))
				return rc;
		} else if (cJSON_IsArray(cnt) && cJSON_GetArraySize(cnt) >= 1 &&
			   cJSON_GetArraySize(cnt) <= RA_LAYOUT_MAX_COUNT) {
			for (int i = 0; i < cJSON_GetArraySize(cnt); i++) {
				char p[32];
				snprintf(p, sizeof p, "header.count[%d]", i);
				if ((rc = get_signal(c, cJSON_GetArrayItem(cnt, i), p, &l->count[i])))
					return rc;
			}
		} else {
			return BAD(c, "header.count: expected a signal or a list of up to %d signals", RA_LAYOUT_MAX_COUNT);
		}
	}
	const cJSON *ctr = cJSON_GetObjectItemCaseSensitive(h, "counter");
	if (ctr && (rc = get_signal(c, ctr, "header.counter", &l->counter)))
		return rc;
	return 0;
}

/* aux: a list of messages beside the detection. */
static int parse_aux(struct ctx *c, const cJSON *root, struct ra_radar_layout *l)
{
	int rc;
	const cJSON *aux = cJSON_GetObjectItemCaseSensitive(root, "aux");
	if (!aux)
		return 0;
	if (!cJSON_IsArray(aux) || cJSON_GetArraySize(aux) > RA_LAYOUT_MAX_AUX)
		return BAD(c, "aux: expected a list of at most %d messages", RA_LAYOUT_MAX_AUX);
	for (int i = 0; i < cJSON_GetArraySize(aux); i++) {
		char p[32];
		snprintf(p, sizeof p, "aux[%d]", i);
		if ((rc = get_message(c, cJSON_GetArrayItem(aux, i), p, &l->aux[i], true)))
			return rc;
		l->n_aux++;
	}
	return 0;
}

/* keep: {field, drop: [values]}: detections whose field has one of the
 * values are dropped. */
static int parse_keep(struct ctx *c, const cJSON *root, struct ra_radar_layout *l)
{
	const cJSON *keep = cJSON_GetObjectItemCaseSensitive(root, "keep");
	if (!keep)
		return 0;
	const cJSON *f = cJSON_GetObjectItemCaseSensitive(keep, "field");
	const cJSON *drop = cJSON_GetObjectItemCaseSensitive(keep, "drop");
	if (!cJSON_IsString(f) || field_index(f->valuestring) < 0)
		return BAD(c, "keep.field: expected a field name");
	if (!cJSON_IsArray(drop) || cJSON_GetArraySize(drop) < 1 || cJSON_GetArraySize(drop) > 4)
		return BAD(c, "keep.drop: expected a list of 1..4 values to drop");
	l->keep_field = field_index(f->valuestring);
	for (int i = 0; i < cJSON_GetArraySize(drop); i++) {
		const cJSON *d = cJSON_GetArrayItem(drop, i);
		if (!cJSON_IsNumber(d))
			return BAD(c, "keep.drop[%d]: expected a number", i);
		l->drop_values[l->n_drop++] = d->valuedouble;
	}
	return 0;
}

/* other_ids: the radar's other messages, counted, not rejected as unknown. */
static int parse_other(struct ctx *c, const cJSON *root, struct ra_radar_layout *l)
{
	int rc;
	const cJSON *other = cJSON_GetObjectItemCaseSensitive(root, "other_ids");
	if (!other)
		return 0;
	if (!cJSON_IsArray(other) || cJSON_GetArraySize(other) > RA_LAYOUT_MAX_OTHER)
		return BAD(c, "other_ids: expected a list of at most %d IDs", RA_LAYOUT_MAX_OTHER);
	for (int i = 0; i < cJSON_GetArraySize(other); i++) {
		char p[32];
		snprintf(p, sizeof p, "other_ids[%d]", i);
		if ((rc = get_id(c, cJSON_GetArrayItem(other, i), p, &l->other_ids[l->n_other])))
			return rc;
		l->n_other++;
	}
	return 0;
}

int ra_radar_layout_from_json(const char *json, struct ra_radar_layout *l, char *err, size_t errlen)
{
	struct ctx c = {err, errlen};
	int rc;
	memset(l, 0, sizeof *l);
	l->keep_field = -1;
	cJSON *root = cJSON_Parse(json);
	if (!root) {
		const char *at = cJSON_GetErrorPtr();
		return BAD(&c, "not valid JSON near '%.20s'", at ? at : "");
	}
	if (!cJSON_IsObject(root))
		rc = BAD(&c, "a layout is a JSON object");
	else if (!(rc = known_keys(&c, root)) && !(rc = parse_top(&c, root, l)) && !(rc = parse_header(&c, root, l)) &&
		 !(rc = get_message(&c, cJSON_GetObjectItemCaseSensitive(root, "detection"), "detection", &l->det, false)) &&
		 !(rc = parse_aux(&c, root, l)) && !(rc = parse_keep(&c, root, l)) && !(rc = parse_other(&c, root, l)))
		rc = ra_radar_layout_finish(l, err, errlen);
	cJSON_Delete(root);
	return rc;
}
