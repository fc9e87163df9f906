/* SPDX-License-Identifier: Apache-2.0 */
/* Scenario defaults and the JSON loader. Every key is looked up from one
 * table (JSON path, destination, allowed range; util/json_keys.h) so an
 * unknown key, a wrong type or an out-of-range value gets the same precise
 * message as in the configuration. One function per section of the file. */
#include "radalign/calib.h"
#include "radalign/core.h"
#include "radalign/radar_layout.h"
#include "sim/sim.h"
#include "sim/sim_physics.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "util/json_keys.h"

/* Field by field on zeroed memory, so that two scenarios built alike compare
 * equal byte for byte (a compound literal leaves its padding unspecified). */
static void set_box(struct ra_sim_box *b, double cx, double cy, double cz, double sx, double sy, double sz,
		    double yaw, double rcs, unsigned intensity)
{
	memset(b, 0, sizeof *b);
	b->center[0] = cx, b->center[1] = cy, b->center[2] = cz;
	b->size[0] = sx, b->size[1] = sy, b->size[2] = sz;
	b->yaw_deg = yaw;
	b->rcs_dbsm = rcs;
	b->intensity = intensity;
}

void ra_scenario_default(struct ra_scenario *s)
{
	memset(s, 0, sizeof *s);
	s->seed = 1;
	s->start_time_s = 1765000000.0;
	s->roughness_wavelength_m = 3.0;
	/* a workshop yard: a wall ahead, one to the left, two parked objects */
	s->n_boxes = 4;
	set_box(&s->box[0], 14.0, 0.0, 1.5, 0.3, 24.0, 3.0, 0.0, 15.0, 60);
	set_box(&s->box[1], 5.0, 11.0, 1.5, 20.0, 0.3, 3.0, 0.0, 12.0, 60);
	set_box(&s->box[2], 9.0, -7.5, 0.75, 4.5, 1.8, 1.5, 10.0, 20.0, 45);
	set_box(&s->box[3], 10.5, 5.5, 0.5, 0.8, 0.8, 1.0, 0.0, 8.0, 35);
	ra_target_default(&s->target);
	s->heights = 17;
	s->positions_per_height = 4;
	s->height_min_m = 0.15;
	s->height_max_m = 2.0;
	s->range_min_m = 2.0;
	s->range_max_m = 7.0;
	s->azimuth_max_deg = 40.0;
	s->rest_s = 4.0; /* each pose held 4 s: with 2 s the RCS noise left pitch short of 0.1° (README) */
	s->move_s = 1.0;
	s->drive_s = 120.0;
	s->drive_speed_mps = 1.5;
	s->drive_pitch_deg = 0.4;
	s->drive_roll_deg = 0.4;
	s->drive_period_s = 2.7;
	s->doppler.static_per_cycle = 20.0;
	s->doppler.movers = 3;
	s->doppler.mover_speed_mps = 8.0;
	s->doppler.ghost_probability = 0.03;
	s->doppler.range_rate_sigma_mps = 0.02;
	s->doppler.static_height_m[0] = 0.1, s->doppler.static_height_m[1] = 1.5;
	s->doppler.static_range_m[0] = 3.0, s->doppler.static_range_m[1] = 45.0;
	s->doppler.static_left_share = 0.5;
	s->radar_mount = (struct ra_mount){{0.60, 0.0, 0.45}, -0.8, 4.8, 0.0};
	s->lidar_mount = (struct ra_mount){{0.55, -0.13, 0.66}, 0.0, 0.0, -90.0};
	strcpy(s->radar_layout, "srr208");
	s->radar_rate_hz = 20.0;
	s->range_sigma_m = 0.05;
	s->azimuth_sigma_deg = 0.5;
	s->rcs_sigma_db = 0.7;
	s->rcs_c0_dbsm = ra_reflector_rcs_dbsm(s->target.reflector_edge_m, 24e9) - 0.5;
	s->rcs_c2 = -0.08;
	s->detect_threshold_dbsm = 4.0;
	s->detect_probability = 0.97;
	s->cycle_drop_probability = 0.01;
	s->clutter_per_cycle = 2.0;
	s->ghost_probability = 0.02;
	s->stand_visible_range_m = 5.0;
	s->lidar_rate_hz = 10.0;
	s->lidar_range_sigma_m = 0.02;
	s->lidar_dropout = 0.01;
	/* the camera, used only when the scenario has a "camera" section: 60°
	 * across 1280 × 720, 5° down, above the radar */
	s->camera.mount = (struct ra_mount){{0.50, 0.10, 1.00}, -95.0, 0.0, -90.0};
	s->camera.width = 1280;
	s->camera.height = 720;
	s->camera.fx = s->camera.fy = 640.0 / tan(30.0 * M_PI / 180.0);
	s->camera.cx = (1280 - 1) / 2.0;
	s->camera.cy = (720 - 1) / 2.0;
	s->camera.k1 = -0.10;
	s->camera.k2 = 0.02;
	s->camera.rate_hz = 10.0;
	s->camera.blur_px = 0.7;
	s->camera.noise_sigma = 2.0;
	ra_sim_physics_default(&s->phys);
}

static int mount(const cJSON *j, const char *path, struct ra_mount *m, char *err, size_t len)
{
	const struct ra_json_num t[] = {{"roll_deg", &m->roll_deg, -180, 180, 1},
					{"pitch_deg", &m->pitch_deg, -90, 90, 1},
					{"yaw_deg", &m->yaw_deg, -180, 180, 1}};
	static const char *const extra[] = {"position_m", NULL};
	char p[160];
	int rc = ra_json_numbers(j, path, t, 3, extra, err, len);
	if (rc)
		return rc;
	const cJSON *pos = cJSON_GetObjectItemCaseSensitive(j, "position_m");
	snprintf(p, sizeof p, "%s.position_m", path);
	return pos ? ra_json_vec(pos, p, m->pos, 3, 50, err, len) : 0;
}

/* A section's reader: j is the section's object (present), s the scenario. */
typedef int section_fn(const cJSON *j, struct ra_scenario *s, char *err, size_t len);

/* The camera section. Focal lengths and the principal point follow the
 * image size unless given: 60° across, centred. */
static int camera_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	struct ra_sim_camera *c = &s->camera;
	double w = c->width, h = c->height, fx = NAN, fy = NAN, cx = NAN, cy = NAN;
	const struct ra_json_num ck[] = {{"width", &w, 64, 8192, 1},
					 {"height", &h, 64, 8192, 1},
					 {"fx", &fx, 10, 1e5, 1},
					 {"fy", &fy, 10, 1e5, 1},
					 {"cx", &cx, 0, 8192, 1},
					 {"cy", &cy, 0, 8192, 1},
					 {"k1", &c->k1, -1, 1, 1},
					 {"k2", &c->k2, -1, 1, 1},
					 {"rate_hz", &c->rate_hz, 0.1, 60, 1},
					 {"blur_px", &c->blur_px, 0, 10, 1},
					 {"noise_sigma", &c->noise_sigma, 0, 50, 1}};
	static const char *const cxk[] = {"mount", NULL};
	int rc = ra_json_numbers(j, "camera", ck, sizeof ck / sizeof ck[0], cxk, err, len);
	if (rc)
		return rc;
	if (w != floor(w) || h != floor(h))
		return ra_json_bad(err, len, "camera.width", "width and height are whole numbers of pixels");
	c->width = (unsigned)w;
	c->height = (unsigned)h;
	c->fx = !isnan(fx) ? fx : !isnan(fy) ? fy : (w / 2.0) / tan(30.0 * M_PI / 180.0);
	c->fy = !isnan(fy) ? fy : c->fx;
	c->cx = !isnan(cx) ? cx : (w - 1) / 2.0;
	c->cy = !isnan(cy) ? cy : (h - 1) / 2.0;
	if (c->cx > w || c->cy > h)
		return ra_json_bad(err, len, "camera.cx", "the principal point is outside the image");
	/* the distortion must not fold back inside the image, or a pixel would
	 * see two directions: r·(1 + k1·r² + k2·r⁴) rising out to the corner */
	double ex = fmax(c->cx, w - 1 - c->cx) / c->fx, ey = fmax(c->cy, h - 1 - c->cy) / c->fy;
	double corner = sqrt(ex * ex + ey * ey), r = 0;
	for (; r * (1 + c->k1 * r * r + c->k2 * r * r * r * r) < corner; r += 1e-3)
		if (1 + 3 * c->k1 * r * r + 5 * c->k2 * r * r * r * r <= 0.05)
			return ra_json_bad(err, len, "camera.k1", "the radial distortion folds back inside the image");
	const cJSON *m = cJSON_GetObjectItemCaseSensitive(j, "mount");
	if (m && (rc = mount(m, "camera.mount", &c->mount, err, len)))
		return rc;
	c->enabled = true;
	return 0;
}

static int ground_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	const struct ra_json_num gk[] = {{"slope_deg", &s->slope_deg, -15, 15, 1},
					 {"roughness_m", &s->roughness_m, 0, 0.2, 1},
					 {"roughness_wavelength_m", &s->roughness_wavelength_m, 0.2, 100, 1}};
	return ra_json_numbers(j, "ground", gk, 3, NULL, err, len);
}

static int box(const cJSON *o, int i, struct ra_sim_box *b, char *err, size_t len)
{
	char p[64], q[80];
	double inten = 50;
	set_box(b, 0, 0, 0, 1, 1, 1, 0, 10, 50);
	const struct ra_json_num bk[] = {{"yaw_deg", &b->yaw_deg, -180, 180, 1},
					 {"rcs_dbsm", &b->rcs_dbsm, -40, 50, 1},
					 {"intensity", &inten, 0, 255, 1}};
	static const char *const bx[] = {"center_m", "size_m", NULL};
	int rc;
	snprintf(p, sizeof p, "objects[%d]", i);
	if ((rc = ra_json_numbers(o, p, bk, 3, bx, err, len)))
		return rc;
	snprintf(q, sizeof q, "%s.center_m", p);
	if ((rc = ra_json_vec(cJSON_GetObjectItemCaseSensitive(o, "center_m"), q, b->center, 3, 200, err, len)))
		return rc;
	snprintf(q, sizeof q, "%s.size_m", p);
	if ((rc = ra_json_vec(cJSON_GetObjectItemCaseSensitive(o, "size_m"), q, b->size, 3, 100, err, len)))
		return rc;
	if (!(b->size[0] > 0 && b->size[1] > 0 && b->size[2] > 0))
		return ra_json_bad(err, len, q, "sizes must be positive");
	b->intensity = (unsigned)inten;
	return 0;
}

static int objects_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	if (!cJSON_IsArray(j) || cJSON_GetArraySize(j) > RA_SIM_MAX_BOXES)
		return ra_json_bad(err, len, "objects", "expected a list of at most 16 boxes");
	s->n_boxes = 0;
	for (int i = 0; i < cJSON_GetArraySize(j); i++) {
		int rc = box(cJSON_GetArrayItem(j, i), i, &s->box[s->n_boxes], err, len);
		if (rc)
			return rc;
		s->n_boxes++;
	}
	return 0;
}

static int person(const cJSON *o, int i, struct ra_sim_person *w, char *err, size_t len)
{
	char p[64], q[80];
	w->speed_mps = 1.2;
	const struct ra_json_num wk[] = {{"speed_mps", &w->speed_mps, 0.1, 5, 1}};
	static const char *const wx[] = {"from_m", "to_m", NULL};
	int rc;
	snprintf(p, sizeof p, "people[%d]", i);
	if ((rc = ra_json_numbers(o, p, wk, 1, wx, err, len)))
		return rc;
	snprintf(q, sizeof q, "%s.from_m", p);
	if ((rc = ra_json_vec(cJSON_GetObjectItemCaseSensitive(o, "from_m"), q, w->from, 2, 200, err, len)))
		return rc;
	snprintf(q, sizeof q, "%s.to_m", p);
	return ra_json_vec(cJSON_GetObjectItemCaseSensitive(o, "to_m"), q, w->to, 2, 200, err, len);
}

static int people_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	if (!cJSON_IsArray(j) || cJSON_GetArraySize(j) > RA_SIM_MAX_PEOPLE)
		return ra_json_bad(err, len, "people", "expected a list of at most 4 people");
	s->n_people = 0;
	for (int i = 0; i < cJSON_GetArraySize(j); i++) {
		int rc = person(cJSON_GetArrayItem(j, i), i, &s->person[s->n_people], err, len);
		if (rc)
			return rc;
		s->n_people++;
	}
	return 0;
}

static int target_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	return ra_target_from_json(j, "target", &s->target, err, len);
}

static int session_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	double heights = s->heights, per = s->positions_per_height;
	const struct ra_json_num sk[] = {{"heights", &heights, 1, 64, 1},
					 {"positions_per_height", &per, 1, 64, 1},
					 {"height_min_m", &s->height_min_m, 0.05, 3, 1},
					 {"height_max_m", &s->height_max_m, 0.05, 3, 1},
					 {"range_min_m", &s->range_min_m, 1, 30, 1},
					 {"range_max_m", &s->range_max_m, 1, 30, 1},
					 {"azimuth_max_deg", &s->azimuth_max_deg, 0, 75, 1},
					 {"azimuth_center_deg", &s->azimuth_center_deg, -180, 180, 1},
					 {"rest_s", &s->rest_s, 0.2, 60, 1},
					 {"move_s", &s->move_s, 0.1, 60, 1}};
	int rc = ra_json_numbers(j, "session", sk, 10, NULL, err, len);
	if (rc)
		return rc;
	if (heights != floor(heights) || per != floor(per))
		return ra_json_bad(err, len, "session.heights", "heights and positions_per_height are whole numbers");
	s->heights = (unsigned)heights;
	s->positions_per_height = (unsigned)per;
	if (s->height_max_m < s->height_min_m || s->range_max_m < s->range_min_m)
		return ra_json_bad(err, len, "session", "a maximum is below its minimum");
	return 0;
}

static int drive_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	const struct ra_json_num dk[] = {{"duration_s", &s->drive_s, 0, 3600, 1},
					 {"speed_mps", &s->drive_speed_mps, 0, 30, 1},
					 {"pitch_deg", &s->drive_pitch_deg, 0, 10, 1},
					 {"roll_deg", &s->drive_roll_deg, 0, 10, 1},
					 {"period_s", &s->drive_period_s, 0.2, 60, 1},
					 {"heading_deg", &s->drive_heading_deg, -180, 180, 1},
					 {"thrust_angle_deg", &s->thrust_angle_deg, -5, 5, 1},
					 {"lidar_yaw_deg", &s->drive_lidar_yaw_deg, -10, 10, 1},
					 {"radius_m", &s->drive_radius_m, -1e6, 1e6, 1}};
	static const char *const dx[] = {"path", NULL};
	int rc = ra_json_numbers(j, "drive", dk, sizeof dk / sizeof dk[0], dx, err, len);
	if (rc)
		return rc;
	const cJSON *p = cJSON_GetObjectItemCaseSensitive(j, "path");
	static const char *const names[] = {"circle", "straight", "arc"};
	if (p) {
		unsigned k = 0;
		while (k < 3 && !(cJSON_IsString(p) && !strcmp(p->valuestring, names[k])))
			k++;
		if (k == 3)
			return ra_json_bad(err, len, "drive.path", "expected \"circle\", \"straight\" or \"arc\"");
		s->drive_path = (enum ra_sim_drive_path)k;
	}
	/* a radius no path reads would be a scenario that does not say what it drives */
	if (s->drive_path == RA_SIM_PATH_ARC && !(fabs(s->drive_radius_m) >= 1))
		return ra_json_bad(err, len, "drive.radius_m", "an arc needs a radius of at least 1 m (signed: positive left)");
	if (s->drive_path != RA_SIM_PATH_ARC && s->drive_radius_m != 0)
		return ra_json_bad(err, len, "drive.radius_m", "only the \"arc\" path has a radius");
	return 0;
}

/* The radar's Doppler during the drive (sim.h's ra_sim_doppler). */
static int doppler_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	struct ra_sim_doppler *d = &s->doppler;
	double on = 1, movers = d->movers;
	const struct ra_json_num k[] = {{"enabled", &on, 0, 1, 1},
					{"static_per_cycle", &d->static_per_cycle, 0, 40, 1},
					{"movers", &movers, 0, 8, 1},
					{"mover_speed_mps", &d->mover_speed_mps, 0, 40, 1},
					{"ghost_probability", &d->ghost_probability, 0, 1, 1},
					{"range_rate_sigma_mps", &d->range_rate_sigma_mps, 0, 2, 1},
					{"static_height_min_m", &d->static_height_m[0], 0, 20, 1},
					{"static_height_max_m", &d->static_height_m[1], 0, 20, 1},
					{"static_range_min_m", &d->static_range_m[0], 1, 45, 1},
					{"static_range_max_m", &d->static_range_m[1], 1, 45, 1},
					{"static_left_share", &d->static_left_share, 0, 1, 1}};
	static const char *const ints[] = {"enabled", "movers", NULL};
	int rc = ra_json_numbers(j, "doppler", k, sizeof k / sizeof k[0], NULL, err, len);
	if (!rc)
		rc = ra_json_integers(j, "doppler", ints, err, len);
	if (rc)
		return rc;
	if (d->static_height_m[1] < d->static_height_m[0] || d->static_range_m[1] < d->static_range_m[0])
		return ra_json_bad(err, len, "doppler.static_height_max_m", "a maximum below its minimum");
	d->enabled = on != 0;
	d->movers = (unsigned)movers;
	return 0;
}

/* radar.layout: a shipped name or a layout JSON file (relative to the
 * working directory), as the configuration's radar.layout; the file is read
 * here so that a bad one is refused before anything is simulated. */
static int radar_layout(const cJSON *l, char *dst, size_t cap, char *err, size_t len)
{
	char names[200], why[400];
	struct ra_radar_layout lay;
	ra_radar_layout_builtin_list(names, sizeof names);
	if (!cJSON_IsString(l) || !l->valuestring[0] || strlen(l->valuestring) >= cap) {
		snprintf(err, len, "radar.layout: expected a shipped layout (%s) or a layout JSON file", names);
		return -EINVAL;
	}
	int rc = ra_layout_load(l->valuestring, &lay, why, sizeof why);
	if (rc == -ENOENT) {
		snprintf(err, len, "radar.layout: expected a shipped layout (%s) or a readable layout JSON file, not '%s'",
			 names, l->valuestring);
		return -EINVAL;
	}
	if (rc)
		return ra_json_bad(err, len, "radar.layout", why);
	strcpy(dst, l->valuestring);
	return 0;
}

static int radar_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	double stand = s->stand_visible;
	const struct ra_json_num rk[] = {{"rate_hz", &s->radar_rate_hz, 1, 100, 1},
					 {"range_sigma_m", &s->range_sigma_m, 0, 2, 1},
					 {"azimuth_sigma_deg", &s->azimuth_sigma_deg, 0, 10, 1},
					 {"rcs_sigma_db", &s->rcs_sigma_db, 0, 10, 1},
					 {"rcs_c0_dbsm", &s->rcs_c0_dbsm, -20, 50, 1},
					 {"rcs_c2", &s->rcs_c2, -5, 0, 1},
					 {"detect_threshold_dbsm", &s->detect_threshold_dbsm, -40, 40, 1},
					 {"detect_probability", &s->detect_probability, 0, 1, 1},
					 {"range_bias_m", &s->range_bias_m, -2, 2, 1},
					 {"cycle_drop_probability", &s->cycle_drop_probability, 0, 0.9, 1},
					 {"clutter_per_cycle", &s->clutter_per_cycle, 0, 50, 1},
					 {"ghost_probability", &s->ghost_probability, 0, 1, 1},
					 {"stand_visible", &stand, 0, 1, 1},
					 {"stand_visible_range_m", &s->stand_visible_range_m, 0, 50, 1}};
	static const char *const rx[] = {"mount", "layout", NULL};
	int rc = ra_json_numbers(j, "radar", rk, 14, rx, err, len);
	if (rc)
		return rc;
	s->stand_visible = stand != 0;
	const cJSON *m = cJSON_GetObjectItemCaseSensitive(j, "mount");
	if (m && (rc = mount(m, "radar.mount", &s->radar_mount, err, len)))
		return rc;
	const cJSON *l = cJSON_GetObjectItemCaseSensitive(j, "layout");
	return l ? radar_layout(l, s->radar_layout, sizeof s->radar_layout, err, len) : 0;
}

static int lidar_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	const struct ra_json_num lk[] = {{"rate_hz", &s->lidar_rate_hz, 5, 20, 1},
					 {"range_sigma_m", &s->lidar_range_sigma_m, 0, 0.5, 1},
					 {"dropout", &s->lidar_dropout, 0, 0.9, 1}};
	static const char *const lx[] = {"mount", "model", NULL};
	int rc = ra_json_numbers(j, "lidar", lk, 3, lx, err, len);
	if (rc)
		return rc;
	const cJSON *model = cJSON_GetObjectItemCaseSensitive(j, "model");
	if (model && !(cJSON_IsString(model) && !strcmp(model->valuestring, "hdl32e")))
		return ra_json_bad(err, len, "lidar.model", "only \"hdl32e\" is simulated");
	const cJSON *m = cJSON_GetObjectItemCaseSensitive(j, "mount");
	return m ? mount(m, "lidar.mount", &s->lidar_mount, err, len) : 0;
}

/* The sections in the order they are read (a refusal names the first bad one). */
static const struct {
	const char *key;
	section_fn *read;
} sections[] = {
	{"ground", ground_section}, {"objects", objects_section}, {"people", people_section},
	{"target", target_section}, {"session", session_section}, {"drive", drive_section},
	{"radar", radar_section},   {"lidar", lidar_section},     {"camera", camera_section},
	{"physics", ra_sim_physics_section},
	{"doppler", doppler_section},
};
#define N_SECTIONS (sizeof sections / sizeof sections[0])

/* The top level: its own numbers, then each section present. */
static int scenario_root(const cJSON *root, struct ra_scenario *s, char *err, size_t len)
{
	double seed = (double)s->seed;
	const struct ra_json_num top[] = {{"seed", &seed, 0, 9007199254740992.0, 1},
					  {"start_time", &s->start_time_s, 0, 4e9, 1}};
	const char *extra[N_SECTIONS + 2];
	for (size_t i = 0; i < N_SECTIONS; i++)
		extra[i] = sections[i].key;
	extra[N_SECTIONS] = "comment";
	extra[N_SECTIONS + 1] = NULL;
	int rc = ra_json_numbers(root, "scenario", top, 2, extra, err, len);
	if (rc)
		return rc;
	if (seed != floor(seed))
		return ra_json_bad(err, len, "scenario.seed", "expected a whole number");
	s->seed = (uint64_t)seed;
	for (size_t i = 0; i < N_SECTIONS && !rc; i++) {
		const cJSON *j = cJSON_GetObjectItemCaseSensitive(root, sections[i].key);
		if (j)
			rc = sections[i].read(j, s, err, len);
	}
	return rc;
}

int ra_scenario_from_json(const char *json, struct ra_scenario *s, char *err, size_t len)
{
	cJSON *root = cJSON_Parse(json);
	if (!root) {
		const char *at = cJSON_GetErrorPtr();
		return ra_json_bad(err, len, "scenario", at ? "not valid JSON" : "empty");
	}
	int rc = scenario_root(root, s, err, len);
	cJSON_Delete(root);
	return rc;
}
