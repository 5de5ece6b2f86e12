#include "fw_tendon.h"

#include <math.h>

#include "fw_linalg.h"

void fw_tendon_output(int n, int output, const double *alpha, const double *alpha_dot, double *q, double *qd)
{
    if (output >= 0 && output < n) {
        *q = alpha[output];
        *qd = alpha_dot[output];
        return;
    }
    *q = 0.0;
    *qd = 0.0;
    for (int i = 0; i < n; ++i) {
        *q += alpha[i];
        *qd += alpha_dot[i];
    }
}

fw_tendon_verdict fw_tendon_law(const fw_xjoint_model *m, const fw_tendon_params *p, fw_tendon_data *d,
                                const fw_state *x, const fw_setpoint *sp)
{
    const int n = x->n;
    if (p->open_loop) {
        fw_tendon_output(n, p->output, x->q_rad, x->qd_rad_s, &d->q, &d->qd);
        d->w = d->w_c = 0.0;
        d->f.lambda_n = 0.0;
        d->f.saturated = 0;
        if (p->f_series) {
            fw_setpoint fs;
            fw_traj_eval(p->f_series, sp->t_s, &fs);
            for (int i = 0; i < 2; ++i) {
                const double f = fs.q_rad[i];
                d->f.f_raw_n[i] = f;
                d->f.f_n[i] = f < p->f_min_n ? p->f_min_n : f > p->f_max_n ? p->f_max_n : f;
                if (d->f.f_n[i] != f) d->f.saturated = 1;
            }
            return FW_TENDON_OK;
        }
        for (int i = 0; i < 2; ++i) d->f.f_raw_n[i] = d->f.f_n[i] = p->f_open_n[i];
        return FW_TENDON_OK;
    }
    double M[FW_MAX_DOF2], L[FW_MAX_DOF2], h[FW_MAX_JOINTS], Z[2 * FW_MAX_JOINTS];
    fw_xjoint_dynamics(m, x->q_rad, x->qd_rad_s, M, h, Z);
    if (fw_cholesky(n, M, L) != 0) return FW_TENDON_SINGULAR;
    /* J M^-1 = (M^-1 J^T)^T: one solve against J^T */
    double Jt[FW_MAX_JOINTS], MiJ[FW_MAX_JOINTS];
    for (int i = 0; i < n; ++i) Jt[i] = (p->output == FW_TENDON_GAMMA || p->output == i) ? 1.0 : 0.0;
    fw_cholesky_solve(n, L, Jt, MiJ);
    double JMh = 0.0, JB[2] = {0.0, 0.0};
    for (int i = 0; i < n; ++i) {
        JMh += MiJ[i] * h[i];
        JB[0] += MiJ[i] * Z[2 * i];
        JB[1] += MiJ[i] * Z[2 * i + 1];
    }
    fw_tendon_output(n, p->output, x->q_rad, x->qd_rad_s, &d->q, &d->qd);
    const double e = sp->q_rad[0] - d->q, ed = sp->qd_rad_s[0] - d->qd;
    d->integral += e * p->Ts_s;
    d->w = sp->qdd_rad_s2[0] + p->kp * e + p->kd * ed + p->ki * d->integral;    /* (7) */
    d->w_c = d->w + JMh;                                                         /* (9) */
    if (fw_tension_distribution(JB, d->w_c, p->f_min_n, p->f_max_n, &d->f) != 0) return FW_TENDON_SINGULAR;
    d->pinned_ticks = d->f.saturated ? d->pinned_ticks + 1 : 0;
    if (p->pin_limit_ticks > 0 && d->pinned_ticks >= p->pin_limit_ticks) return FW_TENDON_PINNED;
    if (fabs(e) > p->e_max_rad) return FW_TENDON_OUTPUT_ERROR;
    return FW_TENDON_OK;
}
