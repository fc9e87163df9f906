/* SPDX-License-Identifier: Apache-2.0 */
/* CAN signals as a DBC describes them: start bit, length, byte order, sign,
 * factor and offset. Pure bit arithmetic; nothing allocates. */
#ifndef RADALIGN_CAN_SIGNAL_H
#define RADALIGN_CAN_SIGNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

struct ra_can_signal {
	uint16_t start;  /* DBC start bit: LSB for Intel, MSB (sawtooth numbering) for Motorola */
	uint8_t len;     /* 1..64; 0 = signal absent */
	bool intel;      /* @1 little-endian; false: @0 Motorola big-endian */
	bool is_signed;  /* two's complement raw value */
	double factor, offset;
};

/* Highest byte index the signal touches (frames must be longer than this). */
unsigned ra_can_signal_last_byte(const struct ra_can_signal *s);

uint64_t ra_can_signal_raw(const struct ra_can_signal *s, const uint8_t *data);
/* raw·factor + offset, the raw value sign-extended when signed. */
double ra_can_signal_get(const struct ra_can_signal *s, const uint8_t *data);

/* Write the raw value (masked to len bits) into data. */
void ra_can_signal_put_raw(const struct ra_can_signal *s, uint8_t *data, uint64_t raw);
/* Encode a physical value, rounded to the resolution; -ERANGE (nothing
 * written) when it does not fit the raw range, -EDOM for NaN. */
int ra_can_signal_set(const struct ra_can_signal *s, uint8_t *data, double phys);

/* Parse "START|LEN@ORDER± (FACTOR,OFFSET)" as written in a DBC SG_ line,
 * e.g. "15|13@0+ (0.2,-500)"; the scaling part may be left out (1,0).
 * Returns 0 or -EINVAL. */
int ra_can_signal_parse(const char *text, struct ra_can_signal *s);

#endif
