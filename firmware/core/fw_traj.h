/* Joint-space point-to-point trajectories, held at q0 before t = 0 and at qf
 * after tf:
 *  - cubic, the SMC paper's Fig. 4.2: q0 + (qf - q0)(3 s^2 - 2 s^3), s = t / tf,
 *    zero velocity at both ends;
 *  - quintic, the toolbox's jtraj (Corke, Section 4): zero acceleration at both
 *    ends and the given end velocities (zero by default);
 *  - fourier, a periodic excitation for parameter identification (Swevers et
 *    al.'s finite Fourier series), played for `cycles` periods from t = 0 and
 *    held at q(0) at rest outside them:
 *      q_j(t) = q0_j + sum_{l=1..H} a_jl/(l wf) sin(l wf t) - b_jl/(l wf) cos(l wf t)
 *    with q0_rad the offset q0_j (q(0) = q0_j - sum_l b_jl/(l wf)). The
 *    excitation generator makes qd(0) = qdd(0) = 0 (sum_l a_jl = 0,
 *    sum_l l b_jl = 0), so the hold joins the series smoothly;
 *  - sweep, joint-by-joint constant-velocity sweeps for friction
 *    identification: sweep k moves joint j_k from rest at v_k for cruise_k s,
 *    the velocity ramped in and out over ramp_s by a smoothstep
 *    (qd = v (3 x^2 - 2 x^3), x = t / ramp_s: qdd continuous at the cruise),
 *    then dwell_s at rest; the other joints hold. Sweep k moves joint j_k by
 *    v_k (ramp_s + cruise_k). Held at q0 before t = 0 and at the end after. */
#ifndef FW_TRAJ_H
#define FW_TRAJ_H

#include "fw_types.h"

typedef enum { FW_TRAJ_CUBIC = 0, FW_TRAJ_QUINTIC = 1, FW_TRAJ_FOURIER = 2, FW_TRAJ_SWEEP = 3 } fw_traj_shape;

#define FW_TRAJ_MAX_HARMONICS 16

typedef struct {
    int harmonics;                                     /* H, 1..FW_TRAJ_MAX_HARMONICS */
    int cycles;                                        /* periods played, >= 1 */
    double wf_rad_s;                                   /* 2 pi base frequency */
    double a[FW_MAX_JOINTS][FW_TRAJ_MAX_HARMONICS];    /* qd amplitudes, rad/s */
    double b[FW_MAX_JOINTS][FW_TRAJ_MAX_HARMONICS];
} fw_traj_fourier;

#define FW_TRAJ_MAX_SWEEPS 64

typedef struct {
    int count;                                 /* sweeps, 1..FW_TRAJ_MAX_SWEEPS */
    double ramp_s, dwell_s;
    int joint[FW_TRAJ_MAX_SWEEPS];             /* 0-based */
    double vel_rad_s[FW_TRAJ_MAX_SWEEPS];
    double cruise_s[FW_TRAJ_MAX_SWEEPS];
} fw_traj_sweep;

typedef struct {
    fw_traj_shape shape;
    int n;
    double tf_s;
    double q0_rad[FW_MAX_JOINTS];
    double qf_rad[FW_MAX_JOINTS];
    double qd0_rad_s[FW_MAX_JOINTS];   /* quintic only */
    double qdf_rad_s[FW_MAX_JOINTS];   /* quintic only */
    fw_traj_fourier fourier;           /* fourier only; q0_rad is the offset, tf_s = cycles * period */
    fw_traj_sweep sweep;               /* sweep only; q0_rad is the start */
} fw_traj;

void fw_traj_eval(const fw_traj *tr, double t_s, fw_setpoint *sp);

/* Fourier: sets wf_rad_s and tf_s from the base frequency and cycles (0, or -1
 * when they or the harmonics count are out of range). */
int fw_traj_fourier_setup(fw_traj *tr, double base_frequency_hz, int cycles);

/* Sweep: sets tf_s (0, or -1 when a count, joint index or duration is out of range). */
int fw_traj_sweep_setup(fw_traj *tr);

#endif
