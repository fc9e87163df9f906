/* SPDX-License-Identifier: Apache-2.0 */
/* Binding a layout to a sensor, and the checks every layout must pass. */
#include "radalign/radar.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *const field_names[RA_NFIELDS] = {
	"range", "azimuth", "x", "y", "rcs", "range_rate", "vx", "vy", "status", "quality", "invalid"};

const char *ra_det_field_name(enum ra_det_field f) { return (unsigned)f < RA_NFIELDS ? field_names[f] : "?"; }

static const char *const reject_names[RA_NREJECT] = {
	"unknown_id", "short_frame", "frame_type", "no_header", "too_many", "duplicate", "bad_key", "unmatched", "can_fd", "error_frame"};

const char *ra_radar_reject_name(enum ra_radar_reject r) { return (unsigned)r < RA_NREJECT ? reject_names[r] : "?"; }

static unsigned sig_bytes(const struct ra_can_signal *s) { return s->len ? ra_can_signal_last_byte(s) + 1 : 0; }

static unsigned msg_min_len(const struct ra_layout_msg *m)
{
	unsigned n = sig_bytes(&m->key);
	if (m->slots) /* grouped: the group and the first slot must be there */
		n = sig_bytes(&m->group) > n ? sig_bytes(&m->group) : n;
	for (int f = 0; f < RA_NFIELDS; f++)
		if (sig_bytes(&m->field[f]) > n)
			n = sig_bytes(&m->field[f]);
	return n;
}

int ra_radar_layout_finish(struct ra_radar_layout *l, char *err, size_t errlen)
{
#define BAD(...) do { snprintf(err, errlen, __VA_ARGS__); return -EINVAL; } while (0)
	if (!l->name[0])
		BAD("layout has no name");
	if (l->det.id_last < l->det.id_first || l->det.id_last - l->det.id_first >= RA_RADAR_MAX_DET)
		BAD("%s: detection ID range %#x..%#x is empty or wider than %d", l->name, l->det.id_first,
		    l->det.id_last, RA_RADAR_MAX_DET);
	if (l->det.id_first != l->det.id_last && l->det.key.len)
		BAD("%s: a detection ID range takes its key from the ID; drop the key signal", l->name);
	if (l->det.id_first == l->det.id_last && !l->det.key.len)
		BAD("%s: a single detection ID needs a key signal", l->name);
	if (l->count_mode == RA_COUNT_HEADER && !l->count[0].len)
		BAD("%s: count mode 'header' needs a count signal in the header", l->name);
	bool polar = l->det.field[RA_F_RANGE].len && l->det.field[RA_F_AZIMUTH].len;
	bool cart = l->det.field[RA_F_X].len && l->det.field[RA_F_Y].len;
	if (l->cartesian ? !cart : !polar)
		BAD("%s: detections need %s", l->name, l->cartesian ? "x and y" : "range and azimuth");
	if (!l->cartesian && !(l->azimuth_scale != 0.0 && isfinite(l->azimuth_scale)))
		BAD("%s: azimuth unit missing", l->name);
	if (l->keep_field >= RA_NFIELDS || l->n_drop > 4 || l->n_aux > RA_LAYOUT_MAX_AUX ||
	    l->n_other > RA_LAYOUT_MAX_OTHER)
		BAD("%s: keep rule, aux or other-ID list out of bounds", l->name);
	l->header_min_len = 0;
	for (int k = 0; k < RA_LAYOUT_MAX_COUNT; k++)
		if (sig_bytes(&l->count[k]) > l->header_min_len)
			l->header_min_len = (uint8_t)sig_bytes(&l->count[k]);
	if (sig_bytes(&l->counter) > l->header_min_len)
		l->header_min_len = (uint8_t)sig_bytes(&l->counter);
	l->det.min_len = (uint8_t)msg_min_len(&l->det);
	for (unsigned a = 0; a < l->n_aux; a++) {
		struct ra_layout_msg *m = &l->aux[a];
		if (m->id_last != m->id_first)
			BAD("%s: auxiliary message %#x: ID ranges are not supported", l->name, m->id_first);
		if (!m->slots && !m->key.len)
			BAD("%s: auxiliary message %#x needs a key signal or a group", l->name, m->id_first);
		if (m->slots && (!m->group.len || !m->stride || m->slot_bits == 0))
			BAD("%s: grouped auxiliary message %#x needs group, stride and slot_bits", l->name, m->id_first);
		m->min_len = (uint8_t)msg_min_len(m);
	}
	/* every ID of the layout must be distinct */
	uint32_t ids[2 + RA_LAYOUT_MAX_AUX + RA_LAYOUT_MAX_OTHER];
	unsigned n = 0;
	ids[n++] = l->header_id;
	for (unsigned a = 0; a < l->n_aux; a++)
		ids[n++] = l->aux[a].id_first;
	for (unsigned o = 0; o < l->n_other; o++)
		ids[n++] = l->other_ids[o];
	for (unsigned i = 0; i < n; i++) {
		if (ids[i] >= l->det.id_first && ids[i] <= l->det.id_last)
			BAD("%s: ID %#x is also a detection ID", l->name, ids[i]);
		for (unsigned j = 0; j < i; j++)
			if (ids[i] == ids[j])
				BAD("%s: ID %#x is used twice", l->name, ids[i]);
	}
	return 0;
#undef BAD
}

int ra_radar_codec_init(struct ra_radar_codec *c, const struct ra_radar_layout *l, unsigned sensor_id,
			char *err, size_t errlen)
{
	char dummy[8];
	if (!err) {
		err = dummy;
		errlen = sizeof dummy;
	}
	if (!c || !l) {
		snprintf(err, errlen, "no layout");
		return -EINVAL;
	}
	if (sensor_id > 15 || (sensor_id && !l->id_stride_per_sensor)) {
		snprintf(err, errlen, "%s: sensor id %u not supported by this layout", l->name, sensor_id);
		return -EINVAL;
	}
	c->lay = *l;
	c->id_offset = sensor_id * l->id_stride_per_sensor;
	return ra_radar_layout_finish(&c->lay, err, errlen);
}

void ra_detection_derive(struct ra_detection *d)
{
	const uint32_t R = 1u << RA_F_RANGE, A = 1u << RA_F_AZIMUTH, X = 1u << RA_F_X, Y = 1u << RA_F_Y;
	if ((d->has & (R | A)) == (R | A) && (d->has & (X | Y)) != (X | Y)) {
		d->v[RA_F_X] = d->v[RA_F_RANGE] * cos(d->v[RA_F_AZIMUTH]);
		d->v[RA_F_Y] = d->v[RA_F_RANGE] * sin(d->v[RA_F_AZIMUTH]);
		d->has |= X | Y;
	} else if ((d->has & (X | Y)) == (X | Y) && (d->has & (R | A)) != (R | A)) {
		d->v[RA_F_RANGE] = hypot(d->v[RA_F_X], d->v[RA_F_Y]);
		d->v[RA_F_AZIMUTH] = atan2(d->v[RA_F_Y], d->v[RA_F_X]);
		d->has |= R | A;
	}
	const uint32_t VX = 1u << RA_F_VX, VY = 1u << RA_F_VY, RR = 1u << RA_F_RANGE_RATE;
	if (!(d->has & RR) && (d->has & (VX | VY)) == (VX | VY) && d->v[RA_F_RANGE] > 0) {
		/* the velocity's line-of-sight component */
		d->v[RA_F_RANGE_RATE] = (d->v[RA_F_X] * d->v[RA_F_VX] + d->v[RA_F_Y] * d->v[RA_F_VY]) / d->v[RA_F_RANGE];
		d->has |= RR;
	}
}

size_t ra_radar_codec_ids(const struct ra_radar_codec *c, uint32_t *ids, size_t cap)
{
	const struct ra_radar_layout *l = &c->lay;
	size_t n = 0;
	if (n < cap)
		ids[n++] = l->header_id + c->id_offset;
	for (uint32_t id = l->det.id_first; id <= l->det.id_last && n < cap; id++)
		ids[n++] = id + c->id_offset;
	for (unsigned a = 0; a < l->n_aux && n < cap; a++)
		ids[n++] = l->aux[a].id_first + c->id_offset;
	return n;
}
