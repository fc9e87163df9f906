/* SPDX-License-Identifier: Apache-2.0 */
/* The status line's blink logic (status_led.h). Pure: no clock, no I/O.
 * Time is quantised to integer microseconds so that the change time this
 * returns, fed back in, lands exactly on the new half-period; with plain
 * doubles, floor(t / half) at a boundary can round down and a timer would
 * fire one tick early, see no change and skip a blink. */
#include "diag/status_led.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>

enum mode { STEADY_OFF, STEADY_ON, BLINK, INVALID };

static enum mode mode_of(enum ra_daemon_state state, enum ra_verdict_status verdict)
{
	switch (state) {
	case RA_STATE_IDLE:
	case RA_STATE_DONE:
		return verdict == RA_VERDICT_PASS ? STEADY_ON : STEADY_OFF;
	case RA_STATE_COLLECTING:
	case RA_STATE_SOLVING:
	case RA_STATE_DRIVING:
	case RA_STATE_ADJUSTING:
		return BLINK;
	case RA_STATE_FAULT:
		return STEADY_OFF;
	default:
		return INVALID;
	}
}

/* 2^53 µs is 285 years: beyond that (or for NaN) the quantisation fails */
#define MAX_US 9.0e15

/* Half-period in µs, at least 1; 0 for an unusable period. */
static int64_t half_us(double period_s)
{
	if (!(period_s > 0) || !(period_s * 1e6 < MAX_US))
		return 0;
	int64_t h = llround(period_s * 0.5e6);
	return h < 1 ? 1 : h;
}

/* now in µs; periods count from 0, so even half-periods are on */
static int quantise(double now_s, int64_t *us)
{
	if (!(fabs(now_s) * 1e6 < MAX_US))
		return -EINVAL;
	*us = llround(now_s * 1e6);
	return 0;
}

static int64_t floor_div(int64_t a, int64_t b)
{
	int64_t q = a / b;
	return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}

int ra_status_led_value(enum ra_daemon_state daemon_state, enum ra_verdict_status verdict, double now_s,
			double blink_period_s)
{
	switch (mode_of(daemon_state, verdict)) {
	case STEADY_ON:
		return 1;
	case STEADY_OFF:
		return 0;
	case INVALID:
		return -EINVAL;
	case BLINK:
		break;
	}
	int64_t h = half_us(blink_period_s), us;
	if (!h || quantise(now_s, &us))
		return -EINVAL;
	return (floor_div(us, h) & 1) ? 0 : 1;
}

double ra_status_led_next_change(enum ra_daemon_state daemon_state, enum ra_verdict_status verdict, double now_s,
				 double blink_period_s)
{
	if (mode_of(daemon_state, verdict) != BLINK)
		return INFINITY;
	int64_t h = half_us(blink_period_s), us;
	if (!h || quantise(now_s, &us))
		return INFINITY;
	return (double)((floor_div(us, h) + 1) * h) / 1e6;
}
