/* The `radalign` program's subcommands. Each returns the process exit
 * status: 0 success, 1 the solve or check failed, 2 usage or bad input. */
#ifndef RADALIGN_CLI_H
#define RADALIGN_CLI_H

#include <stddef.h>

enum { RA_EXIT_OK = 0, RA_EXIT_FAIL = 1, RA_EXIT_USAGE = 2 };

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
