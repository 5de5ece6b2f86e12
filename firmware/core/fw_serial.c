#include "fw_serial.h"

#include <math.h>
#include <string.h>

typedef double v3[3];

static void cross(const double *a, const double *b, double *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

/* y = R x and y = R^T x for a row-major 3x3 R. */
static void rot(const double *R, const double *x, double *y)
{
    for (int i = 0; i < 3; ++i) y[i] = R[3 * i] * x[0] + R[3 * i + 1] * x[1] + R[3 * i + 2] * x[2];
}

static void rot_t(const double *R, const double *x, double *y)
{
    for (int i = 0; i < 3; ++i) y[i] = R[i] * x[0] + R[3 + i] * x[1] + R[6 + i] * x[2];
}

void fw_serial_prepare(fw_serial_model *m)
{
    for (int i = 0; i < m->n; ++i) {
        m->ca[i] = cos(m->alpha_rad[i]);
        m->sa[i] = sin(m->alpha_rad[i]);
    }
}

/* Rotation ^{i-1}R_i of joint i and the vector p between the two origins:
 * standard DH, A = Rz(th) Tz(d) Tx(a) Rx(al): R = Rz(th) Rx(al) and p is
 * O_i - O_{i-1} in frame i, [a, d sin al, d cos al];
 * modified DH, A = Rx(al) Tx(a) Rz(th) Tz(d): R = Rx(al) Rz(th) and p is
 * O_i - O_{i-1} in frame i-1, [a, -d sin al, d cos al]. */
static void link_transform(const fw_serial_model *m, int i, double qi, double *R, double *p)
{
    double th = m->offset[i], d = m->d_m[i];
    if (m->prismatic[i]) d += qi;
    else th += qi;
    const double ct = cos(th), st = sin(th), ca = m->ca[i], sa = m->sa[i];
    if (!m->modified) {
        R[0] = ct; R[1] = -st * ca; R[2] = st * sa;
        R[3] = st; R[4] = ct * ca;  R[5] = -ct * sa;
        R[6] = 0;  R[7] = sa;       R[8] = ca;
        p[0] = m->a_m[i]; p[1] = d * sa; p[2] = d * ca;
    } else {
        R[0] = ct;      R[1] = -st;      R[2] = 0;
        R[3] = st * ca; R[4] = ct * ca;  R[5] = -sa;
        R[6] = st * sa; R[7] = ct * sa;  R[8] = ca;
        p[0] = m->a_m[i]; p[1] = -d * sa; p[2] = d * ca;
    }
}

typedef struct {
    double R[FW_MAX_JOINTS][9], P[FW_MAX_JOINTS][3];
} link_frames;

static void link_transforms(const fw_serial_model *m, const double *q, link_frames *lf)
{
    for (int i = 0; i < m->n; ++i) link_transform(m, i, q[i], lf->R[i], lf->P[i]);
}

/* The Newton-Euler recursion on link transforms already computed: the M(q)
 * columns reuse one set of them (the sines and cosines were most of a column). */
static void rne_pass(const fw_serial_model *m, const link_frames *lf, const double *qd, const double *qdd,
                     const double *g, int flags, double *tau)
{
    const int n = m->n;
    const double (*R)[9] = lf->R, (*P)[3] = lf->P;
    double F[FW_MAX_JOINTS][3], N[FW_MAX_JOINTS][3];
    /* Base acceleration -g carries gravity (Luh, Walker and Paul). */
    double w[3] = {0, 0, 0}, wd[3] = {0, 0, 0}, vd[3] = {-g[0], -g[1], -g[2]};
    for (int i = 0; i < n; ++i) {
        double t1[3], t2[3], t3[3], wn[3], wdn[3], vdn[3];
        const double *Ri = R[i], *p = P[i];
        if (!m->modified) {
            /* joint i moves about z_{i-1}; everything below in frame i */
            double z[3] = {0, 0, 0};
            if (!m->prismatic[i]) {
                double a[3] = {w[0], w[1], w[2] + qd[i]};
                rot_t(Ri, a, wn);
                z[2] = qd[i];
                cross(w, z, t1);
                double b[3] = {wd[0] + t1[0], wd[1] + t1[1], wd[2] + qdd[i] + t1[2]};
                rot_t(Ri, b, wdn);
                rot_t(Ri, vd, vdn);
            } else {
                rot_t(Ri, w, wn);
                rot_t(Ri, wd, wdn);
                double b[3] = {vd[0], vd[1], vd[2] + qdd[i]};
                rot_t(Ri, b, vdn);
                z[2] = qd[i];
                rot_t(Ri, z, t1);                 /* R^T z0 qd */
                cross(wn, t1, t2);
                for (int k = 0; k < 3; ++k) vdn[k] += 2.0 * t2[k];
            }
            cross(wdn, p, t1);
            cross(wn, p, t2);
            cross(wn, t2, t3);
            for (int k = 0; k < 3; ++k) vdn[k] += t1[k] + t3[k];
        } else {
            /* joint i moves about z_i; p is in frame i-1 */
            cross(wd, p, t1);
            cross(w, p, t2);
            cross(w, t2, t3);
            double b[3] = {vd[0] + t1[0] + t3[0], vd[1] + t1[1] + t3[1], vd[2] + t1[2] + t3[2]};
            rot_t(Ri, b, vdn);
            rot_t(Ri, w, wn);
            rot_t(Ri, wd, wdn);
            if (!m->prismatic[i]) {
                double z[3] = {0, 0, qd[i]};
                cross(wn, z, t1);
                for (int k = 0; k < 3; ++k) wdn[k] += t1[k];
                wn[2] += qd[i];
                wdn[2] += qdd[i];
            } else {
                double z[3] = {0, 0, qd[i]};
                cross(wn, z, t1);
                for (int k = 0; k < 3; ++k) vdn[k] += 2.0 * t1[k];
                vdn[2] += qdd[i];
            }
        }
        /* Newton and Euler for link i about its centre of mass */
        const double *r = m->com_m[i], *I = m->I_kgm2[i];
        double ac[3], Iw[3], Iwd[3];
        cross(wdn, r, t1);
        cross(wn, r, t2);
        cross(wn, t2, t3);
        for (int k = 0; k < 3; ++k) {
            ac[k] = vdn[k] + t1[k] + t3[k];
            F[i][k] = m->mass_kg[i] * ac[k];
        }
        rot(I, wn, Iw);
        rot(I, wdn, Iwd);
        cross(wn, Iw, t1);
        for (int k = 0; k < 3; ++k) N[i][k] = Iwd[k] + t1[k];
        memcpy(w, wn, sizeof w);
        memcpy(wd, wdn, sizeof wd);
        memcpy(vd, vdn, sizeof vd);
    }
    /* Backward: force f and moment nn on link i from link i-1 */
    double f[3] = {0, 0, 0}, nn[3] = {0, 0, 0};
    for (int i = n - 1; i >= 0; --i) {
        double t1[3], t2[3], fp[3], np[3];
        const double *r = m->com_m[i];
        if (i + 1 < n) {
            rot(R[i + 1], f, fp);
            rot(R[i + 1], nn, np);
        } else {
            memcpy(fp, f, sizeof fp);
            memcpy(np, nn, sizeof np);
        }
        if (!m->modified) {
            /* moments about O_{i-1}: f_{i+1} acts at O_i = O_{i-1} + p_i, F_i at O_i + r_i */
            double pr[3] = {P[i][0] + r[0], P[i][1] + r[1], P[i][2] + r[2]};
            cross(P[i], fp, t1);
            cross(pr, F[i], t2);
            for (int k = 0; k < 3; ++k) {
                nn[k] = np[k] + t1[k] + t2[k] + N[i][k];
                f[k] = fp[k] + F[i][k];
            }
            double z[3];
            const double z0[3] = {0, 0, 1};
            rot_t(R[i], z0, z);                     /* z_{i-1} in frame i */
            tau[i] = m->prismatic[i] ? (f[0] * z[0] + f[1] * z[1] + f[2] * z[2])
                                     : (nn[0] * z[0] + nn[1] * z[1] + nn[2] * z[2]);
        } else {
            /* moments about O_i: f_{i+1} acts at O_{i+1} = O_i + p_{i+1} (frame i) */
            if (i + 1 < n) cross(P[i + 1], fp, t1);
            else t1[0] = t1[1] = t1[2] = 0.0;
            cross(r, F[i], t2);
            for (int k = 0; k < 3; ++k) {
                nn[k] = np[k] + t1[k] + t2[k] + N[i][k];
                f[k] = fp[k] + F[i][k];
            }
            tau[i] = m->prismatic[i] ? f[2] : nn[2];
        }
    }
    for (int i = 0; i < n; ++i) {
        const double G = m->G[i];
        if (flags & FW_RNE_MOTOR_INERTIA) tau[i] += G * G * m->Jm_kgm2[i] * qdd[i];
        if (flags & FW_RNE_VISCOUS) tau[i] += G * G * m->B_nms[i] * qd[i];
        if (flags & FW_RNE_COULOMB) {
            if (qd[i] > 0.0) tau[i] += fabs(G) * m->Tc_pos_nm[i];
            else if (qd[i] < 0.0) tau[i] += fabs(G) * m->Tc_neg_nm[i];
        }
    }
}

void fw_serial_rne(const fw_serial_model *m, const double *q, const double *qd, const double *qdd,
                   const double *gravity, int flags, double *tau)
{
    link_frames lf;
    link_transforms(m, q, &lf);
    rne_pass(m, &lf, qd, qdd, gravity ? gravity : m->gravity_m_s2, flags, tau);
}

void fw_serial_inertia(const fw_serial_model *m, const double *q, int flags, double *M)
{
    const int n = m->n;
    const double zero3[3] = {0, 0, 0};
    double zero[FW_MAX_JOINTS] = {0}, e[FW_MAX_JOINTS] = {0}, col[FW_MAX_JOINTS];
    link_frames lf;
    link_transforms(m, q, &lf);
    for (int j = 0; j < n; ++j) {
        e[j] = 1.0;
        rne_pass(m, &lf, zero, e, zero3, flags & FW_RNE_MOTOR_INERTIA, col);
        e[j] = 0.0;
        for (int i = 0; i < n; ++i) M[i * n + j] = col[i];
    }
    for (int i = 0; i < n; ++i)              /* symmetric by construction; remove rounding */
        for (int j = i + 1; j < n; ++j) {
            const double s = 0.5 * (M[i * n + j] + M[j * n + i]);
            M[i * n + j] = s;
            M[j * n + i] = s;
        }
}

void fw_serial_add_payload(const fw_serial_model *m, double mass_kg, fw_serial_model *out)
{
    *out = *m;
    const int k = m->n - 1;
    const double m0 = m->mass_kg[k], mt = m0 + mass_kg;
    if (!(mass_kg > 0.0) || !(mt > 0.0)) return;
    const double *r0 = m->com_m[k], *rp = m->payload_com_m;
    double c[3];
    for (int i = 0; i < 3; ++i) c[i] = (m0 * r0[i] + mass_kg * rp[i]) / mt;
    /* parallel axis theorem for both bodies about the new COM */
    double d0[3], dp[3];
    for (int i = 0; i < 3; ++i) { d0[i] = r0[i] - c[i]; dp[i] = rp[i] - c[i]; }
    const double dd0 = d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2];
    const double ddp = dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const double dij = (i == j) ? 1.0 : 0.0;
            out->I_kgm2[k][3 * i + j] = m->I_kgm2[k][3 * i + j] + m0 * (dd0 * dij - d0[i] * d0[j]) +
                                        mass_kg * (ddp * dij - dp[i] * dp[j]);
        }
    out->mass_kg[k] = mt;
    memcpy(out->com_m[k], c, sizeof c);
}

void fw_serial_fkine_pos(const fw_serial_model *m, const double *q, double p[3])
{
    /* T = prod A_i; track rotation Rt and position pt of frame i in the base */
    double Rt[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, pt[3] = {0, 0, 0};
    for (int i = 0; i < m->n; ++i) {
        double R[9], pl[3], Rn[9], dp[3];
        link_transform(m, i, q[i], R, pl);
        if (!m->modified) {
            rot(R, pl, dp);                       /* p is in frame i: to frame i-1 */
            double w[3];
            rot(Rt, dp, w);
            for (int k = 0; k < 3; ++k) pt[k] += w[k];
        } else {
            double w[3];
            rot(Rt, pl, w);                       /* p is in frame i-1 already */
            for (int k = 0; k < 3; ++k) pt[k] += w[k];
        }
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                Rn[3 * r + c] = Rt[3 * r] * R[c] + Rt[3 * r + 1] * R[3 + c] + Rt[3 * r + 2] * R[6 + c];
        memcpy(Rt, Rn, sizeof Rt);
    }
    memcpy(p, pt, sizeof pt);
}
