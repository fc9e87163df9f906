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

int ra_radar_encode(const struct ra_radar_codec *codec, const struct ra_radar_cycle *c,
		    struct ra_can_frame *frames, size_t max)
{
	const struct ra_radar_layout *l = &codec->lay;
	const uint32_t off = codec->id_offset;
	size_t n = 0;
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

	if (!(f = next(frames, max, &n, l->header_id + off, l->header_min_len, c->t_ns)))
		return -ENOSPC;
	if (l->counter.len && (rc = ra_can_signal_set(&l->counter, f->data,
						      fmod((double)c->counter, ldexp(1.0, l->counter.len)))))
		return rc;
	if (l->count_mode == RA_COUNT_HEADER) {
		/* spread the count over the count signals (near, then far) */
		double left = c->n;
		for (int k = 0; k < RA_LAYOUT_MAX_COUNT && l->count[k].len; k++) {
			double cap = ldexp(1.0, l->count[k].len) - 1.0;
			double here = left < cap ? left : cap;
			if ((rc = ra_can_signal_set(&l->count[k], f->data, here)))
				return rc;
			left -= here;
		}
		if (left > 0)
			return -ERANGE;
		for (uint32_t i = 0; i < c->n; i++) {
			if (!(f = next(frames, max, &n, l->det.id_first + off, l->det.min_len, c->t_ns)))
				return -ENOSPC;
			if ((rc = ra_can_signal_set(&l->det.key, f->data, det[i].key)) ||
			    (rc = put_fields(l, &l->det, 0, &det[i], f->data)))
				return rc;
		}
	} else {
		/* every slot is sent; an empty one carries the layout's drop value */
		uint32_t slots = l->det.id_last - l->det.id_first + 1;
		for (uint32_t s = 0; s < slots; s++) {
			if (!(f = next(frames, max, &n, l->det.id_first + s + off, l->det.min_len, c->t_ns)))
				return -ENOSPC;
			const struct ra_detection *d = NULL;
			for (uint32_t i = 0; i < c->n && !d; i++)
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
	}

	for (unsigned a = 0; a < l->n_aux; a++) {
		const struct ra_layout_msg *m = &l->aux[a];
		if (!m->slots) {
			for (uint32_t i = 0; i < c->n; i++) {
				if (!(f = next(frames, max, &n, m->id_first + off, m->min_len, c->t_ns)))
					return -ENOSPC;
				if ((rc = ra_can_signal_set(&m->key, f->data, det[i].key)) ||
				    (rc = put_fields(l, m, 0, &det[i], f->data)))
					return rc;
			}
			continue;
		}
		uint32_t slots = l->count_mode == RA_COUNT_FIXED ? l->det.id_last - l->det.id_first + 1 : RA_RADAR_MAX_DET;
		for (uint32_t g = 0; g * m->stride < slots; g++) {
			if (!(f = next(frames, max, &n, m->id_first + off, 8, c->t_ns)))
				return -ENOSPC;
			if ((rc = ra_can_signal_set(&m->group, f->data, g)))
				return rc;
			for (unsigned k = 0; k < m->slots; k++)
				for (uint32_t i = 0; i < c->n; i++)
					if (det[i].key == g * m->stride + k && (rc = put_fields(l, m, m->slot_bits * k, &det[i], f->data)))
						return rc;
		}
	}
	return (int)n;
}
