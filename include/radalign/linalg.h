/* SPDX-License-Identifier: Apache-2.0 */
/* Small dense linear algebra for the estimator: row-major n×n matrices with
 * n ≤ RA_LA_MAX. Everything works in caller memory; nothing allocates. */
#ifndef RADALIGN_LINALG_H
#define RADALIGN_LINALG_H

#include <stddef.h>

#define RA_LA_MAX 9

/* In-place Cholesky A = L·Lᵀ (lower triangle of a holds L afterwards).
 * Returns 0, or -EDOM when A is not numerically positive definite. */
int ra_la_cholesky(double *a, unsigned n);

/* Solve L·Lᵀ·x = b with L from ra_la_cholesky; b is overwritten with x. */
void ra_la_cholesky_solve(const double *l, unsigned n, double *b);

/* Inverse of a symmetric positive definite matrix; -EDOM when singular. */
int ra_la_spd_inverse(const double *a, unsigned n, double *inv);

/* Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations.
 * Eigenvalues come out in descending order; vecs (optional) holds the
 * matching unit eigenvectors as columns. Returns 0 or -EDOM (no convergence). */
int ra_la_sym_eigen(const double *a, unsigned n, double *vals, double *vecs);

/* c = a·b for n×n matrices. */
void ra_la_matmul(const double *a, const double *b, unsigned n, double *c);

/* c = aᵀ·b·a (a: n×n, b: n×n symmetric). */
void ra_la_congruence(const double *a, const double *b, unsigned n, double *c);

#endif
