#include "cli/cli.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int ra_cli_parse_double(const char *s, double *v)
{
	char *end;
	if (!s || !*s)
		return -EINVAL;
	errno = 0;
	*v = strtod(s, &end);
	if (*end || errno || !isfinite(*v))
		return -EINVAL;
	return 0;
}

int ra_cli_parse_list(const char *s, double *v, unsigned n)
{
	char buf[256];
	unsigned k = 0;
	if (!s || strlen(s) >= sizeof buf)
		return -EINVAL;
	strcpy(buf, s);
	char *save = NULL;
	for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
		if (k == n || ra_cli_parse_double(tok, &v[k]))
			return -EINVAL;
		k++;
	}
	return k == n ? 0 : -EINVAL;
}

int ra_cli_parse_u64(const char *s, unsigned long long *v)
{
	char *end;
	if (!s || !*s || *s == '-')
		return -EINVAL;
	errno = 0;
	*v = strtoull(s, &end, 10);
	return (*end || errno) ? -EINVAL : 0;
}

int ra_cli_usage_error(const char *cmd, const char *fmt, ...)
{
	va_list ap;
	fprintf(stderr, "radalign %s: ", cmd);
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fputc('\n', stderr);
	return RA_EXIT_USAGE;
}
