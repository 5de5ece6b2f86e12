#include "fw_linalg.h"

#include <math.h>
#include <string.h>

#define JACOBI_MAX_SWEEPS 50

void fw_matvec(int n, const double *A, const double *x, double *y)
{
    for (int i = 0; i < n; ++i) {
        double s = 0.0;
        for (int j = 0; j < n; ++j) s += A[i * n + j] * x[j];
        y[i] = s;
    }
}

int fw_cholesky(int n, const double *A, double *L)
{
    memset(L, 0, sizeof(double) * (size_t)(n * n));
    for (int j = 0; j < n; ++j) {
        double d = A[j * n + j];
        for (int k = 0; k < j; ++k) d -= L[j * n + k] * L[j * n + k];
        if (!(d > 0.0) || !isfinite(d)) return -1;   /* also rejects NaN */
        double ljj = sqrt(d);
        L[j * n + j] = ljj;
        for (int i = j + 1; i < n; ++i) {
            double s = A[i * n + j];
            for (int k = 0; k < j; ++k) s -= L[i * n + k] * L[j * n + k];
            L[i * n + j] = s / ljj;
        }
    }
    return 0;
}

void fw_cholesky_solve(int n, const double *L, const double *b, double *x)
{
    double y[FW_MAX_JOINTS];
    for (int i = 0; i < n; ++i) {            /* L y = b */
        double s = b[i];
        for (int k = 0; k < i; ++k) s -= L[i * n + k] * y[k];
        y[i] = s / L[i * n + i];
    }
    for (int i = n - 1; i >= 0; --i) {       /* L^T x = y */
        double s = y[i];
        for (int k = i + 1; k < n; ++k) s -= L[k * n + i] * x[k];
        x[i] = s / L[i * n + i];
    }
}

int fw_sym_eigenvalues(int n, const double *A, double *eig)
{
    double a[FW_MAX_DOF2];
    memcpy(a, A, sizeof(double) * (size_t)(n * n));
    for (int sweep = 0; sweep < JACOBI_MAX_SWEEPS; ++sweep) {
        double off = 0.0, scale = 0.0;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) {
                if (i != j) off += a[i * n + j] * a[i * n + j];
                scale += a[i * n + j] * a[i * n + j];
            }
        if (off <= 1e-30 * scale || off == 0.0) {
            for (int i = 0; i < n; ++i) eig[i] = a[i * n + i];
            return 0;
        }
        for (int p = 0; p < n - 1; ++p)
            for (int q = p + 1; q < n; ++q) {
                double apq = a[p * n + q];
                if (apq == 0.0) continue;
                /* Rotation that zeroes a[p][q] (Golub & Van Loan, Alg. 8.4.1). */
                double theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                double t = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
                for (int k = 0; k < n; ++k) {
                    double akp = a[k * n + p], akq = a[k * n + q];
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for (int k = 0; k < n; ++k) {
                    double apk = a[p * n + k], aqk = a[q * n + k];
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
            }
    }
    return -1;
}

static double max_of(int n, const double *v)
{
    double m = v[0];
    for (int i = 1; i < n; ++i) if (v[i] > m) m = v[i];
    return m;
}

int fw_gen_eig_max(int n, const double *A, const double *B, double *lambda_max)
{
    /* B = L L^T, so B^-1 A is similar to L^-1 A L^-T, which is symmetric. */
    double L[FW_MAX_DOF2], X[FW_MAX_DOF2], S[FW_MAX_DOF2], eig[FW_MAX_JOINTS];
    if (fw_cholesky(n, B, L) != 0) return -1;
    for (int j = 0; j < n; ++j)              /* X = L^-1 A (column by column) */
        for (int i = 0; i < n; ++i) {
            double s = A[i * n + j];
            for (int k = 0; k < i; ++k) s -= L[i * n + k] * X[k * n + j];
            X[i * n + j] = s / L[i * n + i];
        }
    for (int i = 0; i < n; ++i)              /* S = X L^-T = (L^-1 X^T)^T */
        for (int j = 0; j < n; ++j) {
            double s = X[i * n + j];
            for (int k = 0; k < j; ++k) s -= L[j * n + k] * S[i * n + k];
            S[i * n + j] = s / L[j * n + j];
        }
    for (int i = 0; i < n; ++i)              /* symmetrize rounding */
        for (int j = i + 1; j < n; ++j) {
            double m = 0.5 * (S[i * n + j] + S[j * n + i]);
            S[i * n + j] = m;
            S[j * n + i] = m;
        }
    if (fw_sym_eigenvalues(n, S, eig) != 0) return -1;
    *lambda_max = max_of(n, eig);
    return 0;
}

int fw_norm2_binv_a(int n, const double *A, const double *B, double *norm)
{
    double L[FW_MAX_DOF2], M[FW_MAX_DOF2], MtM[FW_MAX_DOF2], eig[FW_MAX_JOINTS];
    double col[FW_MAX_JOINTS];
    if (fw_cholesky(n, B, L) != 0) return -1;
    for (int j = 0; j < n; ++j) {            /* M = B^-1 A */
        for (int i = 0; i < n; ++i) col[i] = A[i * n + j];
        fw_cholesky_solve(n, L, col, col);
        for (int i = 0; i < n; ++i) M[i * n + j] = col[i];
    }
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            double s = 0.0;
            for (int k = 0; k < n; ++k) s += M[k * n + i] * M[k * n + j];
            MtM[i * n + j] = s;
        }
    if (fw_sym_eigenvalues(n, MtM, eig) != 0) return -1;
    double m = max_of(n, eig);
    *norm = sqrt(m > 0.0 ? m : 0.0);
    return 0;
}

double fw_norm2_vec(int n, const double *x)
{
    double s = 0.0;
    for (int i = 0; i < n; ++i) s += x[i] * x[i];
    return sqrt(s);
}

int fw_all_finite(int n, const double *x)
{
    for (int i = 0; i < n; ++i) if (!isfinite(x[i])) return 0;
    return 1;
}
