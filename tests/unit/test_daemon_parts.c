/* SPDX-License-Identifier: Apache-2.0 */
/* The daemon's small parts: its config section, the state store and the
 * atomic file, the status frame and the yaw frame, sd_notify. */
#include "harness.h"
#include "output/atomic_file.h"
#include "util/file.h"
#include "radalign/can_source.h"
#include "radalign/config.h"
#include "daemon/sd_notify.h"
#include "output/state_store.h"
#include "diag/status_frame.h"
#include "diag/uds.h"
#include "daemon/daemon.h"

#include <dirent.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <signal.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static void test_config(void)
{
	struct ra_config c;
	char err[400];
	ra_config_default(&c);
	CHECK(!strcmp(c.daemon.can_interface, "can0") && c.daemon.lidar_port == 2368 && c.daemon.uds_req == 0x7B0 &&
		      c.daemon.status_id == 0x5A0 && !c.daemon.gpio,
	      "defaults");
	const char *good = "{\"daemon\": {\"can_interface\": \"vcan0\", \"lidar_port\": 2400, \"state_dir\": \"/tmp/x\","
			   "\"status_frame\": {\"id\": \"0x18FF10AA\", \"period_ms\": 200},"
			   "\"uds\": {\"physical_request_id\": 1842, \"physical_response_id\": \"0x73A\", \"s3_timeout_ms\": 3000},"
			   "\"gpio\": {\"chip\": \"gpiochip1\", \"name\": \"RADAR_OK\", \"active_low\": true, \"blink_ms\": 250}}}";
	int rc = ra_config_parse(good, &c, err, sizeof err);
	CHECK(rc == 0, "good daemon section: %s", err);
	struct ra_daemon_config *d = &c.daemon;
	CHECK(!strcmp(d->can_interface, "vcan0") && !strcmp(d->uds_interface, "vcan0"), "uds interface follows can");
	CHECK(d->lidar_port == 2400 && !strcmp(d->state_dir, "/tmp/x"), "port, dir");
	CHECK(d->status_id == (0x18FF10AAu | RA_CAN_EFF), "29-bit status id: %x", (unsigned)d->status_id);
	CHECK_NEAR(d->status_period_s, 0.2, 1e-12, "period");
	CHECK(d->uds_req == 1842 && d->uds_resp == 0x73A && d->uds_func == 0x7DF, "uds ids");
	CHECK_NEAR(d->s3_timeout_s, 3.0, 1e-12, "s3");
	CHECK(d->gpio && !strcmp(d->gpio_chip, "gpiochip1") && !strcmp(d->gpio_name, "RADAR_OK") && d->gpio_line == -1 &&
		      d->gpio_active_low,
	      "gpio");
	static const struct {
		const char *json, *want;
	} bad[] = {
		{"{\"daemon\": {\"can_interface\": \"a-very-long-interface-name\"}}", "daemon.can_interface"},
		{"{\"daemon\": {\"lidar_port\": 70000}}", "daemon.lidar_port"},
		{"{\"daemon\": {\"state_dir\": \"relative\"}}", "daemon.state_dir"},
		{"{\"daemon\": {\"status_frame\": {\"id\": \"0x2FFFFFFF\"}}}", "daemon.status_frame.id"},
		{"{\"daemon\": {\"status_frame\": {\"id\": \"12abc\"}}}", "daemon.status_frame.id"},
		{"{\"daemon\": {\"status_frame\": {\"id\": true}}}", "daemon.status_frame.id"},
		{"{\"daemon\": {\"uds\": {\"physical_request_id\": \"0x7B8\"}}}", "daemon.uds"},
		{"{\"daemon\": {\"status_frame\": {\"id\": \"0x7B0\"}}}", "daemon.status_frame.id"},
		{"{\"daemon\": {\"uds\": {\"s3_timeout_ms\": 10}}}", "daemon.uds.s3_timeout_ms"},
		{"{\"daemon\": {\"gpio\": {\"chip\": \"gpiochip0\"}}}", "daemon.gpio"},
		{"{\"daemon\": {\"gpio\": {\"line\": 3, \"name\": \"X\"}}}", "daemon.gpio"},
		{"{\"daemon\": {\"gpio\": {\"line\": 2.5}}}", "daemon.gpio.line"},
		{"{\"daemon\": {\"gpio\": {\"line\": 2, \"active_low\": 1}}}", "daemon.gpio.active_low"},
		{"{\"daemon\": {\"lidar_source\": \"10.0.0.300\"}}", "daemon.lidar_source"},
		{"{\"daemon\": {\"colour\": 1}}", "daemon.colour"},
		{"{\"daemon\": {\"min_poses\": 3}}", "daemon.min_poses"},
		{"{\"daemon\": 5}", "daemon"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		ra_config_default(&c);
		err[0] = 0;
		rc = ra_config_parse(bad[i].json, &c, err, sizeof err);
		CHECK(rc == -EINVAL && !strncmp(err, bad[i].want, strlen(bad[i].want)), "bad case %zu: rc %d '%s'", i, rc, err);
	}
}

/* The temporaries ra_write_atomic left in dir (names ".*.tmp"). */
static int count_temps(const char *dir)
{
	DIR *d = opendir(dir);
	int n = 0;
	for (struct dirent *e; d && (e = readdir(d));) {
		size_t l = strlen(e->d_name);
		n += e->d_name[0] == '.' && l > 4 && !strcmp(e->d_name + l - 4, ".tmp");
	}
	if (d)
		closedir(d);
	return n;
}

static void put(const char *dir, const char *name, const char *text)
{
	char p[600];
	snprintf(p, sizeof p, "%s/%s", dir, name);
	FILE *f = fopen(p, "w");
	if (f) {
		fputs(text, f);
		fclose(f);
	}
}

static int is(const char *dir, const char *name, const char *text)
{
	char p[600], b[256], e[300];
	snprintf(p, sizeof p, "%s/%s", dir, name);
	return ra_read_file(p, b, sizeof b, e, sizeof e) >= 0 && !strcmp(b, text);
}

/* Files in a directory another user may write (issue 18): nothing planted
 * there is followed, opened or replaced, each refusal names the path. */
static void test_atomic_planted(const char *dir, const char *victim)
{
	char err[600] = "", p[600], q[600];
	put(victim, "v", "victim's");
	/* the old fixed temporary, a link to the victim's file: not followed */
	snprintf(p, sizeof p, "%s/.x.tmp", dir);
	snprintf(q, sizeof q, "%s/v", victim);
	CHECK(symlink(q, p) == 0, "plant .x.tmp");
	CHECK(ra_write_atomic(dir, "x", "new", 3, err, sizeof err) == 0 && is(dir, "x", "new"), "write x: %s", err);
	CHECK(is(victim, "v", "victim's"), "the link at .x.tmp was not written through");
	struct stat st;
	CHECK(lstat(p, &st) == 0 && S_ISLNK(st.st_mode), "the planted link itself is left alone");
	unlink(p);
	/* a link at the final name: refused, neither followed nor replaced */
	snprintf(p, sizeof p, "%s/link", dir);
	CHECK(symlink(q, p) == 0, "plant link");
	int rc = ra_write_atomic(dir, "link", "new", 3, err, sizeof err);
	CHECK(rc == -ELOOP && strstr(err, p) && strstr(err, "symbolic link"), "link at the final name: %d %s", rc, err);
	CHECK(is(victim, "v", "victim's") && lstat(p, &st) == 0 && S_ISLNK(st.st_mode), "link and its target untouched");
	unlink(p);
	/* a FIFO (no reader: an open for writing would block) and a directory */
	snprintf(p, sizeof p, "%s/fifo", dir);
	CHECK(mkfifo(p, 0600) == 0, "mkfifo");
	rc = ra_write_atomic(dir, "fifo", "new", 3, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, p) && strstr(err, "FIFO"), "FIFO at the final name: %d %s", rc, err);
	CHECK(lstat(p, &st) == 0 && S_ISFIFO(st.st_mode), "the FIFO is left");
	unlink(p);
	snprintf(p, sizeof p, "%s/sub", dir);
	CHECK(mkdir(p, 0700) == 0, "mkdir");
	rc = ra_write_atomic(dir, "sub", "new", 3, err, sizeof err);
	CHECK(rc == -EISDIR && strstr(err, p) && strstr(err, "directory"), "directory at the final name: %d %s", rc, err);
	rmdir(p);
	CHECK(ra_write_atomic(dir, "a/b", "x", 1, err, sizeof err) == -EINVAL, "a name with a slash");
	CHECK(count_temps(dir) == 0, "no temporary left by the refusals");
	unlink(q);
}

/* The final mode is 0644 less the umask, set once the file is whole; two
 * writers of one name at once never collide; the sweep takes only
 * temporaries. */
static void test_atomic_modes_and_writers(const char *dir)
{
	char err[600] = "", p[600];
	mode_t old = umask(027);
	CHECK(ra_write_atomic(dir, "m", "m", 1, err, sizeof err) == 0, "write m: %s", err);
	umask(old);
	struct stat st;
	snprintf(p, sizeof p, "%s/m", dir);
	CHECK(stat(p, &st) == 0 && (st.st_mode & 07777) == 0640, "mode %o, want 0640", (unsigned)(st.st_mode & 07777));
	unlink(p);
	enum { WRITES = 300 };
	static const char *const text[2] = {"first writer's whole content", "second writer's whole content"};
	pid_t pid[2];
	for (int w = 0; w < 2; w++)
		if ((pid[w] = fork()) == 0) {
			int bad = 0;
			for (int k = 0; k < WRITES; k++)
				bad += ra_write_atomic(dir, "both", text[w], strlen(text[w]), err, sizeof err) != 0;
			if (bad)
				fprintf(stderr, "writer %d: %d failed: %s\n", w, bad, err);
			_exit(bad ? 1 : 0);
		}
	int ok = 0;
	for (int w = 0; w < 2; w++) {
		int status = -1;
		waitpid(pid[w], &status, 0);
		ok += WIFEXITED(status) && WEXITSTATUS(status) == 0;
	}
	CHECK(ok == 2, "two concurrent writers of one name: both succeed every time (%d of 2)", ok);
	CHECK(is(dir, "both", text[0]) || is(dir, "both", text[1]), "the file is one writer's, whole");
	CHECK(count_temps(dir) == 0, "no temporary left by the writers");
	snprintf(p, sizeof p, "%s/both", dir);
	unlink(p);
	put(dir, ".both.0123456789ab.tmp", "left by a crash");
	put(dir, ".both.tmp", "not a temporary of ours");
	put(dir, ".both.0123456789AB.tmp", "not ours either");
	snprintf(p, sizeof p, "%s/.both.ba9876543210.tmp", dir);
	CHECK(symlink("/nonexistent", p) == 0, "a link named like a temporary");
	CHECK(ra_atomic_sweep(dir, "both") == 1 && count_temps(dir) == 3, "the sweep took the crash's temporary alone");
	unlink(p);
	snprintf(p, sizeof p, "%s/.both.tmp", dir);
	unlink(p);
	snprintf(p, sizeof p, "%s/.both.0123456789AB.tmp", dir);
	unlink(p);
}

/* The state's reader: a FIFO (no writer: a plain open would hang), a link
 * or a directory at result.json is refused at once, naming the path. */
static void test_state_reader(const char *dir)
{
	char err[600], p[600], buf[64];
	struct ra_stored_result r;
	snprintf(p, sizeof p, "%s/result.json", dir);
	CHECK(mkfifo(p, 0600) == 0, "mkfifo result.json");
	alarm(20); /* a hang is a failure, not a stuck test */
	int rc = ra_store_read_result(dir, &r, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, p) && strstr(err, "FIFO"), "FIFO result.json: %d %s", rc, err);
	unlink(p);
	put(dir, "real.json", "{}");
	CHECK(symlink("real.json", p) == 0, "link result.json");
	rc = ra_store_read_result(dir, &r, err, sizeof err);
	CHECK(rc == -ELOOP && strstr(err, p) && strstr(err, "symbolic link"), "linked result.json: %d %s", rc, err);
	unlink(p);
	CHECK(mkdir(p, 0700) == 0, "mkdir result.json");
	rc = ra_store_read_result(dir, &r, err, sizeof err);
	CHECK(rc == -EISDIR && strstr(err, p) && strstr(err, "directory"), "directory result.json: %d %s", rc, err);
	CHECK(ra_read_file(p, buf, sizeof buf, err, sizeof err) == -EISDIR && strstr(err, "is a directory"),
	      "plain reader, a directory: %s", err);
	rmdir(p);
	alarm(0);
	snprintf(p, sizeof p, "%s/real.json", dir);
	unlink(p);
}

static void test_atomic(void)
{
	char dir[] = "/tmp/radalign-atomic-XXXXXX", victim[] = "/tmp/radalign-victim-XXXXXX";
	CHECK(mkdtemp(dir) && mkdtemp(victim), "mkdtemp");
	test_atomic_planted(dir, victim);
	test_atomic_modes_and_writers(dir);
	test_state_reader(dir);
	char p[600];
	snprintf(p, sizeof p, "%s/x", dir);
	unlink(p);
	CHECK(rmdir(dir) == 0 && rmdir(victim) == 0, "only our files were left");
}

static void sample(struct ra_stored_result *r)
{
	memset(r, 0, sizeof *r);
	r->mode = 1, r->verdict = RA_VERDICT_FAIL, r->detail = 4;
	r->pitch_deg = 4.8712345678901234, r->roll_deg = -0.8, r->pitch_sigma_deg = 0.27, r->roll_sigma_deg = 0.09;
	r->tolerance_deg = 1;
	for (int k = 0; k < 6; k++)
		r->calib[k] = 0.1 * k - 0.25;
	for (int k = 0; k < 36; k++)
		r->cov6[k] = 1e-6 * (k % 7);
	r->n_poses = 12, r->n_ground = 1180, r->time = 1797000000;
	strcpy(r->correction, "turn the radar \"down\" by 4.9\\");
}

static void test_store(void)
{
	char dir[] = "/tmp/radalign-store-XXXXXX", err[400];
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	struct ra_stored_result a, b;
	CHECK(ra_store_read_result(dir, &b, err, sizeof err) == -ENOENT, "no result yet: %s", err);
	sample(&a);
	CHECK(ra_store_write_result(dir, &a, err, sizeof err) == 0, "write: %s", err);
	CHECK(ra_store_read_result(dir, &b, err, sizeof err) == 0, "read back: %s", err);
	CHECK(!memcmp(&a, &b, sizeof a), "round trip is exact");
	CHECK(count_temps(dir) == 0, "no temporary left");
	/* the yaw and the curve, measured or not, read back as written */
	struct ra_stored_result y = a;
	y.has_curve = true, y.curve[0] = 18.25, y.curve[1] = -0.0833;
	y.has_yaw = y.yaw_measured = true, y.yaw_status = RA_VERDICT_FAIL, y.yaw_deg = 1.3, y.yaw_sigma_deg = 0.04;
	char yt[8192];
	CHECK(ra_store_format_result(&y, yt, sizeof yt) > 0 && ra_store_parse_result(yt, &b, err, sizeof err) == 0 &&
		      !memcmp(&y, &b, sizeof y),
	      "yaw and curve round trip: %s", err);
	y.yaw_measured = false, y.yaw_status = RA_VERDICT_INCONCLUSIVE, y.yaw_deg = y.yaw_sigma_deg = 0;
	CHECK(ra_store_format_result(&y, yt, sizeof yt) > 0 && ra_store_parse_result(yt, &b, err, sizeof err) == 0 &&
		      !memcmp(&y, &b, sizeof y) && strstr(yt, "\"yaw\": {\"status\": 2}"),
	      "an unmeasured yaw: its status only: %s", err);
	/* the curve's kept terms: written only when there are any, read back */
	CHECK(!strstr(yt, "rcs_curve_terms"), "the paper's curve: no terms key (the file as before)");
	y.curve[2] = -0.0021, y.curve[3] = -1.25;
	CHECK(ra_store_format_result(&y, yt, sizeof yt) > 0 && strstr(yt, "\"rcs_curve_terms\": [-0.002") &&
		      ra_store_parse_result(yt, &b, err, sizeof err) == 0 && !memcmp(&y, &b, sizeof y),
	      "c_phi and c4 round trip: %s", err);
	y.curve[2] = y.curve[3] = 0;
	CHECK(ra_store_format_result(&y, yt, sizeof yt) > 0, "format");
	char *at = strstr(yt, "{\"status\": 2}");
	if (at)
		memcpy(at, "3            ", 13); /* "yaw": 3 */
	CHECK(at && ra_store_parse_result(yt, &b, err, sizeof err) == -EINVAL && strstr(err, "yaw"), "a bad yaw: %s", err);

	/* every truncation of the file is refused with a reason, never half-read */
	char text[8192], path[600];
	int n = ra_store_format_result(&a, text, sizeof text);
	CHECK(n > 0, "format");
	int refused = 0;
	for (int cut = 0; cut < n - 2; cut += 7) {
		char t2[8192];
		memcpy(t2, text, (size_t)cut);
		t2[cut] = 0;
		refused += ra_store_parse_result(t2, &b, err, sizeof err) == -EINVAL;
	}
	CHECK(refused == (n - 3) / 7 + 1, "all %d truncations refused (%d)", (n - 3) / 7 + 1, refused);
	CHECK(ra_store_format_result(&a, text, 100) == -ENOSPC, "small buffer");
	const char *wrong[] = {"{\"schema_version\": 2}", "[]", "{\"schema_version\": 1, \"mode\": 1}"};
	for (int i = 0; i < 3; i++)
		CHECK(ra_store_parse_result(wrong[i], &b, err, sizeof err) == -EINVAL, "wrong %d", i);
	snprintf(path, sizeof path, "%s/result.json", dir);
	FILE *f = fopen(path, "w");
	fputs("{\"schema_version\": 1, \"mode\": 1, \"verdict\": 7}", f);
	fclose(f);
	CHECK(ra_store_read_result(dir, &b, err, sizeof err) == -EINVAL && strstr(err, "verdict"), "bad verdict: %s", err);

	uint8_t st[5] = {0x2f, 0, 0x50, 9, 255}, st2[5];
	CHECK(ra_store_read_dtc(dir, st2, 5, err, sizeof err) == -ENOENT, "no dtc yet");
	CHECK(ra_store_write_dtc(dir, st, 5, err, sizeof err) == 0, "dtc write: %s", err);
	CHECK(ra_store_read_dtc(dir, st2, 5, err, sizeof err) == 0 && !memcmp(st, st2, 5), "dtc round trip: %s", err);
	CHECK(ra_store_read_dtc(dir, st2, 4, err, sizeof err) == -EINVAL, "dtc count differs");
	CHECK(ra_store_parse_dtc("{\"schema_version\": 1, \"status\": [1, 2.5]}", st2, 2, err, sizeof err) == -EINVAL,
	      "fractional status");

	/* the atomic writer's errors */
	CHECK(ra_write_atomic("/nonexistent-dir", "x", "a", 1, err, sizeof err) == -ENOENT &&
		      strstr(err, "/nonexistent-dir"),
	      "missing dir: %s", err);
	char big[64];
	snprintf(path, sizeof path, "%s/big", dir);
	CHECK(ra_write_atomic(dir, "big", "0123456789", 10, err, sizeof err) == 0, "write big");
	CHECK(ra_read_file(path, big, 5, err, sizeof err) == -EFBIG, "too big refused");
	CHECK(ra_read_file(path, big, 11, err, sizeof err) == 10 && !strcmp(big, "0123456789"), "exact fit");
	unlink(path);
	snprintf(path, sizeof path, "%s/dtc.json", dir);
	unlink(path);
	snprintf(path, sizeof path, "%s/result.json", dir);
	unlink(path);
	CHECK(rmdir(dir) == 0, "only our files were left");
}

/* kill -9 at random moments while a child rewrites result.json between two
 * contents: every time, the file reads back whole as one of them */
static void test_kill_mid_write(void)
{
	char dir[] = "/tmp/radalign-kill-XXXXXX", err[400];
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	struct ra_stored_result a, b, got;
	sample(&a);
	sample(&b);
	b.pitch_deg = -1.25, b.verdict = RA_VERDICT_PASS, b.n_poses = 99;
	CHECK(ra_store_write_result(dir, &a, err, sizeof err) == 0, "first write");
	int whole = 0, kills = 40;
	for (int i = 0; i < kills; i++) {
		pid_t p = fork();
		if (p == 0) {
			for (unsigned k = 0;; k++)
				ra_store_write_result(dir, k & 1 ? &a : &b, err, sizeof err);
		}
		struct timespec ts = {0, 1000000L + (long)(rand() % 20) * 500000L};
		nanosleep(&ts, NULL);
		kill(p, SIGKILL);
		waitpid(p, NULL, 0);
		if (ra_store_read_result(dir, &got, err, sizeof err) == 0 &&
		    (!memcmp(&got, &a, sizeof got) || !memcmp(&got, &b, sizeof got)))
			whole++;
		else
			fprintf(stderr, "after kill %d: %s\n", i, err);
	}
	CHECK(whole == kills, "%d of %d kills left a whole result", whole, kills);
	/* a kill between create and rename leaves at most its own temporary
	 * (one per kill), which the sweep (the daemon's, at start) removes */
	int left = count_temps(dir);
	CHECK(left <= kills && ra_atomic_sweep(dir, "result.json") == left && count_temps(dir) == 0,
	      "%d temporaries left, swept", left);
	char path[600];
	snprintf(path, sizeof path, "%s/result.json", dir);
	unlink(path);
	CHECK(rmdir(dir) == 0, "only our files were left");
}

static void test_status_frame(void)
{
	struct ra_status_frame s = {.state = RA_STATE_DONE, .verdict = RA_VERDICT_FAIL, .radar_ok = true,
				    .lidar_ok = false, .progress = 100, .have_angles = true, .pitch_deg = 4.875,
				    .roll_deg = -0.8, .detail = 4, .counter = 17};
	uint8_t d[8];
	ra_status_frame_encode(&s, d);
	const uint8_t want[8] = {0x54, 100, 0xE8, 0x01, 0xB0, 0xFF, 4, 1};
	CHECK(!memcmp(d, want, 8), "encoding %02x %02x %02x %02x %02x %02x %02x %02x", d[0], d[1], d[2], d[3], d[4], d[5],
	      d[6], d[7]);
	struct ra_status_frame b;
	CHECK(ra_status_frame_decode(d, 8, &b) == 0 && b.state == RA_STATE_DONE && b.verdict == RA_VERDICT_FAIL &&
		      b.radar_ok && !b.lidar_ok && b.have_angles && fabs(b.pitch_deg - 4.88) < 1e-9 &&
		      fabs(b.roll_deg + 0.8) < 1e-9 && b.counter == 1,
	      "decode");
	s.have_angles = false;
	s.verdict = (enum ra_verdict_status)9; /* not a verdict: sent as none */
	ra_status_frame_encode(&s, d);
	CHECK(d[2] == 0x00 && d[3] == 0x80 && ((d[0] >> 4) & 3) == 3, "no angles, verdict none");
	CHECK(ra_status_frame_decode(d, 8, &b) == 0 && !b.have_angles && b.verdict == RA_VERDICT_NONE, "decode none");
	s.have_angles = true, s.pitch_deg = 1e6, s.roll_deg = NAN;
	ra_status_frame_encode(&s, d);
	/* a NaN is "not available" (0x8000), never a real-looking -327.67 */
	CHECK(d[2] == 0xFF && d[3] == 0x7F && d[4] == 0x00 && d[5] == 0x80, "saturates, NaN is 'not available'");
	CHECK(ra_status_frame_decode(d, 8, &b) == 0 && b.have_angles && fabs(b.pitch_deg - 327.67) < 1e-9 &&
		      isnan(b.roll_deg),
	      "decode: pitch saturated, roll not available");
	s.pitch_deg = -1e6, s.roll_deg = -327.675;
	ra_status_frame_encode(&s, d);
	CHECK(d[2] == 0x01 && d[3] == 0x80 && d[4] == 0x01 && d[5] == 0x80, "saturates at -327.67, not at the code");
	CHECK(ra_status_frame_decode(d, 7, &b) == -EINVAL, "short");
	d[0] = 0x0f;
	CHECK(ra_status_frame_decode(d, 8, &b) == -EINVAL, "bad state");
}

/* The yaw frame (diag/status_frame.h): its bytes, what it says of each
 * kind of stored result (as DID 0xA105 does), its id. */
static void test_yaw_frame(void)
{
	struct ra_uds_status st = {.have_result = true, .validity = RA_RESULT_CURRENT, .has_yaw = true,
				   .yaw_status = RA_VERDICT_FAIL, .yaw_deg = 1.246, .yaw_sigma_deg = 0.0412};
	struct ra_yaw_frame y, b;
	uint8_t d[8];
	ra_yaw_frame_from_status(&st, &y);
	y.counter = 21;
	ra_yaw_frame_encode(&y, d);
	const uint8_t want[8] = {0x7D, 0x00, 0x04, 0x00, 0x04, 0, 0, 0x05};
	CHECK(!memcmp(d, want, 8), "yaw encoding %02x %02x %02x %02x %02x %02x %02x %02x", d[0], d[1], d[2], d[3], d[4],
	      d[5], d[6], d[7]);
	CHECK(ra_yaw_frame_decode(d, 8, &b) == 0 && b.status == RA_YAW_FRAME_MEASURED && b.verdict == RA_VERDICT_FAIL &&
		      fabs(b.yaw_deg - 1.25) < 1e-9 && fabs(b.sigma_deg - 0.04) < 1e-9 && b.counter == 5 &&
		      b.result_state == RA_RESULT_CURRENT,
	      "yaw decode");
	st.yaw_deg = -2.994, st.yaw_sigma_deg = 1e6, st.yaw_status = RA_VERDICT_PASS;
	ra_yaw_frame_from_status(&st, &y);
	ra_yaw_frame_encode(&y, d);
	CHECK(d[0] == 0xD5 && d[1] == 0xFE && d[2] == 0xFE && d[3] == 0xFF && d[4] == 0x00, "negative yaw, sigma saturated");
	/* a previous result: the angle stays, the verdict is none (never an old PASS) */
	st.validity = RA_RESULT_PREVIOUS;
	ra_yaw_frame_from_status(&st, &y);
	ra_yaw_frame_encode(&y, d);
	CHECK(d[0] == 0xD5 && ((d[4] >> 2) & 3) == 3 && ((d[7] >> 4) & 3) == RA_RESULT_PREVIOUS, "previous: %02x %02x",
	      d[4], d[7]);
	/* the drive could not give it: no angle, INCONCLUSIVE */
	st.validity = RA_RESULT_CURRENT, st.yaw_status = RA_VERDICT_INCONCLUSIVE, st.yaw_deg = st.yaw_sigma_deg = NAN;
	ra_yaw_frame_from_status(&st, &y);
	ra_yaw_frame_encode(&y, d);
	CHECK(d[0] == 0x00 && d[1] == 0x80 && d[2] == 0xFF && d[3] == 0xFF && d[4] == (1 | 2 << 2), "inconclusive: %02x",
	      d[4]);
	/* no radial velocity (has_yaw false: its yaw_status is meaningless) */
	st.has_yaw = false, st.yaw_status = RA_VERDICT_PASS, st.yaw_deg = 0.5, st.yaw_sigma_deg = 0.1;
	ra_yaw_frame_from_status(&st, &y);
	ra_yaw_frame_encode(&y, d);
	CHECK(d[1] == 0x80 && d[3] == 0xFF && d[4] == (2 | 3 << 2), "not measured: %02x", d[4]);
	st.have_result = false, st.has_yaw = true;
	ra_yaw_frame_from_status(&st, &y);
	ra_yaw_frame_encode(&y, d);
	CHECK(d[1] == 0x80 && d[4] == (3 | 3 << 2) && ((d[7] >> 4) & 3) == RA_RESULT_NONE, "no result: %02x %02x", d[4],
	      d[7]);
	CHECK(ra_yaw_frame_decode(d, 7, &b) == -EINVAL, "yaw: short");
	d[7] = 0x30;
	CHECK(ra_yaw_frame_decode(d, 8, &b) == -EINVAL, "yaw: result state 3");
	d[7] = 0, d[5] = 0xAB; /* reserved bits: a later sender's, not an error */
	CHECK(ra_yaw_frame_decode(d, 8, &b) == 0, "yaw: reserved bits ignored");

	uint32_t id = 0;
	CHECK(ra_yaw_frame_id(0x5A0, &id) == 0 && id == 0x5A1, "yaw id 0x%X", (unsigned)id);
	CHECK(ra_yaw_frame_id(0x7FF, &id) == -EINVAL, "no 11-bit id after 0x7FF");
	CHECK(ra_yaw_frame_id(0x7FF | RA_CAN_EFF, &id) == 0 && id == (0x800 | RA_CAN_EFF), "29-bit 0x7FF + 1");
	CHECK(ra_yaw_frame_id(0x1FFFFFFF | RA_CAN_EFF, &id) == -EINVAL, "no 29-bit id after 0x1FFFFFFF");
}

/* radalignd's configuration check (start-up, SIGHUP, --check-config): the
 * yaw frame's id (status id + 1) must exist and be no UDS id. */
static void test_yaw_frame_config(void)
{
	static const struct {
		const char *daemon, *want; /* want NULL: valid */
	} cases[] = {
		{"{\"status_frame\": {\"id\": \"0x5A0\"}}", NULL},
		{"{\"status_frame\": {\"id\": \"0x7AF\"}}", "the yaw frame's id 0x7B0 (id + 1) is also a UDS id"},
		{"{\"status_frame\": {\"id\": \"0x7DE\"}}", "the yaw frame's id 0x7DF (id + 1) is also a UDS id"},
		{"{\"status_frame\": {\"id\": \"0x7FF\"}}", "0x7FF is the last 11-bit id"},
		{"{\"status_frame\": {\"id\": \"0x1FFFFFFF\"}}", "0x1FFFFFFF is the last 29-bit id"},
		{"{\"status_frame\": {\"id\": \"0x18FF10AA\"}}", NULL},
	};
	char path[] = "/tmp/radalign-yawid-XXXXXX";
	int fd = mkstemp(path);
	CHECK(fd >= 0, "mkstemp");
	close(fd);
	for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
		FILE *f = fopen(path, "w");
		fprintf(f, "{\"radar\": {\"layout\": \"srr208\"}, \"daemon\": %s}", cases[k].daemon);
		fclose(f);
		static struct ra_config c;
		char err[600] = "";
		int rc = ra_daemon_check_config(path, &c, err, sizeof err);
		if (cases[k].want)
			CHECK(rc == -EINVAL && strstr(err, cases[k].want) && strstr(err, "daemon.status_frame.id"),
			      "%s: %d %s", cases[k].daemon, rc, err);
		else
			CHECK(rc == 0, "%s: %s", cases[k].daemon, err);
	}
	unlink(path);
}

static void test_notify(void)
{
	char path[108];
	snprintf(path, sizeof path, "/tmp/radalign-notify-%d", (int)getpid());
	int fd = socket(AF_UNIX, SOCK_DGRAM, 0);
	struct sockaddr_un a = {.sun_family = AF_UNIX};
	strcpy(a.sun_path, path);
	unlink(path);
	CHECK(bind(fd, (struct sockaddr *)&a, sizeof a) == 0, "bind");
	struct ra_notify n;
	unsetenv("NOTIFY_SOCKET");
	CHECK(ra_notify_open(&n) == 0 && n.fd == -1 && ra_notify_send(&n, "READY=1") == 0, "no-op without systemd");
	setenv("NOTIFY_SOCKET", path, 1);
	setenv("WATCHDOG_USEC", "4000000", 1);
	unsetenv("WATCHDOG_PID");
	CHECK(ra_notify_open(&n) == 0 && n.fd >= 0 && n.watchdog_usec == 4000000, "open");
	CHECK(ra_notify_send(&n, "READY=1") == 0, "send");
	CHECK(ra_notify_status(&n, "collecting\n%d poses", 3) == 0, "status");
	char buf[256];
	ssize_t r = recv(fd, buf, sizeof buf - 1, 0);
	buf[r > 0 ? r : 0] = 0;
	CHECK(!strcmp(buf, "READY=1"), "got '%s'", buf);
	r = recv(fd, buf, sizeof buf - 1, 0);
	buf[r > 0 ? r : 0] = 0;
	CHECK(!strcmp(buf, "STATUS=collecting 3 poses"), "got '%s'", buf);
	ra_notify_close(&n);
	setenv("WATCHDOG_PID", "1", 1);
	CHECK(ra_notify_open(&n) == 0 && n.watchdog_usec == 0, "watchdog for another pid ignored");
	ra_notify_close(&n);
	setenv("NOTIFY_SOCKET", "relative", 1);
	CHECK(ra_notify_open(&n) == -EINVAL && ra_notify_send(&n, "X=1") == 0, "bad socket name refused, sends skipped");
	unsetenv("NOTIFY_SOCKET");
	close(fd);
	unlink(path);
}

int main(void)
{
	test_config();
	test_store();
	test_kill_mid_write();
	test_atomic();
	test_status_frame();
	test_yaw_frame();
	test_yaw_frame_config();
	test_notify();
	return t_finish();
}
