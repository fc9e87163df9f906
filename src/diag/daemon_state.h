/* SPDX-License-Identifier: Apache-2.0 */
/* The daemon's states, as diag reports them: byte 0 of the UDS state DID
 * (0xA102), the status frame's State signal (systemd/radalign-status.dbc's
 * VAL_ table) and what the status line shows. The routine (daemon/routine.h)
 * moves between them. The numbers are on the wire: never renumber them. */
#ifndef RADALIGN_DIAG_DAEMON_STATE_H
#define RADALIGN_DIAG_DAEMON_STATE_H

enum ra_daemon_state {
	RA_STATE_IDLE = 0,
	RA_STATE_COLLECTING = 1,
	RA_STATE_SOLVING = 2,
	RA_STATE_DRIVING = 3,
	RA_STATE_DONE = 4,
	RA_STATE_FAULT = 5,
	RA_STATE_ADJUSTING = 6, /* the live adjustment (routine mode 4) */
	RA_STATE_COUNT
};

#endif
