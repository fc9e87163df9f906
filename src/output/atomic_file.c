/* SPDX-License-Identifier: Apache-2.0 */
/* See atomic_file.h. */
#include "output/atomic_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

static int failed(const char *what, const char *path, char *err, size_t errlen)
{
	int e = errno ? errno : EIO;
	snprintf(err, errlen, "%.300s: %s: %s", path, what, strerror(e));
	return -e;
}

int ra_write_atomic(const char *dir, const char *name, const void *buf, size_t len, char *err, size_t errlen)
{
	char tmp[4096], path[4096];
	if ((size_t)snprintf(tmp, sizeof tmp, "%s/.%s.tmp", dir, name) >= sizeof tmp ||
	    (size_t)snprintf(path, sizeof path, "%s/%s", dir, name) >= sizeof path) {
		snprintf(err, errlen, "%.300s/%s: path too long", dir, name);
		return -ENAMETOOLONG;
	}
	int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
	if (fd < 0)
		return failed("create", tmp, err, errlen);
	const char *p = buf;
	size_t left = len;
	while (left) {
		ssize_t w = write(fd, p, left);
		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0) {
			int rc = failed("write", tmp, err, errlen);
			close(fd);
			unlink(tmp);
			return rc;
		}
		p += w, left -= (size_t)w;
	}
	if (fsync(fd)) {
		int rc = failed("fsync", tmp, err, errlen);
		close(fd);
		unlink(tmp);
		return rc;
	}
	if (close(fd))
		return failed("close", tmp, err, errlen);
	if (rename(tmp, path)) {
		int rc = failed("rename", path, err, errlen);
		unlink(tmp);
		return rc;
	}
	int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (dfd < 0)
		return failed("open directory", dir, err, errlen);
	int rc = fsync(dfd) ? failed("fsync directory", dir, err, errlen) : 0;
	close(dfd);
	return rc;
}
