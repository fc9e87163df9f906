/* SPDX-License-Identifier: Apache-2.0 */
/* radalign simulate: the whole session into radar.log, lidar.pcap and
 * truth.json. Each file is written under a temporary name and renamed
 * when complete, so a directory never holds half a session. */
#include "radalign/candump.h"
#include "output/pcap_writer.h"
#include "sim/sim_camera.h"
#include "sim/sim_sensors.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <sys/stat.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "util/units.h"
#define MAX_THREADS 8
#define CHUNK 2048 /* LiDAR packets per job: about 1.1 s of the sensor */

struct lidar_job {
	const struct ra_sim_lidar *lidar;
	const struct ra_scenario *s;
	double period;
	unsigned long first, n;
	uint8_t (*pkt)[RA_VELO_PACKET_LEN];
	int rc;
};

static void *lidar_chunk(void *arg)
{
	struct lidar_job *j = arg;
	struct ra_sim_state st;
	struct ra_sim_scene sc;
	struct ra_velo_raw raw;
	for (unsigned long k = 0; k < j->n; k++) {
		double t = (j->first + k) * j->period;
		ra_sim_state_at(j->s, t, &st);
		ra_sim_scene_at(j->s, t, &st, &sc);
		ra_sim_lidar_packet(j->lidar, j->first + k, t, &st, &sc, &raw);
		if (ra_velo_encode(&raw, j->pkt[k], RA_VELO_PACKET_LEN) != RA_VELO_PACKET_LEN) {
			j->rc = -EINVAL;
			break;
		}
	}
	return NULL;
}

/* A temporary of its own beside the final file: a random name created
 * exclusively (never a planted file or link, never another run's), 0600
 * until commit() gives it its final mode. */
static FILE *open_tmp(const char *dir, const char *name, char *tmp, size_t len)
{
	if ((size_t)snprintf(tmp, len, "%s/.%s.XXXXXX.tmp", dir, name) >= len)
		return NULL;
	int fd = mkostemps(tmp, 4, O_CLOEXEC);
	if (fd < 0)
		return NULL;
	FILE *f = fdopen(fd, "wb");
	if (!f) {
		close(fd);
		unlink(tmp);
		return NULL;
	}
	setvbuf(f, NULL, _IOFBF, 1 << 20);
	return f;
}

static int commit(FILE *f, const char *tmp, const char *dir, const char *name)
{
	char path[4096];
	int rc = 0;
	if (fflush(f) || fchmod(fileno(f), 0644) || fsync(fileno(f)))
		rc = -errno;
	if (fclose(f) && !rc)
		rc = -errno;
	snprintf(path, sizeof path, "%s/%s", dir, name);
	if (!rc && rename(tmp, path))
		rc = -errno;
	if (rc)
		unlink(tmp);
	return rc;
}

/* Radar ← LiDAR in the estimator's convention: x_r = Rz·Ry·Rx·x_l + p. */
static void truth_calibration(const struct ra_scenario *s, double *c)
{
	struct ra_pose vr, vl, rv, rl;
	ra_mount_pose(&s->radar_mount, &vr);
	ra_mount_pose(&s->lidar_mount, &vl);
	ra_pose_inverse(&vr, &rv);
	ra_pose_compose(&rv, &vl, &rl);
	memcpy(c, rl.t, 3 * sizeof(double));
	c[3] = atan2(rl.R[3], rl.R[0]);
	c[4] = -asin(rl.R[6]);
	c[5] = atan2(rl.R[7], rl.R[8]);
}

static cJSON *vec3(const double *v)
{
	return cJSON_CreateDoubleArray(v, 3);
}

static cJSON *mount_json(const struct ra_mount *m)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddItemToObject(o, "position_m", vec3(m->pos));
	cJSON_AddNumberToObject(o, "roll_deg", m->roll_deg);
	cJSON_AddNumberToObject(o, "pitch_deg", m->pitch_deg);
	cJSON_AddNumberToObject(o, "yaw_deg", m->yaw_deg);
	return o;
}

/* One run of ra_simulate: the scenario, the open files and what the
 * passes count for the truth. On the heap (ra_simulate allocates it once):
 * the radar's codec and a cycle's frames are too large for a stack, and
 * function-local statics would make the simulator non-reentrant. calloc
 * zeroes it, as the statics it replaces were. */
struct sim_run {
	const struct ra_scenario *s;
	const char *dir;
	void (*progress)(double, void *);
	void *ctx;
	char *err;
	size_t len;
	struct ra_sim_radar radar;
	struct ra_radar_cycle cyc;
	struct ra_can_frame frames[1024];
	struct ra_sim_lidar lidar;
	FILE *flog, *fpcap;
	char tmp_log[4096], tmp_pcap[4096];
	double T;         /* the session's duration */
	int64_t start_ns; /* the session's start on the recordings' clock */
	unsigned long n_cycles, n_dropped, n_target, n_packets;
	cJSON *dets; /* truth.json's target_detections */
};

/* radar.log and lidar.pcap under their temporary names. */
static int open_outputs(struct sim_run *w)
{
	w->flog = open_tmp(w->dir, "radar.log", w->tmp_log, sizeof w->tmp_log);
	w->fpcap = w->flog ? open_tmp(w->dir, "lidar.pcap", w->tmp_pcap, sizeof w->tmp_pcap) : NULL;
	if (w->flog && w->fpcap)
		return 0;
	int rc = -errno;
	snprintf(w->err, w->len, "%s: cannot write: %s", w->dir, strerror(errno));
	if (w->flog) {
		fclose(w->flog);
		unlink(w->tmp_log);
	}
	return rc;
}

/* One detection of the target, as truth.json lists it. */
static cJSON *detection_json(const struct sim_run *w, int64_t t_ns, const struct ra_sim_state *st,
			     const struct ra_sim_target_hit *hit)
{
	cJSON *d = cJSON_CreateObject();
	cJSON_AddNumberToObject(d, "t", (double)t_ns / 1e9);
	if (w->radar.codec.lay.counter.len) /* as the header carries it */
		cJSON_AddNumberToObject(d, "counter", (double)(w->cyc.counter & ((1ull << w->radar.codec.lay.counter.len) - 1)));
	cJSON_AddNumberToObject(d, "key", hit->key);
	cJSON_AddNumberToObject(d, "pose", st->pose_index);
	cJSON_AddStringToObject(d, "phase", st->phase == RA_SIM_REST ? "rest" : "moving");
	cJSON_AddNumberToObject(d, "range_m", hit->range_m);
	cJSON_AddNumberToObject(d, "azimuth_deg", hit->azimuth_rad / RA_DEG);
	cJSON_AddNumberToObject(d, "elevation_deg", hit->elevation_deg);
	cJSON_AddNumberToObject(d, "rcs_dbsm", hit->rcs_dbsm);
	cJSON_AddNumberToObject(d, "rcs_expected_dbsm", hit->rcs_expected_dbsm);
	return d;
}

/* The radar: one cycle every 1/rate, frames 0.2 ms apart on the bus. */
static int radar_pass(struct sim_run *w)
{
	const struct ra_scenario *s = w->s;
	struct ra_sim_state st;
	struct ra_sim_scene sc;
	struct ra_sim_target_hit hit;
	char line[256];
	int rc = 0;
	for (double t = 0; t < w->T && !rc; t = ++w->n_cycles / s->radar_rate_hz) {
		ra_sim_state_at(s, t, &st);
		ra_sim_scene_at(s, t, &st, &sc);
		if (ra_sim_radar_cycle(&w->radar, t, &st, &sc, &w->cyc, &hit)) {
			w->n_dropped++;
			continue;
		}
		int64_t t_ns = w->start_ns + (int64_t)llround(t * 1e9);
		w->cyc.t_ns = t_ns;
		int nf = ra_radar_encode(&w->radar.codec, &w->cyc, w->frames, 1024);
		if (nf < 0) {
			snprintf(w->err, w->len, "radar cycle at %.3f s: encoding failed (%s)", t, strerror(-nf));
			rc = nf;
			break;
		}
		for (int i = 0; i < nf; i++) {
			w->frames[i].t_ns = t_ns + (int64_t)i * 200000;
			ra_candump_format(&w->frames[i], "can0", line, sizeof line);
			fputs(line, w->flog);
			fputc('\n', w->flog);
		}
		if (hit.detected) {
			w->n_target++;
			cJSON_AddItemToArray(w->dets, detection_json(w, t_ns, &st, &hit));
		}
		if (w->progress && w->n_cycles % 200 == 0)
			w->progress(0.1 * t / w->T, w->ctx);
	}
	return rc;
}

/* One batch of up to nthreads × CHUNK packets from first: job 0 on this
 * thread, the others each on a thread of its own (or here, when a thread
 * cannot be started). */
static void lidar_batch(struct lidar_job *jobs, unsigned nthreads, unsigned long first, unsigned long n_packets)
{
	pthread_t th[MAX_THREADS];
	unsigned started = 0;
	for (unsigned i = 0; i < nthreads; i++) {
		jobs[i].first = first + (unsigned long)i * CHUNK;
		jobs[i].n = jobs[i].first >= n_packets ? 0 : n_packets - jobs[i].first < CHUNK ? n_packets - jobs[i].first : CHUNK;
		jobs[i].rc = 0;
		if (i > 0 && jobs[i].n && pthread_create(&th[i], NULL, lidar_chunk, &jobs[i]) == 0)
			started |= 1u << i;
		else if (i > 0 && jobs[i].n)
			lidar_chunk(&jobs[i]); /* no thread: do it here */
	}
	lidar_chunk(&jobs[0]);
	for (unsigned i = 1; i < nthreads; i++)
		if (started & (1u << i))
			pthread_join(th[i], NULL);
}

/* A batch's packets into lidar.pcap, in order. */
static int lidar_write_batch(struct sim_run *w, struct ra_pcap_writer *pw, const struct lidar_job *jobs,
			     unsigned nthreads, double period)
{
	int rc = 0;
	for (unsigned i = 0; i < nthreads && !rc; i++) {
		if (jobs[i].rc) {
			snprintf(w->err, w->len, "LiDAR packet %lu: encoding failed", jobs[i].first);
			rc = jobs[i].rc;
			break;
		}
		for (unsigned long k = 0; k < jobs[i].n && !rc; k++) {
			double t = (jobs[i].first + k) * period;
			/* on the wire a little after the last firing */
			int64_t t_ns = w->start_ns + (int64_t)llround((t + period) * 1e9) + 50000;
			if (ra_pcap_write_udp(pw, t_ns, 2368, 2368, jobs[i].pkt[k], RA_VELO_PACKET_LEN)) {
				snprintf(w->err, w->len, "%s: write error", w->tmp_pcap);
				rc = -EIO;
			}
		}
	}
	return rc;
}

/* The LiDAR: HDL-32E data packets at the sensor's own period, made in
 * chunks by one thread per core and written in order. */
static int lidar_pass(struct sim_run *w)
{
	struct ra_pcap_writer pw;
	double period = ra_velo_packet_period_us(RA_VELO_HDL32E, false) * 1e-6;
	w->n_packets = (unsigned long)ceil(w->T / period);
	int rc = 0;
	if (ra_pcap_writer_init(&pw, w->fpcap, 0xC0A801C9u /* 192.168.1.201 */, 0xFFFFFFFFu))
		rc = -EIO;
	long cpus = sysconf(_SC_NPROCESSORS_ONLN);
	struct lidar_job jobs[MAX_THREADS];
	unsigned nthreads = cpus < 1 ? 1 : cpus > MAX_THREADS ? MAX_THREADS : (unsigned)cpus;
	for (unsigned i = 0; i < nthreads; i++) {
		jobs[i] = (struct lidar_job){.lidar = &w->lidar, .s = w->s, .period = period};
		jobs[i].pkt = malloc(sizeof(*jobs[i].pkt) * CHUNK);
		if (!jobs[i].pkt)
			rc = -ENOMEM;
	}
	for (unsigned long first = 0; first < w->n_packets && !rc; first += (unsigned long)nthreads * CHUNK) {
		lidar_batch(jobs, nthreads, first, w->n_packets);
		rc = lidar_write_batch(w, &pw, jobs, nthreads, period);
		if (w->progress)
			w->progress(0.1 + 0.9 * (double)first / (double)w->n_packets, w->ctx);
	}
	for (unsigned i = 0; i < nthreads; i++)
		free(jobs[i].pkt);
	return rc;
}

static void truth_yaw(const struct ra_scenario *s, cJSON *truth);

/* truth.json's head: the session, the true calibration, the RCS curve, the
 * radar's misalignment against the ground and both mounts. */
static void truth_head(const struct sim_run *w, cJSON *truth)
{
	const struct ra_scenario *s = w->s;
	double cal[6];
	truth_calibration(s, cal);
	struct ra_pose vr, rv;
	ra_mount_pose(&s->radar_mount, &vr);
	ra_pose_inverse(&vr, &rv);
	double up[3] = {0, 0, 1}, n_r[3];
	for (int i = 0; i < 3; i++)
		n_r[i] = rv.R[i * 3] * up[0] + rv.R[i * 3 + 1] * up[1] + rv.R[i * 3 + 2] * up[2];
	cJSON_AddNumberToObject(truth, "schema_version", 1);
	cJSON_AddNumberToObject(truth, "seed", (double)s->seed);
	cJSON_AddNumberToObject(truth, "start_time", s->start_time_s);
	cJSON_AddNumberToObject(truth, "duration_s", w->T);
	cJSON_AddStringToObject(truth, "radar_layout", s->radar_layout);
	cJSON *c = cJSON_CreateObject();
	cJSON_AddNumberToObject(c, "p_x", cal[0]);
	cJSON_AddNumberToObject(c, "p_y", cal[1]);
	cJSON_AddNumberToObject(c, "p_z", cal[2]);
	cJSON_AddNumberToObject(c, "theta_z", cal[3] / RA_DEG);
	cJSON_AddNumberToObject(c, "theta_y", cal[4] / RA_DEG);
	cJSON_AddNumberToObject(c, "theta_x", cal[5] / RA_DEG);
	cJSON_AddItemToObject(truth, "radar_from_lidar", c);
	cJSON *curve = cJSON_CreateObject();
	cJSON_AddNumberToObject(curve, "c0_dbsm", s->rcs_c0_dbsm);
	cJSON_AddNumberToObject(curve, "c2_dbsm_per_deg2", s->rcs_c2);
	cJSON_AddItemToObject(truth, "rcs_curve", curve);
	cJSON *mis = cJSON_CreateObject();
	cJSON_AddNumberToObject(mis, "pitch_deg", -asin(n_r[0]) / RA_DEG);
	cJSON_AddNumberToObject(mis, "roll_deg", atan2(n_r[1], n_r[2]) / RA_DEG);
	cJSON_AddItemToObject(mis, "ground_normal_radar", vec3(n_r));
	cJSON_AddItemToObject(truth, "radar_misalignment", mis);
	truth_yaw(s, truth);
	cJSON *mounts = cJSON_CreateObject();
	cJSON_AddItemToObject(mounts, "radar", mount_json(&s->radar_mount));
	cJSON_AddItemToObject(mounts, "lidar", mount_json(&s->lidar_mount));
	cJSON_AddItemToObject(truth, "mounts", mounts);
}

/* truth.json's yaw: the thrust angle and the radar's yaw against the thrust
 * line (positive: the boresight left of it) and against the body's x axis; only for
 * sessions that use the yaw's options, so older sessions keep their bytes. */
static void truth_yaw(const struct ra_scenario *s, cJSON *truth)
{
	if (!s->doppler.enabled && s->drive_path == RA_SIM_PATH_CIRCLE && s->thrust_angle_deg == 0)
		return;
	/* the boresight's heading on the vehicle's ground plane (what the
	 * Doppler of a level static world measures: a pitched and rolled
	 * radar's own azimuth plane is not the ground's) */
	struct ra_pose vr;
	ra_mount_pose(&s->radar_mount, &vr);
	double body = atan2(vr.R[3], vr.R[0]) / RA_DEG, thrust = body - s->thrust_angle_deg;
	cJSON *y = cJSON_CreateObject();
	cJSON_AddNumberToObject(y, "thrust_angle_deg", s->thrust_angle_deg);
	cJSON_AddNumberToObject(y, "yaw_thrust_deg", atan2(sin(thrust * RA_DEG), cos(thrust * RA_DEG)) / RA_DEG);
	cJSON_AddNumberToObject(y, "yaw_body_deg", body);
	static const char *const path[] = {"circle", "straight", "arc"};
	cJSON_AddStringToObject(y, "drive_path", path[s->drive_path]);
	if (s->drive_path == RA_SIM_PATH_ARC)
		cJSON_AddNumberToObject(y, "drive_radius_m", s->drive_radius_m);
	cJSON_AddNumberToObject(y, "drive_speed_mps", s->drive_speed_mps);
	cJSON_AddBoolToObject(y, "doppler", s->doppler.enabled);
	if (s->drive_lidar_yaw_deg != 0)
		cJSON_AddNumberToObject(y, "drive_lidar_yaw_deg", s->drive_lidar_yaw_deg);
	cJSON_AddItemToObject(truth, "radar_yaw", y);
}

/* Each target pose: its times, and the reflector where the sensors see it
 * at rest (a radar cycle for the geometry only: it advances the radar's
 * noise after the radar pass, as it always has). */
static cJSON *truth_poses(struct sim_run *w)
{
	const struct ra_scenario *s = w->s;
	struct ra_sim_state st;
	struct ra_sim_scene sc;
	struct ra_sim_target_hit hit;
	cJSON *poses = cJSON_CreateArray();
	double per = s->move_s + s->rest_s;
	for (unsigned k = 0; k < ra_sim_pose_count(s); k++) {
		double t_rest = k * per + s->move_s;
		ra_sim_state_at(s, t_rest, &st);
		ra_sim_scene_at(s, t_rest, &st, &sc);
		ra_sim_radar_cycle(&w->radar, t_rest, &st, &sc, &w->cyc, &hit); /* for the geometry only */
		cJSON *p = cJSON_CreateObject();
		cJSON_AddNumberToObject(p, "pose", k);
		cJSON_AddNumberToObject(p, "move_start", s->start_time_s + k * per);
		cJSON_AddNumberToObject(p, "rest_start", s->start_time_s + t_rest);
		cJSON_AddNumberToObject(p, "rest_end", s->start_time_s + (k + 1) * per);
		cJSON_AddItemToObject(p, "reflector_world_m", vec3(st.target_pos));
		cJSON_AddItemToObject(p, "reflector_lidar_m", vec3(hit.reflector_lidar));
		cJSON_AddItemToObject(p, "reflector_radar_m", vec3(hit.reflector_radar));
		cJSON_AddNumberToObject(p, "range_m", hit.range_m);
		cJSON_AddNumberToObject(p, "azimuth_deg", hit.azimuth_rad / RA_DEG);
		cJSON_AddNumberToObject(p, "elevation_deg", hit.elevation_deg);
		cJSON_AddNumberToObject(p, "target_yaw_deg", st.target_yaw / RA_DEG);
		cJSON_AddItemToArray(poses, p);
	}
	return poses;
}

/* The whole truth; it takes over w->dets. */
static cJSON *truth_json(struct sim_run *w)
{
	const struct ra_scenario *s = w->s;
	cJSON *truth = cJSON_CreateObject();
	truth_head(w, truth);
	cJSON_AddItemToObject(truth, "target_poses", truth_poses(w));
	double per = s->move_s + s->rest_s;
	cJSON *drive = cJSON_CreateObject();
	cJSON_AddNumberToObject(drive, "start", s->start_time_s + ra_sim_pose_count(s) * per);
	cJSON_AddNumberToObject(drive, "end", s->start_time_s + w->T);
	cJSON_AddItemToObject(truth, "drive", drive);
	cJSON *counts = cJSON_CreateObject();
	cJSON_AddNumberToObject(counts, "radar_cycles", (double)(w->n_cycles - w->n_dropped));
	cJSON_AddNumberToObject(counts, "radar_cycles_dropped", (double)w->n_dropped);
	cJSON_AddNumberToObject(counts, "target_detections", (double)w->n_target);
	cJSON_AddNumberToObject(counts, "lidar_packets", (double)w->n_packets);
	cJSON_AddItemToObject(truth, "counts", counts);
	cJSON_AddItemToObject(truth, "target_detections", w->dets);
	w->dets = NULL;
	return truth;
}

/* truth.json, under its temporary name and renamed when complete. */
static int write_truth(struct sim_run *w, const cJSON *truth)
{
	char tmp_truth[4096];
	int rc = 0;
	FILE *ft = open_tmp(w->dir, "truth.json", tmp_truth, sizeof tmp_truth);
	char *text = cJSON_Print(truth);
	if (!ft || !text || fputs(text, ft) < 0 || fputc('\n', ft) < 0) {
		rc = -EIO;
		snprintf(w->err, w->len, "%s: cannot write truth.json", w->dir);
		if (ft) {
			fclose(ft);
			unlink(tmp_truth);
		}
	} else if ((rc = commit(ft, tmp_truth, w->dir, "truth.json"))) {
		snprintf(w->err, w->len, "%s: cannot write truth.json: %s", w->dir, strerror(-rc));
	}
	free(text);
	return rc;
}

/* After the passes: nothing half-written stays behind on an error (rc);
 * else the recordings renamed into place, then the truth. */
static int finish(struct sim_run *w, cJSON *truth, int rc)
{
	if (rc) {
		fclose(w->flog);
		fclose(w->fpcap);
		unlink(w->tmp_log);
		unlink(w->tmp_pcap);
		return rc;
	}
	int r1 = commit(w->flog, w->tmp_log, w->dir, "radar.log");
	int r2 = commit(w->fpcap, w->tmp_pcap, w->dir, "lidar.pcap");
	if (r1 || r2) {
		rc = r1 ? r1 : r2;
		snprintf(w->err, w->len, "%s: cannot write the session: %s", w->dir, strerror(-rc));
		return rc;
	}
	return write_truth(w, truth);
}

/* The passes in their order: the radar, the LiDAR, the truth (its pose
 * geometry from the radar after its pass), the camera. */
static int simulate_run(struct sim_run *w)
{
	const struct ra_scenario *s = w->s;
	if (ra_sim_radar_init(&w->radar, s, w->err, w->len))
		return -EINVAL;
	ra_sim_lidar_init(&w->lidar, s);
	int rc = open_outputs(w);
	if (rc)
		return rc;
	w->T = ra_sim_duration(s);
	/* whole nanoseconds from here: epoch seconds times 1e9 would round */
	w->start_ns = (int64_t)llround(s->start_time_s * 1e6) * 1000;
	w->dets = cJSON_CreateArray();
	rc = radar_pass(w);
	if (!rc)
		rc = lidar_pass(w);
	cJSON *truth = NULL;
	if (!rc) {
		truth = truth_json(w);
		if (s->camera.enabled)
			rc = ra_sim_camera_session(s, w->dir, truth, w->err, w->len);
	}
	bool done = !rc; /* the session made: its end reported even if writing it fails */
	rc = finish(w, truth, rc);
	cJSON_Delete(truth);
	cJSON_Delete(w->dets);
	if (done && w->progress)
		w->progress(1.0, w->ctx);
	return rc;
}

int ra_simulate(const struct ra_scenario *s, const char *dir, void (*progress)(double, void *), void *ctx,
		char *err, size_t len)
{
	struct sim_run *w = calloc(1, sizeof *w);
	if (!w) {
		snprintf(err, len, "out of memory");
		return -ENOMEM;
	}
	w->s = s, w->dir = dir, w->progress = progress, w->ctx = ctx, w->err = err, w->len = len;
	int rc = simulate_run(w);
	free(w);
	return rc;
}
