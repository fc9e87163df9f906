/* SPDX-License-Identifier: Apache-2.0 */
/* radalignd: the on-vehicle daemon's command line. */
#include "radalign/config.h"
#include "daemon/daemon.h"
#include "diag/uds.h"
#include "radalign/version.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char help[] =
	"usage: radalignd [--config FILE] [--state-dir DIR] [--check-config] [--self-test]\n"
	"                 [--start MODE] [--exit-when-done] [--replay-can LOG --replay-lidar PCAP [--realtime]]\n"
	"                 [--record DIR] [--no-uds] [--no-status-frame] [--foreground] [--version] [--help]\n"
	"Radar-to-LiDAR alignment service: reads the radar on CAN and the Velodyne LiDAR on UDP, runs the\n"
	"alignment routine when a tester starts it over UDS (or --start), sends a CAN status frame and\n"
	"drives the status GPIO.\n"
	"  --config FILE       the configuration (default /etc/radalign/radalign.json)\n"
	"  --state-dir DIR     results and DTCs (default $STATE_DIRECTORY, else daemon.state_dir)\n"
	"  --check-config      validate the configuration and exit (0 valid, 2 not)\n"
	"  --self-test         the boot self-test: both sensors stream, a stored result exists; sets the\n"
	"                      DTCs and exits as below (a sensor missing: 2; not calibrated: 4)\n"
	"  --start MODE        start a routine at once: workshop, drive (with the stored calibration), self-test\n"
	"  --exit-when-done    exit when the started routine has ended (status as for --self-test)\n"
	"  --replay-can LOG    read the radar from a candump -l log instead of the CAN interface\n"
	"  --replay-lidar PCAP read the LiDAR from a pcap instead of UDP (both --replay options together)\n"
	"  --realtime          replay at the recorded pace (default: as fast as possible)\n"
	"  --replay-repeat N   replay the recordings N times in one process, the --start routine again at\n"
	"                      each pass, the data's clock going on (a soak over many routines)\n"
	"  --record DIR        record each routine's input under DIR/routine-<start>/ (radar.log, lidar.pcap,\n"
	"                      result.json) for radalign check (default daemon.record_dir; none: off)\n"
	"  --no-uds            do not serve UDS;  --no-status-frame: do not send the status frame\n"
	"  --foreground        accepted for init scripts: radalignd never forks\n"
	"exit status (--self-test, --exit-when-done: as radalign check's): 0 PASS or stopped cleanly,\n"
	"  1 FAIL, 3 INCONCLUSIVE, 4 no result (too few poses, not converged, not identifiable, no\n"
	"  calibration) or could not start, 2 a bad configuration or option, or unusable input (a sensor\n"
	"  missing, a wrong radar.layout or sensor id, no Velodyne data)\n";

static const struct option opts[] = {
	{"config", required_argument, 0, 'c'},     {"state-dir", required_argument, 0, 's'},
	{"check-config", no_argument, 0, 'k'},     {"self-test", no_argument, 0, 't'},
	{"start", required_argument, 0, 'S'},      {"exit-when-done", no_argument, 0, 'x'},
	{"replay-can", required_argument, 0, 'r'}, {"replay-lidar", required_argument, 0, 'l'},
	{"realtime", no_argument, 0, 'R'},         {"replay-repeat", required_argument, 0, 'P'},
	{"no-uds", no_argument, 0, 'U'},           {"no-status-frame", no_argument, 0, 'F'},
	{"foreground", no_argument, 0, 'f'},       {"record", required_argument, 0, 'D'},
	{"version", no_argument, 0, 'V'},          {"help", no_argument, 0, 'h'},
	{0, 0, 0, 0}};

/* An option with a value to check into o: 0, or the exit status. */
static int valued_option(int c, struct ra_daemon_opts *o)
{
	if (c == 'S') {
		if (!strcmp(optarg, "workshop"))
			o->start_mode = RA_ROUTINE_WORKSHOP;
		else if (!strcmp(optarg, "drive"))
			o->start_mode = RA_ROUTINE_DRIVE_ONLY;
		else if (!strcmp(optarg, "self-test"))
			o->start_mode = RA_ROUTINE_SELFTEST;
		else {
			fprintf(stderr, "radalignd: --start: expected workshop, drive or self-test, got '%s'\n", optarg);
			return RA_DAEMON_EXIT_CONFIG;
		}
		return 0;
	}
	/* 'P': --replay-repeat */
	char *end;
	unsigned long n = strtoul(optarg, &end, 10);
	if (*optarg < '0' || *optarg > '9' || *end || n < 1 || n > 1000000) {
		fprintf(stderr, "radalignd: --replay-repeat: expected 1 to 1000000 passes, got '%s'\n", optarg);
		return RA_DAEMON_EXIT_CONFIG;
	}
	o->replay_repeat = (unsigned)n;
	return 0;
}

/* The options that go only with others: 0, or the exit status. */
static int combinations(const struct ra_daemon_opts *o)
{
	const char *why = NULL;
	if (!o->replay_can != !o->replay_lidar)
		why = "--replay-can and --replay-lidar go together";
	else if (o->realtime && !o->replay_can)
		why = "--realtime is for a replay";
	else if (o->replay_repeat > 1 &&
		 (!o->replay_can || (o->start_mode != RA_ROUTINE_WORKSHOP && o->start_mode != RA_ROUTINE_DRIVE_ONLY)))
		why = "--replay-repeat is for a replay with --start workshop or drive";
	if (!why)
		return 0;
	fprintf(stderr, "radalignd: %s\n", why);
	return RA_DAEMON_EXIT_CONFIG;
}

/* The command line into o: -1 to go on, else the exit status; *check for
 * --check-config. */
static int parse(int argc, char **argv, struct ra_daemon_opts *o, bool *check)
{
	int c, rc;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (c) {
		case 'c': o->config_path = optarg; break;
		case 's': o->state_dir = optarg; break;
		case 'k': *check = true; break;
		case 't': o->self_test = true; break;
		case 'S':
		case 'P':
			if ((rc = valued_option(c, o)))
				return rc;
			break;
		case 'x': o->exit_when_done = true; break;
		case 'r': o->replay_can = optarg; break;
		case 'l': o->replay_lidar = optarg; break;
		case 'R': o->realtime = true; break;
		case 'D': o->record_dir = optarg; break;
		case 'U': o->no_uds = true; break;
		case 'F': o->no_status_frame = true; break;
		case 'f': break;
		case 'V': printf("radalignd %s\n", RA_VERSION); return 0;
		case 'h': fputs(help, stdout); return 0;
		default:
			fprintf(stderr, "radalignd: unknown or incomplete option '%s' (see --help)\n", argv[optind - 1]);
			return RA_DAEMON_EXIT_CONFIG;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "radalignd: unexpected argument '%s'\n", argv[optind]);
		return RA_DAEMON_EXIT_CONFIG;
	}
	rc = combinations(o);
	return rc ? rc : -1;
}

int main(int argc, char **argv)
{
	struct ra_daemon_opts o = {.config_path = "/etc/radalign/radalign.json"};
	bool check = false;
	int rc = parse(argc, argv, &o, &check);
	if (rc >= 0)
		return rc;
	if (check) {
		static struct ra_config cfg;
		char err[800];
		if (ra_daemon_check_config(o.config_path, &cfg, err, sizeof err)) {
			fprintf(stderr, "radalignd: %s\n", err);
			return RA_DAEMON_EXIT_CONFIG;
		}
		printf("%s: valid\n", o.config_path);
		return 0;
	}
	return ra_daemon_run(&o);
}
