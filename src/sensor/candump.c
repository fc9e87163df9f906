/* SPDX-License-Identifier: Apache-2.0 */
#include "radalign/candump.h"

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

static const char *const err_names[RA_CANDUMP_NERROR] = {"ok",       "no_timestamp", "no_interface", "bad_id",
							  "bad_data", "bad_direction", "can_xl", "too_long"};

const char *ra_candump_error_name(enum ra_candump_error e)
{
	return (unsigned)e < RA_CANDUMP_NERROR ? err_names[e] : "?";
}

static int hexval(char c)
{
	if (c >= '0' && c <= '9')
		return c - '0';
	if (c >= 'a' && c <= 'f')
		return c - 'a' + 10;
	if (c >= 'A' && c <= 'F')
		return c - 'A' + 10;
	return -1;
}

/* A line cursor: every step either advances or names what was wrong. */
struct cur {
	const char *p, *end;
	enum ra_candump_error why;
};

static int fail(struct cur *c, enum ra_candump_error e)
{
	c->why = e;
	return -EINVAL;
}

/* Spaces and tabs; candump right-aligns interface names to the longest one
 * it has seen (printf "%*s"), so one field may be preceded by several. */
static size_t skip_blanks(struct cur *c)
{
	const char *s = c->p;
	while (c->p < c->end && (*c->p == ' ' || *c->p == '\t'))
		c->p++;
	return (size_t)(c->p - s);
}

/* "(SEC.USEC)": candump -l writes absolute time ("%010lu.%06lu"), -tz
 * relative time ("%03lu.%06lu"); both are seconds and six fraction digits. */
static int parse_time(struct cur *c, int64_t *t_ns)
{
	if (c->p == c->end || *c->p != '(')
		return fail(c, RA_CANDUMP_NO_TIMESTAMP);
	c->p++;
	int64_t sec = 0, usec = 0;
	int nd = 0;
	while (c->p < c->end && *c->p >= '0' && *c->p <= '9' && nd < 10) {
		sec = sec * 10 + (*c->p++ - '0');
		nd++;
	}
	/* nanoseconds since the epoch must fit 64 bits (until the year 2255) */
	if (!nd || c->p == c->end || *c->p != '.' || sec >= 9000000000LL)
		return fail(c, RA_CANDUMP_NO_TIMESTAMP);
	c->p++;
	nd = 0;
	while (c->p < c->end && *c->p >= '0' && *c->p <= '9' && nd < 9) {
		usec = usec * 10 + (*c->p++ - '0');
		nd++;
	}
	if (nd != 6 || c->p == c->end || *c->p != ')')
		return fail(c, RA_CANDUMP_NO_TIMESTAMP);
	c->p++;
	*t_ns = sec * 1000000000 + usec * 1000;
	return 0;
}

static int parse_iface(struct cur *c, char *iface, size_t iface_len)
{
	if (!skip_blanks(c))
		return fail(c, RA_CANDUMP_NO_IFACE);
	const char *ifs = c->p;
	while (c->p < c->end && *c->p != ' ' && *c->p != '\t') {
		if (*c->p < 33 || *c->p > 126) /* interface names are printable */
			return fail(c, RA_CANDUMP_NO_IFACE);
		c->p++;
	}
	size_t ifl = (size_t)(c->p - ifs);
	if (ifl == 0 || ifl > 15 || !skip_blanks(c) || c->p == c->end)
		return fail(c, RA_CANDUMP_NO_IFACE);
	if (iface && iface_len) {
		size_t k = ifl < iface_len - 1 ? ifl : iface_len - 1;
		memcpy(iface, ifs, k);
		iface[k] = 0;
	}
	return 0;
}

/* Identifier: 3 hex digits standard, 8 extended (the error flag
 * 0x20000000 marks an error frame); ends at '#'. */
static int parse_id(struct cur *c, struct ra_can_frame *f)
{
	const char *ids = c->p;
	uint32_t id = 0;
	while (c->p < c->end && *c->p != '#') {
		int h = hexval(*c->p++);
		if (h < 0 || c->p - ids > 8)
			return fail(c, RA_CANDUMP_BAD_ID);
		id = (id << 4) | (uint32_t)h;
	}
	size_t idl = (size_t)(c->p - ids);
	if (c->p == c->end || (idl != 3 && idl != 8))
		return fail(c, RA_CANDUMP_BAD_ID);
	if (idl == 3) {
		if (id > 0x7ff)
			return fail(c, RA_CANDUMP_BAD_ID);
		f->id = id;
	} else {
		/* 29 ID bits and the error flag are printed; nothing above */
		if (id > 0x3fffffffu)
			return fail(c, RA_CANDUMP_BAD_ID);
		f->id = (id & 0x20000000u) ? (id & RA_CAN_ID_MASK) | RA_CAN_ERR : id | RA_CAN_EFF;
	}
	c->p++; /* '#' */
	return 0;
}

static bool at_field_end(const struct cur *c)
{
	return c->p == c->end || *c->p == ' ' || *c->p == '\t';
}

/* "_D" after 8 data bytes (or "R8"): the raw DLC 9..F of a classic frame
 * (can-utils' len8_dlc). The payload is 8 bytes either way. */
static int parse_raw_dlc(struct cur *c)
{
	if (c->p == c->end || *c->p != '_')
		return 0;
	int h = c->end - c->p >= 2 ? hexval(c->p[1]) : -1;
	if (h < 9)
		return fail(c, RA_CANDUMP_BAD_DATA);
	c->p += 2;
	return 0;
}

static int parse_remote(struct cur *c, struct ra_can_frame *f)
{
	f->id |= RA_CAN_RTR;
	c->p++; /* 'R' */
	if (!at_field_end(c)) {
		int h = hexval(*c->p++);
		if (h < 0 || h > 8)
			return fail(c, RA_CANDUMP_BAD_DATA);
		f->len = (uint8_t)h;
		if (h == 8 && parse_raw_dlc(c))
			return -EINVAL;
	}
	return at_field_end(c) ? 0 : fail(c, RA_CANDUMP_BAD_DATA);
}

static int parse_payload(struct cur *c, struct ra_can_frame *f)
{
	size_t maxlen = 8;
	if (c->p < c->end && *c->p == '#') {
		/* CAN FD: "##F" (F: the flags nibble, BRS 1, ESI 2), then data */
		c->p++;
		int h = c->p < c->end ? hexval(*c->p) : -1;
		if (h < 0)
			return fail(c, RA_CANDUMP_BAD_DATA);
		c->p++;
		f->fd = 1;
		f->fd_flags = (uint8_t)h;
		maxlen = 64;
	} else if (c->p < c->end && (*c->p == 'R' || *c->p == 'r')) {
		return parse_remote(c, f);
	}
	size_t n = 0;
	while (!at_field_end(c)) {
		if (*c->p == '.') { /* candump may separate bytes with dots */
			c->p++;
			continue;
		}
		if (*c->p == ':') /* CAN XL's "SDT:FLAGS:AF#" header */
			return fail(c, RA_CANDUMP_CAN_XL);
		if (*c->p == '_' && n == 8 && !f->fd) {
			if (parse_raw_dlc(c))
				return -EINVAL;
			continue;
		}
		if (c->end - c->p < 2 || n >= maxlen)
			return fail(c, RA_CANDUMP_BAD_DATA);
		int hi = hexval(c->p[0]), lo = hexval(c->p[1]);
		if (hi < 0 || lo < 0)
			return fail(c, RA_CANDUMP_BAD_DATA);
		f->data[n++] = (uint8_t)(hi << 4 | lo);
		c->p += 2;
	}
	f->len = (uint8_t)n;
	return 0;
}

/* After the frame: nothing, or candump -x's / python-can's direction
 * " R" (received) or " T" (sent by this host). */
static int parse_direction(struct cur *c, struct ra_can_frame *f)
{
	skip_blanks(c);
	if (c->p == c->end)
		return 0;
	if (*c->p != 'R' && *c->p != 'T')
		return fail(c, RA_CANDUMP_BAD_DIRECTION);
	f->dir = *c->p == 'R' ? RA_CAN_DIR_RX : RA_CAN_DIR_TX;
	c->p++;
	skip_blanks(c);
	return c->p == c->end ? 0 : fail(c, RA_CANDUMP_BAD_DIRECTION);
}

int ra_candump_parse_line(const char *p, size_t len, struct ra_can_frame *f, char *iface, size_t iface_len,
			  enum ra_candump_error *why)
{
	struct cur c = {.p = p, .end = p + len, .why = RA_CANDUMP_OK};
	memset(f, 0, sizeof *f);
	skip_blanks(&c);
	int rc = parse_time(&c, &f->t_ns) || parse_iface(&c, iface, iface_len) || parse_id(&c, f) ||
			 parse_payload(&c, f) || parse_direction(&c, f)
		     ? -EINVAL
		     : 0;
	if (why)
		*why = c.why;
	return rc;
}

int ra_candump_parse_dropcount(const char *p, size_t len, uint64_t *frames)
{
	static const char tag[] = "DROPCOUNT: dropped ";
	size_t tl = sizeof tag - 1;
	if (len <= tl || memcmp(p, tag, tl))
		return -EINVAL;
	uint64_t n = 0;
	size_t i = tl, nd = 0;
	for (; i < len && p[i] >= '0' && p[i] <= '9' && nd < 10; i++, nd++)
		n = n * 10 + (uint64_t)(p[i] - '0');
	if (!nd)
		return -EINVAL;
	*frames = n;
	return 0;
}

int ra_candump_format(const struct ra_can_frame *f, const char *iface, char *buf, size_t size)
{
	int n;
	int64_t sec = f->t_ns / 1000000000, usec = (f->t_ns % 1000000000) / 1000;
	if (f->id & (RA_CAN_EFF | RA_CAN_ERR))
		n = snprintf(buf, size, "(%" PRId64 ".%06" PRId64 ") %s %08" PRIX32 "#", sec, usec, iface,
			     (f->id & RA_CAN_ID_MASK) | ((f->id & RA_CAN_ERR) ? 0x20000000u : 0));
	else
		n = snprintf(buf, size, "(%" PRId64 ".%06" PRId64 ") %s %03" PRIX32 "#", sec, usec, iface,
			     f->id & RA_CAN_ID_MASK);
	if (n < 0 || (size_t)n >= size)
		return -ENOSPC;
	if (f->id & RA_CAN_RTR)
		n += f->len ? snprintf(buf + n, size - (size_t)n, "R%u", f->len) : snprintf(buf + n, size - (size_t)n, "R");
	else {
		if (f->fd)
			n += snprintf(buf + n, size - (size_t)n, "#%X", f->fd_flags & 0xfu);
		for (unsigned i = 0; i < f->len && (size_t)n + 3 < size; i++)
			n += snprintf(buf + n, size - (size_t)n, "%02X", f->data[i]);
	}
	if (f->dir && (size_t)n + 3 < size)
		n += snprintf(buf + n, size - (size_t)n, " %c", f->dir == RA_CAN_DIR_TX ? 'T' : 'R');
	return n;
}
