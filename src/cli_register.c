/* radalign register: correspondences from a recorded session, through the
 * same streaming core the daemon uses, with live guidance after each pose. */
#include "radalign/atomic_file.h"
#include "radalign/can_drivers.h"
#include "radalign/cli.h"
#include "radalign/core.h"
#include "radalign/report.h"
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

#define DEG (M_PI / 180.0)

static const char reg_help[] =
	"usage: radalign register --config FILE --can radar.log --lidar lidar.pcap --out DIR [--quiet]\n"
	"  --config FILE  radalign configuration (radar layout, rough calibration, target, registration)\n"
	"  --can LOG      the radar's candump -l log\n"
	"  --lidar PCAP   the LiDAR's capture\n"
	"  --out DIR      writes DIR/correspondences.csv and DIR/registration.json\n"
	"  --quiet        no per-pose guidance on stderr\n";

struct run {
	bool quiet;
	cJSON *guidance;
};

static void on_group(struct ra_core *c, const struct ra_reg_group *g, void *ctx)
{
	struct run *r = ctx;
	struct ra_guidance gd;
	ra_guidance_compute(c->corr, c->reg.n_out, c->cfg.reg.init, &c->cfg.guidance, &gd);
	cJSON *o = cJSON_CreateObject();
	cJSON_AddNumberToObject(o, "t", g->t_end);
	cJSON_AddNumberToObject(o, "correspondences", gd.n);
	cJSON_AddNumberToObject(o, "fim_rank", gd.rank);
	cJSON_AddNumberToObject(o, "crlb_step2_theta_y_deg", isfinite(gd.crlb_step2_theta_y_deg) ? gd.crlb_step2_theta_y_deg : -1);
	cJSON_AddNumberToObject(o, "progress", gd.progress);
	cJSON_AddNumberToObject(o, "more_poses", gd.more_poses);
	cJSON *h = cJSON_CreateArray();
	for (unsigned i = 0; i < gd.n_hints; i++)
		cJSON_AddItemToArray(h, cJSON_CreateString(gd.hints[i]));
	cJSON_AddItemToObject(o, "hints", h);
	cJSON_AddItemToArray(r->guidance, o);
	if (r->quiet)
		return;
	fprintf(stderr, "pose %u accepted (%u pairs, range %.2f m, azimuth %+.1f deg): FIM rank %u, theta_y CRLB %.3f deg "
		"(goal %.3f), %.0f%%%s", gd.n, g->pairs, g->range_mean, g->azimuth_mean / DEG, gd.rank,
		gd.crlb_step2_theta_y_deg, gd.goal_theta_y_deg, 100 * gd.progress,
		gd.n_hints ? "; " : "\n");
	for (unsigned i = 0; i < gd.n_hints; i++)
		fprintf(stderr, "%s%s", gd.hints[i], i + 1 < gd.n_hints ? "; " : "\n");
}

int ra_cli_register(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, 0, 'c'}, {"can", required_argument, 0, 'r'},
					     {"lidar", required_argument, 0, 'l'},  {"camera", required_argument, 0, 'm'},
					     {"out", required_argument, 0, 'o'},    {"quiet", no_argument, 0, 'q'},
					     {"help", no_argument, 0, 'h'},         {0, 0, 0, 0}};
	const char *cfgp = NULL, *can = NULL, *lidar = NULL, *out = NULL;
	struct run run = {0};
	int c;
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
		switch (c) {
		case 'c': cfgp = optarg; break;
		case 'r': can = optarg; break;
		case 'l': lidar = optarg; break;
		case 'm': return ra_cli_usage_error("register", "--camera: camera registration is not available yet");
		case 'o': out = optarg; break;
		case 'q': run.quiet = true; break;
		case 'h': fputs(reg_help, stdout); return RA_EXIT_OK;
		default: return ra_cli_usage_error("register", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error("register", "unexpected argument '%s'", argv[optind]);
	if (!cfgp || !can || !lidar || !out)
		return ra_cli_usage_error("register", "--config, --can, --lidar and --out are required");

	static struct ra_config cfg;
	static struct ra_core core;
	char err[512];
	if (ra_core_open_config(&core, cfgp, &cfg, err, sizeof err)) {
		fprintf(stderr, "radalign register: %s\n", err);
		return RA_EXIT_USAGE;
	}
	int rc;
	if (mkdir(out, 0777) && errno != EEXIST) {
		fprintf(stderr, "radalign register: %s: %s\n", out, strerror(errno));
		return RA_EXIT_USAGE;
	}
	run.guidance = cJSON_CreateArray();
	core.on_group = on_group;
	core.ctx = &run;

	if ((rc = ra_core_run_files(&core, can, lidar, err, sizeof err))) {
		fprintf(stderr, "radalign register: %s\n", err);
		ra_core_free(&core);
		return RA_EXIT_USAGE;
	}
	uint64_t bad_lines = core.stats.bad_log_lines;

	/* the correspondences, as radalign solve reads them */
	size_t cap = 256 + core.reg.n_out * 200, used = 0;
	char *csv = malloc(cap);
	if (!csv) {
		ra_core_free(&core);
		return RA_EXIT_FAIL;
	}
	used += (size_t)snprintf(csv + used, cap - used,
				 "# radalign register %s: %zu correspondences from %s and %s\n"
				 "range_m,azimuth_deg,rcs_dbsm,x_m,y_m,z_m,range_var_m2,azimuth_var_deg2,rcs_var_dbsm2,sensor\n",
				 RA_VERSION, core.reg.n_out, can, lidar);
	for (size_t i = 0; i < core.reg.n_out; i++) {
		const struct ra_corr *k = &core.corr[i];
		used += (size_t)snprintf(csv + used, cap - used, "%.6f,%.6f,%.4f,%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,lidar\n",
					 k->range_m, k->azimuth_rad / DEG, k->rcs_dbsm, k->x[0], k->x[1], k->x[2], k->range_var,
					 k->azimuth_var / (DEG * DEG), k->rcs_var);
	}
	/* and what happened */
	cJSON *root = cJSON_CreateObject(), *st = cJSON_CreateObject(), *rej = cJSON_CreateObject(), *gr = cJSON_CreateArray();
	cJSON_AddStringToObject(root, "program", "radalign register");
	cJSON_AddStringToObject(root, "version", RA_VERSION);
	cJSON_AddNumberToObject(st, "radar_cycles", core.stats.radar_cycles);
	cJSON_AddNumberToObject(st, "lidar_packets", core.stats.lidar_packets);
	cJSON_AddNumberToObject(st, "revolutions", core.stats.revolutions);
	cJSON_AddNumberToObject(st, "target_found", core.stats.targets_found);
	cJSON_AddNumberToObject(st, "pairs", (double)core.reg.stats.pairs);
	cJSON_AddNumberToObject(st, "groups", (double)core.reg.stats.groups);
	cJSON_AddNumberToObject(st, "accepted", (double)core.reg.stats.accepted);
	cJSON_AddNumberToObject(st, "time_offset_max_s", core.reg.stats.max_offset_s);
	cJSON_AddNumberToObject(st, "time_offset_mean_s",
				core.reg.stats.pairs ? core.reg.stats.sum_offset_s / core.reg.stats.pairs : 0);
	cJSON_AddNumberToObject(st, "find_ms_mean", core.stats.revolutions ? core.stats.find_ms_sum / core.stats.revolutions : 0);
	cJSON_AddNumberToObject(st, "find_ms_max", core.stats.find_ms_max);
	cJSON_AddNumberToObject(st, "radar_frames_refused", core.stats.can_refused);
	cJSON_AddNumberToObject(st, "lidar_packets_refused", core.stats.lidar_refused);
	cJSON_AddNumberToObject(st, "bad_log_lines", (double)bad_lines);
	for (int k = 0; k < RA_NPAIR_REJECT; k++)
		cJSON_AddNumberToObject(rej, ra_reg_pair_reject_name(k), (double)core.reg.stats.rejects[k]);
	cJSON_AddItemToObject(st, "cycles_not_paired", rej);
	cJSON *lt = cJSON_CreateObject();
	for (int k = 0; k < 7; k++)
		cJSON_AddNumberToObject(lt, ra_lidar_target_status_name(k), core.stats.lt_status[k]);
	cJSON_AddItemToObject(st, "revolutions_by_target_status", lt);
	cJSON_AddItemToObject(st, "rcs_floor", ra_report_rcs_floor_json(&core.reg.floor));
	cJSON_AddItemToObject(root, "stats", st);
	for (size_t i = 0; i < core.reg.n_groups; i++) {
		const struct ra_reg_group *g = &core.groups[i];
		if (g->status == RA_GROUP_MOVING)
			continue; /* the moves between poses: counted in stats.groups only */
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
		cJSON_AddNumberToObject(o, "azimuth_mean_deg", g->azimuth_mean / DEG);
		cJSON_AddNumberToObject(o, "azimuth_sd_deg", g->azimuth_sd / DEG);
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
	cJSON_AddItemToObject(root, "groups", gr);
	cJSON_AddItemToObject(root, "guidance", run.guidance);
	char *js = cJSON_Print(root);
	rc = ra_write_atomic(out, "correspondences.csv", csv, strlen(csv), err, sizeof err);
	if (!rc)
		rc = ra_write_atomic(out, "registration.json", js ? js : "{}", js ? strlen(js) : 2, err, sizeof err);
	free(js);
	free(csv);
	cJSON_Delete(root);
	fprintf(stderr, "radalign register: %zu correspondences from %lu revolutions (target found in %lu) and %lu radar "
		"cycles; %llu pairs in %llu rest groups\n", core.reg.n_out, core.stats.revolutions, core.stats.targets_found,
		core.stats.radar_cycles, (unsigned long long)core.reg.stats.pairs, (unsigned long long)core.reg.stats.accepted);
	size_t n = core.reg.n_out;
	ra_core_free(&core);
	if (rc) {
		fprintf(stderr, "radalign register: %s\n", err);
		return RA_EXIT_FAIL;
	}
	if (n == 0) {
		fprintf(stderr, "radalign register: no correspondence: the target was never seen by both sensors at rest\n");
		return RA_EXIT_FAIL;
	}
	return RA_EXIT_OK;
}
