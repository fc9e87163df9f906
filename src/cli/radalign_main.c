/* SPDX-License-Identifier: Apache-2.0 */
/* radalign: the command-line front end. */
#include "cli/cli.h"
#include "radalign/version.h"

#include <stdio.h>
#include <string.h>

static void usage(FILE *f)
{
	fputs("usage: radalign COMMAND [OPTIONS]\n"
	      "commands:\n"
	      "  solve   two-step calibration from a correspondence CSV\n"
	      "  fim     identifiability (Fisher information, CRLB) of a set of target positions\n"
	      "  dump    decoded radar cycles (CAN) or LiDAR revolutions (Velodyne), live or from a file\n"
	      "  simulate  a workshop session: radar.log, lidar.pcap and truth.json\n"
	      "  register  correspondences from a recorded session (LiDAR target, radar pairs, rest groups)\n"
	      "  check     the main job: calibration, ground plane, pitch/roll verdict and the report\n"
	      "  tester    the workshop's diagnostic tester for radalignd (UDS over ISO-TP): run, status, result,\n"
	      "            dtc, clear, report\n"
	      "run 'radalign COMMAND --help' for its options; --version (on any command) prints the version\n", f);
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		usage(stderr);
		return RA_EXIT_USAGE;
	}
	if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
		usage(stdout);
		return RA_EXIT_OK;
	}
	if (!strcmp(argv[1], "--version")) {
		printf("radalign %s\n", RA_VERSION);
		return RA_EXIT_OK;
	}
	if (!strcmp(argv[1], "solve"))
		return ra_cli_solve(argc - 1, argv + 1);
	if (!strcmp(argv[1], "fim"))
		return ra_cli_fim(argc - 1, argv + 1);
	if (!strcmp(argv[1], "dump"))
		return ra_cli_dump(argc - 1, argv + 1);
	if (!strcmp(argv[1], "simulate"))
		return ra_cli_simulate(argc - 1, argv + 1);
	if (!strcmp(argv[1], "register"))
		return ra_cli_register(argc - 1, argv + 1);
	if (!strcmp(argv[1], "check"))
		return ra_cli_check(argc - 1, argv + 1);
	if (!strcmp(argv[1], "tester"))
		return ra_cli_tester(argc - 1, argv + 1);
	fprintf(stderr, "radalign: unknown command '%s' (commands: solve, fim, dump, simulate, register, check, tester; see radalign --help)\n", argv[1]);
	return RA_EXIT_USAGE;
}
