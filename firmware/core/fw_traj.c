#include "fw_traj.h"

#include <math.h>

static void cubic(const fw_traj *tr, double t_s, fw_setpoint *sp)
{
    double s = 0.0, sd = 0.0, sdd = 0.0;
    const double tf = tr->tf_s;
    if (t_s >= tf) {
        s = 1.0;
    } else if (t_s >= 0.0) {         /* from t = 0 on: qdd_d(0) = 6 dq / tf^2, the right limit */
        const double x = t_s / tf;
        s = x * x * (3.0 - 2.0 * x);
        sd = 6.0 * x * (1.0 - x) / tf;
        sdd = (6.0 - 12.0 * x) / (tf * tf);
    }
    for (int i = 0; i < tr->n; ++i) {
        const double dq = tr->qf_rad[i] - tr->q0_rad[i];
        sp->q_rad[i] = tr->q0_rad[i] + dq * s;
        sp->qd_rad_s[i] = dq * sd;
        sp->qdd_rad_s2[i] = dq * sdd;
    }
}

/* jtraj's polynomial in normalised time x = t / T:
 * q = A x^5 + B x^4 + C x^3 + E x + F, with end velocities scaled by T. */
static void quintic(const fw_traj *tr, double t_s, fw_setpoint *sp)
{
    const double T = tr->tf_s;
    for (int i = 0; i < tr->n; ++i) {
        if (t_s <= 0.0 || t_s >= T) {
            const int end = t_s >= T;
            sp->q_rad[i] = end ? tr->qf_rad[i] : tr->q0_rad[i];
            sp->qd_rad_s[i] = 0.0;                  /* held: at rest outside [0, T] */
            sp->qdd_rad_s2[i] = 0.0;
            continue;
        }
        const double dq = tr->qf_rad[i] - tr->q0_rad[i];
        const double v0 = tr->qd0_rad_s[i] * T, v1 = tr->qdf_rad_s[i] * T;
        const double A = 6.0 * dq - 3.0 * (v1 + v0);
        const double B = -15.0 * dq + 8.0 * v0 + 7.0 * v1;
        const double C = 10.0 * dq - 6.0 * v0 - 4.0 * v1;
        const double x = t_s / T, x2 = x * x, x3 = x2 * x;
        sp->q_rad[i] = ((A * x + B) * x + C) * x3 + v0 * x + tr->q0_rad[i];
        sp->qd_rad_s[i] = ((5.0 * A * x + 4.0 * B) * x + 3.0 * C) * x2 / T + v0 / T;
        sp->qdd_rad_s2[i] = ((20.0 * A * x + 12.0 * B) * x + 6.0 * C) * x / (T * T);
    }
}

int fw_traj_fourier_setup(fw_traj *tr, double base_frequency_hz, int cycles)
{
    const int H = tr->fourier.harmonics;
    if (!(base_frequency_hz > 0.0) || !isfinite(base_frequency_hz) || cycles < 1 || H < 1 ||
        H > FW_TRAJ_MAX_HARMONICS)
        return -1;
    tr->fourier.cycles = cycles;
    tr->fourier.wf_rad_s = 2.0 * 3.14159265358979323846 * base_frequency_hz;
    tr->tf_s = (double)cycles / base_frequency_hz;
    return 0;
}

/* sin(l x), cos(l x) for l = 1..H by the angle-addition recurrence: two libm
 * calls per tick instead of 2 H, error growing like l eps (l <= 16). The
 * phase is taken modulo the period first, so long runs keep full accuracy. */
static void fourier(const fw_traj *tr, double t_s, fw_setpoint *sp)
{
    const fw_traj_fourier *f = &tr->fourier;
    const int H = f->harmonics < FW_TRAJ_MAX_HARMONICS ? f->harmonics : FW_TRAJ_MAX_HARMONICS;
    const double wf = f->wf_rad_s, period = 2.0 * 3.14159265358979323846 / wf;
    const int hold = !(t_s > 0.0 && t_s < tr->tf_s);   /* also a NaN time: at rest at q(0) */
    const double x = hold ? 0.0 : wf * fmod(t_s, period);
    double s[FW_TRAJ_MAX_HARMONICS], c[FW_TRAJ_MAX_HARMONICS];
    const double s1 = sin(x), c1 = cos(x);
    s[0] = s1;
    c[0] = c1;
    for (int l = 1; l < H; ++l) {
        s[l] = s[l - 1] * c1 + c[l - 1] * s1;
        c[l] = c[l - 1] * c1 - s[l - 1] * s1;
    }
    for (int j = 0; j < tr->n; ++j) {
        double q = tr->q0_rad[j], qd = 0.0, qdd = 0.0;
        for (int l = 0; l < H; ++l) {
            const double lw = (double)(l + 1) * wf, a = f->a[j][l], b = f->b[j][l];
            q += (a * s[l] - b * c[l]) / lw;
            qd += a * c[l] + b * s[l];
            qdd += lw * (b * c[l] - a * s[l]);
        }
        sp->q_rad[j] = q;
        sp->qd_rad_s[j] = hold ? 0.0 : qd;
        sp->qdd_rad_s2[j] = hold ? 0.0 : qdd;
    }
}

static double sweep_duration(const fw_traj_sweep *w, int k)
{
    return 2.0 * w->ramp_s + w->cruise_s[k] + w->dwell_s;
}

int fw_traj_sweep_setup(fw_traj *tr)
{
    fw_traj_sweep *w = &tr->sweep;
    if (w->count < 1 || w->count > FW_TRAJ_MAX_SWEEPS || !(w->ramp_s > 0.0) || !(w->dwell_s >= 0.0) ||
        !isfinite(w->ramp_s) || !isfinite(w->dwell_s))
        return -1;
    double T = 0.0;
    for (int k = 0; k < w->count; ++k) {
        if (w->joint[k] < 0 || w->joint[k] >= tr->n || !(w->cruise_s[k] >= 0.0) || !isfinite(w->cruise_s[k]) ||
            !isfinite(w->vel_rad_s[k]))
            return -1;
        T += sweep_duration(w, k);
    }
    tr->tf_s = T;
    return 0;
}

/* Position offset, velocity and acceleration of one sweep tau s after its start. */
static void sweep_profile(const fw_traj_sweep *w, int k, double tau, double *dq, double *qd, double *qdd)
{
    const double v = w->vel_rad_s[k], Tr = w->ramp_s, Tc = w->cruise_s[k];
    *qd = 0.0;
    *qdd = 0.0;
    if (tau <= 0.0) {
        *dq = 0.0;
    } else if (tau < Tr) {
        const double x = tau / Tr;
        *dq = v * Tr * x * x * x * (1.0 - 0.5 * x);
        *qd = v * x * x * (3.0 - 2.0 * x);
        *qdd = v * 6.0 * x * (1.0 - x) / Tr;
    } else if (tau < Tr + Tc) {
        *dq = v * (0.5 * Tr + (tau - Tr));
        *qd = v;
    } else if (tau < 2.0 * Tr + Tc) {
        const double x = (tau - Tr - Tc) / Tr;
        *dq = v * (0.5 * Tr + Tc + Tr * x * (1.0 - x * x + 0.5 * x * x * x));
        *qd = v * (1.0 - x * x * (3.0 - 2.0 * x));
        *qdd = -v * 6.0 * x * (1.0 - x) / Tr;
    } else {
        *dq = v * (Tr + Tc);
    }
}

static void sweep(const fw_traj *tr, double t_s, fw_setpoint *sp)
{
    const fw_traj_sweep *w = &tr->sweep;
    const int count = w->count < FW_TRAJ_MAX_SWEEPS ? w->count : FW_TRAJ_MAX_SWEEPS;
    for (int j = 0; j < tr->n; ++j) {
        sp->q_rad[j] = tr->q0_rad[j];
        sp->qd_rad_s[j] = 0.0;
        sp->qdd_rad_s2[j] = 0.0;
    }
    if (!(t_s > 0.0)) return;                            /* also a NaN time: at rest at q0 */
    double t0 = 0.0;
    for (int k = 0; k < count; ++k) {
        double dq = 0.0, qd = 0.0, qdd = 0.0;
        const int j = w->joint[k];
        if (j < 0 || j >= tr->n) continue;
        sweep_profile(w, k, t_s - t0, &dq, &qd, &qdd);
        sp->q_rad[j] += dq;
        if (t_s > t0 && t_s < t0 + sweep_duration(w, k)) {
            sp->qd_rad_s[j] = qd;
            sp->qdd_rad_s2[j] = qdd;
        }
        t0 += sweep_duration(w, k);
    }
}

void fw_traj_eval(const fw_traj *tr, double t_s, fw_setpoint *sp)
{
    sp->t_s = t_s;
    if (tr->shape == FW_TRAJ_QUINTIC) quintic(tr, t_s, sp);
    else if (tr->shape == FW_TRAJ_FOURIER) fourier(tr, t_s, sp);
    else if (tr->shape == FW_TRAJ_SWEEP) sweep(tr, t_s, sp);
    else cubic(tr, t_s, sp);
}
