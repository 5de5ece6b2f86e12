/* Small dense linear algebra for n <= FW_MAX_JOINTS, row-major, caller-owned
 * storage, fixed loop bounds, no recursion. */
#ifndef FW_LINALG_H
#define FW_LINALG_H

#include "fw_types.h"

/* y = A x for an n x n matrix. */
void fw_matvec(int n, const double *A, const double *x, double *y);
/* Cholesky factor L (lower) of a symmetric positive definite A; returns 0, or
 * -1 when A is not positive definite (or not finite). */
int fw_cholesky(int n, const double *A, double *L);
/* Solves L L^T x = b given the factor L. x may alias b. */
void fw_cholesky_solve(int n, const double *L, const double *b, double *x);
/* Eigenvalues of a symmetric matrix by cyclic Jacobi (bounded sweeps),
 * unsorted. Returns 0 on convergence, -1 otherwise. */
int fw_sym_eigenvalues(int n, const double *A, double *eig);
/* Largest eigenvalue of the pencil (A, B): A v = lambda B v, B SPD, A
 * symmetric; equals lambda_max(B^-1 A). Returns 0 or -1. */
int fw_gen_eig_max(int n, const double *A, const double *B, double *lambda_max);
/* Spectral norm of B^-1 A for SPD B and any A. Returns 0 or -1. */
int fw_norm2_binv_a(int n, const double *A, const double *B, double *norm);
double fw_norm2_vec(int n, const double *x);
int fw_all_finite(int n, const double *x);

#endif
