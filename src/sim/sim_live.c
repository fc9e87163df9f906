/* SPDX-License-Identifier: Apache-2.0 */
/* radalign simulate --live: a generated session streamed in real time, the
 * radar's frames to a CAN interface and the LiDAR's datagrams to a UDP
 * destination, paced by the same replay sources the core reads files with. */
#include "radalign/can_drivers.h"
#include "radalign/lidar_source.h"
#include "sim/sim.h"

#include <arpa/inet.h>
#include <errno.h>
#include <linux/can.h>
#include <net/if.h>
#include <netdb.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

static int can_socket(const char *ifname, char *err, size_t len)
{
	int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
	if (fd < 0) {
		snprintf(err, len, "--can %s: no CAN in this kernel (%s)", ifname, strerror(errno));
		return -1;
	}
	struct sockaddr_can a = {.can_family = AF_CAN, .can_ifindex = (int)if_nametoindex(ifname)};
	if (!a.can_ifindex || bind(fd, (struct sockaddr *)&a, sizeof a)) {
		snprintf(err, len, "--can %s: no such CAN interface", ifname);
		close(fd);
		return -1;
	}
	return fd;
}

static int udp_socket(const char *dest, char *err, size_t len)
{
	char host[256];
	const char *colon = strrchr(dest, ':');
	if (!colon || colon == dest || (size_t)(colon - dest) >= sizeof host || !colon[1]) {
		snprintf(err, len, "--udp %s: expected HOST:PORT", dest);
		return -1;
	}
	memcpy(host, dest, (size_t)(colon - dest));
	host[colon - dest] = 0;
	struct addrinfo hints = {.ai_family = AF_INET, .ai_socktype = SOCK_DGRAM}, *res;
	if (getaddrinfo(host, colon + 1, &hints, &res)) {
		snprintf(err, len, "--udp %s: cannot resolve", dest);
		return -1;
	}
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0), one = 1;
	setsockopt(fd, SOL_SOCKET, SO_BROADCAST, &one, sizeof one);
	if (fd < 0 || connect(fd, res->ai_addr, res->ai_addrlen)) {
		snprintf(err, len, "--udp %s: %s", dest, strerror(errno));
		if (fd >= 0)
			close(fd);
		freeaddrinfo(res);
		return -1;
	}
	freeaddrinfo(res);
	return fd;
}

/* The two streams: the recorded sources and the sockets they go to. */
struct live {
	struct ra_can_source cs;
	struct ra_lidar_source ls;
	bool have_can, have_lidar;
	int cfd, ufd;
};

/* Opens DIR/radar.log toward can_if and DIR/lidar.pcap toward udp_dest
 * (each when given), played at speed in real time. */
static int live_open(struct live *lv, const char *dir, const char *can_if, const char *udp_dest, double speed,
		     char *err, size_t len)
{
	char path[4096];
	int rc;
	if (can_if) {
		if ((lv->cfd = can_socket(can_if, err, len)) < 0)
			return -ENODEV;
		struct ra_candump_opts o = {.realtime = true, .speed = speed};
		snprintf(path, sizeof path, "%s/radar.log", dir);
		if ((rc = ra_candump_open(&lv->cs, path, &o))) {
			snprintf(err, len, "%s: %s", path, strerror(-rc));
			return rc;
		}
		lv->have_can = true;
	}
	if (udp_dest) {
		if ((lv->ufd = udp_socket(udp_dest, err, len)) < 0)
			return -EINVAL;
		struct ra_pcap_opts o = {.realtime = true, .speed = speed};
		snprintf(path, sizeof path, "%s/lidar.pcap", dir);
		char e2[256];
		if ((rc = ra_pcap_open(&lv->ls, path, &o, e2, sizeof e2))) {
			snprintf(err, len, "%s: %s", path, e2);
			return rc;
		}
		lv->have_lidar = true;
	}
	return 0;
}

/* The CAN side: 1 when a frame went out (read again), else 0 with *due the
 * next frame's time (or the stream closed at its end). */
static int live_can(struct live *lv, int64_t *due, unsigned long *sent)
{
	struct ra_can_frame f;
	int r = lv->cs.ops->read(&lv->cs, &f);
	if (r == 0) {
		struct can_frame cf = {.can_id = f.id & RA_CAN_ID_MASK, .can_dlc = f.len};
		if (f.id & RA_CAN_EFF)
			cf.can_id |= CAN_EFF_FLAG;
		memcpy(cf.data, f.data, f.len > 8 ? 8 : f.len);
		if (write(lv->cfd, &cf, sizeof cf) == (ssize_t)sizeof cf)
			++*sent;
		return 1;
	}
	if (r == -ENODATA) {
		lv->cs.ops->close(&lv->cs);
		lv->have_can = false;
	} else {
		*due = lv->cs.ops->next_due_ns(&lv->cs);
	}
	return 0;
}

/* The LiDAR side, as live_can; *due becomes the earlier of the two. */
static int live_lidar(struct live *lv, int64_t *due, unsigned long *sent)
{
	struct ra_lidar_packet p;
	int r = lv->ls.ops->read(&lv->ls, &p);
	if (r == 0) {
		if (send(lv->ufd, p.data, p.len, 0) == (ssize_t)p.len)
			++*sent;
		return 1;
	}
	if (r == -EAGAIN) {
		int64_t d = lv->ls.ops->next_due_ns(&lv->ls);
		if (d > 0 && (*due < 0 || d < *due))
			*due = d;
	} else {
		lv->ls.ops->close(&lv->ls);
		lv->have_lidar = false;
	}
	return 0;
}

int ra_sim_live(const char *dir, const char *can_if, const char *udp_dest, double speed, volatile sig_atomic_t *stop,
		unsigned long *sent_frames, unsigned long *sent_packets, char *err, size_t len)
{
	struct live lv = {.cfd = -1, .ufd = -1};
	*sent_frames = *sent_packets = 0;
	int rc = live_open(&lv, dir, can_if, udp_dest, speed, err, len);
	while (!rc && !*stop && (lv.have_can || lv.have_lidar)) {
		int64_t due = -1;
		if (lv.have_can && live_can(&lv, &due, sent_frames))
			continue;
		if (lv.have_lidar && live_lidar(&lv, &due, sent_packets))
			continue;
		if (due > 0) {
			struct timespec ts = {due / 1000000000, due % 1000000000};
			clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
		}
	}
	if (lv.have_can)
		lv.cs.ops->close(&lv.cs);
	if (lv.have_lidar)
		lv.ls.ops->close(&lv.ls);
	if (lv.cfd >= 0)
		close(lv.cfd);
	if (lv.ufd >= 0)
		close(lv.ufd);
	return rc;
}
