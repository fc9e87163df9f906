/* SPDX-License-Identifier: Apache-2.0 */
/* The streaming core (see core.h). */
#include "radalign/core.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/clock.h"
#include "util/file.h"

/* A layout file is a page of JSON; anything larger is not one. */
#define LAYOUT_FILE_MAX 65535

static const char *const cam_status_names[RA_CAM_NSTATUS] = {"found", "not_found", "not_believable",
							      "unreadable", "wrong_size", "error"};

/* here, not in core_camera.c: report.json names them in every program */
const char *ra_cam_frame_status_name(enum ra_cam_frame_status s)
{
	return (unsigned)s < RA_CAM_NSTATUS ? cam_status_names[s] : "?";
}

int ra_layout_load(const char *spec, struct ra_radar_layout *l, char *err, size_t len)
{
	const struct ra_radar_layout *b = ra_radar_layout_builtin(spec);
	if (b) {
		*l = *b;
		return 0;
	}
	char why[400];
	char *json = ra_read_file_alloc(spec, LAYOUT_FILE_MAX, NULL, why, sizeof why);
	if (!json) {
		int e = errno;
		if (e == EFBIG) {
			snprintf(err, len, "%s: larger than 64 KiB", spec);
			return -EFBIG;
		}
		char names[200];
		ra_radar_layout_builtin_list(names, sizeof names);
		snprintf(err, len, "radar layout %s: not a shipped layout (%s) nor a readable file: %s", spec, names,
			 strerror(e));
		return e == ENOMEM ? -ENOMEM : -ENOENT;
	}
	int rc = ra_radar_layout_from_json(json, l, why, sizeof why);
	free(json);
	if (rc) {
		snprintf(err, len, "%s: %s", spec, why);
		return -EINVAL;
	}
	return 0;
}

int ra_core_init(struct ra_core *c, const struct ra_config *cfg, const struct ra_radar_layout *lay, char *err, size_t len)
{
	memset(c, 0, sizeof *c);
	c->cfg = *cfg;
	c->inputs.linktype = -1;
	int rc = ra_radar_decoder_init(&c->radar, lay, cfg->radar_sensor_id, err, len);
	if (rc)
		return rc;
	enum ra_velo_model m = RA_VELO_MODEL_AUTO;
	if (ra_velo_model_parse(cfg->lidar_model, &m))
		m = RA_VELO_MODEL_AUTO;
	ra_velo_decoder_init(&c->velo, m);
	c->cloud = calloc(RA_CORE_REV_POINTS, sizeof *c->cloud);
	c->corr = calloc(RA_CORE_MAX_CORR, sizeof *c->corr);
	c->groups = calloc(RA_CORE_MAX_GROUPS, sizeof *c->groups);
	c->ground = calloc(RA_CORE_MAX_GROUND, sizeof *c->ground);
	c->scene = calloc(RA_SCENE_LAG + 1, sizeof *c->scene);
	c->dop_layout = ra_radar_layout_field(lay, RA_F_RANGE_RATE)->len ||
			(ra_radar_layout_field(lay, RA_F_VX)->len && ra_radar_layout_field(lay, RA_F_VY)->len);
	c->dop = c->dop_layout ? calloc(RA_CORE_MAX_DOP, sizeof *c->dop) : NULL;
	bool ly = cfg->yaw.lidar;
	c->lyaw_ctx = ly ? calloc(1, sizeof *c->lyaw_ctx) : NULL;
	c->lyaw_scan = ly ? calloc(2, sizeof *c->lyaw_scan) : NULL;
	c->lyaw = ly ? calloc(RA_CORE_MAX_LYAW, sizeof *c->lyaw) : NULL;
	int frc = ra_lidar_target_ctx_new(RA_CORE_REV_POINTS, &c->finder);
	if (!c->cloud || !c->corr || !c->groups || !c->ground || !c->scene || (c->dop_layout && !c->dop) || frc ||
	    (ly && (!c->lyaw_ctx || !c->lyaw_scan || !c->lyaw))) {
		ra_core_free(c);
		snprintf(err, len, "out of memory");
		return -ENOMEM;
	}
	struct ra_reg_opts *o = &c->cfg.reg; /* the camera's registrar starts from these too */
	ra_radar_layout_steps(lay, &o->range_step_m, &o->azimuth_step_rad, &o->rcs_step_db, &o->xy_step_m);
	return ra_reg_init(&c->reg, o, c->corr, RA_CORE_MAX_CORR, c->groups, RA_CORE_MAX_GROUPS);
}

void ra_core_reset(struct ra_core *c)
{
	c->sealed = c->ground_only = c->clock_started = false;
	c->t_begin = c->t_now = c->t_last_pose = c->t_rev = 0;
	c->groups_seen = 0;
	c->n_cloud = 0;
	c->rev_open = false;
	c->n_ground = 0;
	c->n_dop = c->dop_first = 0;
	c->dop_dropped = 0;
	c->scene_n = 0;
	c->lyaw_have = false;
	c->lyaw_rev = 0;
	c->n_lyaw = 0;
	memset(&c->stats, 0, sizeof c->stats);
	memset(&c->inputs, 0, sizeof c->inputs);
	c->inputs.linktype = -1;
	ra_radar_decoder_reset(&c->radar);
	ra_velo_decoder_restart(&c->velo);
	ra_reg_init(&c->reg, &c->cfg.reg, c->corr, RA_CORE_MAX_CORR, c->groups, RA_CORE_MAX_GROUPS);
	if (c->camera) {
		struct ra_reg_opts o = c->cam_reg.o;
		double dt = c->cam_stats.frame_dt_s;
		memset(&c->cam_stats, 0, sizeof c->cam_stats);
		c->cam_stats.frame_dt_s = dt;
		ra_reg_init(&c->cam_reg, &o, c->cam_corr, RA_CORE_MAX_CORR, c->cam_groups, RA_CORE_MAX_GROUPS);
	}
}

int ra_core_open_config(struct ra_core *c, const char *path, struct ra_config *cfg, char *err, size_t len)
{
	struct ra_radar_layout lay; /* copied by the decoder */
	ra_config_default(cfg);
	int rc = ra_config_read_file(path, cfg, err, len);
	if (!rc)
		rc = ra_layout_load(cfg->radar_layout, &lay, err, len);
	if (!rc)
		rc = ra_core_init(c, cfg, &lay, err, len);
	return rc;
}

void ra_core_free(struct ra_core *c)
{
	free(c->cloud);
	free(c->corr);
	free(c->groups);
	free(c->ground);
	free(c->scene);
	c->scene = NULL;
	free(c->lyaw_ctx);
	free(c->lyaw_scan);
	free(c->lyaw);
	c->lyaw_ctx = NULL;
	c->lyaw_scan = NULL;
	c->lyaw = NULL;
	free(c->dop);
	c->dop = NULL;
	free(c->image);
	free(c->cam_corr);
	free(c->cam_groups);
	c->image = NULL;
	c->cam_corr = NULL;
	c->cam_groups = NULL;
	c->camera = false;
	ra_lidar_target_ctx_free(c->finder);
	c->finder = NULL;
	c->ground = NULL;
	c->cloud = NULL;
	c->corr = NULL;
	c->groups = NULL;
}

/* A rest the LiDAR held: a pose, whether or not the radar saw it (a group
 * the target was moving through is not). */
static bool is_rest(const struct ra_reg_group *g)
{
	return g->status != RA_GROUP_MOVING;
}

static void after(struct ra_core *c)
{
	/* the collection lasts while the technician places the target, also
	 * where the radar does not see it (above its beam): the idle time and
	 * the drive's search count from the last rest, not the last accepted one */
	for (; c->groups_seen < c->reg.n_groups; c->groups_seen++)
		if (is_rest(&c->groups[c->groups_seen]) && c->groups[c->groups_seen].t_end > c->t_last_pose)
			c->t_last_pose = c->groups[c->groups_seen].t_end;
	if (!ra_reg_take_accepted(&c->reg))
		return;
	const struct ra_reg_group *g = &c->groups[c->reg.n_groups ? c->reg.n_groups - 1 : 0];
	if (c->on_group)
		c->on_group(c, g, c->ctx);
}

/* The cycle's detections with a radial velocity, for the yaw: a ring of the
 * latest RA_CORE_MAX_DOP (the drive comes last), from before the seal too,
 * as the drive may begin before the collection ends. */
static void keep_doppler(struct ra_core *c)
{
	const uint32_t need = (1u << RA_F_AZIMUTH) | (1u << RA_F_RANGE_RATE);
	for (uint32_t i = 0; i < c->cycle.n; i++) {
		const struct ra_detection *d = &c->cycle.det[i];
		if ((d->has & need) != need)
			continue;
		if (c->n_dop >= RA_CORE_MAX_DOP)
			c->dop_dropped++; /* the oldest, overwritten */
		const uint32_t xy = (1u << RA_F_X) | (1u << RA_F_Y);
		double r = d->has & (1u << RA_F_RANGE) ? d->v[RA_F_RANGE]
			   : (d->has & xy) == xy ? hypot(d->v[RA_F_X], d->v[RA_F_Y]) : NAN;
		c->dop[(c->dop_first + c->n_dop) % RA_CORE_MAX_DOP] =
			(struct ra_dop_det){.t = c->cycle.t_ns / 1e9, .azimuth = d->v[RA_F_AZIMUTH],
					    .range_rate = d->v[RA_F_RANGE_RATE], .range = r};
		if (c->n_dop < RA_CORE_MAX_DOP)
			c->n_dop++;
		else
			c->dop_first = (c->dop_first + 1) % RA_CORE_MAX_DOP;
	}
}

/* A decoded radar cycle to both registrars, until the seal; after it, to the yaw. */
static void radar_cycle(struct ra_core *c)
{
	c->stats.radar_cycles++;
	if (c->dop_layout)
		keep_doppler(c);
	if (c->sealed)
		return;
	ra_reg_cycle(&c->reg, &c->cycle);
	if (c->camera)
		ra_reg_cycle(&c->cam_reg, &c->cycle);
}

void ra_core_can(struct ra_core *c, const struct ra_can_frame *f)
{
	int rc = ra_radar_decode(&c->radar, f, &c->cycle);
	struct ra_core_stats *st = &c->stats;
	st->can_frames++;
	st->can_eff += (f->id & RA_CAN_EFF) != 0;
	st->can_fd += f->fd != 0;
	ra_time_span_add(&st->can_span, f->t_ns / 1e9, RA_INPUT_GAP_RADAR_S);
	if (rc < 0) {
		st->can_refused++;
		/* the ids a wrong layout or sensor id shows: not those the layout
		 * knows but refused (short, duplicate, ...) */
		enum ra_radar_reject w = c->radar.last_reject;
		if (w == RA_REJ_UNKNOWN_ID || w == RA_REJ_FD || w == RA_REJ_FRAME_TYPE)
			ra_tally_add(&st->can_ids, f->id & (RA_CAN_EFF | RA_CAN_ID_MASK));
	}
	if (rc == 1)
		radar_cycle(c);
}

const struct ra_ground_obs *ra_core_floor(const struct ra_core *c)
{
	return c->n_ground ? &c->ground[c->n_ground - 1] : NULL;
}

bool ra_core_collect_over(const struct ra_core *c)
{
	const struct ra_daemon_config *d = &c->cfg.daemon;
	if (!c->clock_started)
		return false;
	if (c->reg.n_out >= d->min_poses && c->t_now - c->t_last_pose >= d->collect_idle_s)
		return true;
	return c->t_now - c->t_begin >= d->collect_timeout_s;
}

double ra_core_collect_end(const struct ra_core *c)
{
	double last = 0;
	for (size_t i = 0; i < c->reg.n_groups; i++)
		if (is_rest(&c->groups[i]) && c->groups[i].t_end > last)
			last = c->groups[i].t_end;
	return last;
}

/* The revolution's range image against the one RA_SCENE_LAG before: the
 * share of the scene that changed (NAN for the first RA_SCENE_LAG
 * revolutions after a reset). The ring's oldest slot is the new one's. */
static double scene_change(struct ra_core *c, double *turn)
{
	int64_t t0 = ra_mono_ns();
	unsigned cur = (c->scene_cur + 1) % (RA_SCENE_LAG + 1), old = (cur + 1) % (RA_SCENE_LAG + 1);
	ra_scene_image_build(c->cloud, c->n_cloud, &c->scene[cur]);
	double ch = c->scene_n >= RA_SCENE_LAG ? ra_scene_change(&c->scene[old], &c->scene[cur]) : NAN;
	/* the turn matters for the drive only (the yaw's straightness) */
	*turn = c->scene_n >= RA_SCENE_LAG && c->ground_only ? ra_scene_turn(&c->scene[old], &c->scene[cur]) : NAN;
	c->scene_cur = cur;
	c->scene_n++;
	double us = (double)(ra_mono_ns() - t0) / 1e3;
	c->stats.scene_us_sum += us;
	if (us > c->stats.scene_us_max)
		c->stats.scene_us_max = us;
	return ch;
}

/* The LiDAR path of the yaw (lidar_yaw.h): every RA_CORE_LYAW_EVERY-th
 * revolution with a ground plane is a keyframe (from the first, not from
 * the seal: the drive may begin before the collection's end is decided, and
 * the job takes the drive's window out of them), its
 * scan matched against the keyframe before it (guessed from the motion
 * before, as the vehicle keeps its speed), and the motion kept. A failed
 * match is kept too (the fit counts it) and the new scan goes on as the
 * keyframe. Bounded: one scan of the revolution's points, one ICP of at
 * most RA_LYAW_MAX_PTS points. */
static void lidar_motion(struct ra_core *c, double t, const struct ra_lidar_target_fix *fix)
{
	if (!c->lyaw_ctx || !fix->ground_valid || c->lyaw_rev++ % RA_CORE_LYAW_EVERY)
		return;
	unsigned nxt = c->lyaw_cur ^ 1u;
	ra_lyaw_scan_build(c->lyaw_ctx, c->cloud, c->n_cloud, fix->ground_normal, fix->ground_d, t, &c->lyaw_scan[nxt]);
	if (c->lyaw_have && c->n_lyaw < RA_CORE_MAX_LYAW) {
		const struct ra_lyaw_motion *last = NULL;
		for (size_t i = c->n_lyaw; i-- > 0 && i + 4 > c->n_lyaw && !last;)
			if (c->lyaw[i].ok)
				last = &c->lyaw[i];
		double guess[3] = {last ? last->tx : 0, last ? last->ty : 0, last ? last->th : 0};
		(void)ra_lyaw_match(c->lyaw_ctx, &c->lyaw_scan[c->lyaw_cur], &c->lyaw_scan[nxt], last ? guess : NULL,
				    &c->lyaw[c->n_lyaw++]);
	}
	c->lyaw_cur = nxt;
	c->lyaw_have = true;
}

/* A revolution is complete: find the target and hand the fix on. */
static void revolution(struct ra_core *c)
{
	struct ra_lidar_target_fix fix;
	double t = ra_mono_ms();
	struct ra_lidar_target_opts o = c->cfg.lidar_target;
	o.ground_only = c->ground_only;
	ra_lidar_target_find(c->finder, c->cloud, c->n_cloud, &c->cfg.target, &o, &fix);
	t = ra_mono_ms() - t;
	c->stats.find_ms_sum += t;
	if (t > c->stats.find_ms_max)
		c->stats.find_ms_max = t;
	c->stats.revolutions++;
	c->stats.lt_status[fix.status & 7]++;
	c->stats.targets_found += fix.status == RA_LT_FOUND;
	double tm = 0.5 * (c->rev_t0 + c->rev_t1);
	c->t_rev = tm;
	double turn;
	double change = scene_change(c, &turn);
	if (fix.ground_valid && c->n_ground < RA_CORE_MAX_GROUND) {
		struct ra_ground_obs *g = &c->ground[c->n_ground++];
		g->t = tm;
		for (int k = 0; k < 3; k++)
			g->n[k] = (float)fix.ground_normal[k];
		g->share = (float)fix.ground_share;
		g->height = (float)fix.ground_d;
		g->change = (float)change;
		g->turn = (float)turn;
		g->target = fix.status == RA_LT_FOUND;
	}
	lidar_motion(c, tm, &fix);
	if (c->sealed)
		return;
	c->reg.o.sighting_s = 0.5 * (c->rev_t1 - c->rev_t0); /* the target is seen within the revolution */
	ra_reg_fix(&c->reg, tm, &fix);
	after(c);
}

void ra_core_lidar(struct ra_core *c, const struct ra_lidar_packet *p)
{
	struct ra_velo_packet_info info;
	c->stats.lidar_datagrams++;
	if (p->len != RA_VELO_PACKET_LEN) {
		c->stats.lidar_not_data++;
		return; /* position packets and anything else */
	}
	int n = ra_velo_decode(&c->velo, p->data, p->len, c->pkt, RA_VELO_MAX_POINTS, &info);
	if (n < 0) {
		c->stats.lidar_refused++;
		return;
	}
	c->stats.lidar_packets++;
	double t = p->t_ns / 1e9;
	ra_time_span_add(&c->stats.lidar_span, t, RA_INPUT_GAP_LIDAR_S);
	for (int b = 0; b < RA_VELO_BLOCKS; b++) {
		if (info.new_revolution & (1u << b)) {
			if (c->rev_open && c->n_cloud)
				revolution(c);
			c->rev_open = true;
			c->n_cloud = 0;
			c->rev_t0 = t;
		}
		if (!c->rev_open)
			continue;
		for (int i = info.block_start[b]; i < info.block_start[b + 1] && c->n_cloud < RA_CORE_REV_POINTS; i++) {
			const struct ra_velo_point *q = &c->pkt[i];
			struct ra_lidar_pt *d = &c->cloud[c->n_cloud++];
			d->x = q->x, d->y = q->y, d->z = q->z;
			d->azimuth_deg = q->azimuth;
			d->ring = q->ring;
			d->intensity = q->intensity;
		}
	}
	c->rev_t1 = t;
	if (!c->clock_started) {
		c->clock_started = true;
		c->t_begin = c->t_last_pose = t;
	}
	if (t > c->t_now)
		c->t_now = t;
	if (c->collect_rule && !c->sealed && ra_core_collect_over(c))
		ra_core_seal(c);
}

void ra_core_seal(struct ra_core *c)
{
	if (c->sealed)
		return;
	if (ra_radar_flush(&c->radar, &c->cycle) == 1)
		radar_cycle(c);
	ra_reg_finish(&c->reg);
	after(c);
	if (c->camera && c->camera_finish)
		c->camera_finish(c);
	c->sealed = true;
	c->ground_only = true; /* the target is of no more use */
}

void ra_core_finish(struct ra_core *c)
{
	ra_core_seal(c);
}
