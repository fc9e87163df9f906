/* SPDX-License-Identifier: Apache-2.0 */
/* First-order propagation: the angles depend on the rotation part of the
 * calibration and on the normal; translations do not enter. */
#include "radalign/misalign.h"
#include "radalign/corr.h"
#include "radalign/rotation.h"

#include <errno.h>
#include <math.h>
#include <string.h>

int ra_misalign_compute(const double *n_sensor, const double *n_cov, const double *calib,
			const double *calib_cov, struct ra_misalign *out)
{
	struct ra_rot rot;
	double len, u[3], nr[3];

	if (!n_sensor || !calib || !out)
		return -EINVAL;
	memset(out, 0, sizeof *out);
	len = sqrt(n_sensor[0] * n_sensor[0] + n_sensor[1] * n_sensor[1] + n_sensor[2] * n_sensor[2]);
	if (!(len > 0) || !isfinite(len))
		return -EINVAL;
	for (int k = 0; k < 3; k++)
		u[k] = n_sensor[k] / len;
	ra_rot_build(calib[RA_TZ], calib[RA_TY], calib[RA_TX], &rot);
	ra_mat3_apply(rot.r, u, nr);
	double yz = nr[1] * nr[1] + nr[2] * nr[2];
	if (!(yz > 1e-12) || fabs(nr[0]) >= 1.0)
		return -EINVAL;
	memcpy(out->n_radar, nr, sizeof nr);
	out->pitch_rad = -asin(nr[0]);
	out->roll_rad = atan2(nr[1], nr[2]);

	/* d(pitch, roll)/d n_r */
	double gp[3] = {-1.0 / sqrt(1.0 - nr[0] * nr[0]), 0.0, 0.0};
	double gr[3] = {0.0, nr[2] / yz, -nr[1] / yz};
	double cov[4] = {0};

	if (calib_cov) {
		/* d n_r / d θ_j = dR_j·u, for θz, θy, θx at calibration indices 3..5 */
		double Jp[6] = {0}, Jr[6] = {0};
		for (int j = 0; j < 3; j++) {
			double d[3];
			ra_mat3_apply(rot.d[j], u, d);
			Jp[RA_TZ + j] = gp[0] * d[0] + gp[1] * d[1] + gp[2] * d[2];
			Jr[RA_TZ + j] = gr[0] * d[0] + gr[1] * d[1] + gr[2] * d[2];
		}
		for (int a = 0; a < 6; a++)
			for (int b = 0; b < 6; b++) {
				double c = calib_cov[a * 6 + b];
				cov[0] += Jp[a] * c * Jp[b];
				cov[1] += Jp[a] * c * Jr[b];
				cov[3] += Jr[a] * c * Jr[b];
			}
	}
	if (n_cov) {
		/* through normalisation u = n/|n| (projector (I − u·uᵀ)/|n|) and R */
		double Gp[3], Gr[3];
		for (int b = 0; b < 3; b++) {
			double col[3];
			for (int a = 0; a < 3; a++)
				col[a] = ((a == b) - u[a] * u[b]) / len;
			double rc[3];
			ra_mat3_apply(rot.r, col, rc);
			Gp[b] = gp[0] * rc[0] + gp[1] * rc[1] + gp[2] * rc[2];
			Gr[b] = gr[0] * rc[0] + gr[1] * rc[1] + gr[2] * rc[2];
		}
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++) {
				double c = n_cov[a * 3 + b];
				cov[0] += Gp[a] * c * Gp[b];
				cov[1] += Gp[a] * c * Gr[b];
				cov[3] += Gr[a] * c * Gr[b];
			}
	}
	cov[2] = cov[1];
	memcpy(out->cov, cov, sizeof cov);
	out->pitch_sigma = sqrt(cov[0]);
	out->roll_sigma = sqrt(cov[3]);
	return 0;
}
