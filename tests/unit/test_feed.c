/* SPDX-License-Identifier: Apache-2.0 */
/* The feeder (core/feed.h) over scripted sources: items in time order (ties:
 * the radar first), a bounded step, a paced source that is only paused
 * (waited for with its due time), the end. And the seal (ra_core_seal): the
 * registrar takes no more input after it, the revolutions give the ground
 * only, a reset undoes it; the collection's rule on the data clock. */
#include "harness.h"
#include "core/feed.h"

#include <errno.h>
#include <string.h>

/* A source that plays a script of times (ms); a negative entry: -EAGAIN once. */
struct script {
	const int *t;
	size_t n, i;
};

static int script_next(struct script *s, int64_t *t_ns)
{
	if (s->i >= s->n)
		return -ENODATA;
	int v = s->t[s->i++];
	if (v < 0)
		return -EAGAIN;
	*t_ns = (int64_t)v * 1000000;
	return 0;
}

static int can_read(struct ra_can_source *s, struct ra_can_frame *f)
{
	return script_next(s->priv, &f->t_ns);
}
static int lidar_read(struct ra_lidar_source *s, struct ra_lidar_packet *p)
{
	p->len = 0; /* not a data packet: the core would ignore it */
	return script_next(s->priv, &p->t_ns);
}
static int no_fd_can(const struct ra_can_source *s) { (void)s; return -1; }
static int no_fd_lidar(const struct ra_lidar_source *s) { (void)s; return -1; }
static int64_t due_can(const struct ra_can_source *s) { (void)s; return 7000; }
static int64_t due_lidar(const struct ra_lidar_source *s) { (void)s; return 5000; }
static void close_can(struct ra_can_source *s) { (void)s; }
static void close_lidar(struct ra_lidar_source *s) { (void)s; }

static const struct ra_can_source_ops can_ops = {"script", can_read, no_fd_can, due_can, close_can};
static const struct ra_lidar_source_ops lidar_ops = {"script", lidar_read, no_fd_lidar, due_lidar, close_lidar};

/* what the sink saw: 'c' or 'l' and the time in ms */
static char seen[64];
static int seen_t[64];
static size_t n_seen;

static void sink_can(void *ctx, const struct ra_can_frame *f)
{
	(void)ctx;
	seen[n_seen] = 'c', seen_t[n_seen++] = (int)(f->t_ns / 1000000);
}
static void sink_lidar(void *ctx, const struct ra_lidar_packet *p)
{
	(void)ctx;
	seen[n_seen] = 'l', seen_t[n_seen++] = (int)(p->t_ns / 1000000);
}

static void test_merge(void)
{
	static const int tc[] = {10, 20, -1, 30, 50}, tl[] = {5, 20, 25, -1, -1, 60};
	struct script sc = {tc, 5, 0}, sl = {tl, 6, 0};
	struct ra_can_source can = {.ops = &can_ops, .priv = &sc};
	struct ra_lidar_source lidar = {.ops = &lidar_ops, .priv = &sl};
	struct ra_feed_sink sink = {sink_can, sink_lidar, NULL};
	struct ra_feed f;
	ra_feed_init(&f, NULL, &can, &lidar, &sink);
	n_seen = 0;
	int64_t due = 0;
	/* a bounded step: two items, then more */
	CHECK(ra_feed_step(&f, 2, &due) == RA_FEED_MORE, "two items, more to come");
	CHECK(n_seen == 2 && seen[0] == 'l' && seen_t[0] == 5 && seen[1] == 'c' && seen_t[1] == 10, "5 l, 10 c");
	/* 20 c before 20 l (a tie: the radar first); then the radar pauses and
	 * is waited for, though the LiDAR holds 20 l: the radar may have earlier */
	CHECK(ra_feed_step(&f, 100, &due) == RA_FEED_WAIT, "the paused radar is waited for");
	CHECK(due == 7000, "the radar's due time: %lld", (long long)due);
	CHECK(n_seen == 3 && seen[2] == 'c' && seen_t[2] == 20, "20 c, and 20 l held");
	/* the LiDAR pauses twice: waited for with its due time */
	int waits = 0;
	enum ra_feed_status st;
	while ((st = ra_feed_step(&f, 100, &due)) != RA_FEED_ENDED)
		waits += st == RA_FEED_WAIT && due == 5000;
	CHECK(waits == 2, "the paused LiDAR waited for twice (%d)", waits);
	static const char want[] = "lccllccl";
	static const int want_t[] = {5, 10, 20, 20, 25, 30, 50, 60};
	CHECK(n_seen == 8 && memcmp(seen, want, 8) == 0, "the order: %.*s", (int)n_seen, seen);
	for (size_t i = 0; i < 8 && i < n_seen; i++)
		CHECK(seen_t[i] == want_t[i], "item %zu at %d ms", i, seen_t[i]);
	CHECK(ra_feed_step(&f, 100, &due) == RA_FEED_ENDED, "ended stays ended");
	ra_feed_free(&f);
}

static void test_seal(void)
{
	static struct ra_core core;
	struct ra_config cfg;
	char err[400];
	CHECK(ra_core_open_config(&core, "systemd/radalign.json", &cfg, err, sizeof err) == 0, "core: %s", err);
	CHECK(!core.sealed && !core.ground_only, "open at the start");
	unsigned long cycles = core.reg.stats.cycles;
	struct ra_radar_cycle c;
	memset(&c, 0, sizeof c);
	ra_reg_cycle(&core.reg, &c);
	CHECK(core.reg.stats.cycles == cycles + 1, "the registrar takes cycles before the seal");
	ra_core_seal(&core);
	/* a radar frame after the seal: decoded and counted by the core, not registered */
	cycles = core.reg.stats.cycles;
	core.cycle.n = 0;
	ra_core_finish(&core);
	CHECK(core.reg.stats.cycles == cycles, "the end of data after the seal registers nothing");
	CHECK(core.sealed && core.ground_only, "sealed: ground only");
	size_t groups = core.reg.n_groups;
	ra_core_seal(&core); /* idempotent */
	CHECK(core.reg.n_groups == groups, "a second seal does nothing");
	/* the collection's rule on the data clock */
	CHECK(!ra_core_collect_over(&core), "no data: not over");
	core.clock_started = true;
	core.t_begin = core.t_last_pose = 1000;
	core.t_now = 1000 + cfg.daemon.collect_idle_s + 1;
	CHECK(!ra_core_collect_over(&core), "idle, but too few poses: not over");
	core.t_now = 1000 + cfg.daemon.collect_timeout_s;
	CHECK(ra_core_collect_over(&core), "the collection's timeout");
	core.reg.n_out = cfg.daemon.min_poses;
	core.t_last_pose = 1500;
	core.t_now = 1500 + cfg.daemon.collect_idle_s - 0.01;
	CHECK(!ra_core_collect_over(&core), "enough poses, not idle long enough");
	core.t_now = 1500 + cfg.daemon.collect_idle_s;
	CHECK(ra_core_collect_over(&core), "enough poses and idle");
	CHECK(ra_core_collect_end(&core) == 0.0, "no accepted group: the collection ends at the epoch, every revolution after it (%g)", ra_core_collect_end(&core));
	/* a routine started mid-stream: a radar cycle half received, the LiDAR's
	 * last azimuth and its decided model are the old stream's */
	core.radar.in_cycle = true;
	core.radar.cur.n = 3;
	core.velo.have_prev = true;
	core.velo.autodet.fixed = RA_VELO_HDL32E;
	ra_core_reset(&core);
	CHECK(!core.sealed && !core.ground_only && !core.clock_started && core.reg.n_out == 0, "a reset opens it again");
	CHECK(!core.radar.in_cycle && core.radar.cur.n == 0, "a reset forgets the radar cycle in progress");
	CHECK(!core.velo.have_prev && core.velo.autodet.fixed == RA_VELO_MODEL_AUTO && core.velo.model == RA_VELO_MODEL_AUTO,
	      "a reset: the LiDAR decoder as a fresh core's (its model decided again)");
	ra_core_free(&core);
}

/* Scripts in ns for the live order: -1 is -EAGAIN once (the socket empty). */
struct nscript {
	const int64_t *t;
	size_t n, i;
};

static int ns_next(struct nscript *s, int64_t *t_ns)
{
	if (s->i >= s->n)
		return -ENODATA;
	int64_t v = s->t[s->i++];
	if (v < 0)
		return -EAGAIN;
	*t_ns = v;
	return 0;
}

static int ns_can_read(struct ra_can_source *s, struct ra_can_frame *f) { return ns_next(s->priv, &f->t_ns); }
static int ns_lidar_read(struct ra_lidar_source *s, struct ra_lidar_packet *p)
{
	p->len = 0;
	return ns_next(s->priv, &p->t_ns);
}
static int64_t no_due_can(const struct ra_can_source *s) { (void)s; return -1; }
static int64_t no_due_lidar(const struct ra_lidar_source *s) { (void)s; return -1; }
static const struct ra_can_source_ops ns_can_ops = {"ns", ns_can_read, no_fd_can, no_due_can, close_can};
static const struct ra_lidar_source_ops ns_lidar_ops = {"ns", ns_lidar_read, no_fd_lidar, no_due_lidar, close_lidar};

static char got[16];
static int64_t got_t[16];
static size_t n_got;
static void got_can(void *ctx, const struct ra_can_frame *f)
{
	(void)ctx;
	got[n_got] = 'c', got_t[n_got++] = f->t_ns;
}
static void got_lidar(void *ctx, const struct ra_lidar_packet *p)
{
	(void)ctx;
	got[n_got] = 'l', got_t[n_got++] = p->t_ns;
}

/* Live, a frame read after the LiDAR's newer packet (its socket was empty a
 * moment before) and a tie the LiDAR won: stamped so that the merge of what
 * live delivered (radalign check on the daemon's recording) gives back the
 * very order live delivered it in. Before, the recording merged to another. */
static void test_live_order(void)
{
	const int64_t ms = 1000000;
	const int64_t tc[] = {-1, 10 * ms, -1, 30 * ms, 40 * ms + 400}, tl[] = {20 * ms, 30 * ms, 35 * ms};
	struct nscript sc = {tc, 5, 0}, sl = {tl, 3, 0};
	struct ra_can_source can = {.ops = &ns_can_ops, .priv = &sc};
	struct ra_lidar_source lidar = {.ops = &ns_lidar_ops, .priv = &sl};
	struct ra_feed_sink sink = {got_can, got_lidar, NULL};
	struct ra_feed f;
	ra_feed_init(&f, NULL, &can, &lidar, &sink);
	ra_feed_set_live(&f);
	n_got = 0;
	int64_t due;
	for (int k = 0; k < 10 && ra_feed_step(&f, 1, &due) == RA_FEED_MORE; k++)
		;
	CHECK(n_got == 6 && !memcmp(got, "lclclc", 6), "live order %.*s", (int)n_got, got);
	CHECK(got_t[1] == 20 * ms + 1000 && got_t[3] == 30 * ms + 1000, "late and tied frames: the next microsecond (%lld, %lld)",
	      (long long)got_t[1], (long long)got_t[3]);
	CHECK(got_t[5] == 40 * ms, "stamps to the microsecond (%lld)", (long long)got_t[5]);
	CHECK(f.live_restamped == 2 && f.live_shift_max_ns == 10 * ms + 1000, "restamped %llu, at most %lld ns",
	      (unsigned long long)f.live_restamped, (long long)f.live_shift_max_ns);
	ra_feed_free(&f);

	/* what was delivered, per source, merged as radalign check merges a recording */
	int64_t rc_[6], rl[6];
	size_t nc = 0, nl = 0;
	char live[8];
	memcpy(live, got, 6);
	for (size_t i = 0; i < 6; i++) {
		if (got[i] == 'c')
			rc_[nc++] = got_t[i];
		else
			rl[nl++] = got_t[i];
	}
	int64_t want[6];
	memcpy(want, got_t, sizeof want);
	struct nscript rc2 = {rc_, nc, 0}, rl2 = {rl, nl, 0};
	can.priv = &rc2, lidar.priv = &rl2;
	ra_feed_init(&f, NULL, &can, &lidar, &sink);
	n_got = 0;
	CHECK(ra_feed_step(&f, 100, &due) == RA_FEED_ENDED, "the recording replays to its end");
	CHECK(n_got == 6 && !memcmp(got, live, 6) && !memcmp(got_t, want, sizeof want), "the recording merges back to %.6s (%.*s)",
	      live, (int)n_got, got);
	ra_feed_free(&f);
}

int main(void)
{
	test_merge();
	test_live_order();
	test_seal();
	return t_finish();
}
