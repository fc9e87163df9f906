/* Scenario defaults and the JSON loader. Every key is looked up from one
 * table (JSON path, destination, allowed range) so an unknown key, a wrong
 * type or an out-of-range value gets the same precise message. */
#include "radalign/calib.h"
#include "radalign/radar_layout.h"
#include "sim/sim.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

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
}

struct numkey {
	const char *key;
	double *dst;
	double lo, hi;
};

static int bad(char *err, size_t len, const char *path, const char *what)
{
	snprintf(err, len, "%s: %s", path, what);
	return -EINVAL;
}

/* Read an object's numeric keys from a table; anything else in the object
 * is an error unless listed in extra. */
static int numbers(const cJSON *j, const char *path, const struct numkey *t, size_t n, const char *const *extra,
		   char *err, size_t len)
{
	char p[160];
	if (!cJSON_IsObject(j))
		return bad(err, len, path, "expected an object");
	for (const cJSON *k = j->child; k; k = k->next) {
		size_t i;
		snprintf(p, sizeof p, "%s.%s", path, k->string);
		for (i = 0; i < n && strcmp(t[i].key, k->string); i++)
			;
		if (i == n) {
			bool ok = false;
			for (const char *const *e = extra; e && *e && !ok; e++)
				ok = !strcmp(*e, k->string);
			if (!ok)
				return bad(err, len, p, "unknown key");
			continue;
		}
		if (!cJSON_IsNumber(k))
			return bad(err, len, p, "expected a number");
		if (!(k->valuedouble >= t[i].lo && k->valuedouble <= t[i].hi)) {
			snprintf(err, len, "%s: %g is out of range [%g, %g]", p, k->valuedouble, t[i].lo, t[i].hi);
			return -EINVAL;
		}
		*t[i].dst = k->valuedouble;
	}
	return 0;
}

static int vec(const cJSON *j, const char *path, double *v, int n, double lim, char *err, size_t len)
{
	if (!cJSON_IsArray(j) || cJSON_GetArraySize(j) != n) {
		snprintf(err, len, "%s: expected a list of %d numbers", path, n);
		return -EINVAL;
	}
	for (int i = 0; i < n; i++) {
		const cJSON *x = cJSON_GetArrayItem(j, i);
		if (!cJSON_IsNumber(x) || fabs(x->valuedouble) > lim) {
			snprintf(err, len, "%s[%d]: expected a number within ±%g", path, i, lim);
			return -EINVAL;
		}
		v[i] = x->valuedouble;
	}
	return 0;
}

static int mount(const cJSON *j, const char *path, struct ra_mount *m, char *err, size_t len)
{
	const struct numkey t[] = {{"roll_deg", &m->roll_deg, -180, 180},
				   {"pitch_deg", &m->pitch_deg, -90, 90},
				   {"yaw_deg", &m->yaw_deg, -180, 180}};
	static const char *const extra[] = {"position_m", NULL};
	char p[160];
	int rc = numbers(j, path, t, 3, extra, err, len);
	if (rc)
		return rc;
	const cJSON *pos = cJSON_GetObjectItemCaseSensitive(j, "position_m");
	snprintf(p, sizeof p, "%s.position_m", path);
	return pos ? vec(pos, p, m->pos, 3, 50, err, len) : 0;
}

/* The camera section. Focal lengths and the principal point follow the
 * image size unless given: 60° across, centred. */
static int camera(const cJSON *j, struct ra_sim_camera *c, char *err, size_t len)
{
	double w = c->width, h = c->height, fx = NAN, fy = NAN, cx = NAN, cy = NAN;
	const struct numkey ck[] = {{"width", &w, 64, 8192},
				    {"height", &h, 64, 8192},
				    {"fx", &fx, 10, 1e5},
				    {"fy", &fy, 10, 1e5},
				    {"cx", &cx, 0, 8192},
				    {"cy", &cy, 0, 8192},
				    {"k1", &c->k1, -1, 1},
				    {"k2", &c->k2, -1, 1},
				    {"rate_hz", &c->rate_hz, 0.1, 60},
				    {"blur_px", &c->blur_px, 0, 10},
				    {"noise_sigma", &c->noise_sigma, 0, 50}};
	static const char *const cxk[] = {"mount", NULL};
	int rc = numbers(j, "camera", ck, sizeof ck / sizeof ck[0], cxk, err, len);
	if (rc)
		return rc;
	if (w != floor(w) || h != floor(h))
		return bad(err, len, "camera.width", "width and height are whole numbers of pixels");
	c->width = (unsigned)w;
	c->height = (unsigned)h;
	c->fx = !isnan(fx) ? fx : !isnan(fy) ? fy : (w / 2.0) / tan(30.0 * M_PI / 180.0);
	c->fy = !isnan(fy) ? fy : c->fx;
	c->cx = !isnan(cx) ? cx : (w - 1) / 2.0;
	c->cy = !isnan(cy) ? cy : (h - 1) / 2.0;
	if (c->cx > w || c->cy > h)
		return bad(err, len, "camera.cx", "the principal point is outside the image");
	/* the distortion must not fold back inside the image, or a pixel would
	 * see two directions: r·(1 + k1·r² + k2·r⁴) rising out to the corner */
	double ex = fmax(c->cx, w - 1 - c->cx) / c->fx, ey = fmax(c->cy, h - 1 - c->cy) / c->fy;
	double corner = sqrt(ex * ex + ey * ey), r = 0;
	for (; r * (1 + c->k1 * r * r + c->k2 * r * r * r * r) < corner; r += 1e-3)
		if (1 + 3 * c->k1 * r * r + 5 * c->k2 * r * r * r * r <= 0.05)
			return bad(err, len, "camera.k1", "the radial distortion folds back inside the image");
	const cJSON *m = cJSON_GetObjectItemCaseSensitive(j, "mount");
	if (m && (rc = mount(m, "camera.mount", &c->mount, err, len)))
		return rc;
	c->enabled = true;
	return 0;
}

int ra_scenario_from_json(const char *json, struct ra_scenario *s, char *err, size_t len)
{
	int rc = 0;
	cJSON *root = cJSON_Parse(json);
	if (!root) {
		const char *at = cJSON_GetErrorPtr();
		return bad(err, len, "scenario", at ? "not valid JSON" : "empty");
	}
	double seed = (double)s->seed, heights = s->heights, per = s->positions_per_height, stand = s->stand_visible;
	const struct numkey top[] = {{"seed", &seed, 0, 9007199254740992.0},
				     {"start_time", &s->start_time_s, 0, 4e9}};
	static const char *const top_extra[] = {"ground", "objects", "people", "target", "session", "drive", "radar",
						"lidar", "camera", "comment", NULL};
	if ((rc = numbers(root, "scenario", top, 2, top_extra, err, len)))
		goto out;
	if (seed != floor(seed)) {
		rc = bad(err, len, "scenario.seed", "expected a whole number");
		goto out;
	}
	s->seed = (uint64_t)seed;

	const cJSON *g = cJSON_GetObjectItemCaseSensitive(root, "ground");
	const struct numkey gk[] = {{"slope_deg", &s->slope_deg, -15, 15},
				    {"roughness_m", &s->roughness_m, 0, 0.2},
				    {"roughness_wavelength_m", &s->roughness_wavelength_m, 0.2, 100}};
	if (g && (rc = numbers(g, "ground", gk, 3, NULL, err, len)))
		goto out;

	const cJSON *objs = cJSON_GetObjectItemCaseSensitive(root, "objects");
	if (objs) {
		if (!cJSON_IsArray(objs) || cJSON_GetArraySize(objs) > RA_SIM_MAX_BOXES) {
			rc = bad(err, len, "objects", "expected a list of at most 16 boxes");
			goto out;
		}
		s->n_boxes = 0;
		for (int i = 0; i < cJSON_GetArraySize(objs); i++) {
			const cJSON *o = cJSON_GetArrayItem(objs, i);
			struct ra_sim_box *b = &s->box[s->n_boxes];
			char p[64], q[80];
			double inten = 50;
			set_box(b, 0, 0, 0, 1, 1, 1, 0, 10, 50);
			const struct numkey bk[] = {{"yaw_deg", &b->yaw_deg, -180, 180},
						    {"rcs_dbsm", &b->rcs_dbsm, -40, 50},
						    {"intensity", &inten, 0, 255}};
			static const char *const bx[] = {"center_m", "size_m", NULL};
			snprintf(p, sizeof p, "objects[%d]", i);
			if ((rc = numbers(o, p, bk, 3, bx, err, len)))
				goto out;
			snprintf(q, sizeof q, "%s.center_m", p);
			if ((rc = vec(cJSON_GetObjectItemCaseSensitive(o, "center_m"), q, b->center, 3, 200, err, len)))
				goto out;
			snprintf(q, sizeof q, "%s.size_m", p);
			if ((rc = vec(cJSON_GetObjectItemCaseSensitive(o, "size_m"), q, b->size, 3, 100, err, len)))
				goto out;
			if (!(b->size[0] > 0 && b->size[1] > 0 && b->size[2] > 0)) {
				rc = bad(err, len, q, "sizes must be positive");
				goto out;
			}
			b->intensity = (unsigned)inten;
			s->n_boxes++;
		}
	}
	const cJSON *ppl = cJSON_GetObjectItemCaseSensitive(root, "people");
	if (ppl) {
		if (!cJSON_IsArray(ppl) || cJSON_GetArraySize(ppl) > RA_SIM_MAX_PEOPLE) {
			rc = bad(err, len, "people", "expected a list of at most 4 people");
			goto out;
		}
		s->n_people = 0;
		for (int i = 0; i < cJSON_GetArraySize(ppl); i++) {
			const cJSON *o = cJSON_GetArrayItem(ppl, i);
			struct ra_sim_person *w = &s->person[s->n_people];
			char p[64], q[80];
			w->speed_mps = 1.2;
			const struct numkey wk[] = {{"speed_mps", &w->speed_mps, 0.1, 5}};
			static const char *const wx[] = {"from_m", "to_m", NULL};
			snprintf(p, sizeof p, "people[%d]", i);
			if ((rc = numbers(o, p, wk, 1, wx, err, len)))
				goto out;
			snprintf(q, sizeof q, "%s.from_m", p);
			if ((rc = vec(cJSON_GetObjectItemCaseSensitive(o, "from_m"), q, w->from, 2, 200, err, len)))
				goto out;
			snprintf(q, sizeof q, "%s.to_m", p);
			if ((rc = vec(cJSON_GetObjectItemCaseSensitive(o, "to_m"), q, w->to, 2, 200, err, len)))
				goto out;
			s->n_people++;
		}
	}
	const cJSON *tg = cJSON_GetObjectItemCaseSensitive(root, "target");
	if (tg && (rc = ra_target_from_json(tg, "target", &s->target, err, len)))
		goto out;

	const cJSON *se = cJSON_GetObjectItemCaseSensitive(root, "session");
	const struct numkey sk[] = {{"heights", &heights, 1, 64},
				    {"positions_per_height", &per, 1, 64},
				    {"height_min_m", &s->height_min_m, 0.05, 3},
				    {"height_max_m", &s->height_max_m, 0.05, 3},
				    {"range_min_m", &s->range_min_m, 1, 30},
				    {"range_max_m", &s->range_max_m, 1, 30},
				    {"azimuth_max_deg", &s->azimuth_max_deg, 0, 75},
				    {"rest_s", &s->rest_s, 0.2, 60},
				    {"move_s", &s->move_s, 0.1, 60}};
	if (se && (rc = numbers(se, "session", sk, 9, NULL, err, len)))
		goto out;
	if (heights != floor(heights) || per != floor(per)) {
		rc = bad(err, len, "session.heights", "heights and positions_per_height are whole numbers");
		goto out;
	}
	s->heights = (unsigned)heights;
	s->positions_per_height = (unsigned)per;
	if (s->height_max_m < s->height_min_m || s->range_max_m < s->range_min_m) {
		rc = bad(err, len, "session", "a maximum is below its minimum");
		goto out;
	}
	const cJSON *dr = cJSON_GetObjectItemCaseSensitive(root, "drive");
	const struct numkey dk[] = {{"duration_s", &s->drive_s, 0, 3600},
				    {"speed_mps", &s->drive_speed_mps, 0, 30},
				    {"pitch_deg", &s->drive_pitch_deg, 0, 10},
				    {"roll_deg", &s->drive_roll_deg, 0, 10},
				    {"period_s", &s->drive_period_s, 0.2, 60}};
	if (dr && (rc = numbers(dr, "drive", dk, 5, NULL, err, len)))
		goto out;

	const cJSON *ra = cJSON_GetObjectItemCaseSensitive(root, "radar");
	if (ra) {
		const struct numkey rk[] = {{"rate_hz", &s->radar_rate_hz, 1, 100},
					    {"range_sigma_m", &s->range_sigma_m, 0, 2},
					    {"azimuth_sigma_deg", &s->azimuth_sigma_deg, 0, 10},
					    {"rcs_sigma_db", &s->rcs_sigma_db, 0, 10},
					    {"rcs_c0_dbsm", &s->rcs_c0_dbsm, -20, 50},
					    {"rcs_c2", &s->rcs_c2, -5, 0},
					    {"detect_threshold_dbsm", &s->detect_threshold_dbsm, -40, 40},
					    {"detect_probability", &s->detect_probability, 0, 1},
					    {"range_bias_m", &s->range_bias_m, -2, 2},
					    {"cycle_drop_probability", &s->cycle_drop_probability, 0, 0.9},
					    {"clutter_per_cycle", &s->clutter_per_cycle, 0, 50},
					    {"ghost_probability", &s->ghost_probability, 0, 1},
					    {"stand_visible", &stand, 0, 1},
					    {"stand_visible_range_m", &s->stand_visible_range_m, 0, 50}};
		static const char *const rx[] = {"mount", "layout", NULL};
		if ((rc = numbers(ra, "radar", rk, 14, rx, err, len)))
			goto out;
		s->stand_visible = stand != 0;
		const cJSON *m = cJSON_GetObjectItemCaseSensitive(ra, "mount");
		if (m && (rc = mount(m, "radar.mount", &s->radar_mount, err, len)))
			goto out;
		const cJSON *l = cJSON_GetObjectItemCaseSensitive(ra, "layout");
		if (l) {
			if (!cJSON_IsString(l) || !ra_radar_layout_builtin(l->valuestring)) {
				rc = bad(err, len, "radar.layout",
					 "expected a shipped layout: srr208, ars408-clusters, ars408-objects, esr or mrr");
				goto out;
			}
			snprintf(s->radar_layout, sizeof s->radar_layout, "%s", l->valuestring);
		}
	}
	const cJSON *li = cJSON_GetObjectItemCaseSensitive(root, "lidar");
	if (li) {
		const struct numkey lk[] = {{"rate_hz", &s->lidar_rate_hz, 5, 20},
					    {"range_sigma_m", &s->lidar_range_sigma_m, 0, 0.5},
					    {"dropout", &s->lidar_dropout, 0, 0.9}};
		static const char *const lx[] = {"mount", "model", NULL};
		if ((rc = numbers(li, "lidar", lk, 3, lx, err, len)))
			goto out;
		const cJSON *model = cJSON_GetObjectItemCaseSensitive(li, "model");
		if (model && !(cJSON_IsString(model) && !strcmp(model->valuestring, "hdl32e"))) {
			rc = bad(err, len, "lidar.model", "only \"hdl32e\" is simulated");
			goto out;
		}
		const cJSON *m = cJSON_GetObjectItemCaseSensitive(li, "mount");
		if (m && (rc = mount(m, "lidar.mount", &s->lidar_mount, err, len)))
			goto out;
	}
	const cJSON *cam = cJSON_GetObjectItemCaseSensitive(root, "camera");
	if (cam && (rc = camera(cam, &s->camera, err, len)))
		goto out;
out:
	cJSON_Delete(root);
	return rc;
}
