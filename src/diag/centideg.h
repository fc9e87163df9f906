/* SPDX-License-Identifier: Apache-2.0 */
/* A σ in 0.01° as the wire carries it, in the UDS data identifiers and in
 * the CAN yaw frame alike (one encoding, so DID 0xA105 and RadalignYaw agree). */
#ifndef RADALIGN_DIAG_CENTIDEG_H
#define RADALIGN_DIAG_CENTIDEG_H

#include "diag/uds.h"

#include <math.h>
#include <stdbool.h>
#include <stdint.h>

/* 0.01° as uint16, saturated to 655.34°; 0xFFFF is "not available" (not
 * valid, not finite, or negative) */
static inline uint16_t ra_centideg_u16(double deg, bool valid)
{
	if (!valid || !isfinite(deg) || deg < 0)
		return RA_UDS_NA_U16;
	double v = deg * 100.0;
	return (uint16_t)llround(v > 65534.0 ? 65534.0 : v);
}

#endif
