/* See status_frame.h. */
#include "diag/status_frame.h"

#include <errno.h>
#include <math.h>
#include <string.h>

static int16_t centi(double deg)
{
	double v = round(deg * 100.0);
	if (!(v > -32767.0)) /* NaN too: -32768 is reserved for "no result" */
		v = -32767.0;
	if (v > 32767.0)
		v = 32767.0;
	return (int16_t)v;
}

static void put16(uint8_t *p, int16_t v)
{
	uint16_t u = (uint16_t)v;
	p[0] = (uint8_t)(u & 0xff);
	p[1] = (uint8_t)(u >> 8);
}

static int16_t get16(const uint8_t *p)
{
	return (int16_t)(uint16_t)(p[0] | (p[1] << 8));
}

void ra_status_frame_encode(const struct ra_status_frame *s, uint8_t out[RA_STATUS_FRAME_LEN])
{
	memset(out, 0, RA_STATUS_FRAME_LEN);
	out[0] = (uint8_t)((s->state & 0x0f) | ((s->verdict > 3 ? 3 : s->verdict) << 4) | (s->radar_ok ? 0x40 : 0) |
			   (s->lidar_ok ? 0x80 : 0));
	out[1] = s->progress > 100 ? 100 : s->progress;
	put16(out + 2, s->have_angles ? centi(s->pitch_deg) : RA_STATUS_NO_ANGLE);
	put16(out + 4, s->have_angles ? centi(s->roll_deg) : RA_STATUS_NO_ANGLE);
	out[6] = s->detail;
	out[7] = s->counter & 0x0f;
}

int ra_status_frame_decode(const uint8_t *d, size_t len, struct ra_status_frame *s)
{
	if (len != RA_STATUS_FRAME_LEN || (d[0] & 0x0f) > 5 || d[1] > 100 || (d[7] & 0xf0))
		return -EINVAL;
	memset(s, 0, sizeof *s);
	s->state = d[0] & 0x0f;
	s->verdict = (d[0] >> 4) & 3;
	s->radar_ok = d[0] & 0x40;
	s->lidar_ok = d[0] & 0x80;
	s->progress = d[1];
	int16_t p = get16(d + 2), r = get16(d + 4);
	s->have_angles = p != RA_STATUS_NO_ANGLE && r != RA_STATUS_NO_ANGLE;
	s->pitch_deg = s->have_angles ? p / 100.0 : NAN;
	s->roll_deg = s->have_angles ? r / 100.0 : NAN;
	s->detail = d[6];
	s->counter = d[7] & 0x0f;
	return 0;
}
