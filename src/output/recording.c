/* SPDX-License-Identifier: Apache-2.0 */
/* A routine's recording: see recording.h. */
#include "output/recording.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "radalign/candump.h"

/* The radar's lines are short (at most ~170 bytes, CAN FD); the LiDAR's
 * buffer holds about 0.4 s of a VLP-16, so a write() comes a few times a
 * second at most. */
#define CAN_BUF (64 * 1024)
#define LIDAR_BUF (512 * 1024)
#define LINE_MAX_LEN 256

int ra_recording_init(struct ra_recording *r)
{
	memset(r, 0, sizeof *r);
	r->dir_fd = r->can_fd = r->lidar_fd = -1;
	r->can_buf = malloc(CAN_BUF);
	r->lidar_buf = malloc(LIDAR_BUF);
	if (!r->can_buf || !r->lidar_buf) {
		ra_recording_free(r);
		return -ENOMEM;
	}
	r->can_cap = CAN_BUF, r->lidar_cap = LIDAR_BUF;
	return 0;
}

static void close_fd(int *fd)
{
	if (*fd >= 0)
		close(*fd);
	*fd = -1;
}

void ra_recording_abort(struct ra_recording *r)
{
	close_fd(&r->can_fd);
	close_fd(&r->lidar_fd);
	close_fd(&r->dir_fd);
	r->can_used = r->lidar_used = 0;
	r->open = false;
}

void ra_recording_free(struct ra_recording *r)
{
	ra_recording_abort(r);
	free(r->can_buf);
	free(r->lidar_buf);
	r->can_buf = r->lidar_buf = NULL;
}

static int failed(struct ra_recording *r, const char *step, const char *name, int e, char *err, size_t errlen)
{
	snprintf(err, errlen, "%s/%s: %s: %s", r->path, name, step, strerror(e));
	return -e;
}

/* base/routine-<UTC time>, or -2, -3 ... when a routine of the same second
 * has one: made here, so nothing in it was there before. */
static int make_dir(struct ra_recording *r, const char *base, time_t started, char *err, size_t errlen)
{
	struct tm tm;
	char stamp[32];
	gmtime_r(&started, &tm);
	strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tm);
	for (int k = 1; k < 100; k++) {
		int n = k == 1 ? snprintf(r->path, sizeof r->path, "%s/routine-%s", base, stamp)
			       : snprintf(r->path, sizeof r->path, "%s/routine-%s-%d", base, stamp, k);
		if (n < 0 || (size_t)n >= sizeof r->path) {
			snprintf(err, errlen, "%s: the recording directory's path is too long", base);
			return -ENAMETOOLONG;
		}
		if (!mkdir(r->path, 0750))
			break;
		if (errno != EEXIST || k == 99) {
			int e = errno;
			snprintf(err, errlen, "%s: mkdir: %s", r->path, strerror(e));
			return -e;
		}
	}
	r->dir_fd = open(r->path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
	if (r->dir_fd < 0) {
		int e = errno;
		snprintf(err, errlen, "%s: open: %s", r->path, strerror(e));
		return -e;
	}
	return 0;
}

static int create(struct ra_recording *r, const char *name, int *fd, char *err, size_t errlen)
{
	*fd = openat(r->dir_fd, name, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0640);
	return *fd < 0 ? failed(r, "create", name, errno, err, errlen) : 0;
}

int ra_recording_begin(struct ra_recording *r, const char *base, time_t started, const char *iface, char *err,
		       size_t errlen)
{
	ra_recording_abort(r);
	r->frames = r->packets = 0;
	snprintf(r->iface, sizeof r->iface, "%s", iface && *iface ? iface : "can0");
	int rc = make_dir(r, base, started, err, errlen);
	if (!rc)
		rc = create(r, "radar.log", &r->can_fd, err, errlen);
	if (!rc)
		rc = create(r, "lidar.pcap", &r->lidar_fd, err, errlen);
	if (rc) {
		ra_recording_abort(r);
		return rc;
	}
	memset(&r->pw, 0, sizeof r->pw);
	r->pw.dst_ip = 0xFFFFFFFFu; /* the sensor broadcasts */
	ra_pcap_file_header(r->lidar_buf);
	r->lidar_used = RA_PCAP_FILE_HEADER_LEN;
	r->open = true;
	return 0;
}

static int write_all(int fd, const uint8_t *p, size_t n)
{
	while (n) {
		ssize_t k = write(fd, p, n);
		if (k < 0 && errno == EINTR)
			continue;
		if (k <= 0)
			return k < 0 ? -errno : -EIO;
		p += k, n -= (size_t)k;
	}
	return 0;
}

static int flush(struct ra_recording *r, int fd, uint8_t *buf, size_t *used, const char *name, char *err,
		 size_t errlen)
{
	int rc = write_all(fd, buf, *used);
	*used = 0;
	if (rc) {
		failed(r, "write", name, -rc, err, errlen);
		ra_recording_abort(r);
	}
	return rc;
}

int ra_recording_can(struct ra_recording *r, const struct ra_can_frame *f, char *err, size_t errlen)
{
	if (!r->open)
		return -EBADF;
	if (r->can_cap - r->can_used < LINE_MAX_LEN) {
		int rc = flush(r, r->can_fd, r->can_buf, &r->can_used, "radar.log", err, errlen);
		if (rc)
			return rc;
	}
	char *line = (char *)r->can_buf + r->can_used;
	int n = ra_candump_format(f, r->iface, line, LINE_MAX_LEN - 1);
	if (n < 0) {
		snprintf(err, errlen, "%s/radar.log: a frame does not fit a line", r->path);
		ra_recording_abort(r);
		return -ENOSPC;
	}
	line[n] = '\n';
	r->can_used += (size_t)n + 1;
	r->frames++;
	return 0;
}

int ra_recording_lidar(struct ra_recording *r, const struct ra_lidar_packet *p, char *err, size_t errlen)
{
	if (!r->open)
		return -EBADF;
	size_t need = RA_PCAP_UDP_HEADER_LEN + p->len;
	if (r->lidar_cap - r->lidar_used < need) {
		int rc = flush(r, r->lidar_fd, r->lidar_buf, &r->lidar_used, "lidar.pcap", err, errlen);
		if (rc)
			return rc;
	}
	r->pw.src_ip = p->src_addr;
	uint8_t *rec = r->lidar_buf + r->lidar_used;
	int rc = ra_pcap_udp_header(&r->pw, p->t_ns, p->src_port, p->dst_port, p->len, rec);
	if (rc)
		return rc; /* not a datagram: left out, the recording goes on */
	memcpy(rec + RA_PCAP_UDP_HEADER_LEN, p->data, p->len);
	r->lidar_used += need;
	r->packets++;
	return 0;
}

/* One file's end: the rest of its buffer, fsync, close. */
static int finish_file(struct ra_recording *r, int *fd, uint8_t *buf, size_t *used, const char *name, char *err,
		       size_t errlen)
{
	int rc = write_all(*fd, buf, *used);
	*used = 0;
	if (!rc && fsync(*fd))
		rc = -errno;
	if (close(*fd) && !rc)
		rc = -errno;
	*fd = -1;
	return rc ? failed(r, "write", name, -rc, err, errlen) : 0;
}

int ra_recording_end(struct ra_recording *r, const void *result, size_t len, char *err, size_t errlen)
{
	if (!r->open)
		return -EBADF;
	int rc = finish_file(r, &r->can_fd, r->can_buf, &r->can_used, "radar.log", err, errlen);
	int rc2 = finish_file(r, &r->lidar_fd, r->lidar_buf, &r->lidar_used, "lidar.pcap", err, errlen);
	rc = rc ? rc : rc2;
	if (!rc && result) {
		int fd;
		if (!(rc = create(r, "result.json", &fd, err, errlen))) {
			if ((rc = write_all(fd, result, len)) == 0 && fsync(fd))
				rc = -errno;
			close(fd);
			if (rc)
				failed(r, "write", "result.json", -rc, err, errlen);
		}
	}
	if (!rc && fsync(r->dir_fd))
		rc = failed(r, "fsync", ".", errno, err, errlen);
	ra_recording_abort(r);
	return rc;
}
