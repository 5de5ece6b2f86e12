/* Computed torque control of one output of the under-actuated tendon-driven
 * robot (Testard, Chevallereau, Wenger, eqs. 6-9): q = J alpha with
 * J = e_k (alpha_k) or [1 .. 1] (gamma, the sum of the joint angles),
 *   w   = qdd_d + kp e + kd e_dot + ki int e                    (7)
 *   w_c = w + J M^-1 (g + c + f_r)                               (9)
 *   f   = (J B)^+ w_c + lambda N_JB,  B = M^-1 Z                 (8), (2)
 * then [f_min, f_max]. Which output is chosen decides stability (the paper's
 * central result): alpha_1 is non-minimum phase and diverges. The law detects
 * that instead of winding up: tensions pinned by the saturation for
 * pin_limit_ticks in a row, or |e| above e_max_rad, is a fault. */
#ifndef FW_TENDON_H
#define FW_TENDON_H

#include "fw_tension.h"
#include "fw_traj.h"
#include "fw_types.h"
#include "fw_xjoint.h"

#define FW_TENDON_GAMMA (-1)

typedef struct {
    int output;                 /* FW_TENDON_GAMMA, or k (0-based) for alpha_{k+1} */
    double kp, kd, ki;          /* 1/s^2, 1/s, 1/s^3 */
    double f_min_n, f_max_n;
    int pin_limit_ticks;        /* saturation acting this many ticks in a row: fault */
    double e_max_rad;           /* |q_d - q| above this: fault */
    double Ts_s;
    int open_loop;              /* 1: no control, the tensions f_open_n (the paper's open-loop step) */
    double f_open_n[2];
    /* open loop: if set, the tensions follow this series (n = 2, tensions in
     * N in place of q, e.g. a Fourier excitation) at the setpoint's time,
     * clipped to [f_min_n, f_max_n] with f.saturated set; else f_open_n */
    const fw_traj *f_series;
} fw_tendon_params;

typedef struct {
    double integral;            /* int e dt */
    int pinned_ticks;
    double q, qd, w, w_c;
    fw_tension_result f;
} fw_tendon_data;

typedef enum { FW_TENDON_OK = 0, FW_TENDON_PINNED = 1, FW_TENDON_OUTPUT_ERROR = 2, FW_TENDON_SINGULAR = 3 } fw_tendon_verdict;

/* q = J alpha and its rate. */
void fw_tendon_output(int n, int output, const double *alpha, const double *alpha_dot, double *q, double *qd);

/* One evaluation; sp holds the output's setpoint in its first entries. */
fw_tendon_verdict fw_tendon_law(const fw_xjoint_model *m, const fw_tendon_params *p, fw_tendon_data *d,
                                const fw_state *x, const fw_setpoint *sp);

#endif
