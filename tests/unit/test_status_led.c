/* SPDX-License-Identifier: Apache-2.0 */
/* The status line's blink logic (steady, off, 50% blink, the next change a
 * timer is armed for) and the GPIO drivers' behaviour that needs no chip:
 * the null driver, and the libgpiod driver's argument and "no chip" errors.
 * The libgpiod driver on a real chip is tests/vm/test_gpio.c. */
#include "harness.h"

#include "radalign/status_gpio.h"
#include "diag/status_led.h"

#include <errno.h>
#include <math.h>
#include <string.h>

static int value(int st, int v, double t) { return ra_status_led_value(st, v, t, 1.0); }
static double next(int st, int v, double t) { return ra_status_led_next_change(st, v, t, 1.0); }

static void steady(void)
{
	const double times[] = {0, 0.25, 0.5, 0.75, 1e6 + 0.3, -3.2};
	for (size_t i = 0; i < sizeof times / sizeof times[0]; i++) {
		double t = times[i];
		CHECK(value(RA_STATE_DONE, RA_VERDICT_PASS, t) == 1, "done + PASS is on at %g", t);
		CHECK(value(RA_STATE_IDLE, RA_VERDICT_PASS, t) == 1, "idle with a stored PASS is on at %g", t);
		CHECK(value(RA_STATE_DONE, RA_VERDICT_FAIL, t) == 0, "FAIL is off");
		CHECK(value(RA_STATE_DONE, RA_VERDICT_INCONCLUSIVE, t) == 0, "INCONCLUSIVE is off");
		CHECK(value(RA_STATE_DONE, RA_VERDICT_NONE, t) == 0, "done without a result is off");
		CHECK(value(RA_STATE_IDLE, RA_VERDICT_NONE, t) == 0, "idle without a result is off");
		CHECK(value(RA_STATE_IDLE, RA_VERDICT_FAIL, t) == 0, "idle with a stored FAIL is off");
		CHECK(value(RA_STATE_FAULT, RA_VERDICT_PASS, t) == 0, "fault is off even after a PASS");
		CHECK(value(RA_STATE_FAULT, RA_VERDICT_NONE, t) == 0, "fault is off");
		CHECK(value(RA_STATE_DONE, 7, t) == 0, "an unknown verdict is not a PASS");
		CHECK(isinf(next(RA_STATE_DONE, RA_VERDICT_PASS, t)), "steady on never changes");
		CHECK(isinf(next(RA_STATE_DONE, RA_VERDICT_FAIL, t)), "off never changes");
		CHECK(isinf(next(RA_STATE_FAULT, RA_VERDICT_PASS, t)), "fault never changes");
	}
	/* a steady value does not depend on a blink period */
	CHECK(ra_status_led_value(RA_STATE_DONE, RA_VERDICT_PASS, 1, 0) == 1, "period unused when steady");
}

static void blink(void)
{
	const int states[] = {RA_STATE_COLLECTING, RA_STATE_SOLVING, RA_STATE_DRIVING};
	const int verdicts[] = {RA_VERDICT_PASS, RA_VERDICT_FAIL, RA_VERDICT_NONE};
	for (int s = 0; s < 3; s++)
		for (int v = 0; v < 3; v++) {
			int st = states[s], vd = verdicts[v];
			CHECK(value(st, vd, 0) == 1 && value(st, vd, 0.25) == 1 && value(st, vd, 0.4999) == 1,
			      "state %d: on for the first half", st);
			CHECK(value(st, vd, 0.5) == 0 && value(st, vd, 0.9999) == 0, "state %d: off for the second", st);
			CHECK(value(st, vd, 1.0) == 1 && value(st, vd, 7.2) == 1 && value(st, vd, 7.7) == 0,
			      "state %d: periodic", st);
			CHECK(value(st, vd, -0.25) == 0 && value(st, vd, -0.75) == 1, "state %d: before 0 too", st);
		}

	/* 50% duty at the period */
	const double periods[] = {0.2, 0.5, 1.0, 1.3};
	for (size_t p = 0; p < 4; p++) {
		int on = 0, n = 0;
		for (double t = 0; t < 20 * periods[p] - 1e-9; t += periods[p] / 1000, n++)
			on += ra_status_led_value(RA_STATE_SOLVING, RA_VERDICT_NONE, t, periods[p]);
		CHECK(fabs((double)on / n - 0.5) < 0.002, "period %g: on %d of %d samples", periods[p], on, n);
	}

	CHECK_NEAR(next(RA_STATE_COLLECTING, RA_VERDICT_NONE, 0), 0.5, 1e-12, "from 0: off at 0.5");
	CHECK_NEAR(next(RA_STATE_COLLECTING, RA_VERDICT_NONE, 0.5), 1.0, 1e-12, "from 0.5: on at 1");
	CHECK_NEAR(next(RA_STATE_COLLECTING, RA_VERDICT_NONE, 0.7), 1.0, 1e-12, "from 0.7: on at 1");
	CHECK_NEAR(next(RA_STATE_COLLECTING, RA_VERDICT_NONE, -0.2), 0.0, 1e-12, "from -0.2: on at 0");
}

/* A timer armed for each change in turn, far into the uptime where plain
 * doubles would round floor(t / half) the wrong way: every wake-up sees
 * the value flip, one half-period after the last, none skipped. */
static void timer_walk(void)
{
	const double starts[] = {0, 0.123, 86400.0 * 365 + 0.3, 1e8 + 0.77};
	const double periods[] = {0.5, 0.8, 1.0 / 3};
	for (size_t s = 0; s < 4; s++)
		for (size_t p = 0; p < 3; p++) {
			double T = periods[p], t = starts[s];
			int v = ra_status_led_value(RA_STATE_DRIVING, RA_VERDICT_NONE, t, T);
			int flips = 0, bad_step = 0, no_flip = 0, early = 0;
			for (int i = 0; i < 10000; i++) {
				double n = ra_status_led_next_change(RA_STATE_DRIVING, RA_VERDICT_NONE, t, T);
				if (!(n > t))
					early++;
				if (i > 0 && fabs((n - t) - T / 2) > 2e-6)
					bad_step++;
				/* just before the change it is still the old value */
				if (ra_status_led_value(RA_STATE_DRIVING, RA_VERDICT_NONE, n - 2e-6, T) != v)
					early++;
				int w = ra_status_led_value(RA_STATE_DRIVING, RA_VERDICT_NONE, n, T);
				if (w == v)
					no_flip++;
				else
					flips++;
				v = w;
				t = n;
			}
			CHECK(flips == 10000 && no_flip == 0 && bad_step == 0 && early == 0,
			      "from %.3f, period %g: %d flips, %d missed, %d uneven, %d early", starts[s], T, flips, no_flip,
			      bad_step, early);
		}
}

static void invalid(void)
{
	CHECK(value(RA_STATE_COUNT, RA_VERDICT_PASS, 0) == -EINVAL, "unknown state");
	CHECK(value(-1, RA_VERDICT_PASS, 0) == -EINVAL, "negative state");
	CHECK(isinf(next(RA_STATE_COUNT, RA_VERDICT_PASS, 0)), "unknown state: no timer");
	CHECK(value(RA_STATE_ADJUSTING, RA_VERDICT_FAIL, 0) == 1 && value(RA_STATE_ADJUSTING, RA_VERDICT_FAIL, 0.75) == 0,
	      "adjusting blinks");
	const double bad[] = {0, -1, NAN, INFINITY, 1e300};
	for (int i = 0; i < 5; i++) {
		CHECK(ra_status_led_value(RA_STATE_SOLVING, RA_VERDICT_NONE, 1, bad[i]) == -EINVAL,
		      "blink period %g refused", bad[i]);
		CHECK(isinf(ra_status_led_next_change(RA_STATE_SOLVING, RA_VERDICT_NONE, 1, bad[i])),
		      "blink period %g: no timer", bad[i]);
	}
	CHECK(value(RA_STATE_SOLVING, RA_VERDICT_NONE, NAN) == -EINVAL, "NaN time");
	CHECK(isinf(next(RA_STATE_SOLVING, RA_VERDICT_NONE, NAN)), "NaN time: no timer");
	/* a tiny period still blinks, at one microsecond per half */
	CHECK(ra_status_led_value(RA_STATE_SOLVING, RA_VERDICT_NONE, 1e-6, 1e-9) == 0, "1 us halves");
}

static void null_driver(void)
{
	struct ra_gpio_line l;
	memset(&l, 0, sizeof l);
	CHECK(ra_gpio_null.set(&l, 1) == -EBADF, "set before open");
	CHECK(ra_gpio_null.open(&l, NULL, -1, NULL, false, "radalignd") == 0, "open without a line");
	CHECK(l.ops == &ra_gpio_null && l.value == 0, "open and off");
	CHECK(ra_gpio_null.set(&l, 1) == 0 && l.value == 1, "set 1");
	CHECK(ra_gpio_null.set(&l, 0) == 0 && l.value == 0, "set 0");
	ra_gpio_null.close(&l);
	ra_gpio_null.close(&l);
	CHECK(l.ops == NULL && ra_gpio_null.set(&l, 1) == -EBADF, "closed");
	CHECK(strcmp(ra_gpio_null.name, "null") == 0, "name");
}

/* what the libgpiod driver says without touching a real chip */
static void libgpiod_no_chip(void)
{
	const struct ra_gpio_ops *g = &ra_gpio_libgpiod;
	struct ra_gpio_line l;
	memset(&l, 0, sizeof l);
	CHECK(g->set(&l, 1) == -EBADF, "set before open");
	g->close(&l);
	CHECK(g->open(&l, NULL, 0, NULL, false, "radalignd") == -EINVAL, "neither chip nor name");
	CHECK(g->open(&l, "gpiochip0", -1, NULL, false, "radalignd") == -EINVAL, "no offset and no name");
	CHECK(g->open(NULL, "gpiochip0", 0, NULL, false, "radalignd") == -EINVAL, "no line storage");
	int rc = g->open(&l, "/dev/radalign-no-such-gpiochip", 0, NULL, false, "radalignd");
	CHECK(rc == -ENODEV, "missing chip path: %d (%s)", rc, ra_gpio_strerror(rc));
	rc = g->open(&l, "radalign-no-such-label", 0, NULL, false, "radalignd");
	CHECK(rc == -ENODEV, "missing chip label: %d", rc);
	rc = g->open(&l, "/dev/null", 0, NULL, false, "radalignd");
	CHECK(rc == -ENODEV, "a device that is no gpiochip: %d", rc);
	rc = g->open(&l, NULL, -1, "RADALIGN_NO_SUCH_LINE_NAME", false, "radalignd");
	CHECK(rc == -ENOENT, "a name no chip has: %d", rc);
	CHECK(l.ops == NULL && g->set(&l, 1) == -EBADF, "a failed open leaves the line closed");
	CHECK(strcmp(ra_gpio_strerror(-ENODEV), "no such GPIO chip") == 0, "strerror ENODEV");
	CHECK(strcmp(ra_gpio_strerror(-ENOENT), "no such GPIO line") == 0, "strerror ENOENT");
	CHECK(strncmp(ra_gpio_strerror(-EBUSY), "GPIO line busy", 14) == 0, "strerror EBUSY");
	CHECK(strcmp(ra_gpio_strerror(-EACCES), strerror(EACCES)) == 0, "strerror other");
}

int main(void)
{
	steady();
	blink();
	timer_walk();
	invalid();
	null_driver();
	libgpiod_no_chip();
	return t_finish();
}
