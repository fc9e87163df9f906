/* SPDX-License-Identifier: Apache-2.0 */
/* radalignd: the event loop (epoll over the radar's CAN socket, the
 * LiDAR's UDP socket, the UDS ISO-TP sockets, a timerfd and a signalfd)
 * around the alignment routine (routine.h). It sends the CAN status frame,
 * drives the status GPIO, serves UDS and speaks sd_notify. The same loop
 * runs on recordings (replay) for tests and for workshop PCs. */
#ifndef RADALIGN_DAEMON_H
#define RADALIGN_DAEMON_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/check.h"

struct ra_daemon_opts {
	const char *config_path;
	const char *state_dir;       /* NULL: $STATE_DIRECTORY, else the config's daemon.state_dir */
	const char *replay_can;      /* a candump log instead of the CAN interface */
	const char *replay_lidar;    /* a pcap instead of the UDP socket */
	const char *record_dir;      /* record each routine's input here (NULL: daemon.record_dir, "" there: off) */
	bool realtime;               /* replay at the recorded pace */
	/* replay the recordings this many times (0, 1: once), the --start
	 * routine again at each pass, the data's clock going on (each pass
	 * shifted past the last): a soak of one process over many routines */
	unsigned replay_repeat;
	int start_mode;              /* start this routine at once (0: wait for a tester) */
	bool exit_when_done;         /* stop once the started routine has ended */
	bool self_test;              /* the boot self-test: start it, exit with its outcome */
	bool no_uds, no_status_frame;
};

/* Exit codes: with --self-test or --exit-when-done those of radalign check
 * (enum ra_exit_status, ra_check_exit_status), which these name. */
enum {
	RA_DAEMON_EXIT_OK = 0,          /* stopped cleanly; routine or self-test: PASS */
	RA_DAEMON_EXIT_NOT_ALIGNED = 1, /* routine or self-test: FAIL (misaligned) */
	RA_DAEMON_EXIT_CONFIG = 2,      /* bad config or options; routine: unusable input, a sensor missing */
	RA_DAEMON_EXIT_INCONCLUSIVE = 3, /* routine or self-test: INCONCLUSIVE */
	RA_DAEMON_EXIT_FAILURE = 4,     /* could not start (sockets, state directory); routine: no result */
};
_Static_assert(RA_DAEMON_EXIT_NOT_ALIGNED == (int)RA_EXIT_FAIL && RA_DAEMON_EXIT_CONFIG == (int)RA_EXIT_USAGE &&
		       RA_DAEMON_EXIT_INCONCLUSIVE == (int)RA_EXIT_INCONCLUSIVE &&
		       RA_DAEMON_EXIT_FAILURE == (int)RA_EXIT_NO_RESULT,
	       "the daemon's exit statuses are radalign check's");

int ra_daemon_run(const struct ra_daemon_opts *o);

struct ra_config;
/* Everything start-up checks in the configuration before it opens a device
 * (the file, the radar layout, the decoder with the sensor id), shared by
 * start-up, SIGHUP and --check-config. 0, or -errno with err. */
int ra_daemon_check_config(const char *path, struct ra_config *cfg, char *err, size_t errlen);

#endif
