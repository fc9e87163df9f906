/* SPDX-License-Identifier: Apache-2.0 */
/* The periodic CAN status frame (8 bytes, little-endian signals; described
 * for other tools by systemd/radalign-status.dbc):
 *   byte 0  bits 0-3 state (ra_daemon_state), bits 4-5 verdict (ra_verdict_frame_value:
 *           0 PASS, 1 FAIL, 2 INCONCLUSIVE, 3 none), bit 6 radar ok, bit 7 LiDAR ok
 *   byte 1  progress, %
 *   byte 2-3 pitch, int16, 0.01°, saturated to ±327.67 (-32768, 0x8000: not
 *            available: no result, or NaN; the same code as in UDS, RA_UDS_NA_I16)
 *   byte 4-5 roll, the same
 *   byte 6  detail code (ra_detail)
 *   byte 7  bits 0-3 alive counter, bits 4-5 result state (ra_result_validity:
 *           0 current, 1 previous result with a re-check running or interrupted,
 *           2 none), bits 6-7 zero
 * The verdict is the current result's: none while the result is previous, so
 * a receiver that knows nothing of the result state never takes an old PASS
 * for a new one; pitch and roll are the stored result's, current or previous.
 *
 * The yaw frame follows the status frame in every period, on the next id
 * (daemon.status_frame.id + 1, in the same 11- or 29-bit format; the DBC's
 * RadalignYaw): the status frame has two spare bits, and its signals keep
 * their places so every decoder of it goes on working. 8 bytes:
 *   byte 0-1 yaw against the thrust line, int16, 0.01°, positive: the
 *            boresight left of the thrust line (as DID 0xA105); -32768 not
 *            available (not measured, or no result)
 *   byte 2-3 its σ, uint16, 0.01°, saturated to 655.34; 0xFFFF not available
 *   byte 4   bits 0-1 yaw status (enum ra_yaw_frame_status), bits 2-3 the
 *            current result's yaw verdict (ra_verdict_frame_value: none while
 *            the result is previous, or without a yaw), bits 4-7 zero
 *   byte 5-6 zero (reserved: the LiDAR path's yaw)
 *   byte 7   bits 0-3 alive counter, bits 4-5 result state: the status
 *            frame's, at the same places, so a receiver can pair the two */
#ifndef RADALIGN_STATUS_FRAME_H
#define RADALIGN_STATUS_FRAME_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "diag/daemon_state.h"
#include "radalign/verdict.h"

#define RA_STATUS_FRAME_LEN 8
#define RA_STATUS_NO_ANGLE (-32768) /* the DBC's VAL_ "not available" */

struct ra_status_frame {
	enum ra_daemon_state state;
	enum ra_verdict_status verdict; /* RA_VERDICT_NONE without a result */
	bool radar_ok, lidar_ok;
	uint8_t progress;   /* % */
	bool have_angles;   /* decoded: at least one angle is available */
	double pitch_deg, roll_deg; /* NaN: not available */
	uint8_t detail;
	uint8_t counter;    /* 0..15 */
	enum ra_result_validity result_state; /* RA_RESULT_NONE without a result */
};

/* The YawStatus signal's value (the DBC's VAL_ table); on the wire. */
enum ra_yaw_frame_status {
	RA_YAW_FRAME_MEASURED = 0,     /* yaw and σ carried; the verdict is the k-σ rule's */
	RA_YAW_FRAME_INCONCLUSIVE = 1, /* the drive could not give it (a turn, too slow, too short ...) */
	RA_YAW_FRAME_NOT_MEASURED = 2, /* the layout has no radial velocity (or the result predates the yaw) */
	RA_YAW_FRAME_NO_RESULT = 3,
};

struct ra_yaw_frame {
	enum ra_yaw_frame_status status;
	enum ra_verdict_status verdict;       /* the current result's yaw verdict, else RA_VERDICT_NONE */
	double yaw_deg, sigma_deg;            /* NaN: not available (sent only when measured) */
	uint8_t counter;                      /* 0..15 */
	enum ra_result_validity result_state; /* RA_RESULT_NONE without a result */
};

/* The yaw frame's id: the status frame's id + 1, in its format (the
 * RA_CAN_EFF flag kept); 0 (-EINVAL) when that is no identifier of the
 * format (an 11-bit 0x7FF, a 29-bit 0x1FFFFFFF). */
int ra_yaw_frame_id(uint32_t status_id, uint32_t *yaw_id);

struct ra_uds_status;
/* The yaw frame of the stored result as the tester sees it: the fields of
 * DID 0xA105 (diag/uds.h), so the frame and the DID never disagree. The
 * counter is left 0. */
void ra_yaw_frame_from_status(const struct ra_uds_status *st, struct ra_yaw_frame *y);
void ra_yaw_frame_encode(const struct ra_yaw_frame *y, uint8_t out[RA_STATUS_FRAME_LEN]);
/* -EINVAL for a frame that is not 8 bytes or has a result state of 3; the
 * reserved bits are not looked at, so a later sender may use them. */
int ra_yaw_frame_decode(const uint8_t *data, size_t len, struct ra_yaw_frame *y);

/* The Verdict signal's value (the DBC's VAL_ table): 0 PASS, 1 FAIL,
 * 2 INCONCLUSIVE, 3 none; a value outside the enum is sent as none. */
unsigned ra_verdict_frame_value(enum ra_verdict_status v);
/* The inverse: 0, or -EINVAL for a value that is no verdict's. */
int ra_verdict_from_frame_value(unsigned f, enum ra_verdict_status *v);

void ra_status_frame_encode(const struct ra_status_frame *s, uint8_t out[RA_STATUS_FRAME_LEN]);
/* -EINVAL for a frame that is not 8 bytes or has a field out of range. */
int ra_status_frame_decode(const uint8_t *data, size_t len, struct ra_status_frame *s);

#endif
