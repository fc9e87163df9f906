/* SPDX-License-Identifier: Apache-2.0 */
/* Reading whole files: the configuration, layouts, calibration XML, the
 * camera's session files, the state store. One reader, so every caller gets
 * the same size limit and the same message shape ("PATH: why"). */
#include "util/file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int failed(const char *what, const char *path, char *err, size_t errlen)
{
	int e = errno ? errno : EIO;
	snprintf(err, errlen, "%.300s: %s: %s", path, what, strerror(e));
	return -e;
}

/* The open file must be one to read whole: a directory never is; with
 * RA_READ_REGULAR only a regular file is (a FIFO would block, a device
 * never end). 0, or -errno with err. */
static int check_kind(int fd, const char *path, unsigned flags, char *err, size_t errlen)
{
	struct stat st;
	if (fstat(fd, &st))
		return failed("stat", path, err, errlen);
	if (S_ISDIR(st.st_mode)) {
		snprintf(err, errlen, "%.300s: is a directory, not a file", path);
		return -EISDIR;
	}
	if ((flags & RA_READ_REGULAR) && !S_ISREG(st.st_mode)) {
		snprintf(err, errlen, "%.300s: not a regular file (a %s): refused", path,
			 S_ISFIFO(st.st_mode) ? "FIFO" : S_ISSOCK(st.st_mode) ? "socket" : "device");
		return -EINVAL;
	}
	return 0;
}

long ra_read_file(const char *path, char *buf, size_t cap, char *err, size_t errlen)
{
	return ra_read_file_flags(path, buf, cap, 0, err, errlen);
}

long ra_read_file_flags(const char *path, char *buf, size_t cap, unsigned flags, char *err, size_t errlen)
{
	/* O_NONBLOCK: a FIFO's open does not wait for a writer (it is refused
	 * next); reading a regular file is the same either way */
	int fd = open(path, O_RDONLY | O_CLOEXEC | (flags & RA_READ_REGULAR ? O_NONBLOCK | O_NOFOLLOW : 0));
	if (fd < 0 && errno == ELOOP && (flags & RA_READ_REGULAR)) {
		snprintf(err, errlen, "%.300s: is a symbolic link: refused (not followed)", path);
		return -ELOOP;
	}
	if (fd < 0)
		return failed("open", path, err, errlen);
	int rc = check_kind(fd, path, flags, err, errlen);
	if (rc) {
		close(fd);
		return rc;
	}
	size_t n = 0;
	for (;;) {
		ssize_t r = read(fd, buf + n, cap - 1 - n);
		if (r < 0 && errno == EINTR)
			continue;
		if (r < 0) {
			int rc = failed("read", path, err, errlen);
			close(fd);
			return rc;
		}
		if (r == 0)
			break;
		n += (size_t)r;
		if (n == cap - 1) {
			char c;
			if (read(fd, &c, 1) > 0) {
				close(fd);
				snprintf(err, errlen, "%.300s: larger than %zu bytes", path, cap - 1);
				return -EFBIG;
			}
			break;
		}
	}
	close(fd);
	buf[n] = 0;
	return (long)n;
}

char *ra_read_file_alloc(const char *path, size_t max, size_t *len, char *err, size_t errlen)
{
	char *buf = malloc(max + 1);
	if (!buf) {
		snprintf(err, errlen, "%.300s: out of memory for %zu bytes", path, max + 1);
		errno = ENOMEM;
		return NULL;
	}
	long n = ra_read_file(path, buf, max + 1, err, errlen);
	if (n < 0) {
		free(buf);
		errno = (int)-n;
		return NULL;
	}
	if (len)
		*len = (size_t)n;
	return buf;
}

ssize_t ra_read_full(int fd, void *buf, size_t n)
{
	size_t got = 0;
	while (got < n) {
		ssize_t k = read(fd, (char *)buf + got, n - got);
		if (k < 0 && errno == EINTR)
			continue;
		if (k < 0)
			return -errno;
		if (k == 0)
			break;
		got += (size_t)k;
	}
	return (ssize_t)got;
}
