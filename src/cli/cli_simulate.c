/* SPDX-License-Identifier: Apache-2.0 */
/* radalign simulate: a workshop session from a scenario file. */
#include "cli/cli.h"
#include "sim/sim.h"

#include <errno.h>
#include <signal.h>
#include <unistd.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "util/file.h"

static const char sim_help[] =
	"usage: radalign simulate [--scenario FILE.json] --out DIR [--seed S] [--quiet]\n"
	"       radalign simulate [--scenario FILE.json] --live [--can IFACE] [--udp HOST:PORT] [--out DIR] [--speed F]\n"
	"       radalign simulate --live --from DIR [--can IFACE] [--udp HOST:PORT] [--speed F]\n"
	"  --scenario FILE  the world, the session and the sensors (default: the built-in workshop)\n"
	"  --out DIR        writes DIR/radar.log (candump -l), DIR/lidar.pcap (HDL-32E), DIR/truth.json\n"
	"  --seed S         overrides the scenario's seed (same seed, same bytes)\n"
	"  --quiet          no progress line\n"
	"  --live           stream the session in real time: the radar to --can IFACE (SocketCAN),\n"
	"                   the LiDAR's datagrams to --udp HOST:PORT (e.g. 127.0.0.1:2368)\n"
	"  --from DIR       stream a session written before (DIR/radar.log, DIR/lidar.pcap) instead of generating one\n"
	"  --speed F        with --live: F recorded seconds per second (default 1; below 1 for a slow machine)\n";

static volatile sig_atomic_t stop_live;
static void on_signal(int sig)
{
	(void)sig;
	stop_live = 1;
}

static void progress(double done, void *ctx)
{
	ra_cli_progress_fraction(ctx, done);
}

/* The scenario file over the defaults in s: 0, or -1 with a message printed. */
static int read_scenario(const char *path, struct ra_scenario *s)
{
	char why[400], err[512];
	char *json = ra_read_file_alloc(path, (1 << 20) - 1, NULL, why, sizeof why);
	if (!json) {
		if (errno == EFBIG)
			fprintf(stderr, "radalign simulate: %s: larger than 1 MiB\n", path);
		else
			fprintf(stderr, "radalign simulate: %s: %s\n", path, strerror(errno));
		return -1;
	}
	int rc = ra_scenario_from_json(json, s, err, sizeof err);
	free(json);
	if (rc)
		fprintf(stderr, "radalign simulate: %s: %s\n", path, err);
	return rc ? -1 : 0;
}

int ra_cli_simulate(int argc, char **argv)
{
	static const struct option opts[] = {{"scenario", required_argument, 0, 's'}, {"out", required_argument, 0, 'o'},
					     {"seed", required_argument, 0, 'e'},     {"quiet", no_argument, 0, 'q'},
					     {"help", no_argument, 0, 'h'}, {"version", no_argument, 0, RA_CLI_OPT_VERSION},          {"live", no_argument, 0, 'l'},
					     {"can", required_argument, 0, 'c'},     {"udp", required_argument, 0, 'u'},
					     {"from", required_argument, 0, 'f'},     {"speed", required_argument, 0, 'p'},
					     {0, 0, 0, 0}};
	const char *scen = NULL, *out = NULL, *can = NULL, *udp = NULL, *from = NULL;
	double speed = 1.0;
	bool live = false;
	unsigned long long seed = 0;
	bool have_seed = false, quiet = false;
	int c;
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (c) {
		case 's': scen = optarg; break;
		case 'o': out = optarg; break;
		case 'e':
			if (ra_cli_parse_u64(optarg, &seed))
				return ra_cli_usage_error("simulate", "--seed: expected a non-negative integer, got '%s'", optarg);
			have_seed = true;
			break;
		case 'q': quiet = true; break;
		case 'l': live = true; break;
		case 'c': can = optarg; break;
		case 'u': udp = optarg; break;
		case 'f': from = optarg; break;
		case 'p':
			if (ra_cli_parse_double(optarg, &speed) || !(speed >= 0.01 && speed <= 100))
				return ra_cli_usage_error("simulate", "--speed: expected 0.01 to 100, got '%s'", optarg);
			break;
		case 'h': fputs(sim_help, stdout); return RA_EXIT_OK;
		case RA_CLI_OPT_VERSION: return ra_cli_version();
		default: return ra_cli_usage_error("simulate", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error("simulate", "unexpected argument '%s'", argv[optind]);
	if (live && !can && !udp)
		return ra_cli_usage_error("simulate", "--live needs --can IFACE and/or --udp HOST:PORT");
	if (!live && (can || udp))
		return ra_cli_usage_error("simulate", "--can and --udp go with --live");
	if (speed != 1.0 && !live)
		return ra_cli_usage_error("simulate", "--speed goes with --live");
	if (from && (!live || scen || out || have_seed))
		return ra_cli_usage_error("simulate", "--from DIR goes with --live, without --scenario, --out or --seed");
	unsigned long frames, packets;
	char err[512];
	if (from) {
		signal(SIGINT, on_signal);
		signal(SIGTERM, on_signal);
		int rc = ra_sim_live(from, can, udp, speed, &stop_live, &frames, &packets, err, sizeof err);
		if (rc) {
			fprintf(stderr, "radalign simulate: %s\n", err);
			return RA_EXIT_FAIL;
		}
		if (!quiet)
			fprintf(stderr, "radalign simulate: streamed %lu CAN frames and %lu LiDAR datagrams from %s\n", frames,
				packets, from);
		return RA_EXIT_OK;
	}
	char tmpdir[] = "/tmp/radalign-live.XXXXXX";
	if (!out && live) {
		if (!mkdtemp(tmpdir)) {
			fprintf(stderr, "radalign simulate: cannot make a temporary directory: %s\n", strerror(errno));
			return RA_EXIT_FAIL;
		}
		out = tmpdir;
	}
	if (!out)
		return ra_cli_usage_error("simulate", "--out DIR is required");

	struct ra_scenario s;
	ra_scenario_default(&s);
	if (scen && read_scenario(scen, &s))
		return RA_EXIT_USAGE;
	if (have_seed)
		s.seed = seed;
	if (mkdir(out, 0777) && errno != EEXIST) {
		fprintf(stderr, "radalign simulate: %s: %s\n", out, strerror(errno));
		return RA_EXIT_USAGE;
	}
	struct ra_cli_progress pr;
	ra_cli_progress_init(&pr, "radalign simulate");
	int rc = ra_simulate(&s, out, quiet ? NULL : progress, &pr, err, sizeof err);
	if (rc) {
		fprintf(stderr, "radalign simulate: %s\n", err);
		return RA_EXIT_FAIL;
	}
	if (!quiet)
		fprintf(stderr, "radalign simulate: %.0f s session (%u target poses, %.0f s drive) written to %s\n",
			ra_sim_duration(&s), ra_sim_pose_count(&s), s.drive_s, out);
	if (!live)
		return RA_EXIT_OK;
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	if (!quiet)
		fprintf(stderr, "radalign simulate: streaming in real time%s%s%s%s\n", can ? " to " : "", can ? can : "",
			udp ? " and to udp " : "", udp ? udp : "");
	rc = ra_sim_live(out, can, udp, speed, &stop_live, &frames, &packets, err, sizeof err);
	if (out == tmpdir) {
		char p[512];
		const char *names[] = {"radar.log", "lidar.pcap", "truth.json"};
		for (int i = 0; i < 3; i++) {
			snprintf(p, sizeof p, "%s/%s", tmpdir, names[i]);
			unlink(p);
		}
		rmdir(tmpdir);
	}
	if (rc) {
		fprintf(stderr, "radalign simulate: %s\n", err);
		return RA_EXIT_USAGE;
	}
	if (!quiet)
		fprintf(stderr, "radalign simulate: sent %lu CAN frames and %lu LiDAR datagrams\n", frames, packets);
	return RA_EXIT_OK;
}
