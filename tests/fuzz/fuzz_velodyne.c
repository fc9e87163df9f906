/* SPDX-License-Identifier: Apache-2.0 */
/* libFuzzer target: the Velodyne decoder, fed a stream of packets cut from
 * the input, must reject or decode each cleanly (finite points, rings and
 * azimuths in range, blocks in order, every rejection counted); a packet it
 * can parse must encode back to the same bytes. The first input byte picks
 * the target: the decoder (model auto, HDL-32E, VLP-16), the position packet,
 * or the calibration XML. */
#include "radalign/velodyne.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static struct ra_velo_decoder dec;
static struct ra_velo_point pts[RA_VELO_MAX_POINTS];

static uint64_t rejected(const struct ra_velo_stats *s)
{
	return s->bad_length + s->unknown_product + s->bad_return_mode + s->bad_flag + s->bad_azimuth +
	       s->model_pending + s->model_conflict;
}

static void decode_stream(enum ra_velo_model model, const uint8_t *data, size_t size)
{
	ra_velo_decoder_init(&dec, model);
	uint64_t bad = 0, good = 0;
	for (size_t off = 0; off < size || off == 0; off += RA_VELO_PACKET_LEN) {
		size_t len = size - off < RA_VELO_PACKET_LEN ? size - off : RA_VELO_PACKET_LEN;
		struct ra_velo_packet_info info;
		int n = ra_velo_decode(&dec, data + off, len, pts, RA_VELO_MAX_POINTS, &info);
		if (n < 0) {
			/* auto: -EAGAIN while the model is undecided, -EPROTO when the evidence disagrees */
			if (n != -EMSGSIZE && n != -EBADMSG && n != -EPROTONOSUPPORT && n != -EAGAIN && n != -EPROTO)
				abort();
			if ((n == -EAGAIN || n == -EPROTO) && model != RA_VELO_MODEL_AUTO)
				abort();
			bad++;
		} else {
			good++;
			if (n > RA_VELO_MAX_POINTS || n != info.n_points || info.block_start[RA_VELO_BLOCKS] != n)
				abort();
			unsigned lasers = ra_velo_lasers(info.model);
			for (int b = 0; b < RA_VELO_BLOCKS; b++)
				if (info.block_start[b] > info.block_start[b + 1] || info.azimuth[b] > 36000)
					abort();
			for (int k = 0; k < n; k++) {
				const struct ra_velo_point *p = &pts[k];
				if (!isfinite(p->x) || !isfinite(p->y) || !isfinite(p->z) || !(p->distance > 0) ||
				    p->distance > 131.1 || p->ring >= lasers || p->block >= RA_VELO_BLOCKS ||
				    !(p->azimuth >= 0 && p->azimuth < 360) || !isfinite(p->time_us))
					abort();
				if (fabs(sqrt((double)p->x * p->x + (double)p->y * p->y + (double)p->z * p->z) -
					 p->distance) > 1e-3)
					abort();
			}
			struct ra_velo_raw r;
			uint8_t again[RA_VELO_PACKET_LEN];
			if (ra_velo_parse_raw(data + off, len, &r) != 0)
				abort();
			/* the decoder takes any timestamp; the encoder only one within the hour */
			int e = ra_velo_encode(&r, again, sizeof again);
			if (r.timestamp_us < RA_VELO_US_PER_HOUR
				    ? e != RA_VELO_PACKET_LEN || memcmp(again, data + off, len)
				    : e != -EINVAL)
				abort();
		}
		if (len == 0)
			break;
	}
	if (rejected(&dec.stats) != bad || dec.stats.packets != good)
		abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (size < 1)
		return 0;
	uint8_t mode = data[0] % 5;
	data++;
	size--;
	if (mode < 3) {
		decode_stream((enum ra_velo_model)mode, data, size);
	} else if (mode == 3) {
		struct ra_velo_position p;
		if (ra_velo_parse_position(data, size, &p) == 0) {
			size_t n = strnlen(p.nmea, sizeof p.nmea);
			if (n == sizeof p.nmea)
				abort();
			for (size_t i = 0; i < n; i++)
				if (p.nmea[i] < 0x20 || p.nmea[i] > 0x7e)
					abort();
		}
	} else {
		struct ra_velo_calib c;
		char err[256];
		int rc = ra_velo_calib_parse_xml((const char *)data, size, "fuzz", &c, err, sizeof err);
		if (rc == 0) {
			if (c.n_lasers < 1 || c.n_lasers > RA_VELO_MAX_LASERS || !(c.dist_lsb_m > 0))
				abort();
			for (unsigned k = 0; k < c.n_lasers; k++)
				if (!isfinite(c.laser[k].vert_deg) || fabs(c.laser[k].vert_deg) > 90)
					abort();
			ra_velo_decoder_init(&dec, RA_VELO_MODEL_AUTO);
			ra_velo_decoder_set_calib(&dec, RA_VELO_MODEL_AUTO, &c);
		} else if (rc != -EINVAL || strncmp(err, "fuzz", 4)) {
			abort(); /* a failure says why, naming the file */
		}
	}
	return 0;
}
