/* SPDX-License-Identifier: Apache-2.0 */
/* The `radalign` program's subcommands. Each returns the process exit
 * status (enum ra_exit_status, radalign/check.h): 0 success or PASS, 1 FAIL
 * (a solve that failed), 2 usage or unusable input, 3 INCONCLUSIVE, 4 no
 * result (the procedure fell short). */
#ifndef RADALIGN_CLI_H
#define RADALIGN_CLI_H

#include <stdbool.h>
#include <stddef.h>
#include <time.h>

#include "radalign/check.h"

int ra_cli_solve(int argc, char **argv);
int ra_cli_fim(int argc, char **argv);
int ra_cli_dump(int argc, char **argv);
int ra_cli_simulate(int argc, char **argv);
int ra_cli_register(int argc, char **argv);
int ra_cli_check(int argc, char **argv);
int ra_cli_tester(int argc, char **argv);

/* Helpers shared by the subcommands. */
int ra_cli_parse_double(const char *s, double *v);
int ra_cli_parse_list(const char *s, double *v, unsigned n); /* "a,b,c": exactly n */
int ra_cli_parse_u64(const char *s, unsigned long long *v);
/* -h and --help, and --version, on every subcommand: getopt_long's value
 * for --version (outside char range, clear of the subcommands' own codes),
 * and what it prints ("radalign VERSION" on stdout, status 0) */
#define RA_CLI_OPT_VERSION 0x1000

/* The schema of the JSON that solve, fim and dump print (each object, each
 * line of dump's JSON Lines): a reader checks it as report.json's. */
#define RA_CLI_JSON_SCHEMA 1
int ra_cli_version(void);
/* Progress on stderr. On a terminal, one line rewritten in place with a
 * carriage return, at most once a second; otherwise (a log, a pipe) one
 * whole line at each tenth reached, so a redirected log reads line by line
 * rather than as one concatenated line. */
struct ra_cli_progress {
	const char *what; /* "radalign simulate" */
	bool tty;         /* stderr is a terminal */
	int tenths;       /* the last tenth printed, off a terminal */
	time_t last;      /* the last print, on a terminal */
};
void ra_cli_progress_init(struct ra_cli_progress *p, const char *what);
/* done in [0, 1]; 1 ends the line (on a terminal) */
void ra_cli_progress_fraction(struct ra_cli_progress *p, double done);
/* Print "radalign CMD: message" on stderr and return RA_EXIT_USAGE. */
int ra_cli_usage_error(const char *cmd, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

#endif
