/* SPDX-License-Identifier: Apache-2.0 */
// The reference for the solver benchmark: the same two-step problem solved
// with Ceres Solver (autodiff cost functions, dense LM), as a user of Ceres
// would write it. Benchmark-only; behind a C API that catches everything.
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <cstring>

extern "C" {
#include "radalign/corr.h"
int bench_ceres_two_step(const struct ra_corr *c, size_t n, const double *init, double c0, double c2,
			 double *calib, double *curve);
}

namespace {

// x_r = Rz(tz)·Ry(ty)·Rx(tx)·x_s + p
template <typename T>
void transform(const T *p, const T &tz, const T &ty, const T &tx, const double *xs, T *xr)
{
	T cz = cos(tz), sz = sin(tz), cy = cos(ty), sy = sin(ty), cx = cos(tx), sx = sin(tx);
	T x = T(xs[0]), y = T(xs[1]), z = T(xs[2]);
	// Rx
	T y1 = cx * y - sx * z, z1 = sx * y + cx * z;
	// Ry
	T x2 = cy * x + sy * z1, z2 = -sy * x + cy * z1;
	// Rz
	xr[0] = cz * x2 - sz * y1 + p[0];
	xr[1] = sz * x2 + cz * y1 + p[1];
	xr[2] = z2 + p[2];
}

struct PointCircle {
	const ra_corr *c;
	template <typename T> bool operator()(const T *q, T *r) const
	{
		T xr[3];
		transform(q, q[3], q[4], q[5], c->x, xr);
		T rho = sqrt(xr[0] * xr[0] + xr[1] * xr[1]);
		T s = sqrt(rho * rho + xr[2] * xr[2]) / rho;
		r[0] = T(c->range_m * std::cos(c->azimuth_rad)) - s * xr[0];
		r[1] = T(c->range_m * std::sin(c->azimuth_rad)) - s * xr[1];
		return true;
	}
};

struct Rcs {
	const ra_corr *c;
	const double *fixed; // p_x, p_y, θz from step 1
	template <typename T> bool operator()(const T *q, T *r) const
	{
		// q = [p_z, θy, θx, c0, c2]
		T p[3] = {T(fixed[0]), T(fixed[1]), q[0]};
		T xr[3];
		transform(p, T(fixed[2]), q[1], q[2], c->x, xr);
		T psi = atan2(xr[2], sqrt(xr[0] * xr[0] + xr[1] * xr[1])) * T(180.0 / M_PI);
		r[0] = T(c->rcs_dbsm) - (q[4] * psi * psi + q[3]);
		return true;
	}
};

void tight(ceres::Solver::Options &o)
{
	o.linear_solver_type = ceres::DENSE_QR;
	o.minimizer_progress_to_stdout = false;
	o.logging_type = ceres::SILENT;
	o.max_num_iterations = 200;
	o.function_tolerance = 1e-15;
	o.gradient_tolerance = 1e-15;
	o.parameter_tolerance = 1e-14;
	o.num_threads = 1;
}

} // namespace

int bench_ceres_two_step(const struct ra_corr *c, size_t n, const double *init, double c0, double c2,
			 double *calib, double *curve)
{
	try {
		double q[6];
		std::memcpy(q, init, sizeof q);
		ceres::Problem p1;
		for (size_t i = 0; i < n; i++)
			p1.AddResidualBlock(new ceres::AutoDiffCostFunction<PointCircle, 2, 6>(new PointCircle{&c[i]}),
					    nullptr, q);
		ceres::Solver::Options o;
		tight(o);
		ceres::Solver::Summary s1;
		ceres::Solve(o, &p1, &s1);
		if (!s1.IsSolutionUsable())
			return -1;

		double fixed[3] = {q[0], q[1], q[3]};
		double q2[5] = {q[2], q[4], q[5], c0, c2};
		ceres::Problem p2;
		for (size_t i = 0; i < n; i++)
			p2.AddResidualBlock(new ceres::AutoDiffCostFunction<Rcs, 1, 5>(new Rcs{&c[i], fixed}), nullptr, q2);
		ceres::Solver::Summary s2;
		ceres::Solve(o, &p2, &s2);
		if (!s2.IsSolutionUsable())
			return -1;
		calib[0] = q[0];
		calib[1] = q[1];
		calib[2] = q2[0];
		calib[3] = q[3];
		calib[4] = q2[1];
		calib[5] = q2[2];
		calib[6] = 0.0;
		curve[0] = q2[3];
		curve[1] = q2[4];
		return 0;
	} catch (...) {
		return -1;
	}
}
