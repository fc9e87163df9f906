/* SPDX-License-Identifier: Apache-2.0 */
/* The job's calibration half (ra_check_calibrate) is reentrant: two checks
 * on two threads at once give, bit for bit, what each gives alone. The
 * daemon runs it on its solver thread; with the function-local static
 * multiplicity and selection buffers it once had, the two bootstraps
 * overwrote each other's resamples and the answers differed. Also: the
 * result's scratch is freed (and cleared) by ra_check_result_free, and the
 * job's calibration is ra_two_step's with the job's policy, and the ground
 * half gives the report's figures their per-run pitch and roll. */
#include "harness.h"
#include "simcorr.h"

#include "radalign/check.h"
#include "radalign/config.h"
#include "radalign/core.h"
#include "radalign/two_step.h"
#include "util/rng.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

enum { N = 40, RUNS = 3 };

struct job {
	struct ra_core *core;
	struct ra_config cfg;
	struct ra_check_opts opt;
	struct ra_check_result r;
	int rc;
	char err[256];
};

static struct ra_corr corr_a[N], corr_b[N];

static void data(struct ra_corr *c, uint64_t seed, double pitch_deg)
{
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	so.truth[RA_TY] = pitch_deg * M_PI / 180.0;
	so.range_sigma = 0.03;
	so.az_sigma_deg = 0.4;
	so.rcs_sigma = 0.6;
	so.set_variances = true;
	ra_rng_seed(&rng, seed);
	sim_generate(&so, &rng, c, N);
}

static void job_init(struct job *j, struct ra_corr *c)
{
	memset(j, 0, sizeof *j);
	/* only corr and reg.n_out are read by the calibration */
	j->core = calloc(1, sizeof *j->core);
	j->core->corr = c;
	j->core->reg.n_out = N;
	ra_config_default(&j->cfg);
	memset(j->cfg.reg.init, 0, sizeof j->cfg.reg.init);
	ra_check_opts_default(&j->opt);
	j->opt.bootstrap = 60;
	j->opt.min_poses = 7;
}

static void *job_run(void *arg)
{
	struct job *j = arg;
	j->rc = ra_check_calibrate(j->core, &j->cfg, &j->opt, &j->r, NULL, j->err, sizeof j->err);
	return NULL;
}

static bool same(const struct ra_check_result *a, const struct ra_check_result *b)
{
	return !memcmp(a->calib, b->calib, sizeof a->calib) && !memcmp(a->cov6, b->cov6, sizeof a->cov6) &&
	       a->boot.used == b->boot.used && a->boot.rejected == b->boot.rejected &&
	       !memcmp(a->boot.cov6, b->boot.cov6, sizeof a->boot.cov6) &&
	       !memcmp(a->samples, b->samples, sizeof(double) * a->boot.runs * RA_BOOT_SAMPLE_LEN) &&
	       a->man_rc == b->man_rc && !memcmp(a->man.calib, b->man.calib, sizeof a->man.calib);
}

static void test_two_threads(void)
{
	struct job alone[2], par[2];
	data(corr_a, 5, 4.8);
	data(corr_b, 17, -1.2);
	job_init(&alone[0], corr_a);
	job_init(&alone[1], corr_b);
	job_run(&alone[0]);
	job_run(&alone[1]);
	CHECK(alone[0].rc == 0 && alone[1].rc == 0, "both check alone (%s / %s)", alone[0].err, alone[1].err);
	CHECK(alone[0].r.boot.used > 50 && alone[1].r.boot.used > 50, "the bootstraps ran (%u, %u)",
	      alone[0].r.boot.used, alone[1].r.boot.used);
	CHECK(alone[0].r.man_rc == 0, "the MAN baseline ran (%d)", alone[0].r.man_rc);
	/* several rounds: one lucky interleaving must not pass a shared buffer */
	for (int round = 0; round < RUNS; round++) {
		pthread_t t[2];
		for (int k = 0; k < 2; k++) {
			job_init(&par[k], k ? corr_b : corr_a);
			CHECK(pthread_create(&t[k], NULL, job_run, &par[k]) == 0, "thread %d", k);
		}
		for (int k = 0; k < 2; k++)
			pthread_join(t[k], NULL);
		for (int k = 0; k < 2; k++) {
			CHECK(par[k].rc == 0, "round %d, check %d on its thread: %s", round, k, par[k].err);
			CHECK(same(&par[k].r, &alone[k].r), "round %d: check %d on two threads = alone", round, k);
			ra_check_result_free(&par[k].r);
			CHECK(!par[k].r.scratch && !par[k].r.samples && !par[k].r.boot_rejected, "freed and cleared");
			free(par[k].core);
		}
	}
	for (int k = 0; k < 2; k++) {
		ra_check_result_free(&alone[k].r);
		free(alone[k].core);
	}
}

/* The job's steps are ra_two_step's with the job's policy, and a check
 * without the bootstrap still has its MAN baseline (the scratch is there). */
static void test_policy(void)
{
	struct job j;
	data(corr_a, 23, 2.0);
	job_init(&j, corr_a);
	j.opt.bootstrap = 0;
	job_run(&j);
	CHECK(j.rc == 0 && j.r.man_rc == 0 && j.r.scratch && !j.r.samples, "no bootstrap: the MAN baseline ran");
	struct ra_two_step_opts o;
	struct ra_two_step_result t;
	ra_two_step_opts_default(&o);
	o.calib.weighted = true;
	o.calib.c0_init = ra_reflector_rcs_dbsm(j.cfg.target.reflector_edge_m, 24e9);
	o.require_convergence = true;
	CHECK(ra_two_step(corr_a, N, &o, &t) == 0, "ra_two_step with the job's policy");
	CHECK(!memcmp(t.calib, j.r.calib, sizeof t.calib) && !memcmp(t.f1.F, j.r.f1.F, sizeof t.f1.F) &&
	      !memcmp(t.f2.F, j.r.f2.F, sizeof t.f2.F) && t.id1 == j.r.id1 && !strcmp(t.msg1, j.r.ident_msg),
	      "the job's calibration, FIMs and verdict are ra_two_step's");
	ra_check_result_free(&j.r);
	free(j.core);
}

/* ra_check_ground gives the figures the verdict's quantities: each
 * bootstrap run's pitch and roll against the ground (their spread the
 * propagated σ's size, their centre the verdict's), each revolution's
 * normal as pitch and roll, and the window's end; all freed and cleared. */
static void test_ground_figures(void)
{
	struct job j;
	data(corr_a, 29, 1.0);
	job_init(&j, corr_a);
	job_run(&j);
	/* a level ground, tilted a little in the LiDAR frame, 50 revolutions */
	enum { NG = 50 };
	static struct ra_ground_obs g[NG];
	for (int i = 0; i < NG; i++) {
		double a = 0.01 * sin(i * 0.7), n[3] = {0.005 + a, -0.003, 1};
		double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
		g[i] = (struct ra_ground_obs){.t = 100 + 0.1 * i, .n = {n[0] / l, n[1] / l, n[2] / l}, .share = 0.6f};
	}
	j.core->ground = g, j.core->n_ground = NG;
	j.opt.drive_from = 101.0;
	enum ra_check_fail why;
	char err[200];
	CHECK(j.rc == 0 && ra_check_ground(j.core, &j.opt, &j.r, &why, err, sizeof err) == 0, "ground: %s", err);
	CHECK(j.r.boot_pitch_roll && j.r.drive_pitch_roll && j.r.n_drive == NG, "the figures' arrays");
	CHECK(fabs(j.r.drive_to - (100 + 0.1 * (NG - 1))) < 1e-9, "drive_to %.3f", j.r.drive_to);
	/* what the report says was seen: the poses, their ranges, the drive's window (from 101.0: 40 revolutions) */
	struct ra_check_seen sn;
	ra_check_seen(j.core, &j.opt, &sn);
	double rmin = INFINITY, rmax = -INFINITY;
	for (size_t i = 0; i < j.r.n; i++)
		rmin = fmin(rmin, j.r.corr[i].range_m), rmax = fmax(rmax, j.r.corr[i].range_m);
	CHECK(sn.poses == j.r.n && sn.range_min_m == rmin && sn.range_max_m == rmax && sn.drive_from == 101.0 &&
	      sn.drive_revolutions == (size_t)j.r.ground.total, "seen: %zu poses, %.2f-%.2f m, %zu drive revolutions (%u)",
	      sn.poses, sn.range_min_m, sn.range_max_m, sn.drive_revolutions, j.r.ground.total);
	if (j.r.boot_pitch_roll && j.r.drive_pitch_roll) {
		double sp = 0, spp = 0, sr = 0, srr = 0;
		unsigned m = 0;
		for (unsigned i = 0; i < j.r.boot.runs; i++) {
			double p = j.r.boot_pitch_roll[2 * i], r = j.r.boot_pitch_roll[2 * i + 1];
			if (!isfinite(p) || j.r.boot_rejected[i])
				continue;
			sp += p, spp += p * p, sr += r, srr += r * r, m++;
		}
		double mp = sp / m, sdp = sqrt(spp / m - mp * mp), mr = sr / m, sdr = sqrt(srr / m - mr * mr);
		CHECK(m > 40 && fabs(mp - j.r.mis.pitch_rad) < 0.5 * j.r.mis.pitch_sigma + 1e-4 &&
		      fabs(mr - j.r.mis.roll_rad) < 0.5 * j.r.mis.roll_sigma + 1e-4,
		      "the runs centre on the verdict: pitch %.4f / %.4f, roll %.4f / %.4f deg", mp * 180 / M_PI,
		      j.r.mis.pitch_rad * 180 / M_PI, mr * 180 / M_PI, j.r.mis.roll_rad * 180 / M_PI);
		CHECK(sdp > 0.5 * j.r.mis.pitch_sigma && sdp < 2 * j.r.mis.pitch_sigma && sdr > 0.5 * j.r.mis.roll_sigma &&
		      sdr < 2 * j.r.mis.roll_sigma, "their spread is the σ's: pitch %.4f / %.4f, roll %.4f / %.4f deg",
		      sdp * 180 / M_PI, j.r.mis.pitch_sigma * 180 / M_PI, sdr * 180 / M_PI, j.r.mis.roll_sigma * 180 / M_PI);
		/* a revolution whose normal is the mean's gives the verdict's angles */
		struct ra_misalign m0;
		ra_misalign_compute((double[3]){g[0].n[0], g[0].n[1], g[0].n[2]}, NULL, j.r.calib, NULL, &m0);
		CHECK(fabs(j.r.drive_pitch_roll[0] - m0.pitch_rad) < 1e-12 && fabs(j.r.drive_pitch_roll[1] - m0.roll_rad) < 1e-12,
		      "revolution 0 as pitch and roll");
	}
	ra_check_result_free(&j.r);
	CHECK(!j.r.boot_pitch_roll && !j.r.drive_pitch_roll && !j.r.n_drive, "freed and cleared");
	free(j.core);
}

/* #15: a calibration the χ² test rejects makes the verdict INCONCLUSIVE
 * with the reason (noise 30× the poses' stated variances), and a mispaired
 * pose is left out by the outlier test and named. */
static void test_fit_findings(void)
{
	enum { NG = 30 };
	static struct ra_ground_obs g[NG];
	for (int i = 0; i < NG; i++)
		g[i] = (struct ra_ground_obs){.t = 100 + 0.1 * i, .n = {0.001, 0, 1}, .share = 0.6f};
	for (int poor = 0; poor < 2; poor++) {
		struct job j;
		enum ra_check_fail why;
		char err[200];
		data(corr_a, 41, 0.5);
		if (poor)
			for (int i = 0; i < N; i++)
				corr_a[i].range_var /= 900, corr_a[i].azimuth_var /= 900;
		else
			corr_a[11].range_m += 3.0; /* paired with the wrong cluster */
		job_init(&j, corr_a);
		j.opt.bootstrap = 0;
		job_run(&j);
		j.core->ground = g, j.core->n_ground = NG;
		j.opt.drive_from = 100.0;
		CHECK(j.rc == 0 && ra_check_ground(j.core, &j.opt, &j.r, &why, err, sizeof err) == 0, "fit %d: %s", poor, err);
		if (poor) {
			CHECK(j.r.s1.poor_fit && strstr(j.r.fit_reason, "fits poorly: chi2") &&
			      j.r.verdict.status == RA_VERDICT_INCONCLUSIVE, "poor fit: '%s', verdict %s", j.r.fit_reason,
			      ra_verdict_name(j.r.verdict.status));
		} else {
			CHECK(j.r.n_rejected == 1 && j.r.rejected[0] == 11 && j.r.kept && !j.r.fit_reason[0],
			      "outlier: %zu rejected, fit '%s'", j.r.n_rejected, j.r.fit_reason);
		}
		ra_check_result_free(&j.r);
		free(j.core);
	}
}

int main(void)
{
	test_two_threads();
	test_ground_figures();
	test_policy();
	test_fit_findings();
	return t_finish();
}
