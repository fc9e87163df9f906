/* SPDX-License-Identifier: Apache-2.0 */
/* What the UDS server reads out: the data identifiers, the routine's result
 * record and their fixed-point encodings (big-endian, as UDS is). A value
 * that is not a number, or a result that does not exist yet, reads as the
 * type's "not available" pattern rather than as a plausible 0. */
#include "diag/uds.h"
#include "diag/centideg.h"
#include "diag/status_frame.h"
#include "util/bytes.h"

#include <errno.h>
#include <math.h>
#include <string.h>

static const char *const detail_texts[RA_DETAIL_COUNT] = {
	[RA_DETAIL_NONE] = "none",
	[RA_DETAIL_TARGET_ENERGY_LOW] = "target energy too low",
	[RA_DETAIL_INTERFERING_OBJECT] = "interfering object near the target",
	[RA_DETAIL_NOT_IDENTIFIABLE] = "calibration not identifiable from the poses",
	[RA_DETAIL_CORRECTION_TOO_LARGE] = "correction too large",
	[RA_DETAIL_TOO_FEW_POSES] = "too few target poses",
	[RA_DETAIL_NO_GROUND] = "no usable ground plane",
	[RA_DETAIL_NOT_CONVERGED] = "solver did not converge",
	[RA_DETAIL_RADAR_MISSING] = "radar data missing",
	[RA_DETAIL_LIDAR_MISSING] = "LiDAR data missing",
	[RA_DETAIL_STOPPED] = "stopped by the tester",
	[RA_DETAIL_STORAGE] = "the result could not be stored (storage error)",
};

const char *ra_detail_text(enum ra_detail d)
{
	return (unsigned)d < RA_DETAIL_COUNT ? detail_texts[d] : "unknown detail";
}

/* Round x (already scaled) into [lo, hi]; the caller has checked it is finite.
 * Clamping before the conversion keeps lround defined for any input. */
static long long clamp_round(double x, double lo, double hi)
{
	if (x < lo)
		x = lo;
	if (x > hi)
		x = hi;
	return llround(x);
}

_Static_assert((int16_t)RA_UDS_NA_I16 == RA_STATUS_NO_ANGLE, "one not-available code for the angles");

/* 0.01° as int16, saturated to ±327.67; 0x8000 is reserved for "not available" */
static uint16_t centideg_i16(double deg, bool valid)
{
	if (!valid || !isfinite(deg))
		return RA_UDS_NA_I16;
	return (uint16_t)(int16_t)clamp_round(deg * 100.0, -32767.0, 32767.0);
}


static uint32_t fixed_i32(double scaled)
{
	if (!isfinite(scaled))
		return RA_UDS_NA_I32;
	return (uint32_t)(int32_t)clamp_round(scaled, -2147483648.0, 2147483646.0);
}

/* No default case: -Wswitch names a new verdict left out here. */
uint8_t ra_verdict_uds_byte(enum ra_verdict_status v)
{
	switch (v) {
	case RA_VERDICT_PASS:
		return 0x00;
	case RA_VERDICT_FAIL:
		return 0x01;
	case RA_VERDICT_INCONCLUSIVE:
		return 0x02;
	case RA_VERDICT_NONE:
	case RA_VERDICT_COUNT:
		break;
	}
	return 0xFF; /* none, and anything that is not a verdict */
}

int ra_verdict_from_uds_byte(uint8_t b, enum ra_verdict_status *v)
{
	for (int k = 0; k < RA_VERDICT_COUNT; k++)
		if (ra_verdict_uds_byte((enum ra_verdict_status)k) == b) {
			*v = (enum ra_verdict_status)k;
			return 0;
		}
	return -EINVAL;
}

uint8_t ra_validity_uds_byte(bool have_result, enum ra_result_validity v)
{
	if (!have_result)
		return 0xFF;
	return v == RA_RESULT_CURRENT ? 0x00 : v == RA_RESULT_PREVIOUS ? 0x01 : 0xFF;
}

/* big-endian fields, advancing */
static uint8_t *put16(uint8_t *p, unsigned v)
{
	ra_put_be16(p, (uint16_t)v);
	return p + 2;
}

static uint8_t *put32(uint8_t *p, uint32_t v)
{
	ra_put_be32(p, v);
	return p + 4;
}

static uint8_t verdict_byte(const struct ra_uds_status *st)
{
	return ra_verdict_uds_byte(st->have_result ? st->verdict : RA_VERDICT_NONE);
}

/* verdict, pitch, roll, σ pitch, σ roll: shared by the result DID and the
 * routine's result record */
static uint8_t *put_verdict(uint8_t *p, const struct ra_uds_status *st, bool r, bool with_verdict)
{
	if (with_verdict)
		*p++ = r ? verdict_byte(st) : 0xFF;
	p = put16(p, centideg_i16(st->pitch_deg, r));
	p = put16(p, centideg_i16(st->roll_deg, r));
	p = put16(p, ra_centideg_u16(st->pitch_sigma_deg, r));
	return put16(p, ra_centideg_u16(st->roll_sigma_deg, r));
}

void ra_uds_routine_record(const struct ra_uds_status *st, uint8_t out[RA_UDS_ROUTINE_RECORD_LEN])
{
	out[0] = st->routine_state;
	out[1] = st->progress_pct;
	out[2] = st->detail;
	/* the result DID keeps the previous result (flagged); this record is the run's */
	bool current = st->have_result && st->validity == RA_RESULT_CURRENT;
	out[3] = current ? verdict_byte(st) : 0xFF;
	put_verdict(out + 4, st, current, false);
}

static uint8_t *put_guidance(uint8_t *p, const struct ra_uds_guidance *g)
{
	bool v = g->valid, nx = v && g->next;
	*p++ = (uint8_t)((v ? 1 : 0) | (nx ? 2 : 0) | (v && g->hold ? 4 : 0) | (v && g->enough ? 8 : 0) |
			 (v && g->floor_known ? 16 : 0));
	p = put16(p, v ? g->poses : 0);
	p = put16(p, v ? g->pairs : 0);
	p = put16(p, v ? g->pairs_needed : 0);
	p = put16(p, ra_centideg_u16(g->pitch_sigma_deg, v));
	p = put16(p, ra_centideg_u16(g->roll_sigma_deg, v));
	p = put16(p, ra_centideg_u16(g->goal_sigma_deg, v));
	p = put16(p, nx ? (uint16_t)clamp_round(g->range_m * 100.0, 0, 65534) : RA_UDS_NA_U16);
	p = put16(p, nx ? (uint16_t)(int16_t)clamp_round(g->azimuth_deg * 10.0, -32767, 32767) : RA_UDS_NA_I16);
	p = put16(p, nx ? (uint16_t)clamp_round(g->height_m * 100.0, 0, 65534) : RA_UDS_NA_U16);
	return put16(p, v ? g->more_poses : 0);
}

static uint16_t fixed_i16(double scaled, bool valid)
{
	if (!valid || !isfinite(scaled))
		return RA_UDS_NA_I16;
	return (uint16_t)(int16_t)clamp_round(scaled, -32767.0, 32767.0);
}

static uint8_t *put_adjust(uint8_t *p, const struct ra_uds_adjust *a)
{
	bool v = a->valid;
	*p++ = v ? a->status : 0xFF;
	p = put16(p, centideg_i16(a->pitch_deg, v));
	p = put16(p, ra_centideg_u16(a->pitch_sigma_deg, v));
	p = put16(p, centideg_i16(a->yaw_change_deg, v));
	p = put16(p, ra_centideg_u16(a->yaw_sigma_deg, v));
	p = put16(p, centideg_i16(a->elevation_deg, v));
	p = put16(p, v && isfinite(a->held_s) ? (uint16_t)clamp_round(a->held_s * 10.0, 0, 65534) : 0);
	*p++ = (uint8_t)(v ? (a->pairs > 255 ? 255 : a->pairs) : 0);
	p = put16(p, v && isfinite(a->range_m) ? (uint16_t)clamp_round(a->range_m * 100.0, 0, 65534) : RA_UDS_NA_U16);
	p = put16(p, v && isfinite(a->height_m) ? (uint16_t)clamp_round(a->height_m * 100.0, 0, 65534) : RA_UDS_NA_U16);
	p = put16(p, fixed_i16(a->vertical_turns * 10.0, v));
	return put16(p, fixed_i16(a->horizontal_turns * 10.0, v));
}

int ra_uds_did_read(const struct ra_uds_server *s, uint16_t did, uint8_t *out, size_t cap)
{
	const struct ra_uds_status *st = s->st;
	uint8_t buf[RA_UDS_IDENT_MAX > RA_UDS_SW_VERSION_MAX ? RA_UDS_IDENT_MAX : RA_UDS_SW_VERSION_MAX];
	_Static_assert(sizeof buf >= RA_UDS_CALIBRATION_DID_LEN, "the largest record fits");
	uint8_t *p = buf;
	const char *text = NULL; /* an ASCII DID */
	switch (did) {
	case RA_UDS_DID_RESULT:
		p = put_verdict(p, st, st->have_result, true);
		p = put16(p, st->n_poses);
		p = put16(p, st->n_ground);
		p = put32(p, st->result_time);
		*p++ = ra_validity_uds_byte(st->have_result, st->validity);
		break;
	case RA_UDS_DID_CALIBRATION:
		for (int i = 0; i < 3; i++) /* m -> 0.1 mm */
			p = put32(p, fixed_i32(st->calib[i] * 1e4));
		for (int i = 3; i < 6; i++) /* rad -> 0.001° */
			p = put32(p, fixed_i32(st->calib[i] * (180.0 / M_PI) * 1e3));
		break;
	case RA_UDS_DID_STATE:
		*p++ = st->daemon_state;
		*p++ = st->routine_state;
		*p++ = st->routine_mode;
		*p++ = st->progress_pct;
		*p++ = st->detail;
		*p++ = (uint8_t)((st->radar_ok ? 1 : 0) | (st->lidar_ok ? 2 : 0));
		break;
	case RA_UDS_DID_GUIDANCE:
		p = put_guidance(p, &st->guide);
		break;
	case RA_UDS_DID_ADJUST:
		p = put_adjust(p, &st->adjust);
		break;
	case RA_UDS_DID_YAW: {
		/* the verdict byte as the result's (0xFF no result), 0xFE: the layout
		 * gives no radial velocity; the angles "not available" unless measured */
		bool r = st->have_result && st->has_yaw;
		*p++ = !st->have_result ? 0xFF : !st->has_yaw ? 0xFE : ra_verdict_uds_byte(st->yaw_status);
		p = put16(p, centideg_i16(st->yaw_deg, r));
		p = put16(p, ra_centideg_u16(st->yaw_sigma_deg, r));
		break;
	}
	case RA_UDS_DID_ACTIVE_SESSION:
		*p++ = s->session;
		break;
	case RA_UDS_DID_SW_VERSION: text = s->sw_version; break;
	case RA_UDS_DID_VIN: text = s->vin; break;
	case RA_UDS_DID_PART: text = s->part; break;
	case RA_UDS_DID_SERIAL: text = s->serial; break;
	case RA_UDS_DID_SW_NUMBER: text = s->sw_number; break;
	default:
		return -ENOENT;
	}
	if (text) {
		size_t n = strlen(text);
		if (!n && did != RA_UDS_DID_SW_VERSION)
			return -ENOENT; /* not configured: not supported */
		memcpy(p, text, n);
		p += n;
	}
	size_t n = (size_t)(p - buf);
	if (n > cap)
		return -ENOSPC;
	memcpy(out, buf, n);
	return (int)n;
}
