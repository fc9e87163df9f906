#include "radalign/candump.h"

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

static const char *const err_names[RA_CANDUMP_NERROR] = {"ok", "no_timestamp", "no_interface", "bad_id",
							  "bad_data"};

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

static int fail(enum ra_candump_error *why, enum ra_candump_error e)
{
	if (why)
		*why = e;
	return -EINVAL;
}

int ra_candump_parse_line(const char *p, size_t len, struct ra_can_frame *f, char *iface, size_t iface_len,
			  enum ra_candump_error *why)
{
	const char *end = p + len;
	memset(f, 0, sizeof *f);
	if (why)
		*why = RA_CANDUMP_OK;
	/* (SEC.USEC) */
	if (p == end || *p != '(')
		return fail(why, RA_CANDUMP_NO_TIMESTAMP);
	p++;
	int64_t sec = 0, usec = 0;
	int nd = 0;
	while (p < end && *p >= '0' && *p <= '9' && nd < 10) {
		sec = sec * 10 + (*p++ - '0');
		nd++;
	}
	/* nanoseconds since the epoch must fit 64 bits (until the year 2255) */
	if (!nd || p == end || *p != '.' || sec >= 9000000000LL)
		return fail(why, RA_CANDUMP_NO_TIMESTAMP);
	p++;
	nd = 0;
	while (p < end && *p >= '0' && *p <= '9' && nd < 9) {
		usec = usec * 10 + (*p++ - '0');
		nd++;
	}
	if (nd != 6 || p == end || *p != ')')
		return fail(why, RA_CANDUMP_NO_TIMESTAMP);
	p++;
	f->t_ns = sec * 1000000000 + usec * 1000;
	/* interface */
	if (p == end || *p != ' ')
		return fail(why, RA_CANDUMP_NO_IFACE);
	p++;
	const char *ifs = p;
	while (p < end && *p != ' ') {
		if (*p < 33 || *p > 126) /* interface names are printable */
			return fail(why, RA_CANDUMP_NO_IFACE);
		p++;
	}
	size_t ifl = (size_t)(p - ifs);
	if (ifl == 0 || ifl > 15 || p == end)
		return fail(why, RA_CANDUMP_NO_IFACE);
	if (iface && iface_len) {
		size_t k = ifl < iface_len - 1 ? ifl : iface_len - 1;
		memcpy(iface, ifs, k);
		iface[k] = 0;
	}
	p++;
	/* identifier: 3 hex digits standard, 8 extended */
	const char *ids = p;
	uint32_t id = 0;
	while (p < end && *p != '#') {
		int h = hexval(*p++);
		if (h < 0)
			return fail(why, RA_CANDUMP_BAD_ID);
		id = (id << 4) | (uint32_t)h;
		if (p - ids > 8)
			return fail(why, RA_CANDUMP_BAD_ID);
	}
	size_t idl = (size_t)(p - ids);
	if (p == end || (idl != 3 && idl != 8))
		return fail(why, RA_CANDUMP_BAD_ID);
	if (idl == 3) {
		if (id > 0x7ff)
			return fail(why, RA_CANDUMP_BAD_ID);
		f->id = id;
	} else {
		/* 29 ID bits and the error flag are printed; nothing above */
		if (id > 0x3fffffffu)
			return fail(why, RA_CANDUMP_BAD_ID);
		f->id = (id & 0x20000000u) ? (id & RA_CAN_ID_MASK) | RA_CAN_ERR : id | RA_CAN_EFF;
	}
	p++; /* '#' */
	size_t maxlen = 8;
	if (p < end && *p == '#') {
		/* CAN FD: "##F" then data */
		p++;
		if (p == end || hexval(*p) < 0)
			return fail(why, RA_CANDUMP_BAD_DATA);
		p++;
		f->fd = 1;
		maxlen = 64;
	} else if (p < end && (*p == 'R' || *p == 'r')) {
		f->id |= RA_CAN_RTR;
		p++;
		if (p < end) {
			int h = hexval(*p++);
			if (h < 0 || h > 8 || p != end)
				return fail(why, RA_CANDUMP_BAD_DATA);
			f->len = (uint8_t)h;
		}
		return 0;
	}
	size_t n = 0;
	while (p < end) {
		if (*p == '.') { /* candump -l may separate bytes with dots */
			p++;
			continue;
		}
		if (end - p < 2 || n >= maxlen)
			return fail(why, RA_CANDUMP_BAD_DATA);
		int hi = hexval(p[0]), lo = hexval(p[1]);
		if (hi < 0 || lo < 0)
			return fail(why, RA_CANDUMP_BAD_DATA);
		f->data[n++] = (uint8_t)(hi << 4 | lo);
		p += 2;
	}
	f->len = (uint8_t)n;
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
		return n + (f->len ? snprintf(buf + n, size - (size_t)n, "R%u", f->len) : snprintf(buf + n, size - (size_t)n, "R"));
	if (f->fd)
		n += snprintf(buf + n, size - (size_t)n, "#0");
	for (unsigned i = 0; i < f->len && (size_t)n + 3 < size; i++)
		n += snprintf(buf + n, size - (size_t)n, "%02X", f->data[i]);
	return n;
}
