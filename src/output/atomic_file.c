/* SPDX-License-Identifier: Apache-2.0 */
/* See atomic_file.h. */
#include "output/atomic_file.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static int failed(const char *what, const char *path, const char *name, char *err, size_t errlen)
{
	int e = errno ? errno : EIO;
	snprintf(err, errlen, "%.300s%s%.200s: %s: %s", path, name ? "/" : "", name ? name : "", what, strerror(e));
	return -e;
}

/* What stands at the final name must be a regular file (or nothing): a
 * symbolic link or a special file there is someone else's, and replacing
 * it would be writing where they point. rename(2) itself never follows a
 * link, so one planted after this look is replaced, never written through. */
static int check_final(int dfd, const char *dir, const char *name, char *err, size_t errlen)
{
	struct stat st;
	if (fstatat(dfd, name, &st, AT_SYMLINK_NOFOLLOW))
		return errno == ENOENT ? 0 : failed("stat", dir, name, err, errlen);
	const char *what = S_ISREG(st.st_mode)   ? NULL
			   : S_ISLNK(st.st_mode) ? "a symbolic link"
			   : S_ISDIR(st.st_mode) ? "a directory"
			   : S_ISFIFO(st.st_mode) ? "a FIFO"
			   : S_ISSOCK(st.st_mode) ? "a socket"
						  : "a device";
	if (!what)
		return 0;
	snprintf(err, errlen, "%.300s/%.200s: is %s, not a regular file: refused (not replaced)", dir, name, what);
	return S_ISLNK(st.st_mode) ? -ELOOP : S_ISDIR(st.st_mode) ? -EISDIR : -EINVAL;
}

/* 48 bits for a temporary's name: getrandom, else the clock and the pid
 * (the name need only differ from a concurrent writer's; O_EXCL decides). */
static uint64_t name_bits(unsigned attempt)
{
	uint64_t v = 0;
	if (getrandom(&v, sizeof v, GRND_NONBLOCK) != (ssize_t)sizeof v) {
		struct timespec ts;
		clock_gettime(CLOCK_MONOTONIC, &ts);
		v = ((uint64_t)ts.tv_nsec << 20) ^ (uint64_t)ts.tv_sec ^ ((uint64_t)getpid() << 32) ^ attempt;
	}
	return v & 0xFFFFFFFFFFFFull;
}

/* A new file .NAME.XXXXXXXXXXXX.tmp in dfd, ours alone: O_EXCL (never an
 * existing file, never through a link), mode 0600 until it is complete.
 * Its fd with tmp[] its name, or -errno. */
static int create_temp(int dfd, const char *name, char *tmp, size_t cap)
{
	for (unsigned attempt = 0; attempt < 64; attempt++) {
		snprintf(tmp, cap, ".%s.%012llx.tmp", name, (unsigned long long)name_bits(attempt));
		int fd = openat(dfd, tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
		if (fd >= 0 || errno != EEXIST)
			return fd >= 0 ? fd : -errno;
	}
	return -EEXIST;
}

/* 0644 less the process's umask, read where reading it changes nothing
 * (umask(2) sets it, a race with other threads); 022 when unknown. */
static mode_t final_mode(void)
{
	unsigned mask = 022;
	char st[2048];
	int fd = open("/proc/self/status", O_RDONLY | O_CLOEXEC);
	ssize_t n = fd >= 0 ? read(fd, st, sizeof st - 1) : -1;
	if (fd >= 0)
		close(fd);
	st[n > 0 ? n : 0] = 0;
	const char *u = strstr(st, "\nUmask:");
	if (u)
		sscanf(u + 7, "%o", &mask);
	return 0644 & ~(mode_t)mask;
}

static int write_all(int fd, const void *buf, size_t len)
{
	const char *p = buf;
	while (len) {
		ssize_t w = write(fd, p, len);
		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0)
			return w < 0 ? -errno : -EIO;
		p += w, len -= (size_t)w;
	}
	return 0;
}

/* The temporary's content made durable, then renamed over the final name
 * and the rename made durable. The temporary is gone on every failure. */
static int fill_and_rename(int dfd, const char *dir, const char *name, const void *buf, size_t len, char *err,
			   size_t errlen)
{
	char tmp[300];
	int fd = create_temp(dfd, name, tmp, sizeof tmp);
	if (fd < 0) {
		errno = -fd;
		snprintf(tmp, sizeof tmp, ".%s.*.tmp", name);
		return failed("create", dir, tmp, err, errlen);
	}
	const char *step = NULL;
	int rc = write_all(fd, buf, len), e = -rc;
	if (rc)
		step = "write";
	else if (fchmod(fd, final_mode()))
		step = "chmod", e = errno;
	else if (fsync(fd))
		step = "fsync", e = errno;
	if (close(fd) && !step)
		step = "close", e = errno;
	if (!step && renameat(dfd, tmp, dfd, name))
		step = "rename", e = errno;
	if (step) {
		errno = e;
		rc = failed(step, dir, strcmp(step, "rename") ? tmp : name, err, errlen);
		unlinkat(dfd, tmp, 0);
		return rc;
	}
	return fsync(dfd) ? failed("fsync directory", dir, NULL, err, errlen) : 0;
}

int ra_write_atomic(const char *dir, const char *name, const void *buf, size_t len, char *err, size_t errlen)
{
	if (!*name || strchr(name, '/') || strlen(name) > 200) {
		snprintf(err, errlen, "%.300s/%.200s: not a file name", dir, name);
		return -EINVAL;
	}
	int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (dfd < 0)
		return failed("open directory", dir, NULL, err, errlen);
	int rc = check_final(dfd, dir, name, err, errlen);
	if (!rc)
		rc = fill_and_rename(dfd, dir, name, buf, len, err, errlen);
	close(dfd);
	return rc;
}

int ra_atomic_sweep(const char *dir, const char *name)
{
	int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (dfd < 0)
		return -errno;
	int fd = dup(dfd);
	DIR *d = fd >= 0 ? fdopendir(fd) : NULL;
	if (!d) {
		if (fd >= 0)
			close(fd);
		close(dfd);
		return -ENOMEM;
	}
	size_t nl = strlen(name);
	int removed = 0;
	for (struct dirent *e; (e = readdir(d));) {
		const char *n = e->d_name;
		size_t l = strlen(n);
		/* exactly .NAME. + 12 hex digits + .tmp */
		if (l != nl + 18 || n[0] != '.' || strncmp(n + 1, name, nl) || n[nl + 1] != '.' ||
		    strspn(n + nl + 2, "0123456789abcdef") != 12 || strcmp(n + nl + 14, ".tmp"))
			continue;
		struct stat st;
		if (!fstatat(dfd, n, &st, AT_SYMLINK_NOFOLLOW) && S_ISREG(st.st_mode) && !unlinkat(dfd, n, 0))
			removed++;
	}
	closedir(d);
	close(dfd);
	return removed;
}
