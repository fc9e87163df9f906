/* SPDX-License-Identifier: Apache-2.0 */
/* What the status line shows, as a pure function of the daemon's state and
 * the stored verdict: steady on when the radar is aligned, off when it is
 * misaligned, inconclusive, faulty or unchecked, blinking while a check is
 * in progress. The daemon drives the GPIO with it and arms its timer for
 * the next change only while blinking. */
#ifndef RADALIGN_STATUS_LED_H
#define RADALIGN_STATUS_LED_H

#include "diag/daemon_state.h"
#include "radalign/verdict.h"

/* 1 on, 0 off, -EINVAL for an unknown state or, while blinking, a period
 * that is not a positive finite number. On: idle or done with a PASS
 * verdict. Off: FAIL, INCONCLUSIVE, no verdict, or fault. Blinking
 * (collecting, solving, driving): on for the first half of each period,
 * periods counted from now_s = 0 (pass the time since the check started
 * to begin on an "on"). Times are taken to the microsecond. */
int ra_status_led_value(enum ra_daemon_state daemon_state, enum ra_verdict_status verdict, double now_s,
			double blink_period_s);

/* The first time after now_s at which ra_status_led_value changes, or
 * INFINITY when it stays as it is (steady, or invalid arguments). At the
 * time returned the new value holds, so a timer armed for it sees it. */
double ra_status_led_next_change(enum ra_daemon_state daemon_state, enum ra_verdict_status verdict, double now_s,
				 double blink_period_s);

#endif
