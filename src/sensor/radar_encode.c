/* SPDX-License-Identifier: Apache-2.0 */
/* The mirror of the decoder: a cycle's frames as the radar would send them.
 * The simulator and the tests produce their CAN traffic with it, so every
 * frame on a simulated bus went through the same tables that decode it. */
#include "radalign/radar.h"

#include <errno.h>
#include <math.h>
#include <string.h>

static int put(const struct ra_can_signal *s, unsigned shift_bits, uint8_t *data, double v)
{
	struct ra_can_signal t = *s;
	t.start = (uint16_t)(t.start + shift_bits);
	return ra_can_signal_set(&t, data, v);
}

static int put_fields(const struct ra_radar_layout *l, const struct ra_layout_msg *m, unsigned shift,
		      const struct ra_detection *det, uint8_t *data)
{
	for (int f = 0; f < RA_NFIELDS; f++) {
		if (!m->field[f].len || !(det->has & (1u << f)))
			continue;
		double v = det->v[f];
		if (f == RA_F_AZIMUTH)
			v /= l->azimuth_scale;
		int rc = put(&m->field[f], shift, data, v);
		if (rc)
			return rc;
	}
	return 0;
}

static struct ra_can_frame *next(struct ra_can_frame *frames, size_t max, size_t *n, uint32_t id,
				 unsigned len, int64_t t)
{
	if (*n >= max)
		return NULL;
	struct ra_can_frame *f = &frames[(*n)++];
	memset(f, 0, sizeof *f);
	f->id = id;
	f->len = (uint8_t)(len > 8 ? len : 8);
	f->t_ns = t;
	return f;
}

/* Where a cycle's frames go: the output and how many are in it. */
struct enc {
	const struct ra_radar_layout *l;
	uint32_t off;
	struct ra_can_frame *frames;
	size_t max, n;
	int64_t t_ns;
};

/* The header's count spread over the count signals (near, then far), then
 * one detection message per detection. */
static int encode_counted(struct enc *e, struct ra_can_frame *hdr, const struct ra_detection *det, uint32_t nd)
{
	const struct ra_radar_layout *l = e->l;
	struct ra_can_frame *f;
	double left = nd;
	int rc;
	for (int k = 0; k < RA_LAYOUT_MAX_COUNT && l->count[k].len; k++) {
		double cap = ldexp(1.0, l->count[k].len) - 1.0;
		double here = left < cap ? left : cap;
		if ((rc = ra_can_signal_set(&l->count[k], hdr->data, here)))
			return rc;
		left -= here;
	}
	if (left > 0)
		return -ERANGE;
	for (uint32_t i = 0; i < nd; i++) {
		if (!(f = next(e->frames, e->max, &e->n, l->det.id_first + e->off, l->det.min_len, e->t_ns)))
			return -ENOSPC;
		if ((rc = ra_can_signal_set(&l->det.key, f->data, det[i].key)) ||
		    (rc = put_fields(l, &l->det, 0, &det[i], f->data)))
			return rc;
	}
	return 0;
}

/* Every slot is sent; an empty one carries the layout's drop value. */
static int encode_slots(struct enc *e, const struct ra_detection *det, uint32_t nd)
{
	const struct ra_radar_layout *l = e->l;
	uint32_t slots = l->det.id_last - l->det.id_first + 1;
	int rc;
	for (uint32_t s = 0; s < slots; s++) {
		struct ra_can_frame *f = next(e->frames, e->max, &e->n, l->det.id_first + s + e->off, l->det.min_len, e->t_ns);
		if (!f)
			return -ENOSPC;
		const struct ra_detection *d = NULL;
		for (uint32_t i = 0; i < nd && !d; i++)
			if (det[i].key == s)
				d = &det[i];
		if (d) {
			if ((rc = put_fields(l, &l->det, 0, d, f->data)))
				return rc;
		} else if (l->keep_field >= 0 && l->n_drop &&
			   (rc = ra_can_signal_set(&l->det.field[l->keep_field], f->data, l->drop_values[0]))) {
			return rc;
		}
	}
	return 0;
}

/* An aux message: one per detection, or (slotted) groups of m->slots. */
static int encode_aux(struct enc *e, const struct ra_layout_msg *m, const struct ra_detection *det, uint32_t nd)
{
	const struct ra_radar_layout *l = e->l;
	struct ra_can_frame *f;
	int rc;
	if (!m->slots) {
		for (uint32_t i = 0; i < nd; i++) {
			if (!(f = next(e->frames, e->max, &e->n, m->id_first + e->off, m->min_len, e->t_ns)))
				return -ENOSPC;
			if ((rc = ra_can_signal_set(&m->key, f->data, det[i].key)) ||
			    (rc = put_fields(l, m, 0, &det[i], f->data)))
				return rc;
		}
		return 0;
	}
	uint32_t slots = l->count_mode == RA_COUNT_FIXED ? l->det.id_last - l->det.id_first + 1 : RA_RADAR_MAX_DET;
	for (uint32_t g = 0; g * m->stride < slots; g++) {
		if (!(f = next(e->frames, e->max, &e->n, m->id_first + e->off, 8, e->t_ns)))
			return -ENOSPC;
		if ((rc = ra_can_signal_set(&m->group, f->data, g)))
			return rc;
		for (unsigned k = 0; k < m->slots; k++)
			for (uint32_t i = 0; i < nd; i++)
				if (det[i].key == g * m->stride + k && (rc = put_fields(l, m, m->slot_bits * k, &det[i], f->data)))
					return rc;
	}
	return 0;
}

int ra_radar_encode(const struct ra_radar_codec *codec, const struct ra_radar_cycle *c,
		    struct ra_can_frame *frames, size_t max)
{
	const struct ra_radar_layout *l = &codec->lay;
	struct enc e = {.l = l, .off = codec->id_offset, .frames = frames, .max = max, .t_ns = c->t_ns};
	int rc;
	struct ra_can_frame *f;

	if (c->n > RA_RADAR_MAX_DET)
		return -EINVAL;
	/* the values as they go on the wire: derived ones filled in */
	struct ra_detection det[RA_RADAR_MAX_DET];
	for (uint32_t i = 0; i < c->n; i++) {
		det[i] = c->det[i];
		ra_detection_derive(&det[i]);
		if (det[i].key >= RA_RADAR_MAX_DET)
			return -ERANGE;
	}

	if (!(f = next(frames, max, &e.n, l->header_id + e.off, l->header_min_len, c->t_ns)))
		return -ENOSPC;
	if (l->counter.len && (rc = ra_can_signal_set(&l->counter, f->data,
						      fmod((double)c->counter, ldexp(1.0, l->counter.len)))))
		return rc;
	rc = l->count_mode == RA_COUNT_HEADER ? encode_counted(&e, f, det, c->n) : encode_slots(&e, det, c->n);
	if (rc)
		return rc;
	for (unsigned a = 0; a < l->n_aux; a++)
		if ((rc = encode_aux(&e, &l->aux[a], det, c->n)))
			return rc;
	return (int)e.n;
}
