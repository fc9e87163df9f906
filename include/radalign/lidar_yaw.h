/* SPDX-License-Identifier: Apache-2.0 */
/* The radar's yaw against the direction of travel from the LiDAR's own
 * motion (issue 17, the LiDAR path). During a straight drive the LiDAR moves
 * along the thrust line; its motion between two revolutions some way apart
 * is found by matching what stands above the ground (walls, posts, parked
 * objects) in the ground plane the revolution's own ground fit gives: each
 * scan is reduced to the points 0.25–2.5 m above that plane, projected into
 * it and thinned to one centroid per 0.2 m cell, and two scans are matched
 * by a planar point-to-line ICP (x, y and the turn θ). The translations of
 * the drive, summed, give the direction of travel in the LiDAR frame; the
 * calibration (LiDAR → radar) carries it into the radar frame, where its
 * angle to the boresight, both on the ground plane, is the radar's yaw
 * against the thrust line. Pure math: no I/O, no allocation (the caller owns
 * the scans, the matcher's context and the fit's scratch), no clock. */
#ifndef RADALIGN_LIDAR_YAW_H
#define RADALIGN_LIDAR_YAW_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/lidar_target.h"

#define RA_LYAW_MAX_PTS 4096   /* a scan's cells after thinning (further cells are left out) */
/* The lengths in whole millimetres, so the grids' sizes can be checked in
 * integer constant expressions (clang refuses floating ones in _Static_assert);
 * the metre values are the same doubles as the literals 0.2, 40.0, 0.5. */
#define RA_LYAW_VOXEL_MM 200      /* the thinning's cell */
#define RA_LYAW_RANGE_MM 40000    /* the half-width of the area a scan keeps (and of the matcher's grid) */
#define RA_LYAW_NN_CELL_MM 500    /* the matcher's neighbour grid */
#define RA_LYAW_VOXEL_M (RA_LYAW_VOXEL_MM / 1000.0)
#define RA_LYAW_RANGE_M (RA_LYAW_RANGE_MM / 1000.0)
#define RA_LYAW_NN_CELL_M (RA_LYAW_NN_CELL_MM / 1000.0)
#define RA_LYAW_NN_SIDE 160    /* 2·RANGE / NN_CELL */
#define RA_LYAW_VOX_SIDE 400   /* 2·RANGE / VOXEL */
#define RA_LYAW_SEGMENTS 4

/* One revolution reduced for matching: points in the ground plane's basis
 * (e1, e2: e1 the LiDAR's x axis projected onto the plane, e2 = n × e1). */
struct ra_lyaw_scan {
	double t;                    /* the revolution's time (epoch s) */
	double n[3], e1[3], e2[3];   /* the ground's up normal and the basis, LiDAR frame */
	size_t n_pts;
	float xy[RA_LYAW_MAX_PTS][2];
	float nrm[RA_LYAW_MAX_PTS][2]; /* the local line's unit normal as a reference (0, 0: not line-like) */
	uint16_t cnt[RA_LYAW_MAX_PTS]; /* returns in the cell */
};

/* The matcher's and the thinning's memory (about 0.8 MB; make it once). */
struct ra_lyaw_ctx {
	uint16_t vox[RA_LYAW_VOX_SIDE * RA_LYAW_VOX_SIDE];   /* cell → point index + 1 */
	uint32_t nn_start[RA_LYAW_NN_SIDE * RA_LYAW_NN_SIDE + 1];
	uint16_t nn_idx[RA_LYAW_MAX_PTS];
	float acc[RA_LYAW_MAX_PTS][2];
	uint32_t cell[RA_LYAW_MAX_PTS];                      /* each point's voxel, to clear it */
};

/* The basis of the ground plane with up normal n (unit). */
void ra_lyaw_basis(const double n[3], double e1[3], double e2[3]);

/* The scan of one revolution's points, with its ground plane n·x + d = 0
 * (n up, unit; d the sensor's height) at time t. The reference's line
 * normals are made too (a scan is matched against the one before it). */
void ra_lyaw_scan_build(struct ra_lyaw_ctx *ctx, const struct ra_lidar_pt *pts, size_t n, const double gn[3],
			double gd, double t, struct ra_lyaw_scan *s);

/* The planar motion of the sensor from scan a to scan b: b's origin in a's
 * plane coordinates (tx, ty) and its turn th (rad, counter-clockwise about
 * the normal), so a point p of b is R(th)·p + t in a's. */
struct ra_lyaw_motion {
	double t0, t1;          /* the two scans' times */
	double tx, ty, th;
	double cov[9];          /* of (tx, ty, th): the residuals' variance · (JᵀJ)⁻¹ */
	double rms_m;           /* the matched residual */
	unsigned used;          /* points matched at the end */
	bool ok;                /* converged with enough matches on both axes */
};

/* Match b against a (a's line normals), from the guess (tx, ty, th) in m
 * (NULL: none); 0, or -ENODATA when too few points match (m->ok false). */
int ra_lyaw_match(struct ra_lyaw_ctx *ctx, const struct ra_lyaw_scan *a, const struct ra_lyaw_scan *b,
		  const double guess[3], struct ra_lyaw_motion *m);

/* The direction of travel over the motions m[0..n) with t0 >= from and
 * t1 <= to that matched: a first direction from their sum, the pairs
 * whose own direction departs more than 4 robust σ (at least 0.5°) from the
 * median left out, then the sum of the rest. Its σ from the scatter of the
 * pairs' lateral steps. */
struct ra_lyaw_fit {
	double beta;            /* the direction in the (e1, e2) basis of the pairs, rad */
	double sigma_beta;      /* from the scatter, rad */
	double speed_mps, distance_m, duration_s;
	double lateral_rms_m;   /* the pairs' steps across the direction */
	double heading_change_deg; /* the summed turns */
	double turn_deg_per_m;  /* RMS over 2-s stretches of the turn rate over the speed */
	unsigned turn_stretches;
	double segment_beta[RA_LYAW_SEGMENTS]; /* each quarter's direction alone (NAN: too few pairs) */
	double segment_shift_deg; /* the largest quarter's departure beyond its 3 σ (0 when none) */
	size_t pairs, used, rejected, failed;
};

/* scratch: n doubles. 0; -ENODATA with fewer than 6 pairs matched. */
int ra_lyaw_fit(const struct ra_lyaw_motion *m, size_t n, double from, double to, double *scratch,
		struct ra_lyaw_fit *out);

/* The radar's yaw against a direction of travel d (a unit vector on the
 * ground plane, radar frame), with n the ground's up normal in the radar
 * frame: the angle from d to the boresight (x) both projected on the
 * ground plane, positive when the boresight is left of d (rad). */
double ra_lyaw_ground_yaw(const double d[3], const double n[3]);

/* A direction of travel given by its azimuth in the radar's own x–y plane
 * (the Doppler's ψ is minus it): the unit direction d on the ground plane
 * (normal n, radar frame) with that azimuth, for ra_lyaw_ground_yaw. A
 * pitched and rolled radar's azimuth plane is not the ground's: the two
 * yaws differ by about roll·tan(pitch). */
void ra_lyaw_ground_dir(double azimuth, const double n[3], double d[3]);

/* The LiDAR path's yaw: the direction beta in the basis of the LiDAR's
 * ground normal n_l through the calibration calib ([p, θz, θy, θx], rad)
 * into the radar frame; sigma_cal the part of σ that the calibration's
 * angles' covariance (cov6, 6 × 6, rows 3–5; may be NULL) gives. rad. */
double ra_lyaw_radar_yaw(double beta, const double n_l[3], const double calib[6], const double *cov6,
			 double *sigma_cal);

#endif
