/* SPDX-License-Identifier: Apache-2.0 */
/* The `candump -l` log format (can-utils): one frame per line,
 * "(SEC.USEC) IFACE ID#DATA", ID with 3 hex digits (standard) or 8 (extended,
 * error frames carry 0x20000000), "ID#R[LEN]" for remote frames and
 * "ID##F DATA" for CAN FD (F: the flags nibble). The dialects read alike:
 * interface names right-aligned with extra spaces (candump pads to the longest
 * name), a trailing direction " R"/" T" (candump -l -x, python-can's
 * CanutilsLogWriter, asc2log), data bytes separated by dots, a classic frame's
 * raw DLC 9..F as "_D" after 8 bytes, relative "-tz" timestamps. CAN XL lines
 * are refused with their own reason. */
#ifndef RADALIGN_CANDUMP_H
#define RADALIGN_CANDUMP_H

#include <stddef.h>
#include <stdint.h>

#include "radalign/can_source.h"

enum ra_candump_error {
	RA_CANDUMP_OK = 0,
	RA_CANDUMP_NO_TIMESTAMP, /* no "(SEC.USEC)" */
	RA_CANDUMP_NO_IFACE,
	RA_CANDUMP_BAD_ID,
	RA_CANDUMP_BAD_DATA,     /* odd or non-hex digits, or too many bytes */
	RA_CANDUMP_BAD_DIRECTION, /* something other than " R" or " T" after the frame */
	RA_CANDUMP_CAN_XL,       /* a CAN XL frame ("ID#SDT:FLAGS:AF#DATA"): not read */
	RA_CANDUMP_TOO_LONG,     /* longer than any candump line (set by the reader) */
	RA_CANDUMP_NERROR
};

const char *ra_candump_error_name(enum ra_candump_error e);

/* Parse one line (without its newline). Pure. iface (optional) receives the
 * interface name. Returns 0, or -EINVAL with *why set. */
int ra_candump_parse_line(const char *line, size_t len, struct ra_can_frame *f, char *iface, size_t iface_len,
			  enum ra_candump_error *why);

/* candump -d writes "DROPCOUNT: dropped N CAN frame(s) on …" into the log:
 * frames the kernel dropped, not a bad line. 0 and *frames = N for such a
 * line, else -EINVAL. */
int ra_candump_parse_dropcount(const char *line, size_t len, uint64_t *frames);

/* Format a frame as candump -l does (for the simulator); returns the length. */
int ra_candump_format(const struct ra_can_frame *f, const char *iface, char *buf, size_t size);

#endif
