/* The `candump -l` log format (can-utils): one frame per line,
 * "(SEC.USEC) IFACE ID#DATA", ID with 3 hex digits (standard) or 8 (extended,
 * error frames carry 0x20000000), "ID#R[LEN]" for remote frames and
 * "ID##F DATA" for CAN FD (F: the flags nibble). */
#ifndef RADALIGN_CANDUMP_H
#define RADALIGN_CANDUMP_H

#include <stddef.h>

#include "radalign/can_source.h"

enum ra_candump_error {
	RA_CANDUMP_OK = 0,
	RA_CANDUMP_NO_TIMESTAMP, /* no "(SEC.USEC)" */
	RA_CANDUMP_NO_IFACE,
	RA_CANDUMP_BAD_ID,
	RA_CANDUMP_BAD_DATA,     /* odd or non-hex digits, or too many bytes */
	RA_CANDUMP_NERROR
};

const char *ra_candump_error_name(enum ra_candump_error e);

/* Parse one line (without its newline). Pure. iface (optional) receives the
 * interface name. Returns 0, or -EINVAL with *why set. */
int ra_candump_parse_line(const char *line, size_t len, struct ra_can_frame *f, char *iface, size_t iface_len,
			  enum ra_candump_error *why);

/* Format a frame as candump -l does (for the simulator); returns the length. */
int ra_candump_format(const struct ra_can_frame *f, const char *iface, char *buf, size_t size);

#endif
