/* SPDX-License-Identifier: Apache-2.0 */
/* `radalign dump`: decoded sensor data on the terminal (text or JSON lines). */
#ifndef RADALIGN_DUMP_H
#define RADALIGN_DUMP_H

#include <stdbool.h>
#include <stdio.h>

struct ra_dump_opts {
	const char *source;  /* CAN: interface name or FILE.log; LiDAR: udp:PORT or FILE.pcap */
	const char *radar;   /* CAN: layout name or layout JSON file */
	unsigned sensor_id;  /* CAN: radar sensor id (IDs shifted by the layout's stride) */
	const char *model;   /* LiDAR: "hdl32e", "vlp16" or NULL (from the packets) */
	const char *calibration; /* LiDAR: VeloView XML file or NULL */
	bool json;           /* one JSON object per line */
	bool realtime;       /* replay at the recorded pace */
	long max_seconds;    /* live: stop after this long (0: until SIGINT) */
};

/* Each returns the process exit status (RA_EXIT_*). */
int ra_dump_can(const struct ra_dump_opts *o, FILE *out);
int ra_dump_lidar(const struct ra_dump_opts *o, FILE *out);

#endif
