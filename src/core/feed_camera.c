/* SPDX-License-Identifier: Apache-2.0 */
/* The feeder's camera half and the file runner over the feeder (radalign
 * check, register, the tests): in libradalign-camera.a with the camera's
 * detection (OpenCV), never in radalignd. */
#include "core/feed.h"
#include "radalign/can_drivers.h"

#include <arpa/inet.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "util/sort.h"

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
		return rc;
	}
	ci->frame = camera_frame;
	return 0;
}

/* The recordings, read as fast as they can be. */
static void run_to_end(struct ra_feed *f)
{
	int64_t due;
	while (ra_feed_step(f, 4096, &due) != RA_FEED_ENDED)
		;
}

/* daemon.lidar_source as the replay's filter (host order; 0: any). */
static uint32_t lidar_source_addr(const struct ra_config *cfg)
{
	struct in_addr a;
	if (!cfg->daemon.lidar_source[0] || inet_pton(AF_INET, cfg->daemon.lidar_source, &a) != 1)
		return 0;
	return ntohl(a.s_addr);
}

/* Two LiDARs in one capture are not one stream: with no source chosen,
 * datagrams from more than one are refused, each source with its count.
 * -EINVAL with the message in err, or 0. */
static int one_lidar(const char *path, const struct ra_lidar_source *ls, uint16_t port, char *err, size_t len)
{
	const struct ra_tally *t = &ls->stats.sources;
	if (t->used < 2)
		return 0;
	unsigned order[4];
	size_t n = ra_tally_top(t, order, 4), used = 0;
	used += (size_t)snprintf(err, len, "%s: UDP datagrams to port %u from %u sources (", path, port, (unsigned)t->used);
	for (size_t i = 0; i < n && used < len; i++) {
		uint32_t a = t->key[order[i]];
		used += (size_t)snprintf(err + used, len - used, "%s%u.%u.%u.%u x%llu", i ? ", " : "", a >> 24, (a >> 16) & 255,
					 (a >> 8) & 255, a & 255, (unsigned long long)t->n[order[i]]);
	}
	if (used < len)
		snprintf(err + used, len - used, "%s): two LiDARs in one capture; set daemon.lidar_source to the one to use",
			 t->used > n ? ", ..." : "");
	return -EINVAL;
}

int ra_core_run_session(struct ra_core *core, const char *can, const char *lidar, const char *camera, char *err,
			size_t len)
{
	struct ra_can_source cs;
	struct ra_lidar_source ls;
	struct ra_candump_opts co = {0};
	struct ra_pcap_opts po = {.dst_port = RA_VELO_DATA_PORT, .src_addr = lidar_source_addr(&core->cfg)};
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
		ra_inputs_take(&core->inputs, can, &cs, lidar, lidar ? &ls : NULL, po.dst_port);
		if (lidar && !po.src_addr)
			rc = one_lidar(lidar, &ls, po.dst_port, err, len);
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
