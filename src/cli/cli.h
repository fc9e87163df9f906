/* The `radalign` program's subcommands. Each returns the process exit
 * status (enum ra_exit_status, radalign/check.h): 0 success or PASS, 1 FAIL
 * (a solve that failed), 2 usage or unusable input, 3 INCONCLUSIVE, 4 no
 * result (the procedure fell short). */
#ifndef RADALIGN_CLI_H
#define RADALIGN_CLI_H

#include <stddef.h>

#include "radalign/check.h"

int ra_cli_solve(int argc, char **argv);
int ra_cli_fim(int argc, char **argv);
int ra_cli_dump(int argc, char **argv);
int ra_cli_simulate(int argc, char **argv);
int ra_cli_register(int argc, char **argv);
int ra_cli_check(int argc, char **argv);

/* Helpers shared by the subcommands. */
int ra_cli_parse_double(const char *s, double *v);
int ra_cli_parse_list(const char *s, double *v, unsigned n); /* "a,b,c": exactly n */
int ra_cli_parse_u64(const char *s, unsigned long long *v);
/* Print "radalign CMD: message" on stderr and return RA_EXIT_USAGE. */
int ra_cli_usage_error(const char *cmd, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

#endif
