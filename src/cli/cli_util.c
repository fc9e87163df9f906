/* SPDX-License-Identifier: Apache-2.0 */
#include "cli/cli.h"
#include "radalign/version.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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

void ra_cli_progress_init(struct ra_cli_progress *p, const char *what)
{
	*p = (struct ra_cli_progress){.what = what, .tty = isatty(STDERR_FILENO) == 1, .tenths = -1};
}

void ra_cli_progress_fraction(struct ra_cli_progress *p, double done)
{
	if (!(done >= 0.0))
		done = 0.0;
	if (done > 1.0)
		done = 1.0;
	if (!p->tty) {
		int t = (int)(done * 10.0 + 1e-9);
		if (t <= p->tenths)
			return;
		p->tenths = t;
		fprintf(stderr, "%s: %d%%\n", p->what, 10 * t);
		return;
	}
	time_t now = time(NULL);
	if (now == p->last && done < 1.0)
		return;
	p->last = now;
	fprintf(stderr, "\r%s: %3.0f%%", p->what, done * 100.0);
	if (done >= 1.0)
		fputc('\n', stderr);
}

int ra_cli_version(void)
{
	printf("radalign %s\n", RA_VERSION);
	return RA_EXIT_OK;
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
