/* The configuration file. Like the scenario loader: a table per object of
 * the numeric keys with their ranges, so every refusal names its path. */
#include "radalign/config.h"
#include "radalign/calib.h"
#include "radalign/radar_layout.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

void ra_config_default(struct ra_config *c)
{
	memset(c, 0, sizeof *c);
	strcpy(c->radar_layout, "srr208");
	strcpy(c->lidar_model, "auto");
	ra_target_default(&c->target);
	ra_reg_opts_default(&c->reg);
	ra_lidar_target_opts_default(&c->lidar_target);
	ra_guidance_opts_default(&c->guidance);
}

struct key {
	const char *name;
	double *dst;
	double lo, hi, scale; /* stored = value · scale */
};

static int object(const cJSON *j, const char *path, const struct key *k, size_t n, const char *const *extra, char *err,
		  size_t len)
{
	if (!cJSON_IsObject(j)) {
		snprintf(err, len, "%s: expected an object", path);
		return -EINVAL;
	}
	for (const cJSON *e = j->child; e; e = e->next) {
		size_t i;
		for (i = 0; i < n && strcmp(k[i].name, e->string); i++)
			;
		if (i == n) {
			int ok = 0;
			for (const char *const *x = extra; x && *x && !ok; x++)
				ok = !strcmp(*x, e->string);
			if (!ok) {
				snprintf(err, len, "%s.%s: unknown key", path, e->string);
				return -EINVAL;
			}
			continue;
		}
		if (!cJSON_IsNumber(e)) {
			snprintf(err, len, "%s.%s: expected a number", path, e->string);
			return -EINVAL;
		}
		if (!(e->valuedouble >= k[i].lo && e->valuedouble <= k[i].hi)) {
			snprintf(err, len, "%s.%s: %g is out of range [%g, %g]", path, e->string, e->valuedouble, k[i].lo,
				 k[i].hi);
			return -EINVAL;
		}
		*k[i].dst = e->valuedouble * k[i].scale;
	}
	return 0;
}

static int string(const cJSON *j, const char *path, char *dst, size_t cap, char *err, size_t len)
{
	if (!cJSON_IsString(j) || !j->valuestring[0] || strlen(j->valuestring) >= cap) {
		snprintf(err, len, "%s: expected a non-empty string", path);
		return -EINVAL;
	}
	strcpy(dst, j->valuestring);
	return 0;
}

int ra_config_parse(const char *json, struct ra_config *c, char *err, size_t len)
{
	int rc = 0;
	cJSON *root = cJSON_Parse(json);
	if (!root) {
		snprintf(err, len, "config: not valid JSON");
		return -EINVAL;
	}
	static const char *const top[] = {"radar", "lidar", "target", "calibration", "registration", "guidance",
					  "lidar_target", "comment", NULL};
	if ((rc = object(root, "config", NULL, 0, top, err, len)))
		goto out;
	const cJSON *j;
	if ((j = cJSON_GetObjectItemCaseSensitive(root, "radar"))) {
		double sid = c->radar_sensor_id;
		double az = c->reg.azimuth_max_rad / DEG, rcs = isfinite(c->reg.rcs_min_dbsm) ? c->reg.rcs_min_dbsm : -100;
		const struct key k[] = {{"sensor_id", &sid, 0, 7, 1}, {"azimuth_window_deg", &az, 1, 90, 1},
					{"rcs_min_dbsm", &rcs, -100, 50, 1}};
		static const char *const x[] = {"layout", NULL};
		if ((rc = object(j, "radar", k, 3, x, err, len)))
			goto out;
		c->radar_sensor_id = (unsigned)sid;
		c->reg.azimuth_max_rad = az * DEG;
		c->reg.rcs_min_dbsm = rcs <= -100 ? -INFINITY : rcs;
		const cJSON *l = cJSON_GetObjectItemCaseSensitive(j, "layout");
		if (l && (rc = string(l, "radar.layout", c->radar_layout, sizeof c->radar_layout, err, len)))
			goto out;
	}
	if ((j = cJSON_GetObjectItemCaseSensitive(root, "lidar"))) {
		static const char *const x[] = {"model", NULL};
		if ((rc = object(j, "lidar", NULL, 0, x, err, len)))
			goto out;
		const cJSON *m = cJSON_GetObjectItemCaseSensitive(j, "model");
		if (m && (rc = string(m, "lidar.model", c->lidar_model, sizeof c->lidar_model, err, len)))
			goto out;
		if (strcmp(c->lidar_model, "auto") && strcmp(c->lidar_model, "hdl32e") && strcmp(c->lidar_model, "vlp16")) {
			snprintf(err, len, "lidar.model: expected \"auto\", \"hdl32e\" or \"vlp16\"");
			rc = -EINVAL;
			goto out;
		}
	}
	if ((j = cJSON_GetObjectItemCaseSensitive(root, "target")) && (rc = ra_target_from_json(j, "target", &c->target, err, len)))
		goto out;
	if ((j = cJSON_GetObjectItemCaseSensitive(root, "calibration"))) {
		static const char *const x[] = {"initial", NULL};
		if ((rc = object(j, "calibration", NULL, 0, x, err, len)))
			goto out;
		const cJSON *i = cJSON_GetObjectItemCaseSensitive(j, "initial");
		double *p = c->reg.init;
		const struct key k[] = {{"p_x", &p[RA_PX], -20, 20, 1},        {"p_y", &p[RA_PY], -20, 20, 1},
					{"p_z", &p[RA_PZ], -20, 20, 1},        {"theta_z", &p[RA_TZ], -180, 180, DEG},
					{"theta_y", &p[RA_TY], -90, 90, DEG},  {"theta_x", &p[RA_TX], -180, 180, DEG},
					{"range_offset", &p[RA_DR], -2, 2, 1}};
		if (i && (rc = object(i, "calibration.initial", k, 7, NULL, err, len)))
			goto out;
	}
	if ((j = cJSON_GetObjectItemCaseSensitive(root, "registration"))) {
		struct ra_reg_opts *o = &c->reg;
		double mf = o->min_fixes, mp = o->min_pairs;
		const struct key k[] = {{"gate_m", &o->gate_m, 0.05, 5, 1},
					{"window_s", &o->window_s, 0.001, 1, 1},
					{"still_m", &o->still_m, 0.002, 1, 1},
					{"lost_s", &o->lost_s, 0.05, 10, 1},
					{"min_fixes", &mf, 1, 1000, 1},
					{"min_pairs", &mp, 1, 1000, 1},
					{"max_range_sd_m", &o->max_range_sd_m, 0.001, 5, 1},
					{"max_azimuth_sd_deg", &o->max_azimuth_sd_rad, 0.01, 30, DEG},
					{"max_rcs_sd_db", &o->max_rcs_sd_db, 0.01, 30, 1}};
		if ((rc = object(j, "registration", k, 9, NULL, err, len)))
			goto out;
		o->min_fixes = (unsigned)mf;
		o->min_pairs = (unsigned)mp;
	}
	if ((j = cJSON_GetObjectItemCaseSensitive(root, "lidar_target"))) {
		struct ra_lidar_target_opts *o = &c->lidar_target;
		const struct key k[] = {{"range_min_m", &o->range_min_m, 0.1, 100, 1},
					{"range_max_m", &o->range_max_m, 0.5, 200, 1},
					{"ground_tolerance_m", &o->ground_tolerance_m, 0.01, 1, 1},
					{"cluster_tolerance_m", &o->cluster_tolerance_m, 0.02, 2, 1},
					{"plane_tolerance_m", &o->plane_tolerance_m, 0.005, 0.5, 1},
					{"azimuth_step_deg", &o->azimuth_step_deg, 0.01, 2, 1}};
		if ((rc = object(j, "lidar_target", k, 6, NULL, err, len)))
			goto out;
	}
	if ((j = cJSON_GetObjectItemCaseSensitive(root, "guidance"))) {
		struct ra_guidance_opts *o = &c->guidance;
		const struct key k[] = {{"goal_theta_y_deg", &o->goal_theta_y_deg, 0.001, 10, 1},
					{"range_sigma_m", &o->range_sigma_m, 0.001, 2, 1},
					{"rcs_sigma_db", &o->rcs_sigma_db, 0.01, 10, 1},
					{"c0_dbsm", &o->c0_dbsm, -20, 50, 1},
					{"c2", &o->c2, -5, 0, 1}};
		if ((rc = object(j, "guidance", k, 5, NULL, err, len)))
			goto out;
	}
out:
	cJSON_Delete(root);
	return rc;
}

int ra_config_read_file(const char *path, struct ra_config *c, char *err, size_t len)
{
	FILE *f = fopen(path, "r");
	if (!f) {
		snprintf(err, len, "%s: %s", path, strerror(errno));
		return -errno;
	}
	static char buf[1 << 20];
	size_t n = fread(buf, 1, sizeof buf - 1, f);
	int big = !feof(f);
	fclose(f);
	if (big) {
		snprintf(err, len, "%s: larger than 1 MiB", path);
		return -EFBIG;
	}
	buf[n] = 0;
	char e2[400];
	int rc = ra_config_parse(buf, c, e2, sizeof e2);
	if (rc)
		snprintf(err, len, "%s: %s", path, e2);
	return rc;
}
