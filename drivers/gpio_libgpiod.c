/* SPDX-License-Identifier: Apache-2.0 */
/* The status line through libgpiod. Debian 12 ships libgpiod 1.6 (the
 * kernel's v1 character-device uAPI, GPIO_CDEV_V1); libgpiod 2.x (the v2
 * uAPI) is built when the Makefile defines RA_GPIOD_V2 from pkg-config's
 * version, since the two APIs share no calls beyond the name. Everything
 * here runs at open, i.e. at start-up: libgpiod allocates then, set does not. */
#include "radalign/status_gpio.h"

#include <errno.h>
#include <gpiod.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef RA_GPIOD_V2
#include <dirent.h>
#endif

/* A chip that cannot be found reaches us as whatever errno the lookup's
 * last attempt left (a missing /dev node, a file that is no gpiochip, a
 * label nobody has); one code keeps the daemon's message clear. */
static int chip_errno(void)
{
	int e = errno;
	if (e == 0 || e == ENOENT || e == ENODEV || e == ENOTTY || e == ENXIO || e == EINVAL)
		return -ENODEV;
	return -e;
}

static int check_args(struct ra_gpio_line *l, const char *chip, int offset, const char *name)
{
	if (!l || (!name && offset < 0) || (!chip && !name))
		return -EINVAL;
	memset(l, 0, sizeof *l);
	return 0;
}

static void set_chip_name(struct ra_gpio_line *l, const char *n)
{
	snprintf(l->chip_name, sizeof l->chip_name, "%s", n ? n : "");
}

#ifndef RA_GPIOD_V2

static int v1_open(struct ra_gpio_line *l, const char *chip, int offset, const char *name, bool active_low,
		   const char *consumer)
{
	int rc = check_args(l, chip, offset, name);
	if (rc)
		return rc;
	struct gpiod_chip *c = NULL;
	struct gpiod_line *line = NULL;

	if (chip) {
		errno = 0;
		c = gpiod_chip_open_lookup(chip);
		if (!c)
			return chip_errno();
		errno = 0;
		if (name)
			line = gpiod_chip_find_line(c, name);
		else if ((unsigned)offset < gpiod_chip_num_lines(c))
			line = gpiod_chip_get_line(c, (unsigned)offset);
		else
			errno = ENOENT;
	} else {
		/* every chip in turn; the line comes with its chip open */
		errno = 0;
		line = gpiod_line_find(name);
		if (line)
			c = gpiod_line_get_chip(line);
	}
	if (!line) {
		rc = errno && errno != ENOENT && errno != EINVAL ? -errno : -ENOENT;
		goto fail;
	}

	int flags = active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
	if (gpiod_line_request_output_flags(line, consumer ? consumer : "radalignd", flags, 0) < 0) {
		rc = errno ? -errno : -EIO;
		goto fail;
	}
	l->chip = c;
	l->req = line;
	l->offset = gpiod_line_offset(line);
	set_chip_name(l, gpiod_chip_name(c));
	l->ops = &ra_gpio_libgpiod;
	return 0;
fail:
	if (c)
		gpiod_chip_close(c);
	return rc;
}

static int v1_set(struct ra_gpio_line *l, int value)
{
	if (!l || !l->ops || !l->req)
		return -EBADF;
	if (gpiod_line_set_value(l->req, value ? 1 : 0) < 0)
		return errno ? -errno : -EIO;
	l->value = value ? 1 : 0;
	return 0;
}

static void v1_close(struct ra_gpio_line *l)
{
	if (!l || !l->ops)
		return;
	/* closing the chip releases its requested lines */
	if (l->chip)
		gpiod_chip_close(l->chip);
	l->chip = l->req = NULL;
	l->ops = NULL;
}

const struct ra_gpio_ops ra_gpio_libgpiod = {
	.name = "libgpiod",
	.open = v1_open,
	.set = v1_set,
	.close = v1_close,
};

#else /* RA_GPIOD_V2 */

/* libgpiod 2 opens chips by path only: numbers, names and labels are
 * resolved here the way 1.6's gpiod_chip_open_lookup did. */
static struct gpiod_chip *v2_open_path(const char *path)
{
	if (!gpiod_is_gpiochip_device(path)) {
		errno = ENODEV;
		return NULL;
	}
	return gpiod_chip_open(path);
}

/* The chips in /dev, in name order so a search by name or label finds
 * the same line on every boot. */
static int v2_chip_list(struct dirent ***list)
{
	int n = scandir("/dev", list, NULL, alphasort);
	if (n < 0)
		return -errno;
	return n;
}

static bool is_gpiochip_entry(const struct dirent *d, char *path, size_t size)
{
	if (strncmp(d->d_name, "gpiochip", 8))
		return false;
	snprintf(path, size, "/dev/%s", d->d_name);
	return gpiod_is_gpiochip_device(path);
}

/* Find the chip that has label, or (label NULL) the line called name:
 * returns the open chip with *offset set, or NULL with errno. */
static struct gpiod_chip *v2_search(const char *label, const char *name, int *offset)
{
	struct dirent **list;
	struct gpiod_chip *found = NULL;
	int n = v2_chip_list(&list);
	if (n < 0) {
		errno = -n;
		return NULL;
	}
	for (int i = 0; i < n; i++) {
		char path[300];
		if (!found && is_gpiochip_entry(list[i], path, sizeof path)) {
			struct gpiod_chip *c = gpiod_chip_open(path);
			if (c && label) {
				struct gpiod_chip_info *info = gpiod_chip_get_info(c);
				if (info && !strcmp(gpiod_chip_info_get_label(info), label))
					found = c;
				gpiod_chip_info_free(info);
			} else if (c) {
				int off = gpiod_chip_get_line_offset_from_name(c, name);
				if (off >= 0) {
					*offset = off;
					found = c;
				}
			}
			if (c && c != found)
				gpiod_chip_close(c);
		}
		free(list[i]);
	}
	free(list);
	if (!found)
		errno = label ? ENODEV : ENOENT;
	return found;
}

static struct gpiod_chip *v2_open_chip(const char *chip)
{
	char path[300];
	if (chip[0] == '/')
		return v2_open_path(chip);
	if (strspn(chip, "0123456789") == strlen(chip))
		snprintf(path, sizeof path, "/dev/gpiochip%s", chip);
	else
		snprintf(path, sizeof path, "/dev/%s", chip);
	if (gpiod_is_gpiochip_device(path))
		return gpiod_chip_open(path);
	int unused;
	return v2_search(chip, NULL, &unused);
}

static struct gpiod_line_request *v2_request(struct gpiod_chip *c, unsigned offset, bool active_low,
					     const char *consumer)
{
	struct gpiod_line_request *req = NULL;
	struct gpiod_line_settings *s = gpiod_line_settings_new();
	struct gpiod_line_config *lc = gpiod_line_config_new();
	struct gpiod_request_config *rc = gpiod_request_config_new();
	if (!s || !lc || !rc) {
		errno = ENOMEM;
		goto out;
	}
	if (gpiod_line_settings_set_direction(s, GPIOD_LINE_DIRECTION_OUTPUT) ||
	    gpiod_line_settings_set_output_value(s, GPIOD_LINE_VALUE_INACTIVE))
		goto out;
	gpiod_line_settings_set_active_low(s, active_low);
	if (gpiod_line_config_add_line_settings(lc, &offset, 1, s))
		goto out;
	gpiod_request_config_set_consumer(rc, consumer);
	req = gpiod_chip_request_lines(c, rc, lc);
out:
	gpiod_request_config_free(rc);
	gpiod_line_config_free(lc);
	gpiod_line_settings_free(s);
	return req;
}

static int v2_open(struct ra_gpio_line *l, const char *chip, int offset, const char *name, bool active_low,
		   const char *consumer)
{
	int rc = check_args(l, chip, offset, name);
	if (rc)
		return rc;
	struct gpiod_chip *c;
	int line_rc = -ENOENT; /* what a line that is not there gives */
	errno = 0;
	if (chip) {
		c = v2_open_chip(chip);
		if (!c)
			return chip_errno();
		if (name) {
			errno = 0;
			offset = gpiod_chip_get_line_offset_from_name(c, name);
			if (offset < 0 && errno && errno != ENOENT)
				line_rc = -errno;
		}
	} else {
		c = v2_search(NULL, name, &offset);
		if (!c)
			return errno && errno != ENOENT ? -errno : -ENOENT;
	}

	struct gpiod_chip_info *info = gpiod_chip_get_info(c);
	if (!info) {
		rc = errno ? -errno : -EIO;
		goto out;
	}
	set_chip_name(l, gpiod_chip_info_get_name(info));
	size_t lines = gpiod_chip_info_get_num_lines(info);
	gpiod_chip_info_free(info);
	if (offset < 0 || (size_t)offset >= lines) {
		rc = line_rc;
		goto out;
	}

	errno = 0;
	struct gpiod_line_request *req = v2_request(c, (unsigned)offset, active_low, consumer ? consumer : "radalignd");
	if (!req) {
		rc = errno ? -errno : -EIO;
		goto out;
	}
	l->req = req;
	l->offset = (unsigned)offset;
	l->ops = &ra_gpio_libgpiod;
out:
	/* a v2 request has its own file descriptor: the chip is not needed */
	gpiod_chip_close(c);
	return rc;
}

static int v2_set(struct ra_gpio_line *l, int value)
{
	if (!l || !l->ops || !l->req)
		return -EBADF;
	if (gpiod_line_request_set_value(l->req, l->offset, value ? GPIOD_LINE_VALUE_ACTIVE : GPIOD_LINE_VALUE_INACTIVE))
		return errno ? -errno : -EIO;
	l->value = value ? 1 : 0;
	return 0;
}

static void v2_close(struct ra_gpio_line *l)
{
	if (!l || !l->ops)
		return;
	if (l->req)
		gpiod_line_request_release(l->req);
	l->chip = l->req = NULL;
	l->ops = NULL;
}

const struct ra_gpio_ops ra_gpio_libgpiod = {
	.name = "libgpiod",
	.open = v2_open,
	.set = v2_set,
	.close = v2_close,
};

#endif /* RA_GPIOD_V2 */

const char *ra_gpio_strerror(int rc)
{
	switch (rc) {
	case -ENODEV:
		return "no such GPIO chip";
	case -ENOENT:
		return "no such GPIO line";
	case -EBUSY:
		return "GPIO line busy (held by another consumer)";
	default:
		return strerror(rc < 0 ? -rc : rc);
	}
}
