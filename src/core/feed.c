/* Feeding the streaming core from recordings: the radar log, the LiDAR
 * capture and the camera's frames merged by their timestamps, as fast as
 * they can be read. */
#include "radalign/camera_files.h"
#include "radalign/can_drivers.h"
#include "radalign/core.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* The camera's files: DIR itself, or DIR/camera when DIR is a session. */
struct cam_in {
	char dir[4096];
	struct ra_camera_frame *f;
	size_t n, next;
};

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

static int camera_open(struct ra_core *core, const char *dir, struct cam_in *ci, char *err, size_t len)
{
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
	/* as many frames as frames.csv has lines */
	snprintf(p, sizeof p, "%s/frames.csv", ci->dir);
	FILE *f = fopen(p, "r");
	if (!f) {
		rc = -errno;
		snprintf(err, len, "%s: %s", p, strerror(errno));
		return rc;
	}
	size_t lines = 1;
	for (int ch; (ch = getc(f)) != EOF;)
		lines += ch == '\n';
	fclose(f);
	ci->f = calloc(lines, sizeof *ci->f);
	if (!ci->f) {
		snprintf(err, len, "%s: out of memory for %zu frames", p, lines);
		return -ENOMEM;
	}
	if ((rc = ra_camera_frames_read(p, ci->f, lines, &ci->n, err, len)))
		return rc;
	if (ci->n == 0) {
		snprintf(err, len, "%s: no frames", p);
		return -EINVAL;
	}
	/* the frame period: the median step (a dropped frame does not count) */
	double dt = 0.1;
	if (ci->n > 1) {
		double *d = malloc((ci->n - 1) * sizeof *d);
		if (!d) {
			snprintf(err, len, "out of memory");
			return -ENOMEM;
		}
		for (size_t i = 1; i < ci->n; i++)
			d[i - 1] = ci->f[i].t - ci->f[i - 1].t;
		qsort(d, ci->n - 1, sizeof *d, cmp_double);
		dt = d[(ci->n - 1) / 2];
		free(d);
	}
	char e2[400];
	if ((rc = ra_core_camera_init(core, &K, dt, e2, sizeof e2))) {
		snprintf(err, len, "%s: %s", ci->dir, e2);
		return rc;
	}
	return 0;
}

/* The next frame: read into the core's buffer and given to it, or skipped. */
static void camera_frame(struct ra_core *core, struct cam_in *ci)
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

int ra_core_run_session(struct ra_core *core, const char *can, const char *lidar, const char *camera, char *err,
			size_t len)
{
	struct ra_can_source cs;
	struct ra_lidar_source ls;
	struct ra_candump_opts co = {0};
	struct ra_pcap_opts po = {.dst_port = RA_VELO_DATA_PORT};
	static struct cam_in ci;
	free(ci.f);
	memset(&ci, 0, sizeof ci);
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
	if (camera && (rc = camera_open(core, camera, &ci, err, len))) {
		cs.ops->close(&cs);
		if (lidar)
			ls.ops->close(&ls);
		free(ci.f);
		ci.f = NULL;
		return rc;
	}
	static struct ra_lidar_packet pkt;
	struct ra_can_frame fr;
	bool have_f = cs.ops->read(&cs, &fr) == 0, have_p = lidar && ls.ops->read(&ls, &pkt) == 0;
	for (;;) {
		/* the earliest of the three */
		double tf = have_f ? fr.t_ns / 1e9 : INFINITY, tp = have_p ? pkt.t_ns / 1e9 : INFINITY;
		double tc = ci.next < ci.n ? ci.f[ci.next].t : INFINITY;
		if (!have_f && !have_p && ci.next >= ci.n)
			break;
		if (have_f && (!have_p || fr.t_ns <= pkt.t_ns) && tf <= tc) {
			ra_core_can(core, &fr);
			have_f = cs.ops->read(&cs, &fr) == 0;
		} else if (have_p && tp <= tc) {
			ra_core_lidar(core, &pkt);
			have_p = ls.ops->read(&ls, &pkt) == 0;
		} else {
			camera_frame(core, &ci);
		}
	}
	ra_core_finish(core);
	core->stats.bad_log_lines = cs.stats.bad_lines;
	cs.ops->close(&cs);
	if (lidar)
		ls.ops->close(&ls);
	free(ci.f);
	ci.f = NULL;
	return 0;
}

int ra_core_run_files(struct ra_core *core, const char *can, const char *lidar, char *err, size_t len)
{
	return ra_core_run_session(core, can, lidar, NULL, err, len);
}
