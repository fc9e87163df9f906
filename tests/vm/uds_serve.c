/* SPDX-License-Identifier: Apache-2.0 */
/* The UDS engine over the real ISO-TP driver, inside the VM (guest_uds.sh):
 * not the daemon, a scripted one. Two modes:
 *
 *   uds_serve --driver-test IFACE
 *     the driver on a real kernel against itself and a CAN_RAW observer:
 *     single and multi-frame messages, block size, back-to-back sends,
 *     29-bit ids, padding on the wire, oversize, functional reception;
 *     prints "N passed, N failed".
 *
 *   uds_serve IFACE [--req ID] [--resp ID] [--func ID] [--padding BYTE|off]
 *     serves UDS until SIGTERM with a scripted status: a routine that
 *     completes after four result polls with a canned result (FAIL, pitch
 *     +4.87 ± 0.27°, roll -0.84 ± 0.09°), self-test mode refused with 0x22,
 *     and a first DTC clear answered 0x78 and completed 4.5 s later (so the
 *     repeated 0x78 goes out too); later clears at once. Says "listening on
 *     IFACE" on stderr when ready and its counts when it ends. */
#include "harness.h"

#include "radalign/isotp.h"
#include "diag/daemon_state.h"
#include "diag/uds.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <math.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#define DEG (M_PI / 180.0)

static double mono(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* ---------------- the driver test ---------------- */

static int open_pair(const char *ifc, uint32_t a, uint32_t b, struct ra_uds_transport *x, struct ra_uds_transport *y,
		     const struct ra_isotp_opts *base)
{
	struct ra_isotp_opts o = *base;
	o.rx_id = a;
	o.tx_id = b;
	int rc = ra_isotp_open(x, ifc, &o);
	if (rc)
		return rc;
	o.rx_id = b;
	o.tx_id = a;
	rc = ra_isotp_open(y, ifc, &o);
	if (rc)
		x->ops->close(x);
	return rc;
}

/* Wait up to ms for a message on t. */
static int recv_wait(struct ra_uds_transport *t, uint8_t *buf, size_t cap, int ms)
{
	double end = mono() + ms / 1000.0;
	for (;;) {
		int n = t->ops->recv(t, buf, cap);
		if (n != -EAGAIN)
			return n;
		int left = (int)((end - mono()) * 1000);
		if (left <= 0)
			return -ETIMEDOUT;
		struct pollfd p = {.fd = t->fd, .events = POLLIN};
		poll(&p, 1, left);
	}
}

static int raw_open(const char *ifc, canid_t id)
{
	int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK, CAN_RAW);
	if (fd < 0)
		return -errno;
	struct can_filter f = {.can_id = id, .can_mask = CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_SFF_MASK};
	setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, &f, sizeof f);
	struct sockaddr_can a = {.can_family = AF_CAN, .can_ifindex = (int)if_nametoindex(ifc)};
	if (bind(fd, (struct sockaddr *)&a, sizeof a)) {
		close(fd);
		return -errno;
	}
	return fd;
}

static int raw_read(int fd, struct can_frame *f, int ms)
{
	struct pollfd p = {.fd = fd, .events = POLLIN};
	if (poll(&p, 1, ms) <= 0)
		return -ETIMEDOUT;
	return read(fd, f, sizeof *f) == (ssize_t)sizeof *f ? 0 : -EIO;
}

/* ISO 15765-2: functional requests are single frames. A First Frame on the
 * functional id (7DF#10 0B 22 ...) gets no Flow Control from the functional
 * socket: nothing on 0x7B8 within 200 ms, and nothing received. */
static void functional_first_frame(const char *ifc, struct ra_uds_transport *func)
{
	int tx = raw_open(ifc, 0x7DF), obs = raw_open(ifc, 0x7B8);
	CHECK(tx >= 0 && obs >= 0, "raw sockets: %d %d", tx, obs);
	if (tx < 0 || obs < 0)
		goto out;
	struct can_frame ff = {.can_id = 0x7DF, .can_dlc = 8, .data = {0x10, 0x0B, 0x22, 0xF1, 0x86, 0xA1, 0x00, 0xA1}};
	CHECK(write(tx, &ff, sizeof ff) == (ssize_t)sizeof ff, "First Frame on 0x7DF sent");
	struct can_frame f;
	int rc = raw_read(obs, &f, 200);
	CHECK(rc == -ETIMEDOUT, "no Flow Control on 0x7B8 after a functional First Frame (got %03X#%02X%02X%02X)",
	      rc ? 0 : f.can_id, rc ? 0 : f.data[0], rc ? 0 : f.data[1], rc ? 0 : f.data[2]);
	uint8_t buf[64];
	CHECK(func->ops->recv(func, buf, sizeof buf) == -EAGAIN, "nothing received from the First Frame alone");
	/* the tester sends the rest anyway: the whole message is dropped */
	struct can_frame cf = {.can_id = 0x7DF, .can_dlc = 8, .data = {0x21, 0x02, 0xA1, 0x01, 0xCC, 0xCC, 0xCC, 0xCC}};
	CHECK(write(tx, &cf, sizeof cf) == (ssize_t)sizeof cf, "Consecutive Frame sent");
	usleep(50000);
	CHECK(func->ops->recv(func, buf, sizeof buf) != 11, "a multi-frame functional message is not delivered");
	CHECK(func->ops->recv(func, buf, sizeof buf) == -EAGAIN, "and nothing after it");
out:
	if (tx >= 0)
		close(tx);
	if (obs >= 0)
		close(obs);
}

/* One single frame of n bytes from a socket with the given padding, as the
 * bus sees it. */
static void check_padding(const char *ifc, int padding, size_t n)
{
	struct ra_isotp_opts o;
	ra_isotp_opts_default(&o);
	o.padding = padding;
	struct ra_uds_transport x, y;
	int fd = raw_open(ifc, 0x7E8);
	CHECK(fd >= 0, "raw socket: %d", fd);
	CHECK(open_pair(ifc, 0x7E0, 0x7E8, &x, &y, &o) == 0, "pair for padding");
	uint8_t msg[8] = {0x62, 0xF1, 0x86, 0x03, 0x11};
	CHECK(x.ops->send(&x, msg, n) == 0, "send %zu", n);
	struct can_frame f;
	CHECK(fd >= 0 && raw_read(fd, &f, 1000) == 0, "frame on the bus");
	if (padding == RA_ISOTP_NO_PADDING) {
		CHECK(f.can_dlc == n + 1, "no padding: DLC %u for %zu bytes", f.can_dlc, n);
	} else {
		int all = f.can_dlc == 8 && f.data[0] == n;
		for (size_t i = n + 1; i < 8; i++)
			all &= f.data[i] == padding;
		CHECK(all, "padding 0x%02X: DLC %u, %02X %02X %02X %02X %02X %02X %02X %02X", padding, f.can_dlc, f.data[0],
		      f.data[1], f.data[2], f.data[3], f.data[4], f.data[5], f.data[6], f.data[7]);
	}
	uint8_t buf[16];
	CHECK(recv_wait(&y, buf, sizeof buf, 1000) == (int)n && !memcmp(buf, msg, n), "padded message received whole");
	x.ops->close(&x);
	y.ops->close(&y);
	if (fd >= 0)
		close(fd);
}

static int driver_test(const char *ifc)
{
	static uint8_t big[4095], buf[4200];
	for (size_t i = 0; i < sizeof big; i++)
		big[i] = (uint8_t)(i * 7 + 3);
	struct ra_isotp_opts o;
	ra_isotp_opts_default(&o);
	struct ra_uds_transport srv, cli, func, fcli;

	CHECK(ra_isotp_open(&srv, "nosuchcan9", &(struct ra_isotp_opts){.rx_id = 1, .tx_id = 2}) == -ENODEV,
	      "missing interface: -ENODEV");
	CHECK(open_pair(ifc, 0x7B0, 0x7B8, &srv, &cli, &o) == 0, "physical pair");
	CHECK(srv.ops->recv(&srv, buf, sizeof buf) == -EAGAIN, "nothing yet: -EAGAIN");

	/* single frame, and the fd says when it is there */
	uint8_t sf[] = {0x22, 0xF1, 0x95};
	CHECK(cli.ops->send(&cli, sf, sizeof sf) == 0, "send a single frame");
	struct pollfd p = {.fd = srv.fd, .events = POLLIN};
	CHECK(poll(&p, 1, 1000) == 1 && (p.revents & POLLIN), "POLLIN on the fd");
	CHECK(srv.ops->recv(&srv, buf, sizeof buf) == 3 && !memcmp(buf, sf, 3), "single frame received");

	/* the largest message, with the receiver asking for blocks of 8 and STmin 1 ms */
	struct ra_isotp_opts ob = o;
	ob.block_size = 8;
	ob.stmin = 0x01;
	struct ra_uds_transport cli8;
	ob.rx_id = 0x7B8;
	ob.tx_id = 0x7B0;
	cli.ops->close(&cli);
	CHECK(ra_isotp_open(&cli8, ifc, &ob) == 0, "receiver with BS 8, STmin 1 ms");
	double t0 = mono();
	CHECK(srv.ops->send(&srv, big, sizeof big) == 0, "send 4095 bytes");
	int n = recv_wait(&cli8, buf, sizeof buf, 5000);
	double dt = mono() - t0;
	CHECK(n == 4095 && !memcmp(buf, big, 4095), "4095 bytes received whole (%d)", n);
	/* 585 consecutive frames at >= 1 ms each */
	CHECK(dt > 0.5, "STmin respected: %.3f s for 585 frames", dt);

	/* back to back: the second message waits for the first (tx_wait_ms) or
	 * gets -EAGAIN */
	CHECK(srv.ops->send(&srv, big, 2000) == 0, "first of two");
	int rc = srv.ops->send(&srv, sf, sizeof sf);
	CHECK(rc == -EAGAIN, "second at once without waiting: %d", rc);
	srv.tx_wait_ms = 5000;
	rc = srv.ops->send(&srv, sf, sizeof sf);
	CHECK(rc == 0, "second after waiting: %d", rc);
	CHECK(recv_wait(&cli8, buf, sizeof buf, 5000) == 2000 && !memcmp(buf, big, 2000), "first arrives");
	CHECK(recv_wait(&cli8, buf, sizeof buf, 5000) == 3 && !memcmp(buf, sf, 3), "then the second");
	srv.tx_wait_ms = 0;

	/* a message larger than the buffer is reported, not cut */
	CHECK(srv.ops->send(&srv, big, 100) == 0, "send 100");
	CHECK(recv_wait(&cli8, buf, 50, 2000) == -EMSGSIZE, "100 bytes into 50: -EMSGSIZE");
	CHECK(srv.ops->send(&srv, sf, 3) == 0 && recv_wait(&cli8, buf, sizeof buf, 2000) == 3, "usable after");
	CHECK(cli8.stats.rx_msgs == 4 && cli8.stats.rx_errors == 1, "rx stats %llu %llu",
	      (unsigned long long)cli8.stats.rx_msgs, (unsigned long long)cli8.stats.rx_errors);

	/* functional: rx 0x7DF, the tester sends single frames there */
	struct ra_isotp_opts of = o;
	of.rx_id = 0x7DF;
	of.tx_id = 0x7B8;
	of.functional = true;
	CHECK(ra_isotp_open(&func, ifc, &of) == 0, "functional socket");
	of.functional = false;
	of.rx_id = 0x7B8;
	of.tx_id = 0x7DF;
	CHECK(ra_isotp_open(&fcli, ifc, &of) == 0, "functional tester socket");
	uint8_t tp[] = {0x3E, 0x80};
	CHECK(fcli.ops->send(&fcli, tp, 2) == 0, "functional send");
	CHECK(recv_wait(&func, buf, sizeof buf, 1000) == 2 && buf[0] == 0x3E, "functional request received");
	CHECK(srv.ops->recv(&srv, buf, sizeof buf) == -EAGAIN, "not on the physical socket");
	functional_first_frame(ifc, &func);

	/* a peer that never sends flow control: the kernel gives up (N_Bs) and
	 * says so on the socket */
	struct ra_uds_transport lone;
	struct ra_isotp_opts ol = o;
	ol.rx_id = 0x6F0;
	ol.tx_id = 0x6F8;
	CHECK(ra_isotp_open(&lone, ifc, &ol) == 0, "socket without a peer");
	CHECK(lone.ops->send(&lone, big, 100) == 0, "multi-frame to nobody");
	p = (struct pollfd){.fd = lone.fd, .events = POLLIN};
	poll(&p, 1, 3000);
	rc = lone.ops->recv(&lone, buf, sizeof buf);
	int rc2 = lone.ops->send(&lone, sf, 3);
	fprintf(stderr, "no flow control: poll revents %#x, recv %d, send after %d\n", p.revents, rc, rc2);
	CHECK(rc == -ECOMM || rc2 == -ECOMM, "flow-control timeout reported (recv %d, send %d)", rc, rc2);
	lone.ops->close(&lone);

	/* 29-bit ids */
	struct ra_uds_transport e1, e2;
	CHECK(open_pair(ifc, 0x18DA10F1 | RA_ISOTP_EFF, 0x18DAF110 | RA_ISOTP_EFF, &e1, &e2, &o) == 0, "29-bit pair");
	int rawfd = raw_open(ifc, 0x18DAF110 | CAN_EFF_FLAG);
	CHECK(e1.ops->send(&e1, big, 200) == 0, "29-bit send");
	CHECK(recv_wait(&e2, buf, sizeof buf, 2000) == 200 && !memcmp(buf, big, 200), "29-bit message");
	struct can_frame f;
	CHECK(rawfd >= 0 && raw_read(rawfd, &f, 1000) == 0 && (f.can_id & CAN_EFF_FLAG) &&
		      (f.can_id & CAN_EFF_MASK) == 0x18DAF110,
	      "extended id on the bus: %#x", f.can_id);
	if (rawfd >= 0)
		close(rawfd);

	/* padding on the wire */
	check_padding(ifc, 0xCC, 3);
	check_padding(ifc, 0x55, 4);
	check_padding(ifc, RA_ISOTP_NO_PADDING, 3);

	srv.ops->close(&srv);
	cli8.ops->close(&cli8);
	func.ops->close(&func);
	fcli.ops->close(&fcli);
	e1.ops->close(&e1);
	e2.ops->close(&e2);
	return t_finish();
}

/* ---------------- the scripted server ---------------- */

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
	(void)sig;
	stop = 1;
}

struct script {
	struct ra_uds_status st;
	int clears;
	bool clear_due;
	double clear_at;
	uint32_t clear_group;
};

static void canned_result(struct ra_uds_status *st)
{
	st->routine_state = RA_ROUTINE_COMPLETED;
	st->daemon_state = RA_STATE_DONE;
	st->progress_pct = 100;
	st->detail = RA_DETAIL_NONE;
	st->have_result = true;
	st->verdict = RA_VERDICT_FAIL;
	st->pitch_deg = 4.87;
	st->roll_deg = -0.84;
	st->pitch_sigma_deg = 0.27;
	st->roll_sigma_deg = 0.09;
	static const double calib[6] = {0.1234, -0.4321, 0.25, 1.5 * DEG, -0.25 * DEG, 90 * DEG};
	memcpy(st->calib, calib, sizeof calib);
	st->n_poses = 34;
	st->n_ground = 120;
	st->result_time = 1700000000;
	ra_dtc_report(&st->dtc_status[RA_DTC_MISALIGNED], true);
	ra_dtc_report(&st->dtc_status[RA_DTC_NOT_CALIBRATED], false);
	ra_dtc_report(&st->dtc_status[RA_DTC_TARGET_NOT_SEEN], false);
}

static int sc_start(void *ctx, uint8_t mode)
{
	struct script *s = ctx;
	if (mode == RA_ROUTINE_SELFTEST)
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT; /* the self-test is the boot's */
	s->st.routine_state = RA_ROUTINE_RUNNING;
	s->st.routine_mode = mode;
	s->st.daemon_state = RA_STATE_COLLECTING;
	s->st.progress_pct = 0;
	s->st.detail = RA_DETAIL_NONE;
	return 0;
}

static int sc_stop(void *ctx)
{
	struct script *s = ctx;
	s->st.routine_state = RA_ROUTINE_ABORTED;
	s->st.daemon_state = RA_STATE_IDLE;
	s->st.detail = RA_DETAIL_STOPPED;
	return 0;
}

static int sc_clear(void *ctx, uint32_t group)
{
	struct script *s = ctx;
	if (s->clears++)
		return 0; /* the engine clears its copy, which is ours */
	s->clear_due = true;
	s->clear_at = mono() + 4.5;
	s->clear_group = group;
	return RA_UDS_PENDING;
}

/* What the daemon would refresh before a request: here, a result poll
 * moves the routine on by a quarter. */
static void refresh(struct script *s, const uint8_t *req, int n)
{
	if (n == 4 && req[0] == 0x31 && (req[1] & 0x7F) == 0x03 && s->st.routine_state == RA_ROUTINE_RUNNING) {
		s->st.progress_pct += 25;
		s->st.daemon_state = s->st.progress_pct < 50 ? RA_STATE_COLLECTING : RA_STATE_DRIVING;
		if (s->st.progress_pct >= 100)
			canned_result(&s->st);
	}
}

static unsigned long n_req, n_resp, n_err;

static void respond(struct ra_uds_transport *t, const uint8_t *resp, size_t n)
{
	if (!n)
		return;
	int rc = t->ops->send(t, resp, n);
	if (rc) {
		n_err++;
		fprintf(stderr, "uds_serve: send %02X: %s\n", resp[0], strerror(-rc));
	} else {
		n_resp++;
	}
}

static uint32_t parse_id(const char *s)
{
	char *end;
	unsigned long v = strtoul(s, &end, 0);
	if (*end || v > 0x1FFFFFFF) {
		fprintf(stderr, "uds_serve: bad id '%s'\n", s);
		exit(2);
	}
	return v > 0x7FF ? (uint32_t)v | RA_ISOTP_EFF : (uint32_t)v;
}

static int serve(const char *ifc, uint32_t req_id, uint32_t resp_id, uint32_t func_id, int padding)
{
	struct sigaction sa = {.sa_handler = on_signal};
	sigaction(SIGTERM, &sa, NULL);
	sigaction(SIGINT, &sa, NULL);

	struct ra_isotp_opts o;
	ra_isotp_opts_default(&o);
	o.padding = padding;
	o.tx_wait_ms = 200;
	struct ra_uds_transport phys, func;
	o.rx_id = req_id;
	o.tx_id = resp_id;
	int rc = ra_isotp_open(&phys, ifc, &o);
	o.rx_id = func_id;
	o.functional = true;
	if (!rc && (rc = ra_isotp_open(&func, ifc, &o)))
		phys.ops->close(&phys);
	if (rc) {
		fprintf(stderr, "uds_serve: ISO-TP on %s: %s\n", ifc, strerror(-rc));
		return 1;
	}

	static struct script sc;
	for (int i = 0; i < RA_DTC_COUNT; i++)
		ra_dtc_clear(&sc.st.dtc_status[i]);
	/* before the routine: the sensors are fine, there is no calibration yet */
	ra_dtc_report(&sc.st.dtc_status[RA_DTC_RADAR_MISSING], false);
	ra_dtc_report(&sc.st.dtc_status[RA_DTC_LIDAR_MISSING], false);
	ra_dtc_report(&sc.st.dtc_status[RA_DTC_NOT_CALIBRATED], true);
	sc.st.radar_ok = sc.st.lidar_ok = true;
	for (int i = 0; i < 6; i++)
		sc.st.calib[i] = NAN;
	struct ra_uds_ops ops = {.routine_start = sc_start, .routine_stop = sc_stop, .clear_dtcs = sc_clear, .ctx = &sc};
	static struct ra_uds_server srv;
	ra_uds_init(&srv, &ops, &sc.st, 5.0, "radalign-uds_serve 1.0");
	fprintf(stderr, "uds_serve: listening on %s\n", ifc);

	static uint8_t req[RA_UDS_MAX_MSG], resp[RA_UDS_MAX_MSG];
	while (!stop) {
		double now = mono();
		/* wake for the engine's deadlines and the scripted completion */
		double due = ra_uds_next_deadline(&srv);
		if (sc.clear_due && (due < 0 || sc.clear_at < due))
			due = sc.clear_at;
		int ms = 200;
		if (due >= 0 && (due - now) * 1000 < ms)
			ms = due <= now ? 0 : (int)((due - now) * 1000) + 1;
		struct pollfd p[2] = {{.fd = phys.fd, .events = POLLIN}, {.fd = func.fd, .events = POLLIN}};
		poll(p, 2, ms);
		now = mono();
		for (int k = 0; k < 2; k++) {
			struct ra_uds_transport *t = k ? &func : &phys;
			for (;;) {
				int n = t->ops->recv(t, req, sizeof req);
				if (n == -EAGAIN)
					break;
				if (n < 0) {
					n_err++;
					fprintf(stderr, "uds_serve: recv: %s\n", strerror(-n));
					break;
				}
				n_req++;
				refresh(&sc, req, n);
				respond(&phys, resp, ra_uds_handle(&srv, req, (size_t)n, k == 1, now, resp, sizeof resp));
			}
		}
		if (sc.clear_due && now >= sc.clear_at) {
			sc.clear_due = false;
			respond(&phys, resp, ra_uds_complete(&srv, 0, now, resp, sizeof resp));
		}
		respond(&phys, resp, ra_uds_poll(&srv, now, resp, sizeof resp));
	}
	fprintf(stderr, "uds_serve: %lu requests, %lu responses, %lu errors\n", n_req, n_resp, n_err);
	phys.ops->close(&phys);
	func.ops->close(&func);
	return 0;
}

int main(int argc, char **argv)
{
	if (argc == 3 && !strcmp(argv[1], "--driver-test"))
		return driver_test(argv[2]);
	if (argc < 2 || argv[1][0] == '-') {
		fprintf(stderr, "usage: uds_serve --driver-test IFACE | uds_serve IFACE [--req ID] [--resp ID] [--func ID] "
				"[--padding BYTE|off]\n");
		return 2;
	}
	uint32_t req = 0x7B0, resp = 0x7B8, func = 0x7DF;
	int padding = 0xCC;
	for (int i = 2; i + 1 < argc; i += 2) {
		if (!strcmp(argv[i], "--req"))
			req = parse_id(argv[i + 1]);
		else if (!strcmp(argv[i], "--resp"))
			resp = parse_id(argv[i + 1]);
		else if (!strcmp(argv[i], "--func"))
			func = parse_id(argv[i + 1]);
		else if (!strcmp(argv[i], "--padding"))
			padding = !strcmp(argv[i + 1], "off") ? RA_ISOTP_NO_PADDING : (int)strtol(argv[i + 1], NULL, 0);
		else {
			fprintf(stderr, "uds_serve: unknown option %s\n", argv[i]);
			return 2;
		}
	}
	return serve(argv[1], req, resp, func, padding);
}
