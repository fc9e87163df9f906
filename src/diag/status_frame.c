/* SPDX-License-Identifier: Apache-2.0 */
/* See status_frame.h. */
#include "diag/status_frame.h"
#include "diag/centideg.h"
#include "diag/uds.h"
#include "radalign/can_source.h"
#include "util/bytes.h"

#include <errno.h>
#include <math.h>
#include <string.h>

/* 0.01 deg, saturated to +-327.67; no angle, or a NaN, is the one
 * not-available code (-32768, as in UDS): never a real-looking value */
static int16_t centi(double deg, bool have)
{
	if (!have || isnan(deg))
		return RA_STATUS_NO_ANGLE;
	double v = round(deg * 100.0);
	if (v < -32767.0)
		v = -32767.0;
	if (v > 32767.0)
		v = 32767.0;
	return (int16_t)v;
}

/* No default case: -Wswitch names a new verdict left out here. */
unsigned ra_verdict_frame_value(enum ra_verdict_status v)
{
	switch (v) {
	case RA_VERDICT_PASS:
		return 0;
	case RA_VERDICT_FAIL:
		return 1;
	case RA_VERDICT_INCONCLUSIVE:
		return 2;
	case RA_VERDICT_NONE:
	case RA_VERDICT_COUNT:
		break;
	}
	return 3; /* none, and anything that is not a verdict */
}

int ra_verdict_from_frame_value(unsigned f, enum ra_verdict_status *v)
{
	for (int k = 0; k < RA_VERDICT_COUNT; k++)
		if (ra_verdict_frame_value((enum ra_verdict_status)k) == f) {
			*v = (enum ra_verdict_status)k;
			return 0;
		}
	return -EINVAL;
}

/* the angles are little-endian signals (the DBC's @1) */
static void put16(uint8_t *p, int16_t v) { ra_put_le16(p, (uint16_t)v); }
static int16_t get16(const uint8_t *p) { return (int16_t)ra_get_le16(p); }

void ra_status_frame_encode(const struct ra_status_frame *s, uint8_t out[RA_STATUS_FRAME_LEN])
{
	memset(out, 0, RA_STATUS_FRAME_LEN);
	out[0] = (uint8_t)(((unsigned)s->state & 0x0f) | ra_verdict_frame_value(s->verdict) << 4 |
			   (s->radar_ok ? 0x40 : 0) | (s->lidar_ok ? 0x80 : 0));
	out[1] = s->progress > 100 ? 100 : s->progress;
	put16(out + 2, centi(s->pitch_deg, s->have_angles));
	put16(out + 4, centi(s->roll_deg, s->have_angles));
	out[6] = s->detail;
	unsigned rs = s->result_state <= RA_RESULT_NONE ? (unsigned)s->result_state : RA_RESULT_NONE;
	out[7] = (uint8_t)((s->counter & 0x0f) | rs << 4);
}

int ra_status_frame_decode(const uint8_t *d, size_t len, struct ra_status_frame *s)
{
	if (len != RA_STATUS_FRAME_LEN || (d[0] & 0x0f) >= RA_STATE_COUNT || d[1] > 100 || (d[7] & 0xc0) ||
	    ((d[7] >> 4) & 3u) > RA_RESULT_NONE)
		return -EINVAL;
	memset(s, 0, sizeof *s);
	if (ra_verdict_from_frame_value((d[0] >> 4) & 3u, &s->verdict))
		return -EINVAL;
	s->state = (enum ra_daemon_state)(d[0] & 0x0f);
	s->radar_ok = d[0] & 0x40;
	s->lidar_ok = d[0] & 0x80;
	s->progress = d[1];
	int16_t p = get16(d + 2), r = get16(d + 4);
	/* each angle on its own: a NaN pitch beside a real roll stays so */
	s->have_angles = p != RA_STATUS_NO_ANGLE || r != RA_STATUS_NO_ANGLE;
	s->pitch_deg = p != RA_STATUS_NO_ANGLE ? p / 100.0 : NAN;
	s->roll_deg = r != RA_STATUS_NO_ANGLE ? r / 100.0 : NAN;
	s->detail = d[6];
	s->counter = d[7] & 0x0f;
	s->result_state = (enum ra_result_validity)((d[7] >> 4) & 3u);
	return 0;
}

void ra_yaw_frame_from_status(const struct ra_uds_status *st, struct ra_yaw_frame *y)
{
	bool yaw = st->have_result && st->has_yaw, measured = yaw && isfinite(st->yaw_deg);
	memset(y, 0, sizeof *y);
	y->status = !st->have_result ? RA_YAW_FRAME_NO_RESULT
		    : !yaw	     ? RA_YAW_FRAME_NOT_MEASURED
		    : measured	     ? RA_YAW_FRAME_MEASURED
				     : RA_YAW_FRAME_INCONCLUSIVE;
	y->result_state = st->have_result ? st->validity : RA_RESULT_NONE;
	/* as the status frame's Verdict: a previous result's is never shown */
	y->verdict = yaw && y->result_state == RA_RESULT_CURRENT ? st->yaw_status : RA_VERDICT_NONE;
	y->yaw_deg = measured ? st->yaw_deg : NAN;
	y->sigma_deg = measured ? st->yaw_sigma_deg : NAN;
}

void ra_yaw_frame_encode(const struct ra_yaw_frame *y, uint8_t out[RA_STATUS_FRAME_LEN])
{
	memset(out, 0, RA_STATUS_FRAME_LEN);
	bool m = y->status == RA_YAW_FRAME_MEASURED;
	put16(out, centi(y->yaw_deg, m));
	ra_put_le16(out + 2, ra_centideg_u16(y->sigma_deg, m));
	out[4] = (uint8_t)(((unsigned)y->status & 3u) | ra_verdict_frame_value(y->verdict) << 2);
	unsigned rs = y->result_state <= RA_RESULT_NONE ? (unsigned)y->result_state : RA_RESULT_NONE;
	out[7] = (uint8_t)((y->counter & 0x0f) | rs << 4);
}

int ra_yaw_frame_decode(const uint8_t *d, size_t len, struct ra_yaw_frame *y)
{
	if (len != RA_STATUS_FRAME_LEN || ((d[7] >> 4) & 3u) > RA_RESULT_NONE)
		return -EINVAL;
	memset(y, 0, sizeof *y);
	if (ra_verdict_from_frame_value((d[4] >> 2) & 3u, &y->verdict))
		return -EINVAL;
	y->status = (enum ra_yaw_frame_status)(d[4] & 3u);
	int16_t a = get16(d);
	uint16_t s = ra_get_le16(d + 2);
	y->yaw_deg = a != RA_STATUS_NO_ANGLE ? a / 100.0 : NAN;
	y->sigma_deg = s != RA_UDS_NA_U16 ? s / 100.0 : NAN;
	y->counter = d[7] & 0x0f;
	y->result_state = (enum ra_result_validity)((d[7] >> 4) & 3u);
	return 0;
}

int ra_yaw_frame_id(uint32_t status_id, uint32_t *yaw_id)
{
	uint32_t id = (status_id & RA_CAN_ID_MASK) + 1;
	if (id > ((status_id & RA_CAN_EFF) ? RA_CAN_ID_MASK : 0x7FFu))
		return -EINVAL;
	*yaw_id = id | (status_id & RA_CAN_EFF);
	return 0;
}
