/* SPDX-License-Identifier: Apache-2.0 */
/* The status GPIO: one output line driven by the daemon (the LED or the
 * line to the vehicle that says "radar aligned"), behind an ops struct so
 * the daemon's tests swap the real driver (libgpiod) for the null one. */
#ifndef RADALIGN_STATUS_GPIO_H
#define RADALIGN_STATUS_GPIO_H

#include <stdbool.h>

struct ra_gpio_ops;

/* One requested line. Filled by open; the caller owns the storage, so the
 * daemon keeps it in its state and nothing is allocated after start-up. */
struct ra_gpio_line {
	const struct ra_gpio_ops *ops; /* the driver that opened it, NULL when closed */
	void *chip, *req;              /* the driver's handles */
	char chip_name[32];            /* the chip opened, e.g. "gpiochip0" */
	unsigned offset;               /* the line's offset on it (also when found by name) */
	int value;                     /* last logical value set; 0 after open */
};

struct ra_gpio_ops {
	const char *name; /* "libgpiod", "null" */
	/* Request the line as an output, logically off (physically high when
	 * active_low). chip: "gpiochip0", "/dev/gpiochip0", a chip's label, or
	 * NULL with a name to search every chip. The line is name when name is
	 * not NULL, else offset. consumer shows in gpioinfo ("radalignd").
	 * 0, or -ENODEV no such chip, -ENOENT no such line on it (name or
	 * offset), -EBUSY held by another consumer, -EINVAL bad arguments,
	 * other negative errno from the kernel (-EACCES ...). */
	int (*open)(struct ra_gpio_line *l, const char *chip, int offset, const char *name, bool active_low,
		    const char *consumer);
	/* Set the logical value (1 on, 0 off; active-low inverts on the wire).
	 * 0, -EBADF when not open, negative errno from the kernel. */
	int (*set)(struct ra_gpio_line *l, int value);
	/* Release the line (it goes back to the chip's default); safe twice. */
	void (*close)(struct ra_gpio_line *l);
};

extern const struct ra_gpio_ops ra_gpio_libgpiod, ra_gpio_null;

/* A short description of an open error for the daemon's log:
 * "no such GPIO chip", "no such GPIO line", "GPIO line busy", or strerror. */
const char *ra_gpio_strerror(int rc);

#endif
