/* SPDX-License-Identifier: Apache-2.0 */
/* The libgpiod status-line driver on a real kernel's gpio-sim chip (run in
 * the VM by guest_gpio.sh, which creates the chip; this program creates
 * nothing). After every set the simulated line is read back from sysfs
 * while the driver still holds it: a released line snaps back to its pull.
 *
 * usage: test_gpio CHIP SYSFS LABEL NAME NAMED_OFFSET BUSY_OFFSET
 *   CHIP "gpiochipN", SYSFS its /sys/devices/platform/DEV/CHIP, LABEL the
 *   bank's label, NAME a line's name at NAMED_OFFSET, BUSY_OFFSET a line
 *   another consumer holds (gpioset --mode=signal)
 * usage: test_gpio --hold CHIP OFFSET VALUE [--active-low]
 *   requests the line as "radalignd", sets VALUE, prints "holding" and keeps
 *   it until SIGTERM or SIGINT (for gpioinfo to look at) */
#include "harness.h"

#include "radalign/status_gpio.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const struct ra_gpio_ops *g = &ra_gpio_libgpiod;
static const char *sysfs;

/* The simulated line's value, 0 or 1, or -1 when unreadable. */
static int sim_value(unsigned offset)
{
	char path[512];
	snprintf(path, sizeof path, "%s/sim_gpio%u/value", sysfs, offset);
	FILE *f = fopen(path, "r");
	if (!f)
		return -1;
	int v = -1;
	if (fscanf(f, "%d", &v) != 1)
		v = -1;
	fclose(f);
	return v;
}

static int hold(int argc, char **argv)
{
	if (argc < 5) {
		fprintf(stderr, "usage: test_gpio --hold CHIP OFFSET VALUE [--active-low]\n");
		return 2;
	}
	bool active_low = argc > 5 && !strcmp(argv[5], "--active-low");
	sigset_t set;
	sigemptyset(&set);
	sigaddset(&set, SIGTERM);
	sigaddset(&set, SIGINT);
	sigprocmask(SIG_BLOCK, &set, NULL);
	struct ra_gpio_line l;
	int rc = g->open(&l, argv[2], atoi(argv[3]), NULL, active_low, "radalignd");
	if (rc == 0)
		rc = g->set(&l, atoi(argv[4]));
	if (rc) {
		fprintf(stderr, "test_gpio --hold: %s\n", ra_gpio_strerror(rc));
		return 1;
	}
	printf("holding %s %u\n", l.chip_name, l.offset);
	fflush(stdout);
	int sig;
	sigwait(&set, &sig);
	g->close(&l);
	return 0;
}

/* open, then set 1, 0, 1 reading the wire after each; the line stays held */
static void drive(struct ra_gpio_line *l, const char *what, bool active_low)
{
	int lo = active_low ? 1 : 0, hi = 1 - lo;
	CHECK(sim_value(l->offset) == lo, "%s: after open the line is off (wire %d, want %d)", what,
	      sim_value(l->offset), lo);
	CHECK(g->set(l, 1) == 0 && sim_value(l->offset) == hi, "%s: set 1: wire %d", what, sim_value(l->offset));
	CHECK(g->set(l, 0) == 0 && sim_value(l->offset) == lo, "%s: set 0: wire %d", what, sim_value(l->offset));
	CHECK(g->set(l, 1) == 0 && sim_value(l->offset) == hi && l->value == 1, "%s: set 1 again: wire %d", what,
	      sim_value(l->offset));
}

int main(int argc, char **argv)
{
	if (argc > 1 && !strcmp(argv[1], "--hold"))
		return hold(argc, argv);
	if (argc < 7) {
		fprintf(stderr, "usage: test_gpio CHIP SYSFS LABEL NAME NAMED_OFFSET BUSY_OFFSET\n");
		return 2;
	}
	const char *chip = argv[1], *label = argv[3], *name = argv[4];
	sysfs = argv[2];
	int named = atoi(argv[5]), busy = atoi(argv[6]);
	char path[300];
	snprintf(path, sizeof path, "/dev/%s", chip);
	struct ra_gpio_line l, l2;
	int rc;

	/* by chip name and offset */
	CHECK(g->open(&l, chip, 5, NULL, false, "radalignd") == 0, "open %s line 5", chip);
	CHECK(l.offset == 5 && !strcmp(l.chip_name, chip), "line %u of %s", l.offset, l.chip_name);
	drive(&l, "by chip name", false);
	rc = g->open(&l2, chip, 5, NULL, false, "radalignd");
	CHECK(rc == -EBUSY, "the same line twice: %d (%s)", rc, ra_gpio_strerror(rc));
	g->close(&l);
	CHECK(sim_value(5) == 0, "released: back to the pull-down (%d)", sim_value(5));
	CHECK(g->set(&l, 1) == -EBADF, "set after close");
	g->close(&l);

	/* by path, by label */
	CHECK(g->open(&l, path, 5, NULL, false, "radalignd") == 0, "open %s line 5 (free again)", path);
	drive(&l, "by path", false);
	g->close(&l);
	CHECK(g->open(&l, label, 2, NULL, false, "radalignd") == 0, "open label %s line 2", label);
	CHECK(!strcmp(l.chip_name, chip), "label %s is %s", label, l.chip_name);
	drive(&l, "by label", false);
	g->close(&l);

	/* by name, on the chip and on whichever chip has it */
	CHECK(g->open(&l, chip, -1, name, false, "radalignd") == 0, "open %s on %s", name, chip);
	CHECK(l.offset == (unsigned)named, "%s is line %u", name, l.offset);
	drive(&l, "by name on the chip", false);
	g->close(&l);
	CHECK(g->open(&l, NULL, -1, name, false, "radalignd") == 0, "open %s on any chip", name);
	CHECK(l.offset == (unsigned)named && !strcmp(l.chip_name, chip), "%s is %s line %u", name, l.chip_name,
	      l.offset);
	drive(&l, "by name on any chip", false);
	g->close(&l);

	/* active-low: logically off is high on the wire */
	CHECK(g->open(&l, chip, 6, NULL, true, "radalignd") == 0, "open line 6 active-low");
	drive(&l, "active-low", true);
	CHECK(g->set(&l, 0) == 0 && sim_value(6) == 1, "active-low off is high");
	g->close(&l);
	CHECK(sim_value(6) == 0, "released: low again (%d)", sim_value(6));

	/* what goes wrong */
	rc = g->open(&l, "gpiochip99", 0, NULL, false, "radalignd");
	CHECK(rc == -ENODEV, "no chip gpiochip99: %d", rc);
	rc = g->open(&l, "/dev/gpiochip99", 0, NULL, false, "radalignd");
	CHECK(rc == -ENODEV, "no chip /dev/gpiochip99: %d", rc);
	rc = g->open(&l, "no-such-label", 0, NULL, false, "radalignd");
	CHECK(rc == -ENODEV, "no chip labelled no-such-label: %d", rc);
	rc = g->open(&l, chip, -1, "NO_SUCH_LINE", false, "radalignd");
	CHECK(rc == -ENOENT, "no line NO_SUCH_LINE on %s: %d", chip, rc);
	rc = g->open(&l, NULL, -1, "NO_SUCH_LINE", false, "radalignd");
	CHECK(rc == -ENOENT, "no line NO_SUCH_LINE anywhere: %d", rc);
	rc = g->open(&l, chip, 8, NULL, false, "radalignd");
	CHECK(rc == -ENOENT, "offset 8 of 8 lines: %d", rc);
	rc = g->open(&l, chip, 1000, NULL, false, "radalignd");
	CHECK(rc == -ENOENT, "offset 1000: %d", rc);
	CHECK(sim_value(busy) == 1, "the other consumer drives line %d high (%d)", busy, sim_value(busy));
	rc = g->open(&l, chip, busy, NULL, false, "radalignd");
	CHECK(rc == -EBUSY, "line %d held by another consumer: %d (%s)", busy, rc, ra_gpio_strerror(rc));
	CHECK(sim_value(busy) == 1, "and left alone (%d)", sim_value(busy));
	CHECK(l.ops == NULL && g->set(&l, 1) == -EBADF, "a failed open leaves the line closed");
	return t_finish();
}
