/* SPDX-License-Identifier: Apache-2.0 */
#include "guided.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "radalign/model.h"
#include "radalign/rotation.h"
#include "sim/sim.h"

#define DEG (M_PI / 180.0)

void guided_setup(uint64_t seed, struct guided_session *s)
{
	struct ra_rng rng;
	memset(s, 0, sizeof *s);
	ra_rng_seed(&rng, seed * 2654435761u + 17);
	s->seed = seed;
	double tz = (6 * ra_rng_uniform(&rng) - 3) * DEG, ty = (4 * ra_rng_uniform(&rng) - 2) * DEG,
	       tx = (4 * ra_rng_uniform(&rng) - 2) * DEG;
	double at[3] = {2.2, 0.0, -1.3}; /* the radar in the LiDAR frame */
	struct ra_rot rot;
	ra_rot_build(tz, ty, tx, &rot);
	double rp[3];
	ra_mat3_apply(rot.r, at, rp);
	for (int k = 0; k < 3; k++)
		s->truth[RA_PX + k] = -rp[k], s->rough[RA_PX + k] = -at[k];
	s->truth[RA_TZ] = tz, s->truth[RA_TY] = ty, s->truth[RA_TX] = tx;
	s->floor.n[2] = 1.0f;
	s->floor.height = 1.8f;
	ra_guidance_opts_default(&s->o);
	s->range_sd = 0.05, s->az_sd = 0.5 * DEG, s->rcs_sd = 0.7;
	s->q_range = 0.2, s->q_az = 2.0 * DEG;
	s->cycles = 40;
}

bool guided_rest(const struct guided_session *s, const struct ra_guidance_pose *p, struct ra_rng *rng,
		 const struct ra_corr *have, size_t n, struct ra_corr *out)
{
	(void)have, (void)n;
	ra_guidance_pose_corr(p, s->truth, &s->o, &s->floor, NULL, 0, out);
	/* the same rule for every strategy: a pose the LiDAR does not see or the
	 * radar's beam leaves too weak gives no rest (its time is spent) */
	double hz = hypot(out->x[0], out->x[1]);
	bool usable = hz > 1.0 && fabs(atan2(out->x[2], hz)) <= s->o.lidar_elevation_max_deg * DEG &&
		      out->rcs_dbsm >= s->o.c0_dbsm - s->o.rcs_drop_max_db;
	out->range_var = ra_reg_mean_var(s->range_sd, s->cycles, s->q_range, 1e-4);
	out->azimuth_var = ra_reg_mean_var(s->az_sd, s->cycles, s->q_az, 1e-5);
	out->rcs_var = s->rcs_sd * s->rcs_sd / s->cycles;
	for (int k = 0; k < 3; k++)
		out->x_cov[k * 4] = 1e-6; /* 1 mm */
	out->range_m += sqrt(out->range_var) * ra_rng_normal(rng);
	out->azimuth_rad += sqrt(out->azimuth_var) * ra_rng_normal(rng);
	out->rcs_dbsm += sqrt(out->rcs_var) * ra_rng_normal(rng);
	return usable;
}

static void design_pose(const struct guided_session *s, unsigned heights, unsigned per, unsigned k,
			struct ra_guidance_pose *p)
{
	struct ra_scenario sc;
	ra_scenario_default(&sc);
	sc.heights = heights, sc.positions_per_height = per;
	sc.seed = s->seed;
	ra_sim_pose_design(&sc, k % (heights * per), &p->range_m, &p->azimuth_deg, &p->height_m);
}

unsigned guided_run(const struct guided_session *s, bool guided, unsigned heights, unsigned per_height, double goal,
		    unsigned max, double *sigma_at)
{
	struct ra_corr *c = calloc(GUIDED_MAX, sizeof *c);
	struct ra_rng rng;
	unsigned got = max + 1;
	ra_rng_seed(&rng, s->seed * 40503u + 1);
	if (max > GUIDED_MAX)
		max = GUIDED_MAX;
	if (!c)
		return 0;
	unsigned k = 0; /* rests kept */
	for (unsigned n = 0; n < max && got > max; n++) {
		struct ra_guidance_pose p;
		if (guided) {
			/* the guidance asked for its next pose at every step (its own
			 * "enough" is on σ at the rough calibration; the run stops on the
			 * σ at the truth) */
			struct ra_guidance_opts o = s->o;
			struct ra_guidance g;
			o.goal_sigma_deg = 1e-9;
			ra_guidance_compute(c, k, s->rough, &o, &s->floor, &g);
			if (!g.have_next)
				break;
			p = g.next;
		} else {
			design_pose(s, heights, per_height, n, &p);
		}
		k += guided_rest(s, &p, &rng, c, k, &c[k]);
		double sp, sr;
		ra_guidance_sigma(c, k, s->truth, &s->o, &s->floor, &sp, &sr);
		if (sigma_at)
			sigma_at[n] = fmax(sp, sr);
		if (fmax(sp, sr) <= goal)
			got = n + 1;
	}
	free(c);
	return got;
}
