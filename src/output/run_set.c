/* SPDX-License-Identifier: Apache-2.0 */
/* See run_set.h. */
#include "output/run_set.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/random.h>
#include <unistd.h>

/* the set, in the order a new run removes it: the marker first */
static const char *const set_files[] = {"report.json", "report.html", "correspondences.csv"};

/* n random bytes: getrandom(2), or /dev/urandom where the kernel lacks it */
static int random_bytes(uint8_t *buf, size_t n)
{
	size_t got = 0;
	while (got < n) {
		ssize_t k = getrandom(buf + got, n - got, 0);
		if (k < 0 && errno == EINTR)
			continue;
		if (k < 0)
			break;
		got += (size_t)k;
	}
	if (got == n)
		return 0;
	int fd = open("/dev/urandom", O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		return -errno;
	for (got = 0; got < n;) {
		ssize_t k = read(fd, buf + got, n - got);
		if (k < 0 && errno == EINTR)
			continue;
		if (k <= 0) {
			int e = k < 0 ? errno : EIO;
			close(fd);
			return -e;
		}
		got += (size_t)k;
	}
	close(fd);
	return 0;
}

int ra_run_id_new(char id[RA_RUN_ID_LEN + 1], char *err, size_t errlen)
{
	uint8_t b[RA_RUN_ID_LEN / 2];
	int rc = random_bytes(b, sizeof b);
	if (rc) {
		snprintf(err, errlen, "no random bytes for the run id: %s", strerror(-rc));
		id[0] = 0;
		return rc;
	}
	for (size_t i = 0; i < sizeof b; i++)
		snprintf(id + 2 * i, 3, "%02x", b[i]);
	return 0;
}

int ra_run_set_begin(const char *dir, char *err, size_t errlen)
{
	char path[4096];
	for (size_t i = 0; i < sizeof set_files / sizeof set_files[0]; i++) {
		if ((size_t)snprintf(path, sizeof path, "%s/%s", dir, set_files[i]) >= sizeof path) {
			snprintf(err, errlen, "%.300s/%s: path too long", dir, set_files[i]);
			return -ENAMETOOLONG;
		}
		if (unlink(path) && errno != ENOENT) {
			int e = errno;
			snprintf(err, errlen, "%.300s: cannot remove the previous run's file: %s", path, strerror(e));
			return -e;
		}
	}
	/* the removals durable before any new file is: after a power cut the
	 * directory never has a new file beside an old report.json */
	int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (dfd < 0 || fsync(dfd)) {
		int e = errno;
		if (dfd >= 0)
			close(dfd);
		snprintf(err, errlen, "%.300s: fsync directory: %s", dir, strerror(e));
		return -e;
	}
	close(dfd);
	return 0;
}
