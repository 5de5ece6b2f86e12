/* Sliding-mode control of the SMC paper (Nguyen, Ha, Nguyen), n joints:
 *   S = C e + e_dot                                    (5), e = q_d - q
 *   u = H^ [u_eq + K rho(S)],  u_eq = C e_dot + qdd_d - a^      (7), (8)
 * with a^ = -H^-1 h^ (the paper writes a = H^-1 h in eq. 3, but u = H qdd + h
 * gives qdd = -H^-1 h + H^-1 u), hence u = H^ (C e_dot + qdd_d + K rho) + h^.
 * rho is one of the three switching functions: sgn (9a), the boundary-layer
 * saturation (15) or the saturated PI function (16). */
#ifndef FW_SMC_H
#define FW_SMC_H

#include "fw_model.h"
#include "fw_traj.h"
#include "fw_types.h"

typedef enum { FW_SMC_SGN = 0, FW_SMC_SAT = 1, FW_SMC_PI_SAT = 2 } fw_smc_switch;

typedef struct {
    int n;
    fw_smc_switch kind;
    double Ts_s;                    /* sample period of the integral */
    double C[FW_MAX_JOINTS];        /* sliding surface slopes, eq. (5) */
    double Phi[FW_MAX_JOINTS];      /* boundary layer thickness, eq. (14) */
    double KI[FW_MAX_JOINTS];       /* integral gain, eq. (16) */
    double K[FW_MAX_JOINTS];        /* switching gain, eq. (9b) */
} fw_smc_params;

typedef struct {
    double integral[FW_MAX_JOINTS]; /* int sigma dt since entry into the layer */
} fw_smc_data;

double fw_smc_sgn(double s);
/* sat(S / Phi), eq. (15). */
double fw_smc_sat(double s, double phi);
/* rho(sigma) of eq. (16), sigma = S / Phi. Inside the layer (|sigma| < 1) the
 * integral accumulates sigma Ts and rho = sigma + KI * integral; at |sigma| >= 1
 * the integral resets to zero, so it restarts from zero on the next entry. */
double fw_smc_pi_sat(double sigma, double KI, double Ts_s, double *integral);

/* The law as a reference acceleration: v = C e_dot + qdd_d + K rho(S), so that
 * u = H^ v + h^ (one inverse-dynamics pass of the nominal model). S and rho
 * receive the sliding variable and the switching value. */
void fw_smc_reference(const fw_smc_params *p, fw_smc_data *d, const fw_state *x, const fw_setpoint *sp,
                      double *v, double *S, double *rho);

/* One evaluation of the law with H^(q) and h^(q, qd) given. */
void fw_smc_control(const fw_smc_params *p, fw_smc_data *d, const double *H, const double *h,
                    const fw_state *x, const fw_setpoint *sp, double *tau, double *S, double *rho);

/* The gain bound of eq. (13) and the sampled-data check. */
typedef struct {
    double K_bound;          /* max over the samples of |beta-1| |u_eq| + beta (alpha + D + da) */
    double beta_max;         /* max |H^-1 H| over samples and payload box, eq. (4) */
    double delta_a_max;      /* max |a^ - a| (rad/s^2) */
    double u_eq_max;         /* max |u_eq| on the trajectory (e = 0) */
    double lambda_max;       /* max eigenvalue of H^-1 H^ (true H over the box) */
    double D_max;            /* the disturbance bound used: D + max |H^-1 tau_unmodelled| */
    int samples;
} fw_smc_bound;

/* Evaluates (13) along the planned trajectory, assuming it is tracked (q = q_d,
 * qd = qd_d, so e_dot = 0 in u_eq), at `samples` instants in [0, tf], over the
 * four corners of the payload box [0, m_max] x [0, J_max]. Norms are 2-norms.
 * K is then a constant: the worst case of the state-dependent bound.
 * tau_unmodelled (NULL: none) bounds, per joint, torques the nominal model
 * leaves out (e.g. Coulomb friction); they enter the disturbance bound as
 * |H^-1 tau_unmodelled| at each sample, on top of D. */
int fw_smc_bound_eq13(const fw_model *nominal, const fw_traj *tr, double alpha,
                      double D, const double *tau_unmodelled, int samples, fw_smc_bound *out);

/* Inside the boundary layer the sampled loop is, per eigen-direction of
 * H^-1 H^ (eigenvalue lambda), S_{k+1} = S_k - g S_{k-d} + ..., with
 * g = Ts K lambda / Phi and d ticks of delay between sampling the state and
 * applying its torque (0 in lockstep; 1 when firmware and plant tick on their
 * own clocks). It is stable iff g < 2 sin(pi / (2 (2d + 1))): 2 for d = 0,
 * 1 for d = 1, 0.618 for d = 2. */
double fw_smc_sampled_limit(int delay_ticks);
/* g for the worst direction: Ts K lambda_max / Phi (stable iff < the limit). */
double fw_smc_sampled_margin(double K, double Ts_s, double Phi, double lambda_max);
/* The 1 kHz-feasible gain: half the stability limit, which for d = 0 puts the
 * worst-case layer pole at 0 (K = Phi / (Ts lambda_max)); never above the
 * bound of (13). */
double fw_smc_feasible_gain(double K_bound, double Ts_s, double Phi, double lambda_max, int delay_ticks);

#endif
