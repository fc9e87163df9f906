/* SPDX-License-Identifier: Apache-2.0 */
/* The null status line, for configurations without a GPIO and for replay:
 * every call succeeds and only the last value is kept, so the daemon runs
 * the same code whether or not a line is wired. */
#include "radalign/status_gpio.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

static int null_open(struct ra_gpio_line *l, const char *chip, int offset, const char *name, bool active_low,
		     const char *consumer)
{
	(void)name;
	(void)active_low;
	(void)consumer;
	if (!l)
		return -EINVAL;
	memset(l, 0, sizeof *l);
	snprintf(l->chip_name, sizeof l->chip_name, "%s", chip ? chip : "null");
	l->offset = offset > 0 ? (unsigned)offset : 0;
	l->ops = &ra_gpio_null;
	return 0;
}

static int null_set(struct ra_gpio_line *l, int value)
{
	if (!l || !l->ops)
		return -EBADF;
	l->value = value ? 1 : 0;
	return 0;
}

static void null_close(struct ra_gpio_line *l)
{
	if (l)
		l->ops = NULL;
}

const struct ra_gpio_ops ra_gpio_null = {
	.name = "null",
	.open = null_open,
	.set = null_set,
	.close = null_close,
};
