#include "fw_smc.h"

#include <math.h>
#include <string.h>

#include "fw_linalg.h"

double fw_smc_sgn(double s)
{
    return (s > 0.0) ? 1.0 : ((s < 0.0) ? -1.0 : 0.0);
}

double fw_smc_sat(double s, double phi)
{
    if (fabs(s) >= phi) return fw_smc_sgn(s);
    return s / phi;
}

double fw_smc_pi_sat(double sigma, double KI, double Ts_s, double *integral)
{
    if (fabs(sigma) >= 1.0) {
        *integral = 0.0;                 /* reset outside, eq. (16) */
        return fw_smc_sgn(sigma);
    }
    *integral += sigma * Ts_s;
    return sigma + KI * (*integral);
}

void fw_smc_reference(const fw_smc_params *p, fw_smc_data *d, const fw_state *x, const fw_setpoint *sp,
                      double *v, double *S, double *rho)
{
    for (int i = 0; i < p->n; ++i) {
        const double e = sp->q_rad[i] - x->q_rad[i];
        const double ed = sp->qd_rad_s[i] - x->qd_rad_s[i];
        S[i] = p->C[i] * e + ed;
        switch (p->kind) {
        case FW_SMC_SGN: rho[i] = fw_smc_sgn(S[i]); break;
        case FW_SMC_SAT: rho[i] = fw_smc_sat(S[i], p->Phi[i]); break;
        default: rho[i] = fw_smc_pi_sat(S[i] / p->Phi[i], p->KI[i], p->Ts_s, &d->integral[i]); break;
        }
        v[i] = p->C[i] * ed + sp->qdd_rad_s2[i] + p->K[i] * rho[i];
    }
}

void fw_smc_control(const fw_smc_params *p, fw_smc_data *d, const double *H, const double *h,
                    const fw_state *x, const fw_setpoint *sp, double *tau, double *S, double *rho)
{
    double v[FW_MAX_JOINTS];
    fw_smc_reference(p, d, x, sp, v, S, rho);
    fw_matvec(p->n, H, v, tau);
    for (int i = 0; i < p->n; ++i) tau[i] += h[i];
}

/* a(q, qd) = -H^-1 h of a model (eq. 2 with the sign fixed). */
static int accel_free(const fw_model *m, const double *q, const double *qd, double *a)
{
    double H[FW_MAX_DOF2], L[FW_MAX_DOF2], h[FW_MAX_JOINTS];
    fw_model_inertia(m, q, H);
    fw_model_bias(m, q, qd, h);
    if (fw_cholesky(m->n, H, L) != 0) return -1;
    fw_cholesky_solve(m->n, L, h, a);
    for (int i = 0; i < m->n; ++i) a[i] = -a[i];
    return 0;
}

int fw_smc_bound_eq13(const fw_model *nominal, const fw_traj *tr, double alpha,
                      double D, const double *tau_unmodelled, int samples, fw_smc_bound *out)
{
    double m_max = 0.0, J_max = 0.0;
    const int n = nominal->n;
    memset(out, 0, sizeof(*out));
    if (samples < 2 || fw_model_payload_max(nominal, &m_max, &J_max) != 0) return -1;
    const double box[4][2] = {{0.0, 0.0}, {m_max, 0.0}, {0.0, J_max}, {m_max, J_max}};
    for (int k = 0; k < samples; ++k) {
        fw_setpoint sp;
        fw_traj_eval(tr, tr->tf_s * (double)k / (double)(samples - 1), &sp);
        double Hn[FW_MAX_DOF2], an[FW_MAX_JOINTS], ueq[FW_MAX_JOINTS];
        fw_model_inertia(nominal, sp.q_rad, Hn);
        if (accel_free(nominal, sp.q_rad, sp.qd_rad_s, an) != 0) return -1;
        for (int i = 0; i < n; ++i) ueq[i] = sp.qdd_rad_s2[i] - an[i];
        const double ueq_norm = fw_norm2_vec(n, ueq);
        if (ueq_norm > out->u_eq_max) out->u_eq_max = ueq_norm;
        double Dk = D;
        if (tau_unmodelled) {
            double L[FW_MAX_DOF2], du[FW_MAX_JOINTS];
            if (fw_cholesky(n, Hn, L) != 0) return -1;
            fw_cholesky_solve(n, L, tau_unmodelled, du);
            Dk += fw_norm2_vec(n, du);
        }
        if (Dk > out->D_max) out->D_max = Dk;
        for (int c = 0; c < 4; ++c) {
            fw_model truth;
            double Ht[FW_MAX_DOF2], at[FW_MAX_JOINTS], da[FW_MAX_JOINTS], beta, lam;
            fw_model_with_payload(nominal, box[c][0], box[c][1], &truth);
            fw_model_inertia(&truth, sp.q_rad, Ht);
            if (accel_free(&truth, sp.q_rad, sp.qd_rad_s, at) != 0) return -1;
            if (fw_norm2_binv_a(n, Ht, Hn, &beta) != 0) return -1;      /* |H^-1 H| */
            if (fw_gen_eig_max(n, Hn, Ht, &lam) != 0) return -1;        /* lambda(H^-1 H^) */
            for (int i = 0; i < n; ++i) da[i] = an[i] - at[i];
            const double dan = fw_norm2_vec(n, da);
            const double K = fabs(beta - 1.0) * ueq_norm + beta * (alpha + Dk + dan);
            if (K > out->K_bound) out->K_bound = K;
            if (beta > out->beta_max) out->beta_max = beta;
            if (dan > out->delta_a_max) out->delta_a_max = dan;
            if (lam > out->lambda_max) out->lambda_max = lam;
        }
    }
    out->samples = samples;
    return 0;
}

double fw_smc_sampled_margin(double K, double Ts_s, double Phi, double lambda_max)
{
    return Ts_s * K * lambda_max / Phi;
}

double fw_smc_sampled_limit(int delay_ticks)
{
    const double pi = 3.14159265358979323846;
    if (delay_ticks < 0) delay_ticks = 0;
    return 2.0 * sin(pi / (2.0 * (2.0 * (double)delay_ticks + 1.0)));
}

double fw_smc_feasible_gain(double K_bound, double Ts_s, double Phi, double lambda_max, int delay_ticks)
{
    const double K = 0.5 * fw_smc_sampled_limit(delay_ticks) * Phi / (Ts_s * lambda_max);
    return K < K_bound ? K : K_bound;
}
