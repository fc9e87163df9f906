/* SPDX-License-Identifier: Apache-2.0 */
/* The streaming core's camera half (see core.h): each frame's target fix
 * goes to a second registrar that pairs the radar with the camera. In
 * libradalign-camera.a (OpenCV): the core reaches it only through
 * c->camera_finish, set here. */
#include "radalign/core.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/clock.h"

int ra_core_camera_init(struct ra_core *c, const struct ra_camera_intrinsics *K, double dt, char *err, size_t len)
{
	const struct ra_camera_config *cc = &c->cfg.camera;
	if (!cc->have_initial) {
		snprintf(err, len, "a camera needs its rough calibration: calibration.initial_camera is not in the config");
		return -EINVAL;
	}
	if (!K || K->width < 8 || K->height < 8 || !(K->fx > 0 && K->fy > 0)) {
		snprintf(err, len, "camera intrinsics: expected an image of at least 8 x 8 pixels and positive focal lengths");
		return -EINVAL;
	}
	if (!(dt > 0 && dt < 10)) {
		snprintf(err, len, "camera frame period %g s: expected (0, 10) s", dt);
		return -EINVAL;
	}
	free(c->image);
	free(c->cam_corr);
	free(c->cam_groups);
	c->camera = false;
	c->image = malloc((size_t)K->width * K->height);
	c->cam_corr = calloc(RA_CORE_MAX_CORR, sizeof *c->cam_corr);
	c->cam_groups = calloc(RA_CORE_MAX_GROUPS, sizeof *c->cam_groups);
	if (!c->image || !c->cam_corr || !c->cam_groups) {
		free(c->image), free(c->cam_corr), free(c->cam_groups);
		c->image = NULL, c->cam_corr = NULL, c->cam_groups = NULL;
		snprintf(err, len, "out of memory for the camera");
		return -ENOMEM;
	}
	c->K = *K;
	/* The registrar's timing was tuned for a 10 Hz LiDAR (0.06 s window,
	 * 0.5 s lost, 5 fixes a rest): keep those durations at other frame
	 * rates, so a rest still takes half a second of frames and every radar
	 * cycle can reach a frame (half a period away at worst). */
	struct ra_reg_opts o = c->cfg.reg;
	memcpy(o.init, cc->initial, sizeof o.init);
	o.sensor = RA_SENSOR_CAMERA;
	o.window_s = cc->window_s > 0 ? cc->window_s : 0.6 * dt;
	o.lost_s = cc->lost_s > 0 ? cc->lost_s : fmax(0.5, 5 * dt);
	o.min_fixes = cc->min_fixes ? cc->min_fixes : (unsigned)fmax(3, floor(0.5 / dt + 0.5));
	memset(&c->cam_stats, 0, sizeof c->cam_stats);
	c->cam_stats.frame_dt_s = dt;
	int rc = ra_reg_init(&c->cam_reg, &o, c->cam_corr, RA_CORE_MAX_CORR, c->cam_groups, RA_CORE_MAX_GROUPS);
	if (rc) {
		snprintf(err, len, "camera registrar: %s", strerror(-rc));
		return rc;
	}
	c->camera = true;
	c->camera_finish = ra_core_camera_finish;
	return 0;
}

static void after(struct ra_core *c)
{
	if (ra_reg_take_accepted(&c->cam_reg) && c->on_camera_group)
		c->on_camera_group(c, &c->cam_groups[c->cam_reg.n_groups ? c->cam_reg.n_groups - 1 : 0], c->ctx);
}

void ra_core_camera(struct ra_core *c, double t, const uint8_t *gray, unsigned w, unsigned h, size_t stride)
{
	if (!c->camera)
		return;
	struct ra_camera_target tg;
	char why[96] = "";
	double ms = ra_mono_ms();
	int rc = ra_camera_target_detect(gray, w, h, stride, &c->K, &c->cfg.target, &c->cfg.camera.target, &tg, why,
					 sizeof why);
	ms = ra_mono_ms() - ms;
	struct ra_core_camera_stats *st = &c->cam_stats;
	st->frames++;
	st->detect_ms_sum += ms;
	if (ms > st->detect_ms_max)
		st->detect_ms_max = ms;
	enum ra_cam_frame_status s = rc == 0 ? RA_CAM_FOUND : rc == -ENOENT ? RA_CAM_NOT_FOUND
				     : rc == -ERANGE ? RA_CAM_NOT_BELIEVABLE : RA_CAM_ERROR;
	st->status[s]++;
	/* the registrar takes the LiDAR's fix struct: status, reflector, covariance */
	struct ra_lidar_target_fix fix;
	memset(&fix, 0, sizeof fix);
	if (s == RA_CAM_FOUND) {
		st->found++;
		fix.status = RA_LT_FOUND;
		memcpy(fix.reflector, tg.reflector_m, sizeof fix.reflector);
		memcpy(fix.cov, tg.cov_m2, sizeof fix.cov);
		fix.points = tg.corners;
		fix.edge_rms_m = NAN;
	} else {
		fix.status = s == RA_CAM_ERROR ? RA_LT_ERROR : RA_LT_NOTHING;
		snprintf(fix.reason, sizeof fix.reason, "%s", why);
		snprintf(st->last_reason, sizeof st->last_reason, "%s", why);
	}
	if (c->sealed)
		return; /* counted, but the registrar is finished */
	ra_reg_fix(&c->cam_reg, t, &fix);
	after(c);
}

void ra_core_camera_skip(struct ra_core *c, enum ra_cam_frame_status why, const char *reason)
{
	if (!c->camera)
		return;
	c->cam_stats.frames++;
	c->cam_stats.status[(unsigned)why < RA_CAM_NSTATUS ? why : RA_CAM_ERROR]++;
	snprintf(c->cam_stats.last_reason, sizeof c->cam_stats.last_reason, "%s", reason ? reason : "");
}

void ra_core_camera_finish(struct ra_core *c)
{
	if (!c->camera)
		return;
	ra_reg_finish(&c->cam_reg);
	after(c);
}
