/* SPDX-License-Identifier: Apache-2.0 */
/* radalign dump: argument parsing; the work is in dump_can.c and dump_lidar.c. */
#include "cli/cli.h"
#include "cli/dump.h"
#include "radalign/radar_layout.h"

#include <getopt.h>
#include <stdio.h>
#include <string.h>

/* printf format: %s is the list of shipped layouts, from their table */
static const char dump_help[] =
	"usage: radalign dump --can IFACE|FILE.log --radar LAYOUT [--sensor-id N] [--json] [--realtime] [--seconds N]\n"
	"       radalign dump --lidar udp:PORT|FILE.pcap [--model hdl32e|vlp16] [--calibration FILE.xml]\n"
	"                     [--json] [--realtime] [--seconds N]\n"
	"  --can SRC       a CAN interface (SocketCAN) or a candump -l log\n"
	"  --radar LAYOUT  %s, or a layout JSON file\n"
	"  --sensor-id N   radar sensor id 0..7 (Continental IDs += 0x10 x N)\n"
	"  --lidar SRC     udp:PORT (live Velodyne) or a pcap file\n"
	"  --model M       force the LiDAR model (the factory byte of early VLP-16s is wrong)\n"
	"  --calibration F VeloView XML calibration\n"
	"  --json          one JSON object per line (per cycle / revolution, then a summary)\n"
	"  --realtime      replay a file at the recorded pace (default: as fast as possible)\n"
	"  --seconds N     live sources: stop after N seconds (default: until Ctrl-C)\n";

enum { O_CAN = 256, O_RADAR, O_SID, O_LIDAR, O_MODEL, O_CAL, O_JSON, O_RT, O_SEC, O_HELP };
static const struct option opts[] = {
	{"can", required_argument, 0, O_CAN},       {"radar", required_argument, 0, O_RADAR},
	{"sensor-id", required_argument, 0, O_SID}, {"lidar", required_argument, 0, O_LIDAR},
	{"model", required_argument, 0, O_MODEL},   {"calibration", required_argument, 0, O_CAL},
	{"json", no_argument, 0, O_JSON},           {"realtime", no_argument, 0, O_RT},
	{"seconds", required_argument, 0, O_SEC},   {"help", no_argument, 0, O_HELP},
	{"version", no_argument, 0, RA_CLI_OPT_VERSION},
	{0, 0, 0, 0}};

int ra_cli_dump(int argc, char **argv)
{
	struct ra_dump_opts o;
	const char *can = NULL, *lidar = NULL;
	unsigned long long v;
	int c;
	memset(&o, 0, sizeof o);
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (c) {
		case O_CAN: can = optarg; break;
		case O_RADAR: o.radar = optarg; break;
		case O_SID:
			if (ra_cli_parse_u64(optarg, &v) || v > 7)
				return ra_cli_usage_error("dump", "--sensor-id: expected 0..7, got '%s'", optarg);
			o.sensor_id = (unsigned)v;
			break;
		case O_LIDAR: lidar = optarg; break;
		case O_MODEL:
			if (strcmp(optarg, "hdl32e") && strcmp(optarg, "vlp16"))
				return ra_cli_usage_error("dump", "--model: expected hdl32e or vlp16, got '%s'", optarg);
			o.model = optarg;
			break;
		case O_CAL: o.calibration = optarg; break;
		case O_JSON: o.json = true; break;
		case O_RT: o.realtime = true; break;
		case O_SEC:
			if (ra_cli_parse_u64(optarg, &v) || v > 86400 * 365)
				return ra_cli_usage_error("dump", "--seconds: expected a number of seconds, got '%s'", optarg);
			o.max_seconds = (long)v;
			break;
		case RA_CLI_OPT_VERSION: return ra_cli_version();
		case 'h':
		case O_HELP: {
			char names[200];
			ra_radar_layout_builtin_list(names, sizeof names);
			printf(dump_help, names);
			return RA_EXIT_OK;
		}
		default:
			return ra_cli_usage_error("dump", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error("dump", "unexpected argument '%s'", argv[optind]);
	if (!!can == !!lidar)
		return ra_cli_usage_error("dump", "give exactly one of --can SRC or --lidar SRC");
	if (can) {
		o.source = can;
		return ra_dump_can(&o, stdout);
	}
	o.source = lidar;
	return ra_dump_lidar(&o, stdout);
}
