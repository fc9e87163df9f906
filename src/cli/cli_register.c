/* SPDX-License-Identifier: Apache-2.0 */
/* radalign register: correspondences from a recorded session, through the
 * same streaming core the daemon uses, with live guidance after each pose. */
#include "output/atomic_file.h"
#include "radalign/can_drivers.h"
#include "cli/cli.h"
#include "radalign/core.h"
#include "radalign/corr_csv.h"
#include "radalign/reg_starts.h"
#include "output/report.h"
#include "radalign/version.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "util/units.h"

static const char reg_help[] =
	"usage: radalign register --config FILE --can radar.log [--lidar lidar.pcap] [--camera DIR] --out DIR [--quiet]\n"
	"  --config FILE  radalign configuration (radar layout, rough calibrations, target, registration)\n"
	"  --can LOG      the radar's candump -l log\n"
	"  --lidar PCAP   the LiDAR's capture (required unless --camera is given)\n"
	"  --camera DIR   camera frames: DIR (or DIR/camera) with intrinsics.json and frames.csv;\n"
	"                 needs calibration.initial_camera in the config\n"
	"  --out DIR      writes DIR/correspondences.csv and DIR/registration.json\n"
	"  --quiet        no per-pose guidance on stderr\n"
	"exit status: 0 correspondences written, 4 none (the target was never seen by both sensors at rest),\n"
	"  2 unusable input or usage (a wrong radar.layout or sensor id, no radar frames or Velodyne data)\n";

struct run {
	bool quiet;
	cJSON *guidance;
	const char *can, *lidar, *camera;
};

static void guide(struct ra_core *c, const struct ra_reg_group *g, struct run *r, enum ra_sensor sensor)
{
	struct ra_guidance gd;
	bool cam = sensor == RA_SENSOR_CAMERA;
	ra_guidance_compute(cam ? c->cam_corr : c->corr, cam ? c->cam_reg.n_out : c->reg.n_out,
			    cam ? c->cfg.camera.initial : c->cfg.reg.init, &c->cfg.guidance, ra_core_floor(c), &gd);
	cJSON *o = cJSON_CreateObject();
	cJSON_AddStringToObject(o, "sensor", cam ? "camera" : "lidar");
	cJSON_AddNumberToObject(o, "t", g->t_end);
	cJSON_AddNumberToObject(o, "correspondences", gd.n);
	cJSON_AddNumberToObject(o, "fim_rank", gd.rank);
	cJSON_AddNumberToObject(o, "crlb_step2_theta_y_deg", isfinite(gd.crlb_step2_theta_y_deg) ? gd.crlb_step2_theta_y_deg : -1);
	cJSON_AddNumberToObject(o, "pitch_sigma_deg", isfinite(gd.pitch_sigma_deg) ? gd.pitch_sigma_deg : -1);
	cJSON_AddNumberToObject(o, "roll_sigma_deg", isfinite(gd.roll_sigma_deg) ? gd.roll_sigma_deg : -1);
	cJSON_AddNumberToObject(o, "goal_sigma_deg", gd.goal_sigma_deg);
	cJSON_AddBoolToObject(o, "enough", gd.enough);
	if (gd.have_next) {
		cJSON *nx = cJSON_AddObjectToObject(o, "next_pose");
		cJSON_AddNumberToObject(nx, "range_m", gd.next.range_m);
		cJSON_AddNumberToObject(nx, "azimuth_deg", gd.next.azimuth_deg);
		cJSON_AddNumberToObject(nx, "height_m", gd.next.height_m);
		cJSON_AddStringToObject(nx, "height_above", gd.floor_known ? "floor" : "lidar");
		cJSON_AddNumberToObject(nx, "pitch_sigma_deg", gd.next_pitch_sigma_deg);
		cJSON_AddNumberToObject(nx, "roll_sigma_deg", gd.next_roll_sigma_deg);
	}
	cJSON_AddNumberToObject(o, "progress", gd.progress);
	cJSON_AddNumberToObject(o, "more_poses", gd.more_poses);
	cJSON *h = cJSON_CreateArray();
	for (unsigned i = 0; i < gd.n_hints; i++)
		cJSON_AddItemToArray(h, cJSON_CreateString(gd.hints[i]));
	cJSON_AddItemToObject(o, "hints", h);
	cJSON_AddItemToArray(r->guidance, o);
	if (r->quiet)
		return;
	char next[120] = "";
	if (gd.have_next)
		ra_guidance_pose_text(&gd.next, gd.floor_known, next, sizeof next);
	char sig[96];
	if (isfinite(gd.pitch_sigma_deg))
		snprintf(sig, sizeof sig, "pitch sigma %.3f, roll sigma %.3f deg (goal %.3f)", gd.pitch_sigma_deg,
			 gd.roll_sigma_deg, gd.goal_sigma_deg);
	else
		snprintf(sig, sizeof sig, "pitch and roll not yet identifiable");
	fprintf(stderr, "%spose %u accepted (%u pairs, range %.2f m, azimuth %+.1f deg): %s, %.0f%%; %s%s%s",
		cam ? "camera " : "", gd.n, g->pairs, g->range_mean, g->azimuth_mean / RA_DEG, sig, 100 * gd.progress,
		gd.enough ? "enough poses" : gd.have_next ? "next: " : "", next, gd.n_hints ? "; " : "\n");
	for (unsigned i = 0; i < gd.n_hints; i++)
		fprintf(stderr, "%s%s", gd.hints[i], i + 1 < gd.n_hints ? "; " : "\n");
}

static void on_group(struct ra_core *c, const struct ra_reg_group *g, void *ctx)
{
	guide(c, g, ctx, RA_SENSOR_LIDAR);
}

static void on_camera_group(struct ra_core *c, const struct ra_reg_group *g, void *ctx)
{
	guide(c, g, ctx, RA_SENSOR_CAMERA);
}

/* The session through the core again from another start (reg_starts.h):
 * a trial counts its poses only (no guidance, no camera frames); the run
 * that stands guides afresh. */
static int rerun(struct ra_core *c, bool trial, void *ctx, char *err, size_t errlen)
{
	struct run *r = ctx;
	c->on_group = trial ? NULL : on_group;
	c->on_camera_group = trial ? NULL : on_camera_group;
	if (!trial) {
		cJSON_Delete(r->guidance);
		r->guidance = cJSON_CreateArray();
	}
	return ra_core_run_session(c, r->can, r->lidar, trial ? NULL : r->camera, err, errlen);
}

/* Too few poses from calibration.initial (the LiDAR's): the session again
 * from θz turned by each further 45°, the start with the most poses (if
 * enough) kept, and said: the configuration must be corrected. */
static int other_starts(struct ra_core *core, struct run *run, struct ra_reg_start *s, char *err, size_t errlen)
{
	if (!run->lidar) {
		ra_reg_start_once(core, s);
		return 0;
	}
	int rc = ra_reg_starts(core, core->cfg.daemon.min_poses, rerun, run, s, err, errlen);
	if (!rc && s->won)
		fprintf(stderr, "radalign register: warning: %s\n", s->note);
	else if (!rc && s->tried > 1)
		fprintf(stderr, "radalign register: calibration.initial's theta_z turned by every 45 deg registered fewer "
			"than %u target poses too: its yaw is not what stops them\n", core->cfg.daemon.min_poses);
	return rc;
}

/* The rest groups (the moves between poses only counted). */
static cJSON *groups_json(const struct ra_reg_group *groups, size_t n)
{
	cJSON *gr = cJSON_CreateArray();
	for (size_t i = 0; i < n; i++) {
		const struct ra_reg_group *g = &groups[i];
		if (g->status == RA_GROUP_MOVING)
			continue;
		cJSON *o = cJSON_CreateObject();
		cJSON_AddStringToObject(o, "status", ra_reg_group_status_name(g->status));
		if (g->reason[0])
			cJSON_AddStringToObject(o, "reason", g->reason);
		cJSON_AddNumberToObject(o, "t_start", g->t_start);
		cJSON_AddNumberToObject(o, "t_end", g->t_end);
		cJSON_AddNumberToObject(o, "fixes", g->fixes);
		cJSON_AddNumberToObject(o, "pairs", g->pairs);
		cJSON_AddItemToObject(o, "position_m", cJSON_CreateDoubleArray(g->position, 3));
		cJSON_AddNumberToObject(o, "range_mean_m", g->range_mean);
		cJSON_AddNumberToObject(o, "range_sd_m", g->range_sd);
		cJSON_AddNumberToObject(o, "azimuth_mean_deg", g->azimuth_mean / RA_DEG);
		cJSON_AddNumberToObject(o, "azimuth_sd_deg", g->azimuth_sd / RA_DEG);
		cJSON_AddNumberToObject(o, "rcs_mean_dbsm", g->rcs_mean);
		cJSON_AddNumberToObject(o, "rcs_sd_db", g->rcs_sd);
		if (g->rcs_shift_db != 0)
			cJSON_AddNumberToObject(o, "rcs_floor_shift_db", g->rcs_shift_db);
		cJSON_AddNumberToObject(o, "correspondence", g->corr_index);
		cJSON *gj = cJSON_CreateObject();
		for (int k = 0; k < RA_NPAIR_REJECT; k++)
			if (g->rejects[k])
				cJSON_AddNumberToObject(gj, ra_reg_pair_reject_name(k), g->rejects[k]);
		cJSON_AddItemToObject(o, "cycles_not_paired", gj);
		cJSON_AddItemToArray(gr, o);
	}
	return gr;
}

static void reg_stats_json(cJSON *st, const struct ra_reg_stats *rs)
{
	cJSON_AddNumberToObject(st, "pairs", (double)rs->pairs);
	cJSON_AddNumberToObject(st, "groups", (double)rs->groups);
	cJSON_AddNumberToObject(st, "accepted", (double)rs->accepted);
	cJSON_AddNumberToObject(st, "time_offset_max_s", rs->max_offset_s);
	cJSON_AddNumberToObject(st, "time_offset_mean_s", rs->pairs ? rs->sum_offset_s / rs->pairs : 0);
}

/* registration.json's camera object: its frames, pairs and groups. */
static cJSON *camera_json(const struct ra_core *c, const char *dir)
{
	const struct ra_core_camera_stats *cs = &c->cam_stats;
	cJSON *cam = cJSON_CreateObject(), *st = cJSON_CreateObject(), *by = cJSON_CreateObject(), *rej = cJSON_CreateObject();
	cJSON_AddStringToObject(cam, "dir", dir);
	cJSON_AddNumberToObject(st, "frames", cs->frames);
	cJSON_AddNumberToObject(st, "target_found", cs->found);
	for (int k = 0; k < RA_CAM_NSTATUS; k++)
		cJSON_AddNumberToObject(by, ra_cam_frame_status_name(k), cs->status[k]);
	cJSON_AddItemToObject(st, "frames_by_status", by);
	if (cs->last_reason[0])
		cJSON_AddStringToObject(st, "last_miss_reason", cs->last_reason);
	unsigned long det = cs->frames - cs->status[RA_CAM_UNREADABLE] - cs->status[RA_CAM_WRONG_SIZE];
	cJSON_AddNumberToObject(st, "detect_ms_mean", det ? cs->detect_ms_sum / det : 0);
	cJSON_AddNumberToObject(st, "detect_ms_max", cs->detect_ms_max);
	cJSON_AddNumberToObject(st, "frame_period_s", cs->frame_dt_s);
	cJSON_AddNumberToObject(st, "window_s", c->cam_reg.o.window_s);
	cJSON_AddNumberToObject(st, "lost_s", c->cam_reg.o.lost_s);
	cJSON_AddNumberToObject(st, "min_fixes", c->cam_reg.o.min_fixes);
	reg_stats_json(st, &c->cam_reg.stats);
	for (int k = 0; k < RA_NPAIR_REJECT; k++)
		cJSON_AddNumberToObject(rej, ra_reg_pair_reject_name(k), (double)c->cam_reg.stats.rejects[k]);
	cJSON_AddItemToObject(st, "cycles_not_paired", rej);
	cJSON_AddItemToObject(st, "rcs_floor", ra_report_rcs_floor_json(&c->cam_reg.floor));
	cJSON_AddItemToObject(cam, "stats", st);
	cJSON_AddItemToObject(cam, "groups", groups_json(c->cam_groups, c->cam_reg.n_groups));
	return cam;
}

/* The exit status, the core freed: the inputs before the target, so a
 * wrong layout or port is said as such (2); no correspondence is no
 * result (4). */
static int outcome(struct ra_core *core, size_t n, bool cam_none, int rc, const char *err)
{
	char diag[1024];
	bool unusable = n == 0 && ra_inputs_diagnose(core, diag, sizeof diag);
	ra_core_free(core);
	if (rc) {
		fprintf(stderr, "radalign register: %s\n", err);
		return RA_EXIT_NO_RESULT;
	}
	if (unusable) {
		fprintf(stderr, "radalign register: %s\n", diag);
		return RA_EXIT_USAGE;
	}
	if (n == 0 || cam_none) {
		fprintf(stderr, "radalign register: no correspondence: the target was never seen by both sensors at rest\n");
		return RA_EXIT_NO_RESULT;
	}
	return RA_EXIT_OK;
}

/* The correspondences, as radalign solve reads them: the LiDAR's, then the
 * camera's; NULL when out of memory. */
static char *corr_csv(const struct ra_core *core, const struct run *run)
{
	size_t n_cam = core->camera ? core->cam_reg.n_out : 0, n_all = core->reg.n_out + n_cam;
	size_t cap = 512 + n_all * RA_CORR_CSV_ROW_MAX, used = 0;
	char *csv = malloc(cap);
	if (!csv)
		return NULL;
	used += (size_t)snprintf(csv + used, cap - used,
				 "# radalign register %s: %zu correspondences (%zu lidar, %zu camera) from %s, %s and %s\n"
				 RA_CORR_CSV_HEADER,
				 RA_VERSION, n_all, core->reg.n_out, n_cam, run->can, run->lidar ? run->lidar : "no lidar",
				 run->camera ? run->camera : "no camera");
	ra_corr_csv_rows(csv, &used, cap, core->corr, core->reg.n_out);
	if (n_cam)
		ra_corr_csv_rows(csv, &used, cap, core->cam_corr, n_cam);
	return csv;
}

/* registration.json's stats: what the session held and what was refused. */
static cJSON *session_stats_json(const struct ra_core *core)
{
	cJSON *st = cJSON_CreateObject(), *rej = cJSON_CreateObject(), *lt = cJSON_CreateObject();
	cJSON_AddNumberToObject(st, "radar_cycles", core->stats.radar_cycles);
	cJSON_AddNumberToObject(st, "lidar_packets", core->stats.lidar_packets);
	cJSON_AddNumberToObject(st, "revolutions", core->stats.revolutions);
	cJSON_AddNumberToObject(st, "target_found", core->stats.targets_found);
	reg_stats_json(st, &core->reg.stats);
	cJSON_AddNumberToObject(st, "find_ms_mean",
				core->stats.revolutions ? core->stats.find_ms_sum / core->stats.revolutions : 0);
	cJSON_AddNumberToObject(st, "find_ms_max", core->stats.find_ms_max);
	cJSON_AddNumberToObject(st, "radar_frames_refused", core->stats.can_refused);
	cJSON_AddNumberToObject(st, "lidar_packets_refused", core->stats.lidar_refused);
	cJSON_AddNumberToObject(st, "bad_log_lines", (double)core->stats.bad_log_lines);
	for (int k = 0; k < RA_NPAIR_REJECT; k++)
		cJSON_AddNumberToObject(rej, ra_reg_pair_reject_name(k), (double)core->reg.stats.rejects[k]);
	cJSON_AddItemToObject(st, "cycles_not_paired", rej);
	for (int k = 0; k < 7; k++)
		cJSON_AddNumberToObject(lt, ra_lidar_target_status_name(k), core->stats.lt_status[k]);
	cJSON_AddItemToObject(st, "revolutions_by_target_status", lt);
	cJSON_AddItemToObject(st, "rcs_floor", ra_report_rcs_floor_json(&core->reg.floor));
	return st;
}

/* registration.json; it takes over run->guidance. */
static cJSON *registration_json(struct ra_core *core, struct run *run, const struct ra_reg_start *start)
{
	cJSON *root = cJSON_CreateObject(), *inp = cJSON_CreateObject();
	cJSON_AddStringToObject(root, "program", "radalign register");
	cJSON_AddStringToObject(root, "version", RA_VERSION);
	cJSON_AddItemToObject(root, "stats", session_stats_json(core));
	cJSON_AddItemToObject(root, "start", ra_report_start_json(start));
	ra_report_inputs_add(inp, core);
	cJSON_AddItemToObject(root, "inputs", inp);
	cJSON_AddItemToObject(root, "groups", groups_json(core->groups, core->reg.n_groups));
	if (core->camera)
		cJSON_AddItemToObject(root, "camera", camera_json(core, run->camera));
	cJSON_AddItemToObject(root, "guidance", run->guidance);
	return root;
}

/* The camera's line on stderr and, when it gave nothing, why: true when it
 * gave correspondences. */
static bool camera_summary(const struct ra_core *core, size_t n_cam)
{
	const struct ra_core_camera_stats *cs = &core->cam_stats;
	unsigned long det = cs->frames - cs->status[RA_CAM_UNREADABLE] - cs->status[RA_CAM_WRONG_SIZE];
	fprintf(stderr, "radalign register: %zu camera correspondences from %lu frames (target found in %lu, %lu "
		"unreadable, %lu of the wrong size; %.0f ms mean, %.0f ms worst to detect) and %lu radar cycles; "
		"%llu pairs in %llu rest groups\n", n_cam, cs->frames, cs->found, cs->status[RA_CAM_UNREADABLE],
		cs->status[RA_CAM_WRONG_SIZE], det ? cs->detect_ms_sum / det : 0, cs->detect_ms_max,
		core->stats.radar_cycles, (unsigned long long)core->cam_reg.stats.pairs,
		(unsigned long long)core->cam_reg.stats.accepted);
	if (cs->found == 0) {
		fprintf(stderr, "radalign register: the camera never saw the target in %lu frames (%lu without the "
			"pattern, %lu not believable, %lu unreadable)%s%s\n", cs->frames, cs->status[RA_CAM_NOT_FOUND],
			cs->status[RA_CAM_NOT_BELIEVABLE], cs->status[RA_CAM_UNREADABLE] + cs->status[RA_CAM_WRONG_SIZE],
			cs->last_reason[0] ? "; last: " : "", cs->last_reason);
		return false;
	}
	if (n_cam == 0) {
		fprintf(stderr, "radalign register: no camera correspondence: the camera saw the target but never at "
			"rest together with one radar detection in the gate (is calibration.initial_camera right?)\n");
		return false;
	}
	return true;
}

int ra_cli_register(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, 0, 'c'}, {"can", required_argument, 0, 'r'},
					     {"lidar", required_argument, 0, 'l'},  {"camera", required_argument, 0, 'm'},
					     {"out", required_argument, 0, 'o'},    {"quiet", no_argument, 0, 'q'},
					     {"help", no_argument, 0, 'h'}, {"version", no_argument, 0, RA_CLI_OPT_VERSION},         {0, 0, 0, 0}};
	const char *cfgp = NULL, *can = NULL, *lidar = NULL, *camera = NULL, *out = NULL;
	struct run run = {0};
	int c;
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (c) {
		case 'c': cfgp = optarg; break;
		case 'r': can = optarg; break;
		case 'l': lidar = optarg; break;
		case 'm': camera = optarg; break;
		case 'o': out = optarg; break;
		case 'q': run.quiet = true; break;
		case 'h': fputs(reg_help, stdout); return RA_EXIT_OK;
		case RA_CLI_OPT_VERSION: return ra_cli_version();
		default: return ra_cli_usage_error("register", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error("register", "unexpected argument '%s'", argv[optind]);
	if (!cfgp || !can || (!lidar && !camera) || !out)
		return ra_cli_usage_error("register", "--config, --can, --out and --lidar or --camera (or both) are required");

	static struct ra_config cfg;
	static struct ra_core core;
	char err[512];
	if (ra_core_open_config(&core, cfgp, &cfg, err, sizeof err)) {
		fprintf(stderr, "radalign register: %s\n", err);
		return RA_EXIT_USAGE;
	}
	int rc;
	if (camera && !cfg.camera.have_initial) {
		fprintf(stderr, "radalign register: %s: --camera needs calibration.initial_camera (the rough radar <- camera "
			"calibration)\n", cfgp);
		ra_core_free(&core);
		return RA_EXIT_USAGE;
	}
	if (mkdir(out, 0777) && errno != EEXIST) {
		fprintf(stderr, "radalign register: %s: %s\n", out, strerror(errno));
		ra_core_free(&core);
		return RA_EXIT_USAGE;
	}
	run.guidance = cJSON_CreateArray();
	core.on_group = on_group;
	core.on_camera_group = on_camera_group;
	core.ctx = &run;
	core.collect_rule = true; /* the registration radalign check makes */

	run.can = can, run.lidar = lidar, run.camera = camera;
	struct ra_reg_start start;
	if ((rc = ra_core_run_session(&core, can, lidar, camera, err, sizeof err)) ||
	    (rc = other_starts(&core, &run, &start, err, sizeof err))) {
		fprintf(stderr, "radalign register: %s\n", err);
		cJSON_Delete(run.guidance);
		ra_core_free(&core);
		return RA_EXIT_USAGE;
	}
	size_t n_cam = core.camera ? core.cam_reg.n_out : 0, n_all = core.reg.n_out + n_cam;
	char *csv = corr_csv(&core, &run);
	if (!csv) {
		cJSON_Delete(run.guidance);
		ra_core_free(&core);
		return RA_EXIT_NO_RESULT;
	}
	cJSON *root = registration_json(&core, &run, &start);
	char *js = cJSON_Print(root);
	rc = ra_write_atomic(out, "correspondences.csv", csv, strlen(csv), err, sizeof err);
	if (!rc)
		rc = ra_write_atomic(out, "registration.json", js ? js : "{}", js ? strlen(js) : 2, err, sizeof err);
	free(js);
	free(csv);
	cJSON_Delete(root); /* and run.guidance with it */
	if (lidar)
		fprintf(stderr, "radalign register: %zu correspondences from %lu revolutions (target found in %lu) and %lu "
			"radar cycles; %llu pairs in %llu rest groups\n", core.reg.n_out, core.stats.revolutions,
			core.stats.targets_found, core.stats.radar_cycles, (unsigned long long)core.reg.stats.pairs,
			(unsigned long long)core.reg.stats.accepted);
	bool cam_none = core.camera && !camera_summary(&core, n_cam);
	return outcome(&core, n_all, cam_none && !lidar, rc, err);
}
