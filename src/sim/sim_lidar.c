/* SPDX-License-Identifier: Apache-2.0 */
/* The HDL-32E model: every laser of every block is a ray cast into the world
 * at its own firing time and azimuth, with Gaussian range noise, missing
 * returns and an intensity by material, and the packet is exactly what the
 * sensor sends (the decoder's own encoder writes it). */
#include "sim/sim_sensors.h"

#include <math.h>
#include <string.h>

#include "util/units.h"

void ra_sim_lidar_init(struct ra_sim_lidar *l, const struct ra_scenario *s)
{
	memset(l, 0, sizeof *l);
	l->s = s;
	ra_mount_pose(&s->lidar_mount, &l->lidar_in_vehicle);
	struct ra_mount turned = s->lidar_mount;
	turned.yaw_deg += s->drive_lidar_yaw_deg;
	ra_mount_pose(&turned, &l->lidar_in_vehicle_drive);
	for (unsigned b = 0; b < RA_VELO_BLOCKS; b++)
		for (unsigned ch = 0; ch < RA_VELO_CHANNELS; ch++)
			l->offset_s[b][ch] = ra_velo_firing_offset_us(RA_VELO_HDL32E, false, b, ch) * 1e-6;
	for (unsigned k = 0; k < 32; k++) {
		double w = ra_velo_elevation_deg(RA_VELO_HDL32E, k) * RA_DEG;
		l->elev_cos[k] = cos(w);
		l->elev_sin[k] = sin(w);
	}
}

void ra_sim_lidar_packet(const struct ra_sim_lidar *l, uint64_t index, double t, const struct ra_sim_state *st,
			 struct ra_sim_scene *sc, struct ra_velo_raw *raw)
{
	const struct ra_scenario *s = l->s;
	/* each packet has its own noise stream, so packets can be made in any
	 * order (in parallel) and still come out the same */
	struct ra_rng rng;
	ra_rng_seed(&rng, (s->seed * 40503u + 3) ^ (index * 0x9e3779b97f4a7c15ull));
	struct ra_pose wl;
	bool turned = s->drive_lidar_yaw_deg != 0 && st->phase == RA_SIM_DRIVE;
	ra_pose_compose(&st->vehicle, turned ? &l->lidar_in_vehicle_drive : &l->lidar_in_vehicle, &wl);
	ra_sim_raycast_from(sc, wl.t);
	memset(raw, 0, sizeof *raw);
	raw->return_mode = RA_VELO_RET_STRONGEST;
	raw->product = RA_VELO_PRODUCT_HDL32E;
	double abs_us = fmod((s->start_time_s + t) * 1e6, 3600e6);
	raw->timestamp_us = (uint32_t)abs_us;
	const double spin = 2.0 * M_PI * s->lidar_rate_hz; /* rad/s */
	const double turn0 = fmod(s->lidar_rate_hz * t, 1.0) * 2.0 * M_PI;
	for (unsigned b = 0; b < RA_VELO_BLOCKS; b++) {
		double db = ra_velo_firing_offset_us(RA_VELO_HDL32E, false, b, 0) * 1e-6;
		double az0 = fmod(turn0 + spin * db, 2.0 * M_PI) / RA_DEG;
		unsigned a = (unsigned)lround(az0 * 100.0) % RA_VELO_AZIMUTH_UNITS;
		raw->block[b].azimuth = (uint16_t)a;
		for (unsigned ch = 0; ch < RA_VELO_CHANNELS; ch++) {
			unsigned k = ra_velo_ring(RA_VELO_HDL32E, ch);
			/* the laser fires at its own instant, so at its own azimuth */
			double alpha = turn0 + spin * l->offset_s[b][ch];
			double dl[3] = {l->elev_cos[k] * sin(alpha), l->elev_cos[k] * cos(alpha), l->elev_sin[k]}, dw[3];
			for (int i = 0; i < 3; i++)
				dw[i] = wl.R[i * 3] * dl[0] + wl.R[i * 3 + 1] * dl[1] + wl.R[i * 3 + 2] * dl[2];
			unsigned inten = 0;
			double d = ra_sim_raycast(sc, dw, 100.0, &inten);
			if (!isfinite(d) || ra_rng_uniform(&rng) < s->lidar_dropout)
				continue; /* no return: distance 0 */
			d += s->lidar_range_sigma_m * ra_rng_normal(&rng);
			raw->block[b].distance[ch] = ra_velo_distance_raw(d);
			int iv = (int)inten + (int)lround(3.0 * ra_rng_normal(&rng));
			raw->block[b].intensity[ch] = (uint8_t)(iv < 0 ? 0 : iv > 255 ? 255 : iv);
		}
	}
}
