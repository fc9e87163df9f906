/* SPDX-License-Identifier: Apache-2.0 */
/* See reports.h. */
#include "daemon/reports.h"
#include "output/report.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define PREFIX "routine-"
#define TMP_PREFIX ".tmp-"
#define KEEP_MAX 1000 /* daemon.reports_keep's bound: the listing's too */

static bool is_routine(const char *n)
{
	return !strncmp(n, PREFIX, strlen(PREFIX)) && strlen(n) < RA_REPORT_NAME_MAX;
}

/* A routine directory and what is in it (regular files only: the writer
 * makes nothing else there), then the directory. */
static int remove_dir(int pfd, const char *name)
{
	int fd = openat(pfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
	if (fd < 0)
		return -errno;
	DIR *d = fdopendir(fd);
	if (!d) {
		int e = errno;
		close(fd);
		return -e;
	}
	for (struct dirent *e; (e = readdir(d));)
		if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
			(void)unlinkat(fd, e->d_name, 0);
	closedir(d);
	return unlinkat(pfd, name, AT_REMOVEDIR) ? -errno : 0;
}

static int cmp_names(const void *a, const void *b)
{
	return strcmp((const char *)a, (const char *)b);
}

/* The routine directories' names, sorted oldest first (their names are
 * their UTC start); up to cap. The count, or -errno; *pfd the open dir. */
static int list(const char *state_dir, char (*names)[RA_REPORT_NAME_MAX], size_t cap, int *pfd)
{
	char path[4096];
	snprintf(path, sizeof path, "%s/" RA_REPORTS_DIR, state_dir);
	int fd = open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (fd < 0)
		return -errno;
	DIR *d = fdopendir(dup(fd));
	if (!d) {
		int e = errno;
		close(fd);
		return -e;
	}
	size_t n = 0;
	for (struct dirent *e; (e = readdir(d));)
		if (is_routine(e->d_name) && n < cap)
			snprintf(names[n++], RA_REPORT_NAME_MAX, "%s", e->d_name);
	closedir(d);
	qsort(names, n, sizeof names[0], cmp_names);
	*pfd = fd;
	return (int)n;
}

int ra_reports_prune(const char *state_dir, unsigned keep, char *err, size_t errlen)
{
	char (*names)[RA_REPORT_NAME_MAX] = malloc(sizeof *names * (KEEP_MAX + 64));
	if (!names) {
		snprintf(err, errlen, "out of memory");
		return -ENOMEM;
	}
	int fd = -1, n = list(state_dir, names, KEEP_MAX + 64, &fd), removed = 0, rc = 0;
	if (n == -ENOENT)
		n = 0;
	else if (n < 0)
		snprintf(err, errlen, "%.300s/" RA_REPORTS_DIR ": %s", state_dir, strerror(-n));
	for (int i = 0; i + (int)keep < n; i++) {
		int e = remove_dir(fd, names[i]);
		if (e && !rc) {
			rc = e;
			snprintf(err, errlen, "%.300s/" RA_REPORTS_DIR "/%s: cannot remove it: %s", state_dir, names[i],
				 strerror(-e));
		}
		removed += !e;
	}
	if (fd >= 0) {
		fsync(fd);
		close(fd);
	}
	free(names);
	return n < 0 ? n : rc ? rc : removed;
}

int ra_reports_latest(const char *state_dir, char name[RA_REPORT_NAME_MAX])
{
	name[0] = 0;
	char path[4096];
	snprintf(path, sizeof path, "%s/" RA_REPORTS_DIR, state_dir);
	DIR *d = opendir(path);
	if (!d)
		return errno == ENOENT ? 0 : -errno;
	for (struct dirent *e; (e = readdir(d));)
		if (is_routine(e->d_name) && strcmp(e->d_name, name) > 0)
			snprintf(name, RA_REPORT_NAME_MAX, "%s", e->d_name);
	closedir(d);
	return 0;
}

int ra_reports_sweep(const char *state_dir)
{
	char path[4096];
	snprintf(path, sizeof path, "%s/" RA_REPORTS_DIR, state_dir);
	int fd = open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (fd < 0)
		return errno == ENOENT ? 0 : -errno;
	DIR *d = fdopendir(dup(fd));
	int n = 0;
	for (struct dirent *e; d && (e = readdir(d));)
		if (!strncmp(e->d_name, TMP_PREFIX PREFIX, strlen(TMP_PREFIX PREFIX)))
			n += remove_dir(fd, e->d_name) == 0;
	if (d)
		closedir(d);
	close(fd);
	return n;
}

/* reports/ made if need be; *fd open on it. */
static int open_reports(const char *state_dir, int *fd, char *err, size_t errlen)
{
	char path[4096];
	snprintf(path, sizeof path, "%s/" RA_REPORTS_DIR, state_dir);
	if (mkdir(path, 0755) && errno != EEXIST) {
		int e = errno;
		snprintf(err, errlen, "%.300s: %s", path, strerror(e));
		return -e;
	}
	*fd = open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
	if (*fd < 0) {
		int e = errno;
		snprintf(err, errlen, "%.300s: %s", path, strerror(e));
		return -e;
	}
	return 0;
}

/* The routine's name: its UTC start, and a suffix when that is taken. */
static int pick_name(int fd, int64_t started, char name[RA_REPORT_NAME_MAX])
{
	char base[32] = "unknown";
	struct tm tm;
	time_t t = (time_t)started;
	if (gmtime_r(&t, &tm))
		strftime(base, sizeof base, "%Y%m%dT%H%M%SZ", &tm);
	for (int k = 1; k < 100; k++) {
		if (k == 1)
			snprintf(name, RA_REPORT_NAME_MAX, PREFIX "%s", base);
		else
			snprintf(name, RA_REPORT_NAME_MAX, PREFIX "%s-%02d", base, k);
		struct stat st;
		if (fstatat(fd, name, &st, AT_SYMLINK_NOFOLLOW) && errno == ENOENT)
			return 0;
	}
	return -EEXIST;
}

int ra_reports_write(const char *state_dir, int64_t started, const struct ra_check_result *r,
		     char name[RA_REPORT_NAME_MAX], char *err, size_t errlen)
{
	name[0] = 0;
	int fd = -1, rc = open_reports(state_dir, &fd, err, errlen);
	if (rc)
		return rc;
	char tmp[RA_REPORT_NAME_MAX + 8], path[4096];
	if ((rc = pick_name(fd, started, name))) {
		snprintf(err, errlen, "%.300s/" RA_REPORTS_DIR ": no free name for the routine's report", state_dir);
		goto out;
	}
	snprintf(tmp, sizeof tmp, TMP_PREFIX "%s", name);
	(void)remove_dir(fd, tmp); /* a crash's leftover of this very name */
	snprintf(path, sizeof path, "%s/" RA_REPORTS_DIR "/%s", state_dir, tmp);
	if (mkdirat(fd, tmp, 0755)) {
		rc = -errno;
		snprintf(err, errlen, "%.300s: %s", path, strerror(-rc));
		goto out;
	}
	/* each file atomic and durable (ra_write_atomic fsyncs them and the
	 * directory); then the directory renamed into place and that made durable */
	if ((rc = ra_report_write(r, path, err, errlen)))
		goto undo;
	if (renameat(fd, tmp, fd, name)) {
		rc = -errno;
		snprintf(err, errlen, "%.300s: rename to %s: %s", path, name, strerror(-rc));
		goto undo;
	}
	if (fsync(fd)) {
		rc = -errno;
		snprintf(err, errlen, "%.300s/" RA_REPORTS_DIR ": fsync: %s", state_dir, strerror(-rc));
		goto out;
	}
	close(fd);
	return 0;
undo:
	(void)remove_dir(fd, tmp);
out:
	close(fd);
	name[0] = 0;
	return rc;
}
