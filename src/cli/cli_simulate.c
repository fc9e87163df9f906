/* SPDX-License-Identifier: Apache-2.0 */
/* radalign simulate: a workshop session from a scenario file. */
#include "cli/cli.h"
#include "sim/sim.h"

#include <errno.h>
#include <ftw.h>
#include <limits.h>
#include <signal.h>
#include <unistd.h>
#include <getopt.h>
#include <stdbool.h>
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

/* What the command line asked for. */
struct sim_args {
	const char *scen, *out, *can, *udp, *from;
	double speed;
	bool live, have_seed, quiet;
	unsigned long long seed;
};

static const struct option sim_opts[] = {
	{"scenario", required_argument, 0, 's'}, {"out", required_argument, 0, 'o'},
	{"seed", required_argument, 0, 'e'},     {"quiet", no_argument, 0, 'q'},
	{"help", no_argument, 0, 'h'},           {"version", no_argument, 0, RA_CLI_OPT_VERSION},
	{"live", no_argument, 0, 'l'},           {"can", required_argument, 0, 'c'},
	{"udp", required_argument, 0, 'u'},      {"from", required_argument, 0, 'f'},
	{"speed", required_argument, 0, 'p'},    {0, 0, 0, 0}};

/* The options' combinations that mean nothing: 0, or the usage error. */
static int sim_combinations(const struct sim_args *a)
{
	if (a->live && !a->can && !a->udp)
		return ra_cli_usage_error("simulate", "--live needs --can IFACE and/or --udp HOST:PORT");
	if (!a->live && (a->can || a->udp))
		return ra_cli_usage_error("simulate", "--can and --udp go with --live");
	if (a->speed != 1.0 && !a->live)
		return ra_cli_usage_error("simulate", "--speed goes with --live");
	if (a->from && (!a->live || a->scen || a->out || a->have_seed))
		return ra_cli_usage_error("simulate", "--from DIR goes with --live, without --scenario, --out or --seed");
	if (!a->out && !a->live)
		return ra_cli_usage_error("simulate", "--out DIR is required");
	return 0;
}

/* The command line into a: -1 to go on, else the exit code. */
static int sim_parse(int argc, char **argv, struct sim_args *a)
{
	int c;
	memset(a, 0, sizeof *a);
	a->speed = 1.0;
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", sim_opts, NULL)) != -1) {
		switch (c) {
		case 's': a->scen = optarg; break;
		case 'o': a->out = optarg; break;
		case 'e':
			if (ra_cli_parse_u64(optarg, &a->seed))
				return ra_cli_usage_error("simulate", "--seed: expected a non-negative integer, got '%s'", optarg);
			a->have_seed = true;
			break;
		case 'q': a->quiet = true; break;
		case 'l': a->live = true; break;
		case 'c': a->can = optarg; break;
		case 'u': a->udp = optarg; break;
		case 'f': a->from = optarg; break;
		case 'p':
			if (ra_cli_parse_double(optarg, &a->speed) || !(a->speed >= 0.01 && a->speed <= 100))
				return ra_cli_usage_error("simulate", "--speed: expected 0.01 to 100, got '%s'", optarg);
			break;
		case 'h': fputs(sim_help, stdout); return RA_EXIT_OK;
		case RA_CLI_OPT_VERSION: return ra_cli_version();
		default: return ra_cli_usage_error("simulate", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error("simulate", "unexpected argument '%s'", argv[optind]);
	int rc = sim_combinations(a);
	return rc ? rc : -1;
}

/* Streams the session in dir in real time; the exit code. */
static int sim_stream(const struct sim_args *a, const char *dir, int fail_code)
{
	unsigned long frames, packets;
	char err[512];
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	if (!a->quiet && !a->from)
		fprintf(stderr, "radalign simulate: streaming in real time%s%s%s%s\n", a->can ? " to " : "",
			a->can ? a->can : "", a->udp ? " and to udp " : "", a->udp ? a->udp : "");
	int rc = ra_sim_live(dir, a->can, a->udp, a->speed, &stop_live, &frames, &packets, err, sizeof err);
	if (rc) {
		fprintf(stderr, "radalign simulate: %s\n", err);
		return fail_code;
	}
	if (!a->quiet && a->from)
		fprintf(stderr, "radalign simulate: streamed %lu CAN frames and %lu LiDAR datagrams from %s\n", frames,
			packets, dir);
	else if (!a->quiet)
		fprintf(stderr, "radalign simulate: sent %lu CAN frames and %lu LiDAR datagrams\n", frames, packets);
	return RA_EXIT_OK;
}

/* rm -r of one entry of the temporary session (nftw, depth first, not
 * following symbolic links: only what the simulator wrote in the directory
 * mkdtemp made goes). */
static int remove_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
	(void)st, (void)flag, (void)ftw;
	remove(path);
	return 0;
}

/* Generates the session into a->out (a temporary directory for --live
 * without --out, removed afterwards, whatever the simulator wrote in it:
 * the camera's frames too) and streams it with --live. */
static int sim_generate(const struct sim_args *a)
{
	struct ra_scenario s;
	char err[512], tmpdir[PATH_MAX];
	const char *out = a->out;
	ra_scenario_default(&s);
	if (a->scen && read_scenario(a->scen, &s))
		return RA_EXIT_USAGE;
	if (a->have_seed)
		s.seed = a->seed;
	if (!out) { /* --live alone: in TMPDIR, as a user's other tools put theirs */
		const char *td = getenv("TMPDIR");
		snprintf(tmpdir, sizeof tmpdir, "%s/radalign-live.XXXXXX", td && td[0] ? td : "/tmp");
		if (!mkdtemp(tmpdir)) {
			fprintf(stderr, "radalign simulate: cannot make a temporary directory in %s: %s\n",
				td && td[0] ? td : "/tmp", strerror(errno));
			return RA_EXIT_FAIL;
		}
		out = tmpdir;
	} else if (mkdir(out, 0777) && errno != EEXIST) {
		fprintf(stderr, "radalign simulate: %s: %s\n", out, strerror(errno));
		return RA_EXIT_USAGE;
	}
	struct ra_cli_progress pr;
	ra_cli_progress_init(&pr, "radalign simulate");
	int rc = ra_simulate(&s, out, a->quiet ? NULL : progress, &pr, err, sizeof err);
	if (rc) {
		fprintf(stderr, "radalign simulate: %s\n", err);
		rc = RA_EXIT_FAIL;
	} else {
		if (!a->quiet)
			fprintf(stderr, "radalign simulate: %.0f s session (%u target poses, %.0f s drive) written to %s\n",
				ra_sim_duration(&s), ra_sim_pose_count(&s), s.drive_s, out);
		rc = a->live ? sim_stream(a, out, RA_EXIT_USAGE) : RA_EXIT_OK;
	}
	if (out == tmpdir)
		nftw(tmpdir, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
	return rc;
}

int ra_cli_simulate(int argc, char **argv)
{
	struct sim_args a;
	int rc = sim_parse(argc, argv, &a);
	if (rc >= 0)
		return rc;
	if (a.from)
		return sim_stream(&a, a.from, RA_EXIT_FAIL);
	return sim_generate(&a);
}
