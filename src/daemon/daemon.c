/* SPDX-License-Identifier: Apache-2.0 */
/* radalignd's event loop: see daemon.h. Everything is opened at start;
 * the loop itself allocates nothing. Only this layer logs. */
#include "daemon/daemon.h"
#include "core/feed.h"
#include "radalign/can_drivers.h"
#include "radalign/isotp.h"
#include "daemon/lidar_watch.h"
#include "daemon/routine.h"
#include "daemon/sd_notify.h"
#include "daemon/worker.h"
#include "util/clock.h"
#include "diag/status_frame.h"
#include "radalign/status_gpio.h"
#include "diag/status_led.h"
#include "output/atomic_file.h"
#include "radalign/version.h"
#include "daemon/reports.h"
#include "util/file.h"

#include <arpa/inet.h>
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <math.h>
#include <net/if.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/epoll.h>
#include <sys/file.h>
#include <stddef.h>
#include <sys/ioctl.h>
#include <sys/random.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

enum { EV_SIGNAL, EV_TIMER, EV_CAN, EV_LIDAR, EV_UDS_PHYS, EV_UDS_FUNC, EV_WORKER };

/* The ring's depth: over a second of a VLP-16 (754 packets/s) and the
 * radar, so a slow revolution on the worker loses nothing live. */
#define RING_ITEMS 2048
/* How long a UDS request waits for the worker before it is answered 0x78
 * (and finally once the worker has answered): well within P2 (50 ms). */
#define UDS_WAIT_S 0.02

/* Threads: this struct is the event loop's, but for rt, which the core
 * worker owns from ra_worker_start to ra_worker_stop (daemon/worker.h:
 * the loop reads it through v, the worker's published view). */
struct daemon {
	struct ra_daemon_opts o;
	char config_path[1024], state_dir[256];
	struct ra_config cfg;
	struct ra_routine rt;
	struct ra_can_source can;
	struct ra_lidar_source lidar;
	bool can_open, lidar_open;
	struct ra_feed feed;       /* the sources merged by time (live: what each holds now) */
	struct ra_worker w;
	struct ra_view v;          /* the worker's view, refreshed per wake-up */
	unsigned long msg_seen;    /* v.msg_seq logged so far */
	unsigned long msg_dropped; /* v.msg_dropped logged so far */
	bool uds_wait;             /* a UDS request waits on the worker's answer */
	bool end_pushed;           /* replay: the end of data is in the ring */
	/* a repeated replay (o.replay_repeat): the pass, the shift of its
	 * stamps past the previous pass's last, the first pass's first stamp */
	unsigned pass;
	bool pass_pushed, have_first;
	int64_t shift_ns, first_ns, last_ns;
	struct ra_lidar_packet shifted; /* a packet restamped on its way to the ring */
	bool inputs_taken;         /* replay: the sources' counters are in rt.core.inputs */
	int status_fd;
	bool status_on;            /* the status frame is sent (status_fd -1: lost, reopening) */
	uint64_t can_reopens;      /* the radar socket's reopens when its fd was registered */
	double next_revive;        /* the next try at the sockets a vanished interface took */
	struct ra_uds_transport phys, func;
	bool uds_open;
	struct ra_uds_server uds;
	struct ra_uds_status ust;
	/* SecurityAccess's secret (daemon.uds.security_key_file, read at start) */
	uint8_t key[RA_UDS_SECRET_MAX];
	size_t key_len;
	struct ra_gpio_line gpio;
	const struct ra_gpio_ops *gpio_ops;
	struct ra_notify notify;
	int ep, tfd, sfd;
	int lock_fd;               /* STATE_DIR/radalignd.lock, flock'ed for the process's life */
	uint8_t counter;
	double next_watchdog, data_tick;
	char status[600];          /* the last STATUS= sent: the routine's line, the LiDAR's refusals */
	struct ra_lidar_watch lw;
	bool stop;
	unsigned long status_sent, status_errors, uds_requests;
};

static bool journal;

static void logf_(int prio, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void logf_(int prio, const char *fmt, ...)
{
	char buf[1024];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(buf, sizeof buf, fmt, ap);
	va_end(ap);
	if (journal)
		fprintf(stderr, "<%d>%s\n", prio, buf);
	else
		fprintf(stderr, "radalignd: %s\n", buf);
}
#define LOG_ERR 3
#define LOG_WARN 4
#define LOG_NOTICE 5
#define LOG_INFO 6

static double mono(void) { return ra_mono_s(); }

static int watch(struct daemon *d, int fd, int tag)
{
	struct epoll_event e = {.events = EPOLLIN, .data.u32 = (uint32_t)tag};
	return fd < 0 ? 0 : epoll_ctl(d->ep, EPOLL_CTL_ADD, fd, &e) ? -errno : 0;
}

static int load_config(const char *path, struct ra_config *cfg, char *err, size_t errlen)
{
	return ra_daemon_check_config(path, cfg, err, errlen);
}

/* The yaw frame goes on daemon.status_frame.id + 1 (diag/status_frame.h):
 * that id must exist in the status frame's format and be no UDS id. */
static int check_yaw_frame_id(const char *path, const struct ra_daemon_config *c, char *err, size_t errlen)
{
	uint32_t y, sid = c->status_id & RA_CAN_ID_MASK;
	if (ra_yaw_frame_id(c->status_id, &y)) {
		snprintf(err, errlen, "%.300s: daemon.status_frame.id: 0x%X is the last %s id: the yaw frame needs the next (id + 1)",
			 path, (unsigned)sid, (c->status_id & RA_CAN_EFF) ? "29-bit" : "11-bit");
		return -EINVAL;
	}
	if (y == c->uds_req || y == c->uds_resp || y == c->uds_func) {
		snprintf(err, errlen, "%.300s: daemon.status_frame.id: 0x%X: the yaw frame's id 0x%X (id + 1) is also a UDS id",
			 path, (unsigned)sid, (unsigned)(y & RA_CAN_ID_MASK));
		return -EINVAL;
	}
	return 0;
}

/* Start-up, SIGHUP and --check-config all come here, so --check-config
 * passes exactly what start-up accepts: the file, the radar layout it
 * names, and the decoder for that layout and sensor id (the routine's core
 * builds the same one). Nothing is opened. */
int ra_daemon_check_config(const char *path, struct ra_config *cfg, char *err, size_t errlen)
{
	ra_config_default(cfg);
	int rc = ra_config_read_file(path, cfg, err, errlen);
	if (rc)
		return rc;
	struct ra_radar_layout *lay = malloc(sizeof *lay);
	struct ra_radar_decoder *dec = malloc(sizeof *dec);
	char e[400];
	if (!lay || !dec)
		rc = -ENOMEM, snprintf(e, sizeof e, "out of memory");
	else if (!(rc = ra_layout_load(cfg->radar_layout, lay, e, sizeof e)))
		rc = ra_radar_decoder_init(dec, lay, cfg->radar_sensor_id, e, sizeof e);
	if (rc)
		snprintf(err, errlen, "%.300s: radar.layout \"%.200s\" (sensor_id %u): %s", path, cfg->radar_layout,
			 cfg->radar_sensor_id, e);
	free(lay);
	free(dec);
	return rc ? rc : check_yaw_frame_id(path, &cfg->daemon, err, errlen);
}

/* UDS hooks: the worker answers. What it cannot answer within UDS_WAIT_S
 * (it is in a revolution's target search, a stop waits for the solver's
 * next bootstrap run) is answered 0x78 and completed from EV_WORKER; a DTC
 * clear writes to storage, so it does not wait at all (0x78 first). */
static int ask_worker(struct daemon *d, int cmd, uint32_t arg, double wait_s)
{
	int rc = 0, got = ra_worker_post(&d->w, cmd, arg, NULL, NULL, wait_s, &rc);
	if (got < 0)
		return RA_UDS_NRC_BUSY_REPEAT_REQUEST;
	if (got)
		return rc;
	d->uds_wait = true;
	return RA_UDS_PENDING;
}

static int uds_start(void *ctx, uint8_t mode)
{
	return ask_worker(ctx, RA_CMD_START, mode, UDS_WAIT_S);
}

static int uds_stop(void *ctx)
{
	struct daemon *d = ctx;
	ra_routine_cancel(&d->rt); /* at once: the solve gives up at its next run */
	return ask_worker(d, RA_CMD_STOP, 0, UDS_WAIT_S);
}

static int uds_clear(void *ctx, uint32_t group)
{
	struct daemon *d = ctx; /* the engine has checked the group */
	return ask_worker(d, RA_CMD_CLEAR, group, 0); /* the write is the worker's: 0x78, then the final */
}

/* 0x27's seeds: the kernel's CSPRNG (getrandom(2), blocking only before
 * the pool is first initialised, long before a tester connects). */
static int uds_random(void *ctx, uint8_t *buf, size_t n)
{
	(void)ctx;
	size_t got = 0;
	while (got < n) {
		ssize_t k = getrandom(buf + got, n - got, GRND_NONBLOCK);
		if (k < 0 && errno == EINTR)
			continue;
		if (k < 0)
			return -errno;
		got += (size_t)k;
	}
	return 0;
}

/* 0x38 readFile: the newest routine's report file read whole into memory
 * now (at most RA_UDS_FILE_MAX bytes, one local file: bounded work), so
 * the upload is of one version however the worker goes on writing. */
static int uds_file_open(void *ctx, const char *name, const uint8_t **data, size_t *len)
{
	struct daemon *d = ctx;
	char path[600];
	if (!d->v.report[0] || !d->cfg.daemon.reports_keep)
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT; /* no routine has left a report */
	snprintf(path, sizeof path, "%s/" RA_REPORTS_DIR "/%s/%s", d->state_dir, d->v.report, name);
	int fd = open(path, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
	struct stat st;
	if (fd < 0 || fstat(fd, &st) || !S_ISREG(st.st_mode) || st.st_size > (off_t)RA_UDS_FILE_MAX) {
		int e = fd < 0 ? errno : 0;
		logf_(LOG_WARN, "UDS 0x38: %s: %s", path, e ? strerror(e) : "not a regular file, or too large");
		if (fd >= 0)
			close(fd);
		return e == ENOENT ? RA_UDS_NRC_CONDITIONS_NOT_CORRECT : RA_UDS_NRC_UPLOAD_NOT_ACCEPTED;
	}
	uint8_t *buf = malloc(st.st_size ? (size_t)st.st_size : 1);
	ssize_t got = buf ? ra_read_full(fd, buf, (size_t)st.st_size) : -ENOMEM;
	close(fd);
	if (got != (ssize_t)st.st_size) {
		logf_(LOG_WARN, "UDS 0x38: %s: %s", path, got < 0 ? strerror((int)-got) : "changed while read");
		free(buf);
		return RA_UDS_NRC_UPLOAD_NOT_ACCEPTED;
	}
	*data = buf;
	*len = (size_t)st.st_size;
	return 0;
}

static void uds_file_close(void *ctx, const uint8_t *data)
{
	(void)ctx;
	free((void *)data);
}

static int open_status_socket(struct daemon *d, char *err, size_t errlen)
{
	int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
	if (fd < 0) {
		snprintf(err, errlen, "status frame: CAN socket: %s", strerror(errno));
		return -errno;
	}
	struct sockaddr_can a = {.can_family = AF_CAN};
	a.can_ifindex = (int)if_nametoindex(d->cfg.daemon.can_interface);
	/* transmit only: no receive filter matches anything */
	setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, NULL, 0);
	if (!a.can_ifindex || bind(fd, (struct sockaddr *)&a, sizeof a)) {
		int e = a.can_ifindex ? errno : ENODEV;
		snprintf(err, errlen, "status frame: %s: %s", d->cfg.daemon.can_interface, strerror(e));
		close(fd);
		return -e;
	}
	d->status_fd = fd;
	d->status_on = true;
	return 0;
}

/* One frame on the status socket: 0, or -errno (logged here). */
static int write_frame(struct daemon *d, uint32_t id, const uint8_t data[RA_STATUS_FRAME_LEN])
{
	struct can_frame f;
	memset(&f, 0, sizeof f);
	f.can_id = id & RA_CAN_ID_MASK;
	if (id & RA_CAN_EFF)
		f.can_id |= CAN_EFF_FLAG;
	f.can_dlc = RA_STATUS_FRAME_LEN;
	memcpy(f.data, data, RA_STATUS_FRAME_LEN);
	if (write(d->status_fd, &f, sizeof f) == (ssize_t)sizeof f)
		return 0;
	int e = errno;
	if (e == ENXIO || e == ENODEV) {
		/* the interface went away: the socket is unbound for good */
		logf_(LOG_WARN, "status frame: %s: %s; reopening", d->cfg.daemon.can_interface, strerror(e));
		close(d->status_fd);
		d->status_fd = -1;
	} else if (d->status_errors++ == 0) {
		logf_(LOG_WARN, "status frame: %s (further errors counted, not logged)", strerror(e));
	}
	return -e;
}

/* The status frame, then the yaw frame on the next id (diag/status_frame.h),
 * both with this period's alive counter. status_sent counts the periods. */
static void send_status(struct daemon *d, double now)
{
	if (d->status_fd < 0)
		return;
	uint8_t st[RA_STATUS_FRAME_LEN], yaw[RA_STATUS_FRAME_LEN];
	ra_view_frames(&d->v, now, d->counter++, st, yaw);
	if (write_frame(d, d->cfg.daemon.status_id, st))
		return;
	d->status_sent++;
	uint32_t yid;
	if (!ra_yaw_frame_id(d->cfg.daemon.status_id, &yid)) /* checked with the configuration */
		write_frame(d, yid, yaw);
}

static void set_gpio(struct daemon *d, double now)
{
	if (!d->gpio.ops)
		return;
	int v = ra_status_led_value(d->v.state, d->v.verdict, now, d->cfg.daemon.blink_s);
	if (v >= 0 && v != d->gpio.value)
		d->gpio_ops->set(&d->gpio, v);
}

static void uds_send(struct daemon *d, const uint8_t *resp, size_t n)
{
	if (!n)
		return;
	int rc = d->phys.ops->send(&d->phys, resp, n);
	if (rc)
		logf_(LOG_WARN, "UDS: response 0x%02X not sent: %s", resp[0], strerror(-rc));
}

/* The tester's view of the routine: the worker's, with the sensors' health now. */
static void uds_status(struct daemon *d, double now)
{
	ra_worker_view(&d->w, &d->v);
	d->ust = d->v.ust;
	d->ust.radar_ok = ra_view_radar_ok(&d->v, now);
	d->ust.lidar_ok = ra_view_lidar_ok(&d->v, now);
}

static void uds_request(struct daemon *d, struct ra_uds_transport *t, bool functional)
{
	static uint8_t req[RA_UDS_MAX_MSG], resp[RA_UDS_MAX_MSG];
	for (;;) {
		int n = t->ops->recv(t, req, sizeof req);
		if (n == -EAGAIN)
			return;
		if (n < 0) {
			logf_(LOG_INFO, "UDS: a request was not received whole: %s", strerror(-n));
			return;
		}
		double now = mono();
		d->uds_requests++;
		uds_status(d, now);
		size_t m = ra_uds_handle(&d->uds, req, (size_t)n, functional, now, resp, sizeof resp);
		uds_send(d, resp, m);
	}
}

/* EV_WORKER: the worker answered the request that was given a 0x78. */
static void uds_answered(struct daemon *d)
{
	static uint8_t resp[RA_UDS_MAX_MSG];
	int rc;
	if (!ra_worker_woken(&d->w, d->uds_wait, &rc))
		return;
	d->uds_wait = false;
	uds_status(d, mono());
	size_t m = ra_uds_complete(&d->uds, rc, mono(), resp, sizeof resp);
	uds_send(d, resp, m);
}

static void report_messages(struct daemon *d)
{
	ra_worker_view(&d->w, &d->v);
	const struct ra_view *v = &d->v;
	if (v->msg_seq - d->msg_seen > RA_VIEW_MSGS) {
		logf_(LOG_WARN, "(%lu messages not logged)", v->msg_seq - d->msg_seen - RA_VIEW_MSGS);
		d->msg_seen = v->msg_seq - RA_VIEW_MSGS;
	}
	if (v->msg_dropped != d->msg_dropped) {
		logf_(LOG_WARN, "(%lu messages dropped before they could be logged)", v->msg_dropped - d->msg_dropped);
		d->msg_dropped = v->msg_dropped;
	}
	for (; d->msg_seen < v->msg_seq; d->msg_seen++)
		logf_(v->msg_prio[d->msg_seen % RA_VIEW_MSGS], "%s", v->msg[d->msg_seen % RA_VIEW_MSGS]);
	/* the LiDAR's refused datagrams beside the routine's line: the loop owns
	 * the source and its counters */
	char refused[200], line[sizeof d->status];
	ra_lidar_refused_text(&d->lidar.stats, refused, sizeof refused);
	snprintf(line, sizeof line, "%s%s%s", v->describe, refused[0] ? "; " : "", refused);
	if (strcmp(line, d->status)) {
		strcpy(d->status, line);
		ra_notify_status(&d->notify, "%s", line);
	}
	char msg[300];
	if (d->lidar_open && ra_lidar_watch_step(&d->lw, &d->lidar.stats, d->cfg.daemon.lidar_source, msg, sizeof msg))
		logf_(LOG_WARN, "%s", msg);
}

/* The status period's duties, in every state: nothing here waits on the
 * worker (the routine itself is ticked there). */
static void revive(struct daemon *d, double now);

static void tick(struct daemon *d, double now)
{
	report_messages(d);
	send_status(d, now);
	set_gpio(d, now);
	if (d->notify.watchdog_usec && now >= d->next_watchdog) {
		ra_notify_send(&d->notify, "WATCHDOG=1");
		d->next_watchdog = now + d->notify.watchdog_usec * 0.5e-6;
	}
	if (d->uds_open) {
		uint8_t r78[8];
		uds_send(d, r78, ra_uds_poll(&d->uds, now, r78, sizeof r78)); /* P2*: 0x78 again */
	}
	revive(d, now);
}

/* Worker: the reloaded settings into the routine and its core. */
static void reload_apply(void *ctx)
{
	struct daemon *d = ctx;
	if (ra_routine_running(&d->rt))
		return; /* started since the loop looked: kept as it was */
	d->rt.cfg = d->cfg;
	d->rt.core.cfg = d->cfg;
	ra_core_reset(&d->rt.core);
}

/* SIGHUP: every configuration key, and whether a reload applies it or it
 * waits for the next start. A key that names an interface, an identifier
 * the kernel filters on, the radar's decoder or a device the daemon holds
 * is read at start only; the rest is taken at once (the routine is idle). */
enum { KEY_STR, KEY_BYTES };
static const struct reload_key {
	const char *name;
	size_t off, size;
	int kind;
	bool live;
} reload_keys[] = {
#define K(name, field, kind, live) {name, offsetof(struct ra_config, field), sizeof(((struct ra_config *)0)->field), kind, live}
	K("radar.layout", radar_layout, KEY_STR, false),
	K("radar.sensor_id", radar_sensor_id, KEY_BYTES, false),
	K("lidar.model", lidar_model, KEY_STR, false),
	K("daemon.can_interface", daemon.can_interface, KEY_STR, false),
	K("daemon.lidar_port", daemon.lidar_port, KEY_BYTES, false),
	K("daemon.lidar_source", daemon.lidar_source, KEY_STR, false),
	K("daemon.state_dir", daemon.state_dir, KEY_STR, false),
	K("daemon.record_dir", daemon.record_dir, KEY_STR, false),
	K("daemon.uds.interface", daemon.uds_interface, KEY_STR, false),
	K("daemon.uds.physical_request_id", daemon.uds_req, KEY_BYTES, false),
	K("daemon.uds.physical_response_id", daemon.uds_resp, KEY_BYTES, false),
	K("daemon.uds.functional_request_id", daemon.uds_func, KEY_BYTES, false),
	/* the key is read once, at start (the service may drop the right to read it) */
	K("daemon.uds.security_key_file", daemon.security_key_file, KEY_STR, false),
	K("daemon.uds.security.routine_control", daemon.security_routine, KEY_BYTES, false),
	K("daemon.uds.security.clear_dtc", daemon.security_clear_dtc, KEY_BYTES, false),
	K("daemon.gpio", daemon.gpio, KEY_BYTES, false),
	K("daemon.gpio.chip", daemon.gpio_chip, KEY_STR, false),
	K("daemon.gpio.name", daemon.gpio_name, KEY_STR, false),
	K("daemon.gpio.line", daemon.gpio_line, KEY_BYTES, false),
	K("daemon.gpio.active_low", daemon.gpio_active_low, KEY_BYTES, false),
	K("daemon.gpio.blink_ms", daemon.blink_s, KEY_BYTES, true),
	K("daemon.status_frame.id", daemon.status_id, KEY_BYTES, true),
	K("daemon.status_frame.period_ms", daemon.status_period_s, KEY_BYTES, true),
	K("daemon.uds.s3_timeout_ms", daemon.s3_timeout_s, KEY_BYTES, true),
	K("daemon.sensor_timeout_ms", daemon.sensor_timeout_s, KEY_BYTES, true),
	K("daemon.tolerance_deg", daemon.tolerance_deg, KEY_BYTES, true),
	K("daemon.k_sigma", daemon.k_sigma, KEY_BYTES, true),
	K("daemon.drive_s", daemon.drive_s, KEY_BYTES, true),
	K("daemon.bootstrap", daemon.bootstrap, KEY_BYTES, true),
	K("daemon.min_poses", daemon.min_poses, KEY_BYTES, true),
	K("daemon.collect_idle_s", daemon.collect_idle_s, KEY_BYTES, true),
	K("daemon.collect_timeout_s", daemon.collect_timeout_s, KEY_BYTES, true),
	K("daemon.max_correction_deg", daemon.max_correction_deg, KEY_BYTES, true),
	K("daemon.reports_keep", daemon.reports_keep, KEY_BYTES, true),
	K("target", target, KEY_BYTES, true),
	/* also radar.azimuth_window_deg, rcs_min_dbsm, detection_floor_dbsm and calibration.initial */
	K("registration", reg, KEY_BYTES, true),
	K("lidar_target", lidar_target, KEY_BYTES, true),
	K("guidance", guidance, KEY_BYTES, true),
	K("camera", camera, KEY_BYTES, true),
#undef K
};

static bool key_changed(const struct reload_key *k, const struct ra_config *a, const struct ra_config *b)
{
	const char *x = (const char *)a + k->off, *y = (const char *)b + k->off;
	return k->kind == KEY_STR ? strncmp(x, y, k->size) != 0 : memcmp(x, y, k->size) != 0;
}

/* The changed keys' names, live ones into applied, the others into later;
 * those are put back to the running values in *c. */
static void reload_diff(const struct ra_config *run, struct ra_config *c, char *applied, char *later, size_t len)
{
	applied[0] = later[0] = 0;
	for (size_t i = 0; i < sizeof reload_keys / sizeof reload_keys[0]; i++) {
		const struct reload_key *k = &reload_keys[i];
		if (!key_changed(k, run, c))
			continue;
		char *list = k->live ? applied : later;
		size_t n = strlen(list);
		snprintf(list + n, len - n, "%s%s", n ? ", " : "", k->name);
		if (!k->live)
			memcpy((char *)c + k->off, (const char *)run + k->off, k->size);
	}
}

static void arm_status_timer(struct daemon *d)
{
	long ns = (long)(d->cfg.daemon.status_period_s * 1e9);
	struct itimerspec its = {.it_interval = {ns / 1000000000, ns % 1000000000}, .it_value = {ns / 1000000000, ns % 1000000000}};
	timerfd_settime(d->tfd, 0, &its, NULL);
}

/* The new config, refused as a whole when it is bad or a routine runs.
 * NULL when applied, else why not (for the log and STATUS=). */
static const char *reload(struct daemon *d, char *why, size_t len)
{
	static struct ra_config c;
	char err[600], applied[700], later[500];
	if (load_config(d->config_path, &c, err, sizeof err)) {
		snprintf(why, len, "reload refused, the running configuration is kept: %s", err);
		return why;
	}
	ra_worker_view(&d->w, &d->v);
	if (d->v.running) {
		snprintf(why, len, "reload refused: a routine is running (stop it or wait)");
		return why;
	}
	reload_diff(&d->cfg, &c, applied, later, sizeof applied);
	bool period = c.daemon.status_period_s != d->cfg.daemon.status_period_s;
	d->cfg = c;
	d->uds.s3_timeout_s = c.daemon.s3_timeout_s;
	if (period)
		arm_status_timer(d);
	/* the routine is the worker's: it takes the settings between two items */
	int rc;
	if (ra_worker_post(&d->w, RA_CMD_CALL, 0, reload_apply, d, 5.0, &rc) != 1)
		logf_(LOG_WARN, "reload: the core worker is busy; the routine takes the new settings at its next start");
	logf_(LOG_NOTICE, "configuration reloaded from %s; applied: %s", d->config_path, applied[0] ? applied : "no change");
	if (later[0])
		logf_(LOG_WARN, "reload: %s changed, taking effect at the next restart (the running values are kept)", later);
	return NULL;
}

static void on_signal(struct daemon *d)
{
	struct signalfd_siginfo si;
	while (read(d->sfd, &si, sizeof si) == (ssize_t)sizeof si) {
		if (si.ssi_signo == SIGHUP) {
			/* Type=notify-reload wants the reload's start on CLOCK_MONOTONIC */
			char msg[1024], why[700];
			snprintf(msg, sizeof msg, "RELOADING=1\nMONOTONIC_USEC=%llu", (unsigned long long)(mono() * 1e6));
			ra_notify_send(&d->notify, msg);
			const char *refused = reload(d, why, sizeof why);
			if (refused)
				logf_(LOG_ERR, "%s", refused);
			snprintf(msg, sizeof msg, "READY=1\nSTATUS=%.450s%s%.500s", d->status, d->status[0] ? "; " : "",
				 refused ? refused : "configuration reloaded");
			for (char *p = strchr(msg, '='); p && *p; p++)
				if (*p == '\n' && strncmp(p + 1, "STATUS=", 7))
					*p = ' '; /* no newline inside STATUS= */
			ra_notify_send(&d->notify, msg);
		} else {
			d->stop = true;
		}
	}
}

static void drain_live(struct daemon *d);

/* A UDS socket whose interface went away: open again and registered. */
static void revive_uds(struct daemon *d, struct ra_uds_transport *t, int tag, const char *which)
{
	if (t->fd >= 0 || ra_isotp_reopen(t))
		return;
	int rc = watch(d, t->fd, tag);
	if (rc)
		logf_(LOG_ERR, "UDS %s: epoll: %s", which, strerror(-rc));
	else
		logf_(LOG_NOTICE, "UDS %s channel on %s: reopened", which, d->cfg.daemon.uds_interface);
}

/* An interface that goes away and comes back (ip link del/add) takes the
 * sockets bound to it: the drivers close them on ENODEV, and epoll forgets
 * a closed fd. Every 250 ms of the status timer (never a busy loop) the
 * lost ones are opened again and the new fds registered; the radar's
 * driver reopens on its next read and says so in stats.reopens. Until the
 * radar's cycles arrive again the routine reports the radar missing. */
static void revive(struct daemon *d, double now)
{
	if (now < d->next_revive || d->v.replay)
		return;
	d->next_revive = now + 0.25;
	if (d->can.ops->fd(&d->can) < 0)
		drain_live(d); /* the driver's read reopens it */
	int fd = d->can.ops->fd(&d->can);
	if (d->can.stats.reopens != d->can_reopens && fd >= 0) {
		int rc = watch(d, fd, EV_CAN);
		if (rc && rc != -EEXIST)
			logf_(LOG_ERR, "radar CAN: epoll: %s", strerror(-rc));
		else
			logf_(LOG_NOTICE, "radar CAN on %s: reopened", d->cfg.daemon.can_interface);
		d->can_reopens = d->can.stats.reopens;
	}
	char err[300];
	if (d->status_on && d->status_fd < 0 && !open_status_socket(d, err, sizeof err))
		logf_(LOG_NOTICE, "status frame on %s: reopened", d->cfg.daemon.can_interface);
	if (d->uds_open) {
		revive_uds(d, &d->phys, EV_UDS_PHYS, "physical");
		revive_uds(d, &d->func, EV_UDS_FUNC, "functional");
	}
}

/* The feeder's sink: each item into the ring, stamped with its arrival on
 * the monotonic clock (the sensors' liveness). Live, a full ring drops the
 * item (counted); replay never offers more than the ring has room for. */
static int64_t restamp(struct daemon *d, int64_t t)
{
	if (!d->have_first)
		d->first_ns = t, d->have_first = true;
	t += d->shift_ns;
	if (t > d->last_ns)
		d->last_ns = t;
	return t;
}

static void to_ring_can(void *ctx, const struct ra_can_frame *f)
{
	struct daemon *d = ctx;
	if (d->o.replay_repeat > 1) {
		struct ra_can_frame c = *f;
		c.t_ns = restamp(d, c.t_ns);
		ra_worker_push_can(&d->w, &c, mono());
		return;
	}
	ra_worker_push_can(&d->w, f, mono());
}

static void to_ring_lidar(void *ctx, const struct ra_lidar_packet *p)
{
	struct daemon *d = ctx;
	if (d->o.replay_repeat > 1) {
		memcpy(&d->shifted, p, offsetof(struct ra_lidar_packet, data) + p->len);
		d->shifted.t_ns = restamp(d, p->t_ns);
		ra_worker_push_lidar(&d->w, &d->shifted, mono());
		return;
	}
	ra_worker_push_lidar(&d->w, p, mono());
}

/* Live: what the sockets hold now, a bounded batch per wake-up, so the
 * tester and the timer are served in between. */
static void drain_live(struct daemon *d)
{
	int64_t due;
	unsigned long dropped = d->w.dropped;
	ra_feed_step(&d->feed, 256, &due);
	ra_worker_kick(&d->w);
	if (d->w.dropped != dropped && dropped == 0)
		logf_(LOG_WARN, "the core worker falls behind: sensor data dropped (counted, reported at the end)");
}

/* Replay: a bounded step of the feeder, as far as the ring has room (the
 * worker's pace holds the feeder back; nothing is lost). Returns the epoll
 * timeout in ms (-1: the recordings have ended; 0: more now). */
static int pump_replay(struct daemon *d)
{
	size_t room = ra_ring_space(&d->w.ring);
	if (room < 1)
		return 1;
	int64_t due;
	enum ra_feed_status st = ra_feed_step(&d->feed, room > 4096 ? 4096 : (unsigned)room, &due);
	ra_worker_kick(&d->w);
	if (st != RA_FEED_WAIT)
		return st == RA_FEED_ENDED ? -1 : 0;
	int64_t now = ra_mono_ns();
	return due < 0 ? 1 : due <= now ? 0 : (int)((due - now) / 1000000 + 1);
}

static int open_sources(struct daemon *d, char *err, size_t errlen)
{
	int rc;
	if (d->o.replay_can) {
		struct ra_candump_opts co = {.realtime = d->o.realtime};
		if ((rc = ra_candump_open(&d->can, d->o.replay_can, &co))) {
			snprintf(err, errlen, "%s: %s", d->o.replay_can, strerror(-rc));
			return rc;
		}
	} else {
		uint32_t ids[RA_SOCKETCAN_MAX_FILTERS];
		struct ra_socketcan_opts so = {.ids = ids};
		so.n_ids = ra_radar_codec_ids(&d->rt.core.radar.codec, ids, RA_SOCKETCAN_MAX_FILTERS);
		if ((rc = ra_socketcan_open(&d->can, d->cfg.daemon.can_interface, &so))) {
			snprintf(err, errlen, "radar CAN on %s: %s", d->cfg.daemon.can_interface,
				 rc == -EAFNOSUPPORT ? "this kernel has no CAN support" : strerror(-rc));
			return rc;
		}
	}
	d->can_open = true;
	if (d->o.replay_lidar) {
		/* the replay takes what the socket would: from daemon.lidar_source only, when set */
		struct in_addr a;
		struct ra_pcap_opts po = {.realtime = d->o.realtime, .dst_port = 0};
		if (d->cfg.daemon.lidar_source[0] && inet_pton(AF_INET, d->cfg.daemon.lidar_source, &a) == 1)
			po.src_addr = ntohl(a.s_addr);
		if ((rc = ra_pcap_open(&d->lidar, d->o.replay_lidar, &po, err, errlen)))
			return rc;
	} else {
		struct ra_velo_udp_opts uo = {.port = d->cfg.daemon.lidar_port,
					      .source_addr = d->cfg.daemon.lidar_source[0] ? d->cfg.daemon.lidar_source : NULL};
		if ((rc = ra_velo_udp_open(&d->lidar, &uo, err, errlen)))
			return rc;
	}
	d->lidar_open = true;
	/* the loop's feeder hands every item to the ring (the sink), never to
	 * the core, which is the worker's */
	struct ra_feed_sink sink = {.can = to_ring_can, .lidar = to_ring_lidar, .ctx = d};
	ra_feed_init(&d->feed, &d->rt.core, &d->can, &d->lidar, &sink);
	if (!d->o.replay_lidar)
		ra_feed_set_live(&d->feed);
	return 0;
}

static int open_uds(struct daemon *d, char *err, size_t errlen)
{
	struct ra_isotp_opts io;
	ra_isotp_opts_default(&io);
	io.rx_id = (d->cfg.daemon.uds_req & RA_CAN_ID_MASK) | (d->cfg.daemon.uds_req & RA_CAN_EFF ? RA_ISOTP_EFF : 0);
	io.tx_id = (d->cfg.daemon.uds_resp & RA_CAN_ID_MASK) | (d->cfg.daemon.uds_resp & RA_CAN_EFF ? RA_ISOTP_EFF : 0);
	io.tx_wait_ms = 20;
	int rc = ra_isotp_open(&d->phys, d->cfg.daemon.uds_interface, &io);
	if (!rc) {
		io.rx_id = (d->cfg.daemon.uds_func & RA_CAN_ID_MASK) | (d->cfg.daemon.uds_func & RA_CAN_EFF ? RA_ISOTP_EFF : 0);
		io.functional = true; /* single frames only: a First Frame there gets no Flow Control */
		rc = ra_isotp_open(&d->func, d->cfg.daemon.uds_interface, &io);
		if (rc)
			d->phys.ops->close(&d->phys);
	}
	if (rc) {
		snprintf(err, errlen, "UDS over ISO-TP on %s: %s", d->cfg.daemon.uds_interface,
			 rc == -EAFNOSUPPORT ? "this kernel has no CAN ISO-TP support" : strerror(-rc));
		return rc;
	}
	struct ra_uds_ops ops = {.routine_start = uds_start, .routine_stop = uds_stop, .clear_dtcs = uds_clear,
				 .random = uds_random, .file_open = uds_file_open, .file_close = uds_file_close, .ctx = d};
	/* 0xF195 as the README has it; 0xF189 the bare version */
	ra_uds_init(&d->uds, &ops, &d->ust, d->cfg.daemon.s3_timeout_s, "radalign " RA_VERSION);
	const struct ra_vehicle_config *v = &d->cfg.vehicle;
	ra_uds_set_ident(&d->uds, v->vin, v->radar_part, v->radar_serial, RA_VERSION);
	if (d->key_len) {
		unsigned req = (d->cfg.daemon.security_routine ? RA_UDS_SEC_ROUTINE : 0) |
			       (d->cfg.daemon.security_clear_dtc ? RA_UDS_SEC_CLEAR : 0);
		ra_uds_set_security(&d->uds, d->key, d->key_len, req);
		logf_(LOG_INFO, "UDS SecurityAccess (0x27, level 1) guards %s", !req ? "nothing (daemon.uds.security: all false)"
		      : req == (RA_UDS_SEC_ROUTINE | RA_UDS_SEC_CLEAR) ? "the routine's start and stop (0x31) and clearing DTCs (0x14)"
		      : req & RA_UDS_SEC_ROUTINE ? "the routine's start and stop (0x31)" : "clearing DTCs (0x14)");
	} else {
		logf_(LOG_NOTICE, "UDS SecurityAccess is off (no daemon.uds.security_key_file): the routine and clearing "
		      "DTCs need only the extended session");
	}
	memset(d->key, 0, sizeof d->key);
	d->uds_open = true;
	return 0;
}

/* After ra_worker_stop: the routine is the loop's again. The status is
 * radalign check's (ra_check_exit_status): 0 PASS, 1 FAIL, 3 INCONCLUSIVE,
 * 4 no result (not calibrated, too few poses, not converged, stopped), 2
 * unusable input (a sensor missing, or its data unusable). */
static int exit_code(const struct daemon *d)
{
	const struct ra_routine *r = &d->rt;
	if (!d->o.self_test && !d->o.start_mode)
		return RA_DAEMON_EXIT_OK;
	if (r->rstate == RA_ROUTINE_FAILED || r->rstate == RA_ROUTINE_ABORTED)
		return (int)ra_check_exit_status(ra_routine_fail_why(r), RA_VERDICT_NONE);
	return (int)ra_check_exit_status(RA_CHECK_OK, ra_routine_current_verdict(r));
}

static void shutdown_all(struct daemon *d)
{
	if (d->uds_open) {
		ra_uds_fini(&d->uds);
		d->phys.ops->close(&d->phys);
		d->func.ops->close(&d->func);
	}
	if (d->gpio.ops)
		d->gpio_ops->close(&d->gpio);
	if (d->status_fd >= 0)
		close(d->status_fd);
	if (d->can_open)
		d->can.ops->close(&d->can);
	if (d->lidar_open)
		d->lidar.ops->close(&d->lidar);
	if (d->tfd >= 0)
		close(d->tfd);
	if (d->lock_fd >= 0)
		close(d->lock_fd); /* the lock goes with it; the file stays, for the next start */
	if (d->sfd >= 0)
		close(d->sfd);
	if (d->ep >= 0)
		close(d->ep);
	ra_worker_stop(&d->w); /* before the routine goes: the worker owns it */
	ra_worker_free(&d->w);
	ra_routine_free(&d->rt);
	ra_notify_close(&d->notify);
}

/* --record DIR or daemon.record_dir: the worker records each routine
 * there (its buffers taken now). 0, or the exit status. */
static int init_record(struct daemon *d, const struct ra_daemon_opts *o)
{
	const char *dir = o->record_dir ? o->record_dir : d->cfg.daemon.record_dir;
	if (!dir[0])
		return 0;
	struct stat st;
	int e = stat(dir, &st) ? errno : S_ISDIR(st.st_mode) ? 0 : ENOTDIR;
	if (e) {
		logf_(LOG_ERR, "recording directory %s: %s", dir, strerror(e));
		return RA_DAEMON_EXIT_FAILURE;
	}
	int rc = ra_worker_record(&d->w, dir, d->cfg.daemon.can_interface);
	if (rc) {
		logf_(LOG_ERR, "recording directory %s: %s", dir, strerror(-rc));
		return RA_DAEMON_EXIT_FAILURE;
	}
	logf_(LOG_INFO, "each routine's input is recorded under %s", dir);
	return 0;
}

/* Each routine's report under STATE_DIR/reports (daemon/reports.h),
 * named as radalign check names its inputs: the replayed files, or the
 * live interfaces. 0, or the exit status. */
static int init_reports(struct daemon *d, const struct ra_daemon_opts *o)
{
	char can[64], lidar[64];
	snprintf(can, sizeof can, "%s", d->cfg.daemon.can_interface);
	snprintf(lidar, sizeof lidar, "udp:%u", d->cfg.daemon.lidar_port);
	int rc = ra_worker_reports(&d->w, d->config_path, o->replay_can ? o->replay_can : can,
				   o->replay_lidar ? o->replay_lidar : lidar);
	if (rc) {
		logf_(LOG_ERR, "the routines' reports: %s", strerror(-rc));
		return RA_DAEMON_EXIT_FAILURE;
	}
	if (!d->cfg.daemon.reports_keep)
		logf_(LOG_INFO, "daemon.reports_keep is 0: no routine reports are written");
	return 0;
}

/* One daemon per state directory: an exclusive flock(2) on
 * STATE_DIR/radalignd.lock (holding the pid, for the message), as chrony
 * and systemd do with their pid and lock files. The kernel drops the lock
 * with the process, however it ends, so a stale file never blocks a start.
 * Held, it makes sweeping the temporaries a crash left safe: no other
 * process writes here. 0, or the exit status. */
static int lock_state(struct daemon *d)
{
	char path[300], pid[32] = "";
	snprintf(path, sizeof path, "%s/radalignd.lock", d->state_dir);
	int fd = open(path, O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
	struct stat st;
	if (fd < 0 || fstat(fd, &st) || !S_ISREG(st.st_mode)) {
		logf_(LOG_ERR, "state directory lock %s: %s", path, fd < 0 || errno ? strerror(errno) : "not a regular file");
		if (fd >= 0)
			close(fd);
		return RA_DAEMON_EXIT_FAILURE;
	}
	if (flock(fd, LOCK_EX | LOCK_NB)) {
		int e = errno;
		ssize_t n = e == EWOULDBLOCK ? pread(fd, pid, sizeof pid - 1, 0) : -1;
		pid[n > 0 ? n : 0] = 0;
		pid[strcspn(pid, "\n")] = 0;
		if (e == EWOULDBLOCK)
			logf_(LOG_ERR, "state directory %s is in use by another radalignd (pid %s, lock %s): not started",
			      d->state_dir, pid[0] ? pid : "unknown", path);
		else
			logf_(LOG_ERR, "state directory lock %s: %s", path, strerror(e));
		close(fd);
		return RA_DAEMON_EXIT_FAILURE;
	}
	int n = snprintf(pid, sizeof pid, "%ld\n", (long)getpid());
	if (ftruncate(fd, 0) || pwrite(fd, pid, (size_t)n, 0) != n)
		logf_(LOG_WARN, "state directory lock %s: cannot write the pid: %s", path, strerror(errno));
	d->lock_fd = fd;
	static const char *const ours[] = {"result.json", "dtc.json"};
	for (size_t i = 0; i < sizeof ours / sizeof ours[0]; i++) {
		int k = ra_atomic_sweep(d->state_dir, ours[i]);
		if (k > 0)
			logf_(LOG_INFO, "removed %d temporar%s of %s left by a crash", k, k == 1 ? "y" : "ies", ours[i]);
	}
	return 0;
}

/* daemon.uds.security_key_file, read once at start (the service may lose
 * the right to read it later): a regular file only the daemon's user can
 * read or write (0600 or 0400), of 1 to RA_UDS_SECRET_MAX bytes. Anything
 * else is refused, and the daemon does not start: a key others can read
 * guards nothing. 0, or the exit status. */
static int load_key(struct daemon *d)
{
	const char *path = d->cfg.daemon.security_key_file;
	if (!path[0])
		return 0;
	int fd = open(path, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
	struct stat st;
	const char *why = NULL;
	char mode[80];
	if (fd < 0 || fstat(fd, &st))
		why = strerror(errno);
	else if (!S_ISREG(st.st_mode))
		why = "not a regular file";
	else if (st.st_mode & (S_IRWXG | S_IRWXO))
		snprintf(mode, sizeof mode, "mode 0%03o: group or others may use it (chmod 600)", (unsigned)(st.st_mode & 0777)),
			why = mode;
	else if (st.st_size < 1 || st.st_size > RA_UDS_SECRET_MAX)
		snprintf(mode, sizeof mode, "%lld bytes; a key of 1 to %d bytes is needed", (long long)st.st_size,
			 RA_UDS_SECRET_MAX), why = mode;
	else if (ra_read_full(fd, d->key, (size_t)st.st_size) != (ssize_t)st.st_size)
		why = "cannot be read whole";
	if (fd >= 0)
		close(fd);
	if (why) {
		memset(d->key, 0, sizeof d->key);
		logf_(LOG_ERR, "daemon.uds.security_key_file %s: %s; not started", path, why);
		return RA_DAEMON_EXIT_CONFIG;
	}
	d->key_len = (size_t)st.st_size;
	return 0;
}

/* Init, first half: the configuration, the state directory, the routine
 * (its stored result and DTCs). 0, or the exit status. */
static int init_state(struct daemon *d, const struct ra_daemon_opts *o)
{
	char err[800];
	int rc;
	snprintf(d->config_path, sizeof d->config_path, "%s", o->config_path);
	if (load_config(d->config_path, &d->cfg, err, sizeof err)) {
		logf_(LOG_ERR, "%s", err);
		return RA_DAEMON_EXIT_CONFIG;
	}
	const char *sd = o->state_dir ? o->state_dir : getenv("STATE_DIRECTORY");
	/* systemd may list several directories separated by ':'; ours is the first */
	const char *dir = sd && *sd ? sd : d->cfg.daemon.state_dir;
	size_t dl = strcspn(dir, ":");
	if (dl >= sizeof d->state_dir) {
		logf_(LOG_ERR, "state directory path too long");
		return RA_DAEMON_EXIT_CONFIG;
	}
	memcpy(d->state_dir, dir, dl);
	d->state_dir[dl] = 0;
	struct stat st;
	/* errno only when stat failed: after a success it is stale */
	if ((rc = stat(d->state_dir, &st) ? -errno : 0) || !S_ISDIR(st.st_mode)) {
		logf_(LOG_ERR, "state directory %s: %s", d->state_dir, rc ? strerror(-rc) : "not a directory");
		return RA_DAEMON_EXIT_FAILURE;
	}
	if ((rc = lock_state(d)))
		return rc;
	ra_notify_open(&d->notify);
	rc = ra_routine_init(&d->rt, &d->cfg, d->state_dir, mono(), err, sizeof err);
	if (rc) {
		logf_(LOG_ERR, "%s", err);
		return rc == -ENOMEM ? RA_DAEMON_EXIT_FAILURE : RA_DAEMON_EXIT_CONFIG;
	}
	d->rt.replay = o->replay_can || o->replay_lidar;
	if ((rc = ra_worker_init(&d->w, &d->rt, d->cfg.daemon.status_period_s, RING_ITEMS))) {
		logf_(LOG_ERR, "the core worker: %s", strerror(-rc));
		return RA_DAEMON_EXIT_FAILURE;
	}
	if ((rc = init_record(d, o)))
		return rc;
	if ((rc = init_reports(d, o)))
		return rc;
	if ((rc = load_key(d)))
		return rc;
	report_messages(d);
	return 0;
}

/* Init, second half: the sensors, the status frame, UDS and the GPIO. */
static int init_io(struct daemon *d)
{
	const struct ra_daemon_opts *o = &d->o;
	char err[800];
	int rc = open_sources(d, err, sizeof err);
	if (!rc && !d->rt.replay && !o->no_status_frame)
		rc = open_status_socket(d, err, sizeof err);
	if (!rc && !d->rt.replay && !o->no_uds && !o->self_test)
		rc = open_uds(d, err, sizeof err);
	if (rc) {
		logf_(LOG_ERR, "%s", err);
		return RA_DAEMON_EXIT_FAILURE;
	}
	if (d->cfg.daemon.gpio) {
		d->gpio_ops = &ra_gpio_libgpiod;
		const struct ra_daemon_config *c = &d->cfg.daemon;
		rc = d->gpio_ops->open(&d->gpio, c->gpio_chip, c->gpio_line, c->gpio_name[0] ? c->gpio_name : NULL,
				       c->gpio_active_low, "radalignd");
		if (rc) {
			logf_(LOG_ERR, "status GPIO %s %s: %s", c->gpio_chip, c->gpio_name[0] ? c->gpio_name : "", ra_gpio_strerror(rc));
			return RA_DAEMON_EXIT_FAILURE;
		}
	}
	return 0;
}

/* The event loop's own descriptors: signals, the status timer, epoll. */
static int init_loop(struct daemon *d)
{
	sigset_t mask;
	sigemptyset(&mask);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	sigaddset(&mask, SIGHUP);
	sigprocmask(SIG_BLOCK, &mask, NULL);
	signal(SIGPIPE, SIG_IGN);
	d->sfd = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
	d->tfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	d->ep = epoll_create1(EPOLL_CLOEXEC);
	if (d->sfd < 0 || d->tfd < 0 || d->ep < 0) {
		logf_(LOG_ERR, "event loop: %s", strerror(errno));
		return RA_DAEMON_EXIT_FAILURE;
	}
	arm_status_timer(d);
	if (watch(d, d->sfd, EV_SIGNAL) || watch(d, d->tfd, EV_TIMER) || watch(d, d->w.efd, EV_WORKER) ||
	    (!d->rt.replay && (watch(d, d->can.ops->fd(&d->can), EV_CAN) || watch(d, d->lidar.ops->fd(&d->lidar), EV_LIDAR))) ||
	    (d->uds_open && (watch(d, d->phys.fd, EV_UDS_PHYS) || watch(d, d->func.fd, EV_UDS_FUNC)))) {
		logf_(LOG_ERR, "event loop: %s", strerror(errno));
		return RA_DAEMON_EXIT_FAILURE;
	}
	return 0;
}

/* --start / --self-test, the start-up line, READY=1. */
static int init_start(struct daemon *d)
{
	const struct ra_daemon_opts *o = &d->o;
	int start = o->self_test ? RA_ROUTINE_SELFTEST : o->start_mode, rc;
	if (start && (rc = ra_routine_start(&d->rt, (uint8_t)start, mono()))) {
		logf_(LOG_ERR, "cannot start the %s routine (UDS NRC 0x%02X)%s",
		      start == RA_ROUTINE_WORKSHOP ? "workshop" : start == RA_ROUTINE_DRIVE_ONLY ? "drive-only" : "self-test", rc,
		      start == RA_ROUTINE_DRIVE_ONLY ? ": no stored workshop calibration" : "");
		return RA_DAEMON_EXIT_FAILURE; /* no result */
	}
	report_messages(d);
	if ((rc = ra_worker_start(&d->w))) {
		logf_(LOG_ERR, "the core worker: %s", strerror(-rc));
		return RA_DAEMON_EXIT_FAILURE;
	}
	if (d->rt.replay)
		logf_(LOG_INFO, "replaying %s and %s%s", o->replay_can, o->replay_lidar, o->realtime ? " at the recorded pace" : "");
	else
		logf_(LOG_INFO, "radalignd %s: radar on %s, LiDAR on UDP %u from %s, UDS 0x%X/0x%X (functional 0x%X), status 0x%X every %.0f ms",
		      RA_VERSION, d->cfg.daemon.can_interface, d->cfg.daemon.lidar_port,
		      d->cfg.daemon.lidar_source[0] ? d->cfg.daemon.lidar_source : "any source", (unsigned)(d->cfg.daemon.uds_req & RA_CAN_ID_MASK),
		      (unsigned)(d->cfg.daemon.uds_resp & RA_CAN_ID_MASK), (unsigned)(d->cfg.daemon.uds_func & RA_CAN_ID_MASK),
		      (unsigned)(d->cfg.daemon.status_id & RA_CAN_ID_MASK), d->cfg.daemon.status_period_s * 1e3);
	if (!d->rt.replay && !d->cfg.daemon.lidar_source[0])
		logf_(LOG_WARN, "daemon.lidar_source is not set: LiDAR datagrams from any source are accepted on UDP port %u; "
		      "set it to the LiDAR's address (and radalignd.service's IPAddressAllow= to the same)",
		      d->cfg.daemon.lidar_port);
	ra_notify_send(&d->notify, "READY=1");
	return 0;
}

/* One wake-up's events: the tester first, so a request does not wait
 * behind a burst of sensor data. */
static void dispatch(struct daemon *d, const struct epoll_event *ev, int n)
{
	for (int i = 0; i < n; i++) {
		if (ev[i].data.u32 == EV_UDS_PHYS)
			uds_request(d, &d->phys, false);
		else if (ev[i].data.u32 == EV_UDS_FUNC)
			uds_request(d, &d->func, true);
	}
	for (int i = 0; i < n; i++) {
		switch (ev[i].data.u32) {
		case EV_SIGNAL: on_signal(d); break;
		case EV_TIMER: {
			uint64_t x;
			if (read(d->tfd, &x, sizeof x) > 0)
				tick(d, mono());
			break;
		}
		case EV_WORKER: uds_answered(d); break;
		case EV_CAN:
		case EV_LIDAR: drain_live(d); break;
		}
	}
}

static bool more_passes(const struct daemon *d)
{
	return d->rt.replay && d->o.replay_repeat > d->pass + 1;
}

/* A repeated replay's pass is over: the routine told (the pass's end in
 * the ring), then, once it has ended, the recordings opened again with
 * their stamps shifted past this pass's last, and the routine started
 * again. The epoll timeout in ms, or -1 when the sources cannot reopen. */
static int next_pass(struct daemon *d)
{
	if (!d->pass_pushed) {
		d->pass_pushed = ra_worker_push_pass_end(&d->w);
		ra_worker_kick(&d->w);
		return 1;
	}
	/* the pass's end taken by the worker (the view is published after it),
	 * and the routine over */
	ra_worker_view(&d->w, &d->v);
	if (d->v.passes_ended < d->pass + 1 || d->v.running)
		return 5;
	char err[400];
	d->can.ops->close(&d->can);
	d->lidar.ops->close(&d->lidar);
	d->can_open = d->lidar_open = false;
	ra_feed_free(&d->feed);
	if (open_sources(d, err, sizeof err)) {
		logf_(LOG_ERR, "replay pass %u: %s", d->pass + 2, err);
		return -1;
	}
	d->shift_ns = d->last_ns + 1000000000LL - d->first_ns;
	d->pass++;
	d->pass_pushed = false;
	int rc = 0;
	int got = ra_worker_post(&d->w, RA_CMD_START, (uint32_t)d->o.start_mode, NULL, NULL, 10.0, &rc);
	logf_(LOG_INFO, "replay pass %u of %u%s", d->pass + 1, d->o.replay_repeat,
	      got > 0 && rc == 0 ? "" : ": the routine did not start");
	return 0;
}

/* The loop, until a signal stops it or (with --exit-when-done, the
 * self-test, a replay) there is nothing left to do. 0, or the exit status. */
static int run_loop(struct daemon *d)
{
	const struct ra_daemon_opts *o = &d->o;
	bool started = (o->self_test ? RA_ROUTINE_SELFTEST : o->start_mode) != 0;
	while (!d->stop) {
		int timeout = -1;
		if (d->rt.replay && !d->end_pushed) {
			timeout = pump_replay(d);
			if (timeout < 0 && more_passes(d)) {
				if ((timeout = next_pass(d)) < 0)
					return RA_DAEMON_EXIT_FAILURE;
			} else if (timeout < 0) { /* the end of data, in order behind the last item */
				/* the replay's counters for the diagnosis: written once, here,
				 * before the end item; the worker reads them only after it pops
				 * that item (the ring's release and acquire order the two) */
				if (!d->inputs_taken) {
					ra_inputs_take(&d->rt.core.inputs, o->replay_can, &d->can, o->replay_lidar, &d->lidar,
						       RA_VELO_DATA_PORT);
					d->inputs_taken = true;
				}
				d->end_pushed = ra_worker_push_end(&d->w);
				ra_worker_kick(&d->w);
				timeout = 1;
			}
		} else if (d->rt.replay) {
			timeout = 5; /* the worker finishes the routine: look again soon */
		}
		ra_worker_view(&d->w, &d->v);
		bool ended = d->v.ended;
		if ((started || o->exit_when_done) && (o->self_test || o->exit_when_done) && !d->v.running &&
		    (!d->rt.replay || ended || d->v.rstate != RA_ROUTINE_RUNNING) && !more_passes(d))
			break;
		if (d->rt.replay && ended && !started)
			break;
		struct epoll_event ev[8];
		int n = epoll_wait(d->ep, ev, 8, timeout);
		if (n < 0 && errno != EINTR) {
			logf_(LOG_ERR, "event loop: %s", strerror(errno));
			return RA_DAEMON_EXIT_FAILURE;
		}
		dispatch(d, ev, n);
	}
	return 0;
}

/* chrony's order: init (state, I/O, the loop's descriptors, the start),
 * the loop, fini. */
int ra_daemon_run(const struct ra_daemon_opts *o)
{
	static struct daemon dd;
	struct daemon *d = &dd;
	memset(d, 0, sizeof *d);
	d->o = *o;
	d->status_fd = d->ep = d->tfd = d->sfd = -1;
	d->phys.fd = d->func.fd = -1;
	d->notify.fd = -1;
	d->w.efd = -1;
	d->lock_fd = -1;
	journal = getenv("JOURNAL_STREAM") != NULL;
	int code = init_state(d, o);
	if (code)
		goto out; /* nothing opened but, perhaps, the notify socket */
	if ((code = init_io(d)) || (code = init_loop(d)) || (code = init_start(d)) || (code = run_loop(d)))
		goto out;
	ra_notify_send(&d->notify, "STOPPING=1");
	ra_worker_stop(&d->w);
	report_messages(d);
	code = exit_code(d);
	logf_(LOG_INFO, "the status at the stop: %s", d->status);
	char refused[200];
	ra_lidar_refused_text(&d->lidar.stats, refused, sizeof refused);
	logf_(LOG_INFO, "stopping: %lu radar cycles, %lu LiDAR packets, %lu UDS requests, %lu status frames%s%s", d->rt.radar_cycles,
	      d->rt.lidar_packets, d->uds_requests, d->status_sent, refused[0] ? "; " : "", refused);
	if (d->w.dropped)
		logf_(LOG_WARN, "%lu sensor items dropped: the core worker fell behind", d->w.dropped);
	if (d->feed.live_restamped)
		logf_(LOG_INFO, "%lu live items came in behind the other sensor's newer one: stamped up to %.3f ms later to "
		      "keep the order they were fed in", (unsigned long)d->feed.live_restamped, d->feed.live_shift_max_ns / 1e6);
out:
	shutdown_all(d);
	ra_feed_free(&d->feed);
	return code;
}
