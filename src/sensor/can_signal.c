/* SPDX-License-Identifier: Apache-2.0 */
/* DBC bit numbering: Intel signals run upwards from their LSB; Motorola
 * signals start at their MSB and run down each byte, then on to bit 7 of the
 * next byte (the "sawtooth"). Walking the bits one by one keeps both orders
 * in one obviously correct loop; 8-byte frames make that cheap enough. */
#include "radalign/can_signal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Bit position of the i-th bit from the signal's MSB (i = 0) for Motorola,
 * from its LSB for Intel. */
static unsigned next_motorola(unsigned pos) { return (pos % 8 == 0) ? pos + 15 : pos - 1; }

unsigned ra_can_signal_last_byte(const struct ra_can_signal *s)
{
	if (s->len == 0)
		return 0;
	if (s->intel)
		return (unsigned)(s->start + s->len - 1) / 8;
	unsigned pos = s->start, maxb = pos / 8;
	for (unsigned i = 1; i < s->len; i++) {
		pos = next_motorola(pos);
		if (pos / 8 > maxb)
			maxb = pos / 8;
	}
	return maxb;
}

uint64_t ra_can_signal_raw(const struct ra_can_signal *s, const uint8_t *data)
{
	uint64_t raw = 0;
	if (s->intel) {
		for (unsigned i = 0; i < s->len; i++) {
			unsigned pos = s->start + i;
			raw |= (uint64_t)((data[pos / 8] >> (pos % 8)) & 1u) << i;
		}
	} else {
		unsigned pos = s->start;
		for (unsigned i = 0; i < s->len; i++) {
			raw = (raw << 1) | ((data[pos / 8] >> (pos % 8)) & 1u);
			pos = next_motorola(pos);
		}
	}
	return raw;
}

double ra_can_signal_get(const struct ra_can_signal *s, const uint8_t *data)
{
	uint64_t raw = ra_can_signal_raw(s, data);
	double v;
	if (s->is_signed && s->len < 64 && (raw >> (s->len - 1)) & 1u)
		v = (double)(int64_t)(raw | ~((UINT64_C(1) << s->len) - 1));
	else if (s->is_signed)
		v = (double)(int64_t)raw;
	else
		v = (double)raw;
	return v * s->factor + s->offset;
}

void ra_can_signal_put_raw(const struct ra_can_signal *s, uint8_t *data, uint64_t raw)
{
	if (s->intel) {
		for (unsigned i = 0; i < s->len; i++) {
			unsigned pos = s->start + i;
			uint8_t bit = (uint8_t)(1u << (pos % 8));
			if ((raw >> i) & 1u)
				data[pos / 8] |= bit;
			else
				data[pos / 8] &= (uint8_t)~bit;
		}
	} else {
		unsigned pos = s->start;
		for (unsigned i = 0; i < s->len; i++) {
			uint8_t bit = (uint8_t)(1u << (pos % 8));
			if ((raw >> (s->len - 1 - i)) & 1u)
				data[pos / 8] |= bit;
			else
				data[pos / 8] &= (uint8_t)~bit;
			pos = next_motorola(pos);
		}
	}
}

int ra_can_signal_set(const struct ra_can_signal *s, uint8_t *data, double phys)
{
	if (isnan(phys) || s->factor == 0.0)
		return -EDOM;
	double r = nearbyint((phys - s->offset) / s->factor);
	double lo, hi;
	if (s->is_signed) {
		lo = -ldexp(1.0, s->len - 1);
		hi = ldexp(1.0, s->len - 1) - 1.0;
	} else {
		lo = 0.0;
		hi = ldexp(1.0, s->len) - 1.0;
	}
	if (!(r >= lo && r <= hi))
		return -ERANGE;
	uint64_t raw = r < 0 ? (uint64_t)(int64_t)r : (uint64_t)r;
	if (s->len < 64)
		raw &= (UINT64_C(1) << s->len) - 1;
	ra_can_signal_put_raw(s, data, raw);
	return 0;
}

int ra_can_signal_parse(const char *text, struct ra_can_signal *s)
{
	unsigned start, len, order;
	char sign;
	int used = 0;
	memset(s, 0, sizeof *s);
	if (sscanf(text, " %u | %u @ %u %c%n", &start, &len, &order, &sign, &used) != 4)
		return -EINVAL;
	if (len < 1 || len > 64 || start > 511 || order > 1 || (sign != '+' && sign != '-'))
		return -EINVAL;
	s->start = (uint16_t)start;
	s->len = (uint8_t)len;
	s->intel = order == 1;
	s->is_signed = sign == '-';
	s->factor = 1.0;
	s->offset = 0.0;
	const char *rest = text + used;
	while (*rest == ' ')
		rest++;
	if (*rest) {
		double f, o;
		int n2 = 0;
		if (sscanf(rest, "( %lf , %lf )%n", &f, &o, &n2) != 2 || !isfinite(f) || !isfinite(o) || f == 0.0)
			return -EINVAL;
		rest += n2;
		while (*rest == ' ')
			rest++;
		if (*rest)
			return -EINVAL;
		s->factor = f;
		s->offset = o;
	}
	/* the whole signal must fit a 64-byte (CAN FD) frame */
	if (ra_can_signal_last_byte(s) >= 64 || (s->intel && start + len > 512))
		return -EINVAL;
	return 0;
}
