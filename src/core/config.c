/* SPDX-License-Identifier: Apache-2.0 */
/* The configuration file. Like the scenario loader: a table per object of
 * the numeric keys with their ranges (util/json_keys.h), so every refusal
 * names its path. One function per section of the file. */
#include "radalign/config.h"
#include "radalign/calib.h"
#include "radalign/can_source.h"
#include "radalign/core.h"
#include "radalign/radar_layout.h"

#include <cjson/cJSON.h>
#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/file.h"
#include "util/json_keys.h"
#include "util/units.h"

void ra_config_default(struct ra_config *c)
{
	memset(c, 0, sizeof *c);
	strcpy(c->radar_layout, "srr208");
	strcpy(c->lidar_model, "auto");
	ra_target_default(&c->target);
	ra_reg_opts_default(&c->reg);
	ra_lidar_target_opts_default(&c->lidar_target);
	ra_guidance_opts_default(&c->guidance);
	c->guidance.select_model = c->rcs_curve != RA_RCS_CURVE_PAPER;
	ra_camera_target_opts_default(&c->camera.target);
	struct ra_daemon_config *d = &c->daemon;
	strcpy(d->can_interface, "can0");
	d->lidar_port = 2368;
	strcpy(d->state_dir, "/var/lib/radalign");
	d->sensor_timeout_s = 1.0;
	d->tolerance_deg = 1.0;
	d->k_sigma = 2.0;
	c->yaw = (struct ra_yaw_config){.tolerance_deg = 1.0, .min_speed_mps = 1.0, .min_distance_m = 20.0,
					.max_turn_deg_per_m = 3.0, .axle_distance_m = 4.0, .max_curve_bias_share = 0.25,
					.max_segment_shift_deg = 0.1, .range_rate_noise_mps = 0.03, .azimuth_noise_deg = 0.5,
					.sigma_floor_deg = 0.01, .lidar = true, .lidar_sigma_floor_deg = 0.03,
					.paths_k_sigma = 3.0};
	d->drive_s = 120;
	d->min_drive_s = 10;
	d->drive_wait_s = 120;
	d->bootstrap = 200;
	d->min_poses = 7;
	d->collect_idle_s = 20;
	d->collect_timeout_s = 900;
	d->max_correction_deg = 5;
	d->status_id = 0x5A0;
	d->status_period_s = 0.1;
	d->uds_req = 0x7B0, d->uds_resp = 0x7B8, d->uds_func = 0x7DF;
	d->s3_timeout_s = 5.0;
	d->security_routine = d->security_clear_dtc = true;
	d->reports_keep = 5;
	d->gpio_line = -1;
	d->blink_s = 0.5;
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

/* A CAN identifier: a number or a "0x..." string; above 0x7FF it is 29-bit. */
static int can_id(const cJSON *j, const char *path, uint32_t *id, char *err, size_t len)
{
	double v = -1;
	if (cJSON_IsNumber(j)) {
		v = j->valuedouble;
	} else if (cJSON_IsString(j)) {
		char *end;
		errno = 0;
		unsigned long u = strtoul(j->valuestring, &end, 0);
		if (!errno && end != j->valuestring && !*end && j->valuestring[0] != '-')
			v = (double)u;
	} else {
		snprintf(err, len, "%s: expected a CAN identifier (a number or a string like \"0x7B0\")", path);
		return -EINVAL;
	}
	if (!(v >= 0 && v <= 0x1FFFFFFF) || v != floor(v)) {
		snprintf(err, len, "%s: not a CAN identifier (0 to 0x1FFFFFFF)", path);
		return -EINVAL;
	}
	*id = (uint32_t)v | (v > 0x7FF ? RA_CAN_EFF : 0);
	return 0;
}

static int iface(const cJSON *j, const char *path, char *dst, char *err, size_t len)
{
	int rc = string(j, path, dst, 16, err, len);
	if (rc)
		snprintf(err, len, "%s: expected an interface name of 1 to 15 characters", path);
	else if (strchr(dst, '/') || strchr(dst, ' ')) {
		snprintf(err, len, "%s: '%s' is not an interface name", path, dst);
		rc = -EINVAL;
	}
	return rc;
}

static int daemon_status_frame(const cJSON *j, struct ra_daemon_config *d, char *err, size_t len)
{
	int rc;
	double period = d->status_period_s * 1e3;
	const struct ra_json_num ks[] = {{"period_ms", &period, 10, 10000, 1}};
	static const char *const xs[] = {"id", NULL};
	if ((rc = ra_json_numbers(j, "daemon.status_frame", ks, 1, xs, err, len)))
		return rc;
	d->status_period_s = period / 1e3;
	const cJSON *i = cJSON_GetObjectItemCaseSensitive(j, "id");
	if (i && (rc = can_id(i, "daemon.status_frame.id", &d->status_id, err, len)))
		return rc;
	return 0;
}

/* daemon.uds.security: which services SecurityAccess guards, true or false each. */
static int daemon_uds_security(const cJSON *j, struct ra_daemon_config *d, char *err, size_t len)
{
	static const char *const keys[] = {"routine_control", "clear_dtc", NULL};
	bool *dst[] = {&d->security_routine, &d->security_clear_dtc};
	int rc = ra_json_numbers(j, "daemon.uds.security", NULL, 0, keys, err, len);
	if (rc)
		return rc;
	for (int k = 0; keys[k]; k++) {
		const cJSON *b = cJSON_GetObjectItemCaseSensitive(j, keys[k]);
		if (!b)
			continue;
		if (!cJSON_IsBool(b)) {
			snprintf(err, len, "daemon.uds.security.%s: expected true or false", keys[k]);
			return -EINVAL;
		}
		*dst[k] = cJSON_IsTrue(b);
	}
	return 0;
}

/* daemon.uds; *uds_if is set when it names its own interface. */
static int daemon_uds(const cJSON *j, struct ra_daemon_config *d, bool *uds_if, char *err, size_t len)
{
	int rc;
	double s3 = d->s3_timeout_s * 1e3;
	const struct ra_json_num ku[] = {{"s3_timeout_ms", &s3, 500, 60000, 1}};
	static const char *const xu[] = {"interface", "physical_request_id", "physical_response_id",
					 "functional_request_id", "security_key_file", "security", NULL};
	if ((rc = ra_json_numbers(j, "daemon.uds", ku, 1, xu, err, len)))
		return rc;
	d->s3_timeout_s = s3 / 1e3;
	const cJSON *i;
	if ((i = cJSON_GetObjectItemCaseSensitive(j, "security_key_file"))) {
		if ((rc = string(i, "daemon.uds.security_key_file", d->security_key_file, sizeof d->security_key_file, err,
				 len)))
			return rc;
		if (d->security_key_file[0] != '/') {
			snprintf(err, len, "daemon.uds.security_key_file: expected an absolute path");
			return -EINVAL;
		}
	}
	if ((i = cJSON_GetObjectItemCaseSensitive(j, "security")) && (rc = daemon_uds_security(i, d, err, len)))
		return rc;
	if ((i = cJSON_GetObjectItemCaseSensitive(j, "interface"))) {
		if ((rc = iface(i, "daemon.uds.interface", d->uds_interface, err, len)))
			return rc;
		*uds_if = true;
	}
	static const char *const ids[] = {"physical_request_id", "physical_response_id", "functional_request_id"};
	uint32_t *dst[] = {&d->uds_req, &d->uds_resp, &d->uds_func};
	for (int n = 0; n < 3; n++) {
		char path[64];
		snprintf(path, sizeof path, "daemon.uds.%s", ids[n]);
		if ((i = cJSON_GetObjectItemCaseSensitive(j, ids[n])) && (rc = can_id(i, path, dst[n], err, len)))
			return rc;
	}
	if (d->uds_req == d->uds_resp || d->uds_func == d->uds_resp || d->uds_req == d->uds_func) {
		snprintf(err, len, "daemon.uds: the request, response and functional ids must differ");
		return -EINVAL;
	}
	return 0;
}

static int daemon_gpio(const cJSON *j, struct ra_daemon_config *d, char *err, size_t len)
{
	int rc;
	double blink = d->blink_s * 1e3, line = -1;
	const struct ra_json_num kg[] = {{"blink_ms", &blink, 50, 10000, 1}, {"line", &line, 0, 4095, 1}};
	static const char *const xg[] = {"chip", "name", "active_low", NULL};
	if ((rc = ra_json_numbers(j, "daemon.gpio", kg, 2, xg, err, len)))
		return rc;
	static const char *const whole[] = {"line", NULL};
	if ((rc = ra_json_integers(j, "daemon.gpio", whole, err, len)))
		return rc;
	d->blink_s = blink / 1e3;
	d->gpio_line = (int)line;
	const cJSON *i;
	strcpy(d->gpio_chip, "gpiochip0");
	if ((i = cJSON_GetObjectItemCaseSensitive(j, "chip")) &&
	    (rc = string(i, "daemon.gpio.chip", d->gpio_chip, sizeof d->gpio_chip, err, len)))
		return rc;
	if ((i = cJSON_GetObjectItemCaseSensitive(j, "name")) &&
	    (rc = string(i, "daemon.gpio.name", d->gpio_name, sizeof d->gpio_name, err, len)))
		return rc;
	if ((i = cJSON_GetObjectItemCaseSensitive(j, "active_low"))) {
		if (!cJSON_IsBool(i)) {
			snprintf(err, len, "daemon.gpio.active_low: expected true or false");
			return -EINVAL;
		}
		d->gpio_active_low = cJSON_IsTrue(i);
	}
	if ((d->gpio_line >= 0) == (d->gpio_name[0] != 0)) {
		snprintf(err, len, "daemon.gpio: give exactly one of \"line\" (an offset on the chip) or \"name\"");
		return -EINVAL;
	}
	d->gpio = true;
	return 0;
}

static int daemon_section(const cJSON *j, struct ra_daemon_config *d, char *err, size_t len)
{
	double port = d->lidar_port, timeout = d->sensor_timeout_s * 1e3, boot = d->bootstrap, mp = d->min_poses,
	       keep = d->reports_keep;
	const struct ra_json_num k[] = {{"lidar_port", &port, 1, 65535, 1},
				{"sensor_timeout_ms", &timeout, 50, 600000, 1},
				{"tolerance_deg", &d->tolerance_deg, 0.01, 45, 1},
				{"k_sigma", &d->k_sigma, 0, 10, 1},
				{"drive_s", &d->drive_s, 1, 7200, 1},
				{"min_drive_s", &d->min_drive_s, 1, 7200, 1},
				{"drive_wait_s", &d->drive_wait_s, 1, 86400, 1},
				{"bootstrap", &boot, 0, 100000, 1},
				{"min_poses", &mp, 7, RA_CORE_MAX_CORR, 1},
				{"collect_idle_s", &d->collect_idle_s, 1, 3600, 1},
				{"collect_timeout_s", &d->collect_timeout_s, 10, 86400, 1},
				{"max_correction_deg", &d->max_correction_deg, 0.1, 45, 1},
				{"reports_keep", &keep, 0, 1000, 1}};
	static const char *const x[] = {"can_interface", "lidar_source", "state_dir", "record_dir",
					"status_frame",  "uds",          "gpio",      NULL};
	static const char *const whole[] = {"lidar_port", "bootstrap", "min_poses", "reports_keep", NULL};
	int rc = ra_json_numbers(j, "daemon", k, sizeof k / sizeof k[0], x, err, len);
	if (!rc)
		rc = ra_json_integers(j, "daemon", whole, err, len);
	if (rc)
		return rc;
	d->lidar_port = (uint16_t)port;
	d->sensor_timeout_s = timeout / 1e3;
	d->bootstrap = (unsigned)boot;
	d->min_poses = (unsigned)mp;
	d->reports_keep = (unsigned)keep;
	const cJSON *e;
	bool uds_if = false;
	if ((e = cJSON_GetObjectItemCaseSensitive(j, "can_interface")) &&
	    (rc = iface(e, "daemon.can_interface", d->can_interface, err, len)))
		return rc;
	if ((e = cJSON_GetObjectItemCaseSensitive(j, "lidar_source"))) {
		struct in_addr a;
		if ((rc = string(e, "daemon.lidar_source", d->lidar_source, sizeof d->lidar_source, err, len)))
			return rc;
		if (inet_pton(AF_INET, d->lidar_source, &a) != 1) {
			snprintf(err, len, "daemon.lidar_source: '%s' is not an IPv4 address", d->lidar_source);
			return -EINVAL;
		}
	}
	if ((e = cJSON_GetObjectItemCaseSensitive(j, "state_dir"))) {
		if ((rc = string(e, "daemon.state_dir", d->state_dir, sizeof d->state_dir, err, len)))
			return rc;
		if (d->state_dir[0] != '/') {
			snprintf(err, len, "daemon.state_dir: expected an absolute path");
			return -EINVAL;
		}
	}
	if ((e = cJSON_GetObjectItemCaseSensitive(j, "record_dir"))) {
		if ((rc = string(e, "daemon.record_dir", d->record_dir, sizeof d->record_dir, err, len)))
			return rc;
		if (d->record_dir[0] != '/') {
			snprintf(err, len, "daemon.record_dir: expected an absolute path");
			return -EINVAL;
		}
	}
	if ((e = cJSON_GetObjectItemCaseSensitive(j, "status_frame")) && (rc = daemon_status_frame(e, d, err, len)))
		return rc;
	if ((e = cJSON_GetObjectItemCaseSensitive(j, "uds")) && (rc = daemon_uds(e, d, &uds_if, err, len)))
		return rc;
	if (!uds_if)
		strcpy(d->uds_interface, d->can_interface);
	if (d->status_id == d->uds_req || d->status_id == d->uds_resp || d->status_id == d->uds_func) {
		snprintf(err, len, "daemon.status_frame.id: 0x%X is also a UDS id", (unsigned)(d->status_id & RA_CAN_ID_MASK));
		return -EINVAL;
	}
	if ((e = cJSON_GetObjectItemCaseSensitive(j, "gpio")) && (rc = daemon_gpio(e, d, err, len)))
		return rc;
	return 0;
}

/* A rough calibration object: metres and degrees in, metres and radians kept. */
static int initial(const cJSON *j, const char *path, double *p, char *err, size_t len)
{
	const struct ra_json_num k[] = {{"p_x", &p[RA_PX], -20, 20, 1},       {"p_y", &p[RA_PY], -20, 20, 1},
				{"p_z", &p[RA_PZ], -20, 20, 1},       {"theta_z", &p[RA_TZ], -180, 180, RA_DEG},
				{"theta_y", &p[RA_TY], -90, 90, RA_DEG}, {"theta_x", &p[RA_TX], -180, 180, RA_DEG},
				{"range_offset", &p[RA_DR], -2, 2, 1}};
	return ra_json_numbers(j, path, k, 7, NULL, err, len);
}

/* A section's reader: j is the section's object (present), c the configuration. */
typedef int section_fn(const cJSON *j, struct ra_config *c, char *err, size_t len);

/* radar.detection_floor_dbsm: "auto", "off" or a fixed floor. */
static int detection_floor(const cJSON *fl, struct ra_reg_opts *o, char *err, size_t len)
{
	if (cJSON_IsString(fl) && !strcmp(fl->valuestring, "auto")) {
		o->rcs_floor_mode = RA_RCS_FLOOR_AUTO;
	} else if (cJSON_IsString(fl) && !strcmp(fl->valuestring, "off")) {
		o->rcs_floor_mode = RA_RCS_FLOOR_OFF;
	} else if (cJSON_IsNumber(fl) && fl->valuedouble >= -100 && fl->valuedouble <= 50) {
		o->rcs_floor_mode = RA_RCS_FLOOR_FIXED;
		o->rcs_floor_dbsm = fl->valuedouble;
	} else {
		snprintf(err, len, "radar.detection_floor_dbsm: expected \"auto\", \"off\" or a number in [-100, 50]");
		return -EINVAL;
	}
	return 0;
}

static int radar_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	double sid = c->radar_sensor_id;
	double az = c->reg.azimuth_max_rad / RA_DEG, rcs = isfinite(c->reg.rcs_min_dbsm) ? c->reg.rcs_min_dbsm : -100;
	const struct ra_json_num k[] = {{"sensor_id", &sid, 0, 7, 1}, {"azimuth_window_deg", &az, 1, 90, 1},
					{"rcs_min_dbsm", &rcs, -100, 50, 1}};
	static const char *const x[] = {"layout", "detection_floor_dbsm", NULL};
	static const char *const whole[] = {"sensor_id", NULL};
	int rc = ra_json_numbers(j, "radar", k, 3, x, err, len);
	if (!rc)
		rc = ra_json_integers(j, "radar", whole, err, len);
	if (rc)
		return rc;
	const cJSON *fl = cJSON_GetObjectItemCaseSensitive(j, "detection_floor_dbsm");
	if (fl && (rc = detection_floor(fl, &c->reg, err, len)))
		return rc;
	c->radar_sensor_id = (unsigned)sid;
	c->reg.azimuth_max_rad = az * RA_DEG;
	c->reg.rcs_min_dbsm = rcs <= -100 ? -INFINITY : rcs;
	const cJSON *l = cJSON_GetObjectItemCaseSensitive(j, "layout");
	return l ? string(l, "radar.layout", c->radar_layout, sizeof c->radar_layout, err, len) : 0;
}

static int lidar_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	static const char *const x[] = {"model", NULL};
	int rc = ra_json_numbers(j, "lidar", NULL, 0, x, err, len);
	if (rc)
		return rc;
	const cJSON *m = cJSON_GetObjectItemCaseSensitive(j, "model");
	if (m && (rc = string(m, "lidar.model", c->lidar_model, sizeof c->lidar_model, err, len)))
		return rc;
	if (strcmp(c->lidar_model, "auto") && strcmp(c->lidar_model, "hdl32e") && strcmp(c->lidar_model, "vlp16")) {
		snprintf(err, len, "lidar.model: expected \"auto\", \"hdl32e\" or \"vlp16\"");
		return -EINVAL;
	}
	return 0;
}

static int target_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	return ra_target_from_json(j, "target", &c->target, err, len);
}

static int calibration_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	static const char *const x[] = {"initial", "initial_camera", "model", NULL};
	static const char *const curves[] = {"auto", "paper", "azimuth"};
	int rc = ra_json_numbers(j, "calibration", NULL, 0, x, err, len);
	if (rc)
		return rc;
	const cJSON *rcv = cJSON_GetObjectItemCaseSensitive(j, "model");
	if (rcv) {
		int k = 3;
		while (k-- > 0 && !(cJSON_IsString(rcv) && !strcmp(rcv->valuestring, curves[k])))
			;
		if (k < 0)
			return ra_json_bad(err, len, "calibration.model", "expected \"auto\", \"paper\" or \"azimuth\"");
		c->rcs_curve = (enum ra_rcs_curve)k;
	}
	const cJSON *i = cJSON_GetObjectItemCaseSensitive(j, "initial");
	if (i && (rc = initial(i, "calibration.initial", c->reg.init, err, len)))
		return rc;
	if ((i = cJSON_GetObjectItemCaseSensitive(j, "initial_camera"))) {
		if ((rc = initial(i, "calibration.initial_camera", c->camera.initial, err, len)))
			return rc;
		c->camera.have_initial = true;
	}
	return 0;
}

static int registration_camera(const cJSON *cam, struct ra_camera_config *cc, char *err, size_t len)
{
	double cmf = cc->min_fixes;
	const struct ra_json_num kc[] = {{"window_s", &cc->window_s, 0.001, 1, 1},
					 {"lost_s", &cc->lost_s, 0.05, 10, 1},
					 {"min_fixes", &cmf, 1, 1000, 1}};
	static const char *const whole[] = {"min_fixes", NULL};
	int rc = ra_json_numbers(cam, "registration.camera", kc, 3, NULL, err, len);
	if (!rc)
		rc = ra_json_integers(cam, "registration.camera", whole, err, len);
	if (rc)
		return rc;
	cc->min_fixes = (unsigned)cmf;
	return 0;
}

static int registration_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	struct ra_reg_opts *o = &c->reg;
	double mf = o->min_fixes, mp = o->min_pairs;
	const struct ra_json_num k[] = {{"gate_m", &o->gate_m, 0.05, 5, 1},
					{"window_s", &o->window_s, 0.001, 1, 1},
					{"still_m", &o->still_m, 0.002, 1, 1},
					{"lost_s", &o->lost_s, 0.05, 10, 1},
					{"min_fixes", &mf, 1, 1000, 1},
					{"min_pairs", &mp, 1, 1000, 1},
					{"max_range_sd_m", &o->max_range_sd_m, 0.001, 5, 1},
					{"max_azimuth_sd_deg", &o->max_azimuth_sd_rad, 0.01, 30, RA_DEG},
					{"max_rcs_sd_db", &o->max_rcs_sd_db, 0.01, 30, 1}};
	static const char *const x[] = {"camera", NULL};
	static const char *const whole[] = {"min_fixes", "min_pairs", NULL};
	int rc = ra_json_numbers(j, "registration", k, 9, x, err, len);
	if (!rc)
		rc = ra_json_integers(j, "registration", whole, err, len);
	if (rc)
		return rc;
	o->min_fixes = (unsigned)mf;
	o->min_pairs = (unsigned)mp;
	const cJSON *cam = cJSON_GetObjectItemCaseSensitive(j, "camera");
	return cam ? registration_camera(cam, &c->camera, err, len) : 0;
}

static int lidar_target_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	struct ra_lidar_target_opts *o = &c->lidar_target;
	const struct ra_json_num k[] = {{"range_min_m", &o->range_min_m, 0.1, 100, 1},
					{"range_max_m", &o->range_max_m, 0.5, 200, 1},
					{"ground_tolerance_m", &o->ground_tolerance_m, 0.01, 1, 1},
					{"cluster_tolerance_m", &o->cluster_tolerance_m, 0.02, 2, 1},
					{"plane_tolerance_m", &o->plane_tolerance_m, 0.005, 0.5, 1},
					{"azimuth_step_deg", &o->azimuth_step_deg, 0.01, 2, 1}};
	return ra_json_numbers(j, "lidar_target", k, 6, NULL, err, len);
}

static int camera_target_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	struct ra_camera_target_opts *o = &c->camera.target;
	const struct ra_json_num k[] = {{"min_range_m", &o->min_range_m, 0.05, 100, 1},
					{"max_range_m", &o->max_range_m, 0.5, 500, 1},
					{"max_rms_px", &o->max_rms_px, 0.05, 20, 1},
					{"min_contrast", &o->min_contrast, 0, 255, 1}};
	int rc = ra_json_numbers(j, "camera_target", k, 4, NULL, err, len);
	if (rc)
		return rc;
	if (o->min_range_m >= o->max_range_m) {
		snprintf(err, len, "camera_target.min_range_m: must be below max_range_m");
		return -EINVAL;
	}
	return 0;
}

static int guidance_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	struct ra_guidance_opts *o = &c->guidance;
	const struct ra_json_num k[] = {{"goal_theta_y_deg", &o->goal_theta_y_deg, 0.001, 10, 1},
					{"range_sigma_m", &o->range_sigma_m, 0.001, 2, 1},
					{"rcs_sigma_db", &o->rcs_sigma_db, 0.01, 10, 1},
					{"c0_dbsm", &o->c0_dbsm, -20, 50, 1},
					{"c2", &o->c2, -5, 0, 1},
					{"goal_sigma_deg", &o->goal_sigma_deg, 0.001, 10, 1},
					{"range_min_m", &o->range_min_m, 0.5, 50, 1},
					{"range_max_m", &o->range_max_m, 0.5, 50, 1},
					{"azimuth_max_deg", &o->azimuth_max_deg, 0, 80, 1},
					{"height_min_m", &o->height_min_m, 0, 5, 1},
					{"height_max_m", &o->height_max_m, 0, 5, 1},
					{"lidar_elevation_max_deg", &o->lidar_elevation_max_deg, 3, 45, 1},
					{"rcs_drop_max_db", &o->rcs_drop_max_db, 5.5, 40, 1}};
	int rc = ra_json_numbers(j, "guidance", k, sizeof k / sizeof k[0], NULL, err, len);
	if (!rc && (o->range_max_m < o->range_min_m || o->height_max_m < o->height_min_m))
		return ra_json_bad(err, len, "guidance", "a maximum is below its minimum");
	return rc;
}

/* A VIN as ISO 3779 writes it: 17 digits and capital letters, no I, O or Q
 * (they read as 1 and 0). A typo here would file the report under the
 * wrong vehicle, so it is refused rather than copied. */
static int vin(const cJSON *j, char *dst, char *err, size_t len)
{
	const char *v = cJSON_IsString(j) ? j->valuestring : NULL;
	bool ok = v && strlen(v) == 17;
	for (size_t i = 0; ok && v[i]; i++)
		ok = ((v[i] >= '0' && v[i] <= '9') || (v[i] >= 'A' && v[i] <= 'Z')) && !strchr("IOQ", v[i]);
	if (!ok) {
		snprintf(err, len, "vehicle.vin: expected 17 characters, digits and capital letters except I, O and Q");
		return -EINVAL;
	}
	strcpy(dst, v);
	return 0;
}

static int vehicle_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	static const char *const x[] = {"vin", "radar_part", "radar_serial", NULL};
	struct ra_vehicle_config *v = &c->vehicle;
	int rc = ra_json_numbers(j, "vehicle", NULL, 0, x, err, len);
	const cJSON *e;
	if (!rc && (e = cJSON_GetObjectItemCaseSensitive(j, "vin")))
		rc = vin(e, v->vin, err, len);
	if (!rc && (e = cJSON_GetObjectItemCaseSensitive(j, "radar_part")))
		rc = string(e, "vehicle.radar_part", v->radar_part, sizeof v->radar_part, err, len);
	if (!rc && (e = cJSON_GetObjectItemCaseSensitive(j, "radar_serial")))
		rc = string(e, "vehicle.radar_serial", v->radar_serial, sizeof v->radar_serial, err, len);
	return rc;
}

/* "check": the yaw's tolerance and what a drive must be for it. */
static int check_section(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	struct ra_yaw_config *y = &c->yaw;
	const struct ra_json_num k[] = {{"yaw_tolerance_deg", &y->tolerance_deg, 0.01, 45, 1},
					{"yaw_min_speed_mps", &y->min_speed_mps, 0.1, 50, 1},
					{"yaw_min_distance_m", &y->min_distance_m, 1, 10000, 1},
					{"yaw_max_turn_deg_per_m", &y->max_turn_deg_per_m, 0.001, 100, 1},
					{"yaw_axle_distance_m", &y->axle_distance_m, 0, 20, 1},
					{"yaw_max_curve_bias_share", &y->max_curve_bias_share, 0.01, 1, 1},
					{"yaw_max_segment_shift_deg", &y->max_segment_shift_deg, 0.001, 10, 1},
					{"yaw_range_rate_noise_mps", &y->range_rate_noise_mps, 0.001, 2, 1},
					{"yaw_azimuth_noise_deg", &y->azimuth_noise_deg, 0, 10, 1},
					{"yaw_sigma_floor_deg", &y->sigma_floor_deg, 0, 5, 1},
					{"yaw_lidar_sigma_floor_deg", &y->lidar_sigma_floor_deg, 0, 5, 1},
					{"yaw_paths_k_sigma", &y->paths_k_sigma, 1, 10, 1}};
	static const char *const x[] = {"yaw_required", "yaw_lidar", NULL};
	int rc = ra_json_numbers(j, "check", k, sizeof k / sizeof k[0], x, err, len);
	const char *bk[] = {"check.yaw_required", "check.yaw_lidar"};
	bool *bv[] = {&y->required, &y->lidar};
	for (int i = 0; !rc && i < 2; i++) {
		const cJSON *b = cJSON_GetObjectItemCaseSensitive(j, bk[i] + 6);
		if (!b)
			continue;
		if (!cJSON_IsBool(b)) {
			snprintf(err, len, "%s: expected true or false", bk[i]);
			return -EINVAL;
		}
		*bv[i] = cJSON_IsTrue(b);
	}
	return rc;
}

static int daemon_section_of(const cJSON *j, struct ra_config *c, char *err, size_t len)
{
	return daemon_section(j, &c->daemon, err, len);
}

/* The sections in the order they are read (a refusal names the first bad one). */
static const struct {
	const char *key;
	section_fn *read;
} sections[] = {
	{"radar", radar_section},
	{"lidar", lidar_section},
	{"target", target_section},
	{"calibration", calibration_section},
	{"registration", registration_section},
	{"lidar_target", lidar_target_section},
	{"camera_target", camera_target_section},
	{"guidance", guidance_section},
	{"daemon", daemon_section_of},
	{"vehicle", vehicle_section},
	{"check", check_section},
};
#define N_SECTIONS (sizeof sections / sizeof sections[0])

static int config_root(const cJSON *root, struct ra_config *c, char *err, size_t len)
{
	const char *top[N_SECTIONS + 2];
	for (size_t i = 0; i < N_SECTIONS; i++)
		top[i] = sections[i].key;
	top[N_SECTIONS] = "comment";
	top[N_SECTIONS + 1] = NULL;
	int rc = ra_json_numbers(root, "config", NULL, 0, top, err, len);
	for (size_t i = 0; i < N_SECTIONS && !rc; i++) {
		const cJSON *j = cJSON_GetObjectItemCaseSensitive(root, sections[i].key);
		if (j)
			rc = sections[i].read(j, c, err, len);
	}
	/* the guidance bounds the model radalign check will fit */
	c->guidance.select_model = c->rcs_curve != RA_RCS_CURVE_PAPER;
	return rc;
}

/* Where parsing stopped, as an editor shows it: line and column (both
 * from 1, the column in bytes), and the text there. */
static void json_error(const char *json, const char *at, char *err, size_t len)
{
	unsigned line = 1;
	const char *bol = json;
	for (const char *p = json; p < at; p++)
		if (*p == '\n')
			line++, bol = p + 1;
	/* the text went on after a whole value: say so, not "not valid" */
	const char *end = NULL;
	cJSON *first = cJSON_ParseWithOpts(json, &end, 0);
	bool trailing = first != NULL;
	cJSON_Delete(first);
	char near[24];
	size_t n = 0;
	for (const char *p = at; *p && *p != '\n' && n < sizeof near - 1; p++)
		near[n++] = (unsigned char)*p < 0x20 ? ' ' : *p;
	near[n] = 0;
	const char *what = !*at ? "the file ends there" : *at == '\n' ? "the line ends there" : "near '";
	snprintf(err, len, "config: %s at line %u, column %u: %s%s%s", trailing ? "text after the JSON value" : "not valid JSON",
		 line, (unsigned)(at - bol) + 1, what, n ? near : "", n ? "'" : "");
}

int ra_config_parse(const char *json, struct ra_config *c, char *err, size_t len)
{
	const char *end = NULL;
	/* require_null_terminated: nothing but white space after the value */
	cJSON *root = cJSON_ParseWithOpts(json, &end, 1);
	if (!root) {
		json_error(json, end && end >= json ? end : json, err, len);
		return -EINVAL;
	}
	int rc = config_root(root, c, err, len);
	cJSON_Delete(root);
	return rc;
}

/* A configuration is a few kilobytes; a mebibyte is not one. */
#define CONFIG_FILE_MAX ((1 << 20) - 1)

int ra_config_read_file(const char *path, struct ra_config *c, char *err, size_t len)
{
	char why[400];
	size_t n;
	char *json = ra_read_file_alloc(path, CONFIG_FILE_MAX, &n, why, sizeof why);
	if (!json) {
		int e = errno;
		if (e == EFBIG)
			snprintf(err, len, "%s: larger than 1 MiB", path);
		else if (e == EISDIR)
			snprintf(err, len, "%s: is a directory, not a configuration file", path);
		else
			snprintf(err, len, "%s: %s", path, strerror(e));
		return -e;
	}
	size_t text = strlen(json);
	if (text != n) { /* the parser would stop at the NUL, the rest unread */
		free(json);
		snprintf(err, len, "%s: config: a NUL byte at offset %zu: not a text file", path, text);
		return -EINVAL;
	}
	int rc = ra_config_parse(json, c, why, sizeof why);
	free(json);
	if (rc)
		snprintf(err, len, "%s: %s", path, why);
	return rc;
}
