/* The feeder (see feed.h) and the file runner over it: the radar log, the
 * LiDAR capture and the camera's frames merged by their timestamps. */
#include "core/feed.h"
#include "radalign/can_drivers.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "util/sort.h"

void ra_feed_init(struct ra_feed *f, struct ra_core *core, struct ra_can_source *can, struct ra_lidar_source *lidar,
		  const struct ra_feed_sink *sink)
{
	memset(f, 0, sizeof *f);
	f->core = core;
	f->can = can;
	f->lidar = lidar;
	if (sink)
		f->sink = *sink;
	f->can_ended = !can;
	f->lidar_ended = !lidar;
}

void ra_feed_set_live(struct ra_feed *f)
{
	f->live = true;
}

void ra_feed_free(struct ra_feed *f)
{
	free(f->cam.f);
	f->cam.f = NULL;
	f->cam.n = f->cam.next = 0;
}

/* as many frames as frames.csv has lines */
static int camera_frames(struct ra_feed_camera *ci, const char *p, char *err, size_t len)
{
	FILE *fp = fopen(p, "r");
	if (!fp) {
		int rc = -errno;
		snprintf(err, len, "%s: %s", p, strerror(errno));
		return rc;
	}
	size_t lines = 1;
	for (int ch; (ch = getc(fp)) != EOF;)
		lines += ch == '\n';
	fclose(fp);
	ci->f = calloc(lines, sizeof *ci->f);
	if (!ci->f) {
		snprintf(err, len, "%s: out of memory for %zu frames", p, lines);
		return -ENOMEM;
	}
	int rc = ra_camera_frames_read(p, ci->f, lines, &ci->n, err, len);
	if (!rc && ci->n == 0) {
		snprintf(err, len, "%s: no frames", p);
		rc = -EINVAL;
	}
	return rc;
}

/* the frame period: the median step (a dropped frame does not count) */
static int camera_period(const struct ra_feed_camera *ci, double *dt, char *err, size_t len)
{
	*dt = 0.1;
	if (ci->n < 2)
		return 0;
	double *d = malloc((ci->n - 1) * sizeof *d);
	if (!d) {
		snprintf(err, len, "out of memory");
		return -ENOMEM;
	}
	for (size_t i = 1; i < ci->n; i++)
		d[i - 1] = ci->f[i].t - ci->f[i - 1].t;
	qsort(d, ci->n - 1, sizeof *d, ra_cmp_double);
	*dt = d[(ci->n - 1) / 2];
	free(d);
	return 0;
}

int ra_feed_camera_open(struct ra_feed *f, const char *dir, char *err, size_t len)
{
	struct ra_feed_camera *ci = &f->cam;
	char p[4200];
	struct stat sb;
	snprintf(p, sizeof p, "%s/camera/frames.csv", dir);
	if (stat(p, &sb) == 0)
		snprintf(ci->dir, sizeof ci->dir, "%s/camera", dir);
	else
		snprintf(ci->dir, sizeof ci->dir, "%s", dir);
	struct ra_camera_intrinsics K;
	snprintf(p, sizeof p, "%s/intrinsics.json", ci->dir);
	int rc = ra_camera_intrinsics_read(p, &K, err, len);
	if (rc)
		return rc;
	snprintf(p, sizeof p, "%s/frames.csv", ci->dir);
	double dt;
	if ((rc = camera_frames(ci, p, err, len)) || (rc = camera_period(ci, &dt, err, len))) {
		ra_feed_free(f);
		return rc;
	}
	char e2[400];
	if ((rc = ra_core_camera_init(f->core, &K, dt, e2, sizeof e2))) {
		snprintf(err, len, "%s: %s", ci->dir, e2);
		ra_feed_free(f);
	}
	return rc;
}

/* The next frame: read into the core's buffer and given to it, or skipped. */
static void camera_frame(struct ra_core *core, struct ra_feed_camera *ci)
{
	const struct ra_camera_frame *fr = &ci->f[ci->next++];
	char p[4200], why[160];
	unsigned w = 0, h = 0;
	snprintf(p, sizeof p, "%s/%s", ci->dir, fr->file);
	int rc = ra_camera_image_read(p, core->image, (size_t)core->K.width * core->K.height, &w, &h, why, sizeof why);
	if (rc == 0 && (w != core->K.width || h != core->K.height))
		rc = -ENOSPC;
	if (rc == -ENOSPC) {
		char r[200];
		snprintf(r, sizeof r, "%s: %u x %u pixels, the intrinsics say %u x %u", fr->file, w, h, core->K.width,
			 core->K.height);
		ra_core_camera_skip(core, RA_CAM_WRONG_SIZE, r);
	} else if (rc) {
		char r[300];
		snprintf(r, sizeof r, "%s: %s", fr->file, why);
		ra_core_camera_skip(core, RA_CAM_UNREADABLE, r);
	} else {
		ra_core_camera(core, fr->t, core->image, w, h, w);
	}
}

/* Each source's next item, when it has one ready; a paused source stays
 * neither held nor ended. */
static void refill(struct ra_feed *f)
{
	if (!f->have_frame && !f->can_ended) {
		int rc = f->can->ops->read(f->can, &f->frame);
		if (rc == 0)
			f->have_frame = true;
		else if (rc != -EAGAIN && !f->live)
			f->can_ended = true;
	}
	if (!f->have_pkt && !f->lidar_ended) {
		int rc = f->lidar->ops->read(f->lidar, &f->pkt);
		if (rc == 0)
			f->have_pkt = true;
		else if (rc != -EAGAIN && !f->live)
			f->lidar_ended = true;
	}
}

/* The earliest due of the paused sources, -1 when none says. */
static int64_t paused_due(const struct ra_feed *f, bool can_wait, bool lidar_wait)
{
	int64_t due = -1, a = can_wait ? f->can->ops->next_due_ns(f->can) : -1;
	int64_t b = lidar_wait ? f->lidar->ops->next_due_ns(f->lidar) : -1;
	if (a >= 0)
		due = a;
	if (b >= 0 && (due < 0 || b < due))
		due = b;
	return due;
}

/* One item to its place: the earliest of the three (ties: radar, LiDAR, camera). */
static void feed_one(struct ra_feed *f)
{
	double tf = f->have_frame ? f->frame.t_ns / 1e9 : INFINITY, tp = f->have_pkt ? f->pkt.t_ns / 1e9 : INFINITY;
	double tc = f->cam.next < f->cam.n ? f->cam.f[f->cam.next].t : INFINITY;
	if (f->have_frame && (!f->have_pkt || f->frame.t_ns <= f->pkt.t_ns) && tf <= tc) {
		f->have_frame = false;
		if (f->sink.can)
			f->sink.can(f->sink.ctx, &f->frame);
		else
			ra_core_can(f->core, &f->frame);
	} else if (f->have_pkt && tp <= tc) {
		f->have_pkt = false;
		if (f->sink.lidar)
			f->sink.lidar(f->sink.ctx, &f->pkt);
		else
			ra_core_lidar(f->core, &f->pkt);
	} else {
		camera_frame(f->core, &f->cam);
	}
}

enum ra_feed_status ra_feed_step(struct ra_feed *f, unsigned max_items, int64_t *due_ns)
{
	for (unsigned k = 0; k < max_items; k++) {
		refill(f);
		if (f->live) {
			if (!f->have_frame && !f->have_pkt) {
				*due_ns = -1;
				return RA_FEED_WAIT;
			}
			feed_one(f);
			continue;
		}
		/* a source that is only paused may hold the earliest item: wait for it */
		bool can_wait = !f->have_frame && !f->can_ended, lidar_wait = !f->have_pkt && !f->lidar_ended;
		if (can_wait || lidar_wait) {
			*due_ns = paused_due(f, can_wait, lidar_wait);
			return RA_FEED_WAIT;
		}
		if (!f->have_frame && !f->have_pkt && f->cam.next >= f->cam.n)
			return RA_FEED_ENDED;
		feed_one(f);
	}
	return RA_FEED_MORE;
}

/* The recordings, read as fast as they can be. */
static void run_to_end(struct ra_feed *f)
{
	int64_t due;
	while (ra_feed_step(f, 4096, &due) != RA_FEED_ENDED)
		;
}

int ra_core_run_session(struct ra_core *core, const char *can, const char *lidar, const char *camera, char *err,
			size_t len)
{
	struct ra_can_source cs;
	struct ra_lidar_source ls;
	struct ra_candump_opts co = {0};
	struct ra_pcap_opts po = {.dst_port = RA_VELO_DATA_PORT};
	int rc = ra_candump_open(&cs, can, &co);
	if (rc) {
		snprintf(err, len, "%s: %s", can, strerror(-rc));
		return rc;
	}
	char e2[256];
	if (lidar && (rc = ra_pcap_open(&ls, lidar, &po, e2, sizeof e2))) {
		snprintf(err, len, "%s: %s", lidar, e2);
		cs.ops->close(&cs);
		return rc;
	}
	struct ra_feed f;
	ra_feed_init(&f, core, &cs, lidar ? &ls : NULL, NULL);
	if (!camera || !(rc = ra_feed_camera_open(&f, camera, err, len))) {
		run_to_end(&f);
		ra_core_finish(core);
		core->stats.bad_log_lines = cs.stats.bad_lines;
	}
	ra_feed_free(&f);
	cs.ops->close(&cs);
	if (lidar)
		ls.ops->close(&ls);
	return rc;
}

int ra_core_run_files(struct ra_core *core, const char *can, const char *lidar, char *err, size_t len)
{
	return ra_core_run_session(core, can, lidar, NULL, err, len);
}
