#include "excitation_load.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "param_file.h"

static fw_pf g_exc_pf;

/* Samples per period for the limit check: 64 per period of the highest
 * harmonic; the position peak is then missed by at most ~0.1% of its amplitude. */
#define SAMPLES_PER_HARMONIC 64
/* qd(0), qdd(0) below these count as at rest (the file's printed precision). */
#define REST_TOL_RAD_S 1e-6
#define REST_TOL_RAD_S2 1e-5

static int count_of(fw_pf *pf, const char *key, int lo, int hi, int *out, char *err, size_t errlen)
{
    double x = 0.0;
    if (fw_pf_number(pf, key, &x, err, errlen)) return -1;
    if (x != floor(x) || x < lo || x > hi) {
        snprintf(err, errlen, "%s: %s = %g must be an integer in [%d, %d]", pf->path, key, x, lo, hi);
        return -1;
    }
    *out = (int)x;
    return 0;
}

/* kind = sweep (fw_traj.h): num_sweeps = K, ramp_s, dwell_s, q0 = [N],
 * sweep_joint = [K] (1-based), sweep_vel_rad_s = [K], sweep_cruise_s = [K].
 * Refused: positions outside [q_min, q_max] at a sweep's end (each sweep is
 * monotonic) or speeds above qd_max. */
static int load_sweep(fw_pf *pf, const char *path, const fw_model *m, int n, fw_traj *tr, char *err, size_t errlen)
{
    static double joint[FW_PF_MAX_VALUES];
    fw_traj_sweep *w = &tr->sweep;
    int K = 0;
    if (count_of(pf, "num_sweeps", 1, FW_TRAJ_MAX_SWEEPS, &K, err, errlen) ||
        fw_pf_number(pf, "ramp_s", &w->ramp_s, err, errlen) || fw_pf_number(pf, "dwell_s", &w->dwell_s, err, errlen) ||
        fw_pf_vector(pf, "q0", n, tr->q0_rad, err, errlen) || fw_pf_vector(pf, "sweep_joint", K, joint, err, errlen) ||
        fw_pf_vector(pf, "sweep_vel_rad_s", K, w->vel_rad_s, err, errlen) ||
        fw_pf_vector(pf, "sweep_cruise_s", K, w->cruise_s, err, errlen) || fw_pf_check_all_used(pf, err, errlen))
        return -1;
    tr->shape = FW_TRAJ_SWEEP;
    tr->n = n;
    w->count = K;
    for (int k = 0; k < K; ++k) {
        if (joint[k] != floor(joint[k]) || joint[k] < 1 || joint[k] > n) {
            snprintf(err, errlen, "%s: sweep_joint[%d] = %g must be a joint number in [1, %d]", path, k, joint[k], n);
            return -1;
        }
        w->joint[k] = (int)joint[k] - 1;
    }
    if (fw_traj_sweep_setup(tr)) {
        snprintf(err, errlen, "%s: ramp_s must be > 0, dwell_s and sweep_cruise_s >= 0", path);
        return -1;
    }
    /* For rcs-fw's summary line: one "period" of the whole sweep. */
    tr->fourier.cycles = 1;
    tr->fourier.wf_rad_s = 2.0 * 3.14159265358979323846 / tr->tf_s;
    double t = 0.0;
    for (int k = 0; k <= K; ++k) {
        fw_setpoint sp;
        fw_traj_eval(tr, k == K ? tr->tf_s + 1.0 : t, &sp);
        for (int j = 0; j < n; ++j)
            if (sp.q_rad[j] < m->q_min_rad[j] || sp.q_rad[j] > m->q_max_rad[j]) {
                snprintf(err, errlen, "%s: joint %d reaches q = %g rad at t = %.3f s, outside [%g, %g] of %s", path,
                         j + 1, sp.q_rad[j], t, m->q_min_rad[j], m->q_max_rad[j], m->name);
                return -1;
            }
        if (k < K) {
            const int j = w->joint[k];
            if (m->qd_max_rad_s[j] > 0.0 && fabs(w->vel_rad_s[k]) > m->qd_max_rad_s[j]) {
                snprintf(err, errlen, "%s: sweep %d: |qd| = %g rad/s above qd_max %g of joint %d", path, k + 1,
                         fabs(w->vel_rad_s[k]), m->qd_max_rad_s[j], j + 1);
                return -1;
            }
            t += 2.0 * w->ramp_s + w->cruise_s[k] + w->dwell_s;
        }
    }
    return 0;
}

int fw_excitation_load(const char *path, const fw_model *m, int cycles, fw_traj *tr, int *is_tension, char *err,
                       size_t errlen)
{
    fw_pf *pf = &g_exc_pf;
    char kind[FW_PF_STR_LEN], robot[FW_PF_STR_LEN];
    int n = 0, H = 0;
    double f_hz = 0.0;
    static double a[FW_PF_MAX_VALUES], b[FW_PF_MAX_VALUES];
    memset(tr, 0, sizeof *tr);
    if (fw_pf_load(pf, path, err, errlen) || fw_pf_string(pf, "kind", kind, sizeof kind, err, errlen) ||
        fw_pf_string(pf, "robot", robot, sizeof robot, err, errlen))
        return -1;
    const int tension = !strcmp(kind, "tension");
    if (!strcmp(kind, "sweep")) {
        if (strcmp(robot, m->name) || m->kind == FW_ROBOT_XJOINT) {
            snprintf(err, errlen, "%s: a sweep for robot %s does not fit %s (sweeps are for arms)", path, robot, m->name);
            return -1;
        }
        *is_tension = 0;
        if (count_of(pf, "num_joints", m->n, m->n, &n, err, errlen)) return -1;
        return load_sweep(pf, path, m, n, tr, err, errlen);
    }
    if (!tension && strcmp(kind, "joint")) {
        snprintf(err, errlen, "%s: kind = %s: expected joint, tension or sweep", path, kind);
        return -1;
    }
    if (strcmp(robot, m->name)) {
        snprintf(err, errlen, "%s: an excitation for robot %s, not %s", path, robot, m->name);
        return -1;
    }
    if (tension != (m->kind == FW_ROBOT_XJOINT)) {
        snprintf(err, errlen, "%s: kind = %s does not fit %s (tension is the tendon robot's, joint an arm's)", path,
                 kind, m->name);
        return -1;
    }
    const int n_want = tension ? FW_MAX_TENDONS : m->n;
    if (count_of(pf, "num_joints", 1, FW_MAX_JOINTS, &n, err, errlen) ||
        count_of(pf, "harmonics", 1, FW_TRAJ_MAX_HARMONICS, &H, err, errlen) ||
        fw_pf_number(pf, "base_frequency_hz", &f_hz, err, errlen))
        return -1;
    if (n != n_want) {
        snprintf(err, errlen, "%s: num_joints = %d, but %s has %d %s", path, n, m->name, n_want,
                 tension ? "tendons" : "joints");
        return -1;
    }
    if (n * H > FW_PF_MAX_VALUES) {
        snprintf(err, errlen, "%s: %d series x %d harmonics = %d coefficients; at most %d per list", path, n, H,
                 n * H, FW_PF_MAX_VALUES);
        return -1;
    }
    if (fw_pf_vector(pf, "q0", n, tr->q0_rad, err, errlen) || fw_pf_vector(pf, "fourier_a", n * H, a, err, errlen) ||
        fw_pf_vector(pf, "fourier_b", n * H, b, err, errlen) || fw_pf_check_all_used(pf, err, errlen))
        return -1;
    tr->shape = FW_TRAJ_FOURIER;
    tr->n = n;
    tr->fourier.harmonics = H;
    for (int j = 0; j < n; ++j)
        for (int l = 0; l < H; ++l) {
            tr->fourier.a[j][l] = a[j * H + l];
            tr->fourier.b[j][l] = b[j * H + l];
        }
    if (fw_traj_fourier_setup(tr, f_hz, cycles)) {
        snprintf(err, errlen, "%s: base_frequency_hz = %g must be > 0 (and --cycles >= 1)", path, f_hz);
        return -1;
    }
    /* The run starts from rest at q(0): the series must start there too. */
    for (int j = 0; j < n; ++j) {
        double qd0 = 0.0, qdd0 = 0.0;
        for (int l = 0; l < H; ++l) {
            qd0 += tr->fourier.a[j][l];
            qdd0 += (double)(l + 1) * tr->fourier.wf_rad_s * tr->fourier.b[j][l];
        }
        if (fabs(qd0) > REST_TOL_RAD_S || fabs(qdd0) > REST_TOL_RAD_S2) {
            snprintf(err, errlen, "%s: series %d does not start at rest (qd(0) = %g, qdd(0) = %g; need sum_l a_jl = 0 "
                     "and sum_l l b_jl = 0)", path, j + 1, qd0, qdd0);
            return -1;
        }
    }
    if (tension) {
        *is_tension = 1;
        return 0;
    }
    /* One period (the series is periodic), sampled inside (0, T). */
    const double period = 2.0 * 3.14159265358979323846 / tr->fourier.wf_rad_s;
    const int samples = SAMPLES_PER_HARMONIC * H;
    for (int k = 0; k <= samples; ++k) {
        fw_setpoint sp;
        const double t = period * ((double)k + 0.5) / ((double)samples + 1.0);
        fw_traj_eval(tr, t, &sp);
        for (int j = 0; j < n; ++j) {
            if (sp.q_rad[j] < m->q_min_rad[j] || sp.q_rad[j] > m->q_max_rad[j]) {
                snprintf(err, errlen, "%s: joint %d reaches q = %g rad at t = %.3f s, outside [%g, %g] of %s", path,
                         j + 1, sp.q_rad[j], t, m->q_min_rad[j], m->q_max_rad[j], m->name);
                return -1;
            }
            if (m->qd_max_rad_s[j] > 0.0 && fabs(sp.qd_rad_s[j]) > m->qd_max_rad_s[j]) {
                snprintf(err, errlen, "%s: joint %d reaches |qd| = %g rad/s at t = %.3f s, above qd_max %g of %s", path,
                         j + 1, fabs(sp.qd_rad_s[j]), t, m->qd_max_rad_s[j], m->name);
                return -1;
            }
        }
    }
    *is_tension = 0;
    return 0;
}
