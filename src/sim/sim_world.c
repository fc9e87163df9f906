/* SPDX-License-Identifier: Apache-2.0 */
/* Poses, the session timeline and LiDAR ray casting against the world. */
#include "sim/sim_world.h"
#include "util/rng.h"

#include <math.h>
#include <string.h>

#include "util/units.h"

static void rot_zyx(double yaw, double pitch, double roll, double *R)
{
	double cz = cos(yaw), sz = sin(yaw), cy = cos(pitch), sy = sin(pitch), cx = cos(roll), sx = sin(roll);
	R[0] = cz * cy, R[1] = cz * sy * sx - sz * cx, R[2] = cz * sy * cx + sz * sx;
	R[3] = sz * cy, R[4] = sz * sy * sx + cz * cx, R[5] = sz * sy * cx - cz * sx;
	R[6] = -sy, R[7] = cy * sx, R[8] = cy * cx;
}

void ra_mount_pose(const struct ra_mount *m, struct ra_pose *p)
{
	rot_zyx(m->yaw_deg * RA_DEG, m->pitch_deg * RA_DEG, m->roll_deg * RA_DEG, p->R);
	memcpy(p->t, m->pos, sizeof p->t);
}

void ra_pose_apply(const struct ra_pose *p, const double *x, double *y)
{
	for (int i = 0; i < 3; i++)
		y[i] = p->R[i * 3] * x[0] + p->R[i * 3 + 1] * x[1] + p->R[i * 3 + 2] * x[2] + p->t[i];
}

void ra_pose_compose(const struct ra_pose *a, const struct ra_pose *b, struct ra_pose *ab)
{
	struct ra_pose r;
	for (int i = 0; i < 3; i++) {
		for (int j = 0; j < 3; j++)
			r.R[i * 3 + j] = a->R[i * 3] * b->R[j] + a->R[i * 3 + 1] * b->R[3 + j] + a->R[i * 3 + 2] * b->R[6 + j];
		r.t[i] = a->R[i * 3] * b->t[0] + a->R[i * 3 + 1] * b->t[1] + a->R[i * 3 + 2] * b->t[2] + a->t[i];
	}
	*ab = r;
}

void ra_pose_inverse(const struct ra_pose *p, struct ra_pose *inv)
{
	struct ra_pose r;
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			r.R[i * 3 + j] = p->R[j * 3 + i];
	for (int i = 0; i < 3; i++)
		r.t[i] = -(r.R[i * 3] * p->t[0] + r.R[i * 3 + 1] * p->t[1] + r.R[i * 3 + 2] * p->t[2]);
	*inv = r;
}

unsigned ra_sim_pose_count(const struct ra_scenario *s) { return s->heights * s->positions_per_height; }

double ra_sim_duration(const struct ra_scenario *s)
{
	return ra_sim_pose_count(s) * (s->move_s + s->rest_s) + s->drive_s;
}

double ra_sim_ground_z(const struct ra_scenario *s, double x, double y)
{
	double z = tan(s->slope_deg * RA_DEG) * x;
	if (s->roughness_m > 0) {
		double k = 2.0 * M_PI / s->roughness_wavelength_m;
		z += s->roughness_m * sin(k * x + 0.7) * sin(0.83 * k * y + 1.3);
	}
	return z;
}

/* Target pose k, in the vehicle frame: horizontal range and azimuth from the
 * radar (around session.azimuth_center_deg), reflector height above the ground. Heights go up one by one; the
 * positions at each height spread over range and azimuth (golden-ratio
 * steps, jittered by the seed). */
void ra_sim_pose_design(const struct ra_scenario *s, unsigned k, double *range_m, double *azimuth_deg, double *height_m)
{
	unsigned i = k / s->positions_per_height, j = k % s->positions_per_height;
	struct ra_rng rng;
	ra_rng_seed(&rng, s->seed * 7919u + k);
	double f1 = fmod(0.618034 * j + 0.3719 * i + 0.15 * ra_rng_uniform(&rng), 1.0);
	double f2 = fmod(0.381966 * j + 0.7071 * i + 0.15 * ra_rng_uniform(&rng), 1.0);
	*range_m = s->range_min_m + (s->range_max_m - s->range_min_m) * f1;
	*azimuth_deg = s->azimuth_center_deg + s->azimuth_max_deg * (2.0 * f2 - 1.0);
	*height_m = s->heights > 1 ? s->height_min_m + (s->height_max_m - s->height_min_m) * i / (s->heights - 1)
				   : s->height_min_m;
}

static void pose_design(const struct ra_scenario *s, unsigned k, double *v)
{
	double r, az, h;
	ra_sim_pose_design(s, k, &r, &az, &h);
	v[0] = s->radar_mount.pos[0] + r * cos(az * RA_DEG);
	v[1] = s->radar_mount.pos[1] + r * sin(az * RA_DEG);
	v[2] = h;
}

static void vehicle_static(const struct ra_scenario *s, struct ra_pose *p)
{
	/* standing on the slope: pitched nose-up by the slope (Ry(−slope)) */
	struct ra_mount m = {{0, 0, ra_sim_ground_z(s, 0, 0)}, 0, -s->slope_deg, 0};
	ra_mount_pose(&m, p);
}

/* The arc: the vehicle's origin (the rear axle's centre, where the thrust
 * line meets the instant centre's perpendicular) on a circle of
 * drive_radius_m from where it stood, heading drive_heading_deg at first
 * and turning by s/R after s metres; the body turned from the tangent by
 * the thrust angle. Its radar, ahead of the origin, moves with v + ω × r. */
static void arc_at(const struct ra_scenario *s, double td, double *x, double *y, double *yaw)
{
	double h = s->drive_heading_deg * RA_DEG, k = 1.0 / s->drive_radius_m, d = s->drive_speed_mps * td;
	*x = (sin(h + k * d) - sin(h)) / k;
	*y = (cos(h) - cos(h + k * d)) / k;
	*yaw = h + k * d - s->thrust_angle_deg * RA_DEG;
}

void ra_sim_state_at(const struct ra_scenario *s, double t, struct ra_sim_state *st)
{
	unsigned n = ra_sim_pose_count(s);
	double per = s->move_s + s->rest_s;
	memset(st, 0, sizeof *st);
	vehicle_static(s, &st->vehicle);
	if (t < n * per) {
		unsigned k = (unsigned)(t / per);
		if (k >= n)
			k = n - 1;
		double u = t - k * per;
		double to[3], from[3], v[3];
		pose_design(s, k, to);
		if (k > 0)
			pose_design(s, k - 1, from);
		else
			memcpy(from, to, sizeof from);
		if (u < s->move_s) {
			st->phase = RA_SIM_MOVING;
			double a = u / s->move_s;
			for (int c = 0; c < 3; c++)
				v[c] = from[c] + a * (to[c] - from[c]);
		} else {
			st->phase = RA_SIM_REST;
			memcpy(v, to, sizeof v);
		}
		st->pose_index = (int)k;
		/* height above the ground at that spot, then to the world */
		double p[3] = {v[0], v[1], 0.0};
		ra_pose_apply(&st->vehicle, p, st->target_pos);
		st->target_pos[2] = ra_sim_ground_z(s, st->target_pos[0], st->target_pos[1]) + v[2];
		/* the reflector's axis points back at the radar, horizontally */
		double radar_w[3];
		ra_pose_apply(&st->vehicle, s->radar_mount.pos, radar_w);
		st->target_yaw = atan2(radar_w[1] - st->target_pos[1], radar_w[0] - st->target_pos[0]);
		return;
	}
	if (t <= ra_sim_duration(s) && s->drive_s > 0) {
		/* the drive: a circle of 3 m radius around (5, 0), or a straight line or
		 * an arc from where the vehicle stood (drive.path), rocking gently */
		double td = t - n * per, R = 3.0, w = s->drive_speed_mps / R, a = w * td;
		double x = 5.0 + R * sin(a), y = -R * cos(a) + 0.0;
		/* the vehicle moves along its thrust line: the body is turned from
		 * the direction of travel (the tangent) by the thrust angle */
		double yaw = a - s->thrust_angle_deg * RA_DEG;
		if (s->drive_path == RA_SIM_PATH_STRAIGHT) {
			double h = s->drive_heading_deg * RA_DEG;
			x = s->drive_speed_mps * td * cos(h);
			y = s->drive_speed_mps * td * sin(h);
			yaw = h - s->thrust_angle_deg * RA_DEG;
		} else if (s->drive_path == RA_SIM_PATH_ARC)
			arc_at(s, td, &x, &y, &yaw);
		/* lying on the plane z = tan(slope)·x: the vehicle's z axis, Rz(yaw)·Ry(pitch)·Rx(roll)·e_z
		 * = Rz(yaw)·(sin(pitch)·cos(roll), −sin(roll), cos(pitch)·cos(roll)), must be the
		 * plane's normal n = (−sin(slope), 0, cos(slope)), i.e. Rz(−yaw)·n =
		 * (−sin(slope)·cos(yaw), sin(slope)·sin(yaw), cos(slope)). So roll =
		 * −asin(sin(slope)·sin(yaw)) and pitch = atan2(−sin(slope)·cos(yaw), cos(slope)):
		 * ≈ −slope·sin(yaw) and −slope·cos(yaw). Heading +y (yaw 90°) the left side (−x) is
		 * downhill: roll −slope, the left side down. The rocking is added on top. */
		double sl = s->slope_deg * RA_DEG;
		double pitch = s->drive_pitch_deg * sin(2 * M_PI * td / s->drive_period_s) +
			       atan2(-sin(sl) * cos(yaw), cos(sl)) / RA_DEG;
		double roll = s->drive_roll_deg * sin(2 * M_PI * td / (1.37 * s->drive_period_s)) -
			      asin(sin(sl) * sin(yaw)) / RA_DEG;
		struct ra_mount m = {{x, y, ra_sim_ground_z(s, x, y)}, roll, pitch, yaw / RA_DEG};
		ra_mount_pose(&m, &st->vehicle);
		st->phase = RA_SIM_DRIVE;
		st->pose_index = -1;
		return;
	}
	st->phase = RA_SIM_END;
	st->pose_index = -1;
}

void ra_sim_person_at(const struct ra_sim_person *p, double t, double xy[2])
{
	double dx = p->to[0] - p->from[0], dy = p->to[1] - p->from[1], len = hypot(dx, dy);
	double u = len > 0 ? fmod(t * p->speed_mps, 2.0 * len) : 0.0;
	if (u > len)
		u = 2.0 * len - u;
	xy[0] = p->from[0] + (len > 0 ? dx * u / len : 0);
	xy[1] = p->from[1] + (len > 0 ? dy * u / len : 0);
}

void ra_sim_scene_at(const struct ra_scenario *s, double t, const struct ra_sim_state *st, struct ra_sim_scene *sc)
{
	memset(sc, 0, sizeof *sc);
	sc->s = s;
	sc->target_present = st->phase == RA_SIM_MOVING || st->phase == RA_SIM_REST;
	if (sc->target_present) {
		struct ra_mount m = {{st->target_pos[0], st->target_pos[1], st->target_pos[2]}, 0, 0, st->target_yaw / RA_DEG};
		ra_mount_pose(&m, &sc->target);
		double v[3][3];
		ra_target_triangle(&s->target, v);
		for (int i = 0; i < 3; i++)
			ra_pose_apply(&sc->target, v[i], sc->tri[i]);
		for (int c = 0; c < 3; c++)
			sc->tri_n[c] = sc->target.R[c * 3]; /* the target's x axis */
		for (int c = 0; c < 3; c++)
			sc->tri_center[c] = (sc->tri[0][c] + sc->tri[1][c] + sc->tri[2][c]) / 3.0;
		sc->tri_radius = 0.0;
		for (int i = 0; i < 3; i++) {
			double d = 0;
			for (int c = 0; c < 3; c++)
				d += (sc->tri[i][c] - sc->tri_center[c]) * (sc->tri[i][c] - sc->tri_center[c]);
			sc->tri_radius = fmax(sc->tri_radius, sqrt(d));
		}
		/* the stand: a post from the ground up to the triangle's base */
		sc->stand_base[0] = st->target_pos[0];
		sc->stand_base[1] = st->target_pos[1];
		sc->stand_base[2] = ra_sim_ground_z(s, st->target_pos[0], st->target_pos[1]);
		sc->stand_top_z = fmin(sc->tri[1][2], sc->tri[2][2]);
		double hh = fmax(0.0, sc->stand_top_z - sc->stand_base[2]) / 2.0;
		sc->stand_center[0] = sc->stand_base[0];
		sc->stand_center[1] = sc->stand_base[1];
		sc->stand_center[2] = sc->stand_base[2] + hh;
		sc->stand_radius = hh + s->target.stand_radius_m;
	}
	for (unsigned i = 0; i < s->n_people; i++)
		ra_sim_person_at(&s->person[i], t, sc->people[i]);
	for (unsigned i = 0; i < s->n_boxes; i++) {
		struct ra_mount m = {{s->box[i].center[0], s->box[i].center[1], s->box[i].center[2]}, 0, 0,
				     s->box[i].yaw_deg};
		struct ra_pose p;
		ra_mount_pose(&m, &p);
		ra_pose_inverse(&p, &sc->box_inv[i]);
		memcpy(sc->box_center[i], s->box[i].center, sizeof sc->box_center[i]);
		const double *z = s->box[i].size;
		sc->box_radius[i] = 0.5 * sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
	}
	sc->ground_k = tan(s->slope_deg * RA_DEG);
	double sl = s->slope_deg * RA_DEG;
	sc->ground_n[0] = -sin(sl);
	sc->ground_n[1] = 0;
	sc->ground_n[2] = cos(sl);
}

static double hit_ground(const struct ra_sim_scene *sc, const double *o, const double *d, double max)
{
	const struct ra_scenario *s = sc->s;
	double k = sc->ground_k;
	double den = d[2] - k * d[0];
	if (den >= -1e-9)
		return INFINITY; /* parallel to or away from the plane */
	double lam = (k * o[0] - o[2]) / den;
	if (s->roughness_m > 0) {
		/* Newton on the rough surface, starting from the plane */
		for (int it = 0; it < 4; it++) {
			double x = o[0] + lam * d[0], y = o[1] + lam * d[1], z = o[2] + lam * d[2];
			double f = z - ra_sim_ground_z(s, x, y);
			double h = 1e-4;
			double fp = (o[2] + (lam + h) * d[2] - ra_sim_ground_z(s, x + h * d[0], y + h * d[1]) - f) / h;
			if (fabs(fp) < 1e-9)
				break;
			lam -= f / fp;
		}
	}
	return lam > 0 && lam <= max ? lam : INFINITY;
}

static double hit_box(const struct ra_pose *inv, const double *size, const double *lo, const double *d)
{
	double ld[3], t0 = 0, t1 = INFINITY;
	for (int i = 0; i < 3; i++)
		ld[i] = inv->R[i * 3] * d[0] + inv->R[i * 3 + 1] * d[1] + inv->R[i * 3 + 2] * d[2];
	for (int i = 0; i < 3; i++) {
		double h = size[i] / 2;
		if (fabs(ld[i]) < 1e-12) {
			if (lo[i] < -h || lo[i] > h)
				return INFINITY;
			continue;
		}
		double a = (-h - lo[i]) / ld[i], b = (h - lo[i]) / ld[i];
		if (a > b) {
			double t = a;
			a = b;
			b = t;
		}
		t0 = a > t0 ? a : t0;
		t1 = b < t1 ? b : t1;
		if (t0 > t1)
			return INFINITY;
	}
	return t0 > 0 ? t0 : INFINITY;
}

/* A vertical cylinder (x, y, radius) from z0 to z1. */
static double hit_cylinder(double cx, double cy, double r, double z0, double z1, const double *o, const double *d)
{
	double ox = o[0] - cx, oy = o[1] - cy;
	double a = d[0] * d[0] + d[1] * d[1], b = 2 * (ox * d[0] + oy * d[1]), c = ox * ox + oy * oy - r * r;
	double disc = b * b - 4 * a * c;
	if (a < 1e-12 || disc < 0)
		return INFINITY;
	double lam = (-b - sqrt(disc)) / (2 * a);
	if (lam <= 0)
		return INFINITY;
	double z = o[2] + lam * d[2];
	return z >= z0 && z <= z1 ? lam : INFINITY;
}

/* The triangle, and where on its pattern the hit falls. */
static double hit_target(const struct ra_sim_scene *sc, const double *o, const double *d, unsigned *inten)
{
	const double *n = sc->tri_n;
	double den = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
	if (fabs(den) < 1e-9)
		return INFINITY;
	double lam = ((sc->tri[0][0] - o[0]) * n[0] + (sc->tri[0][1] - o[1]) * n[1] + (sc->tri[0][2] - o[2]) * n[2]) / den;
	if (lam <= 0)
		return INFINITY;
	double p[3] = {o[0] + lam * d[0], o[1] + lam * d[1], o[2] + lam * d[2]};
	/* inside: the edge cross products all point the same way along n */
	int pos = 0, neg = 0;
	for (int e = 0; e < 3; e++) {
		const double *a = sc->tri[e], *b = sc->tri[(e + 1) % 3];
		double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
		double cr[3] = {ab[1] * ap[2] - ab[2] * ap[1], ab[2] * ap[0] - ab[0] * ap[2], ab[0] * ap[1] - ab[1] * ap[0]};
		double side = cr[0] * n[0] + cr[1] * n[1] + cr[2] * n[2];
		pos += side >= 0;
		neg += side <= 0;
	}
	if (pos != 3 && neg != 3)
		return INFINITY;
	/* pattern: target-frame y (left) and z (up) relative to the centroid */
	double rel[3] = {p[0] - sc->tri_center[0], p[1] - sc->tri_center[1], p[2] - sc->tri_center[2]};
	double ty = sc->target.R[1] * rel[0] + sc->target.R[4] * rel[1] + sc->target.R[7] * rel[2];
	double tz = sc->target.R[2] * rel[0] + sc->target.R[5] * rel[1] + sc->target.R[8] * rel[2];
	const struct ra_target *t = &sc->s->target;
	double hw = t->pattern_cols * t->square_m / 2, hh = t->pattern_rows * t->square_m / 2;
	*inten = 90;
	if (fabs(ty) < hw && fabs(tz) < hh) {
		int cy = (int)floor((ty + hw) / t->square_m), cz = (int)floor((tz + hh) / t->square_m);
		if ((cy + cz) % 2 == 0)
			*inten = 8; /* a black square */
	}
	return lam;
}

void ra_sim_raycast_from(struct ra_sim_scene *sc, const double *o)
{
	memcpy(sc->origin, o, sizeof sc->origin);
	for (unsigned i = 0; i < sc->s->n_boxes; i++)
		ra_pose_apply(&sc->box_inv[i], o, sc->box_origin[i]);
}

/* Does the ray pass through the sphere (c, r) before distance best? */
static bool meets(const double *o, const double *d, const double *c, double r, double best)
{
	double oc[3] = {c[0] - o[0], c[1] - o[1], c[2] - o[2]};
	double along = oc[0] * d[0] + oc[1] * d[1] + oc[2] * d[2];
	double off2 = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - along * along;
	return along + r >= 0 && off2 <= r * r && along - r <= best;
}

double ra_sim_raycast(const struct ra_sim_scene *sc, const double *d, double max, unsigned *inten)
{
	const struct ra_scenario *s = sc->s;
	const double *o = sc->origin;
	double best = hit_ground(sc, o, d, max);
	*inten = 15;
	for (unsigned i = 0; i < s->n_boxes; i++) {
		/* only boxes whose bounding sphere the ray meets before its best hit */
		if (!meets(o, d, sc->box_center[i], sc->box_radius[i], best))
			continue;
		double lam = hit_box(&sc->box_inv[i], s->box[i].size, sc->box_origin[i], d);
		if (lam < best) {
			best = lam;
			*inten = s->box[i].intensity;
		}
	}
	for (unsigned i = 0; i < s->n_people; i++) {
		double z0 = ra_sim_ground_z(s, sc->people[i][0], sc->people[i][1]);
		double lam = hit_cylinder(sc->people[i][0], sc->people[i][1], 0.22, z0, z0 + 1.75, o, d);
		if (lam < best) {
			best = lam;
			*inten = 30;
		}
	}
	if (sc->target_present) {
		/* skip the triangle and the stand for rays that pass well clear of them */
		if (meets(o, d, sc->tri_center, sc->tri_radius, best)) {
			unsigned ti = 0;
			double lam = hit_target(sc, o, d, &ti);
			if (lam < best) {
				best = lam;
				*inten = ti;
			}
		}
		double lam = meets(o, d, sc->stand_center, sc->stand_radius, best)
				     ? hit_cylinder(sc->stand_base[0], sc->stand_base[1], s->target.stand_radius_m,
						    sc->stand_base[2], sc->stand_top_z, o, d)
				     : INFINITY;
		if (lam < best) {
			best = lam;
			*inten = 25;
		}
	}
	return best <= max ? best : INFINITY;
}
