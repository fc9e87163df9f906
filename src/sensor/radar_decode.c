/* SPDX-License-Identifier: Apache-2.0 */
/* The cycle state machine: a header opens a cycle (closing the one before),
 * detection messages fill it, auxiliary messages complete detections by
 * key. A cycle is delivered at the next header, or at once when its last
 * detection arrives and the layout has no auxiliary messages to wait for
 * (an empty list waits for the next header). */
#include "radalign/radar.h"

#include <errno.h>
#include <string.h>

int ra_radar_decoder_init(struct ra_radar_decoder *d, const struct ra_radar_layout *l, unsigned sensor_id,
			  char *err, size_t errlen)
{
	if (!d)
		return -EINVAL;
	memset(d, 0, sizeof *d);
	return ra_radar_codec_init(&d->codec, l, sensor_id, err, errlen);
}

void ra_radar_decoder_reset(struct ra_radar_decoder *d)
{
	d->in_cycle = false;
	d->local_counter = 0;
	memset(d->slot_of_key, 0, sizeof d->slot_of_key);
	memset(&d->cur, 0, sizeof d->cur);
	d->last_reject = 0;
}

static int reject(struct ra_radar_decoder *d, enum ra_radar_reject r)
{
	d->stats.rejected[r]++;
	d->last_reject = r;
	return -EBADMSG;
}

static int finish(struct ra_radar_decoder *d, struct ra_radar_cycle *out)
{
	if (!d->in_cycle)
		return 0;
	d->in_cycle = false;
	d->cur.complete = d->cur.received == d->cur.expected;
	d->stats.cycles++;
	d->stats.incomplete_cycles += !d->cur.complete;
	for (uint32_t i = 0; i < d->cur.n; i++)
		ra_detection_derive(&d->cur.det[i]);
	/* copy only what is filled: a cycle holds up to 256 detections */
	size_t head = offsetof(struct ra_radar_cycle, det);
	memcpy(out, &d->cur, head + sizeof(struct ra_detection) * d->cur.n);
	return 1;
}

int ra_radar_flush(struct ra_radar_decoder *d, struct ra_radar_cycle *out) { return finish(d, out); }

static void read_fields(const struct ra_radar_layout *l, const struct ra_layout_msg *m, const uint8_t *data,
			unsigned len, unsigned shift_bits, struct ra_detection *det)
{
	for (int f = 0; f < RA_NFIELDS; f++) {
		struct ra_can_signal s = m->field[f];
		if (!s.len)
			continue;
		s.start = (uint16_t)(s.start + shift_bits);
		if (ra_can_signal_last_byte(&s) >= len)
			continue;
		double v = ra_can_signal_get(&s, data);
		if (f == RA_F_AZIMUTH)
			v *= l->azimuth_scale;
		det->v[f] = v;
		det->has |= 1u << f;
	}
}

static bool dropped(const struct ra_radar_layout *l, const struct ra_detection *det)
{
	if (l->keep_field < 0 || !(det->has & (1u << l->keep_field)))
		return false;
	for (unsigned k = 0; k < l->n_drop; k++)
		if (det->v[l->keep_field] == l->drop_values[k])
			return true;
	return false;
}

static int detection(struct ra_radar_decoder *d, const struct ra_can_frame *f, uint32_t id)
{
	const struct ra_radar_layout *l = &d->codec.lay;
	if (f->len < l->det.min_len)
		return reject(d, RA_REJ_SHORT);
	if (!d->in_cycle)
		return reject(d, RA_REJ_NO_HEADER);
	uint64_t key = l->det.key.len ? ra_can_signal_raw(&l->det.key, f->data) : id - l->det.id_first;
	if (key >= RA_RADAR_MAX_DET)
		return reject(d, RA_REJ_BAD_KEY);
	if (d->cur.received >= d->cur.expected && l->count_mode == RA_COUNT_HEADER)
		return reject(d, RA_REJ_TOO_MANY);
	if (d->slot_of_key[key] != -1)
		return reject(d, RA_REJ_DUPLICATE);
	d->cur.received++;
	d->stats.detections++;
	struct ra_detection *det = &d->cur.det[d->cur.n];
	memset(det, 0, sizeof *det);
	det->key = (uint32_t)key;
	read_fields(l, &l->det, f->data, f->len, 0, det);
	if (dropped(l, det)) {
		d->slot_of_key[key] = -2;
		d->stats.dropped_detections++;
	} else {
		d->slot_of_key[key] = (int16_t)d->cur.n++;
	}
	return 0;
}

static int auxiliary(struct ra_radar_decoder *d, const struct ra_can_frame *f, unsigned a)
{
	const struct ra_radar_layout *l = &d->codec.lay;
	const struct ra_layout_msg *m = &l->aux[a];
	if (f->len < m->min_len)
		return reject(d, RA_REJ_SHORT);
	if (!d->in_cycle)
		return reject(d, RA_REJ_NO_HEADER);
	d->stats.aux++;
	if (!m->slots) {
		uint64_t key = ra_can_signal_raw(&m->key, f->data);
		if (key >= RA_RADAR_MAX_DET)
			return reject(d, RA_REJ_BAD_KEY);
		int slot = d->slot_of_key[key];
		if (slot == -1)
			return reject(d, RA_REJ_UNMATCHED);
		if (slot >= 0)
			read_fields(l, m, f->data, f->len, 0, &d->cur.det[slot]);
		d->cur.aux[a]++;
		return 0;
	}
	/* grouped: slot k of group g belongs to key g·stride + k */
	uint64_t g = ra_can_signal_raw(&m->group, f->data);
	for (unsigned k = 0; k < m->slots; k++) {
		uint64_t key = g * m->stride + k;
		if (key >= RA_RADAR_MAX_DET)
			break;
		int slot = d->slot_of_key[key];
		if (slot >= 0)
			read_fields(l, m, f->data, f->len, m->slot_bits * k, &d->cur.det[slot]);
	}
	d->cur.aux[a]++;
	return 0;
}

int ra_radar_decode(struct ra_radar_decoder *d, const struct ra_can_frame *f, struct ra_radar_cycle *out)
{
	const struct ra_radar_layout *l = &d->codec.lay;
	d->stats.frames++;
	/* before the ID: an error frame's "ID" is its error class, and an FD
	 * frame on a layout's ID is still not that layout's message */
	if (f->id & RA_CAN_ERR)
		return reject(d, RA_REJ_ERROR_FRAME);
	if (f->fd)
		return reject(d, RA_REJ_FD);
	if (f->id & (RA_CAN_RTR | RA_CAN_EFF))
		return reject(d, RA_REJ_FRAME_TYPE);
	if ((f->id & RA_CAN_ID_MASK) < d->codec.id_offset)
		return reject(d, RA_REJ_UNKNOWN_ID);
	uint32_t id = (f->id & RA_CAN_ID_MASK) - d->codec.id_offset;

	if (id == l->header_id) {
		if (f->len < l->header_min_len)
			return reject(d, RA_REJ_SHORT);
		int done = finish(d, out);
		d->stats.headers++;
		d->in_cycle = true;
		memset(&d->cur, 0, offsetof(struct ra_radar_cycle, det));
		memset(d->slot_of_key, 0xff, sizeof d->slot_of_key); /* all -1 */
		d->cur.t_ns = f->t_ns;
		d->cur.counter = l->counter.len ? (uint32_t)ra_can_signal_raw(&l->counter, f->data) : d->local_counter;
		d->local_counter++;
		if (l->count_mode == RA_COUNT_FIXED) {
			d->cur.expected = l->det.id_last - l->det.id_first + 1;
		} else {
			for (int k = 0; k < RA_LAYOUT_MAX_COUNT; k++)
				if (l->count[k].len)
					d->cur.expected += (uint32_t)ra_can_signal_raw(&l->count[k], f->data);
		}
		/* an empty list is delivered with the next header */
		return done;
	}
	if (id >= l->det.id_first && id <= l->det.id_last) {
		int rc = detection(d, f, id);
		if (rc)
			return rc;
		if (l->n_aux == 0 && d->cur.received == d->cur.expected)
			return finish(d, out);
		return 0;
	}
	for (unsigned a = 0; a < l->n_aux; a++)
		if (id == l->aux[a].id_first)
			return auxiliary(d, f, a);
	for (unsigned o = 0; o < l->n_other; o++)
		if (id == l->other_ids[o]) {
			d->stats.other++;
			return 0;
		}
	return reject(d, RA_REJ_UNKNOWN_ID);
}
