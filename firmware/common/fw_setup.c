/* The controller's configuration from the options (fw_options.c holds the
 * table, its parser and the defaults): the trajectory end points, the limits, the gain
 * design (the bound of eq. (13) and the sampled-data check) and the figures
 * published on CTRL_CONFIG. Platform-neutral: rcs-fw (POSIX) and the
 * microcontroller image (firmware/mcu) build the same configuration. */
#include "fw_setup.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fw_arm2.h"
#include "robot_load.h"

void fw_setup_defaults(fw_setup *s) { fw_options_defaults(&s->opt); }

int fw_setup_option(fw_setup *s, const char *key, const char *val, char *err, size_t errlen)
{
    return fw_options_set(&s->opt, key, val, err, errlen);
}

/* A per-joint list given once applies to every joint. */
static int per_joint(const char *name, const double *v, int count, int n, double *out, char *err, size_t errlen)
{
    if (count != 1 && count != n) {
        snprintf(err, errlen, "--%s has %d values; the robot has %d joints (give 1 or %d)", name, count, n, n);
        return -1;
    }
    for (int i = 0; i < n; ++i) {
        out[i] = v[count == 1 ? 0 : i];
        if (!(out[i] > 0.0)) {
            snprintf(err, errlen, "--%s values must be > 0", name);
            return -1;
        }
    }
    return 0;
}

static int endpoint(fw_setup *s, const char *name, const double *v, int count, int is_xy, const char *pose, double *q,
                    char *err, size_t errlen)
{
    const int n = !strncmp(s->opt.controller, "tendon_", 7) ? 1 : s->model.n;
    if (pose[0]) {
        if (fw_robot_pose(pose, n, q)) {
            snprintf(err, errlen, "--%s-pose %s: the robot file has no pose_%s of %d values", name, pose, pose, n);
            return -1;
        }
        return 0;
    }
    if (count == 0) {
        snprintf(err, errlen, "give the trajectory %s: --%s-q q1,q2.. or --%s-pose NAME", name, name, name);
        return -1;
    }
    if (is_xy) {
        if (s->model.kind != FW_ROBOT_ARM2 || count != 2) {
            snprintf(err, errlen, "--%s-xy needs the planar 2-link arm and 2 numbers", name);
            return -1;
        }
        if (fw_arm2_ikine(&s->model.u.arm2, v[0], v[1], s->opt.elbow_positive, q)) {
            snprintf(err, errlen, "--%s-xy %g,%g is out of reach of %s", name, v[0], v[1], s->model.name);
            return -1;
        }
        return 0;
    }
    if (count != n) {
        snprintf(err, errlen, "--%s-q has %d values; the robot has %d joints", name, count, n);
        return -1;
    }
    for (int i = 0; i < n; ++i) q[i] = v[i];
    return 0;
}

/* Configuration published on CTRL_CONFIG so a log says what produced it. */
void fw_setup_param(fw_setup *s, const char *name, int joint, double v)
{
    if (s->pcount == FW_SETUP_MAX_PARAMS) return;
    if (joint > 0) snprintf(s->pname_store[s->pcount], 32, "%s_%d", name, joint);
    else snprintf(s->pname_store[s->pcount], 32, "%s", name);
    s->pnames[s->pcount] = s->pname_store[s->pcount];
    s->pvalues[s->pcount++] = v;
}

/* --trajectory fourier: an arm tracks the series from q(0); the tendon robot
 * plays it as tensions in open loop (its output setpoint held at 0). */
static int load_excitation(fw_setup *s, char *err, size_t errlen)
{
    fw_options *o = &s->opt;
    fw_ctrl_config *c = &s->cfg;
    int is_tension = 0;
    if (!o->excitation[0]) { snprintf(err, errlen, "--trajectory fourier needs --excitation FILE.exc"); return -1; }
    fw_traj *tr = c->kind == FW_CTRL_TENDON ? &s->exc_tension : &c->traj;
    if (!s->load_excitation) { snprintf(err, errlen, "--excitation: this platform reads no excitation files"); return -1; }
    if (s->load_excitation(o->excitation, &s->model, o->cycles, tr, &is_tension, err, errlen)) return -1;
    if (is_tension) {
        if (!c->tendon.open_loop) {
            snprintf(err, errlen, "a tension excitation is played by --controller tendon_open_loop");
            return -1;
        }
        fw_setpoint f0;
        fw_traj_eval(tr, 0.0, &f0);
        c->tendon.f_series = tr;
        c->tendon.f_open_n[0] = f0.q_rad[0];    /* recorded: the tensions at rest, f(0) */
        c->tendon.f_open_n[1] = f0.q_rad[1];
        c->traj.shape = FW_TRAJ_CUBIC;          /* the output setpoint: held at 0 */
        c->traj.q0_rad[0] = c->traj.qf_rad[0] = 0.0;
        c->traj.tf_s = tr->tf_s;
    }
    if (!o->duration_set) o->duration_s = tr->tf_s;
    s->exc = tr;
    s->exc_is_tension = is_tension;
    return 0;
}

/* Excitation figures for CTRL_CONFIG (after the controller's own). */
static void excitation_params(fw_setup *s, const fw_traj *tr)
{
    if (tr->shape != FW_TRAJ_FOURIER) return;
    fw_setpoint s0;
    fw_traj_eval(tr, 0.0, &s0);
    fw_setup_param(s, "traj_fourier", 0, 1.0);
    fw_setup_param(s, "exc_harmonics", 0, (double)tr->fourier.harmonics);
    fw_setup_param(s, "exc_base_frequency_hz", 0, tr->fourier.wf_rad_s / (2.0 * 3.14159265358979323846));
    fw_setup_param(s, "exc_cycles", 0, (double)tr->fourier.cycles);
    for (int i = 0; i < tr->n; ++i) fw_setup_param(s, "exc_start", i + 1, s0.q_rad[i]);
}

/* The limits and the state machine's settings (fw_limits.h) into s->cfg. */
static int setup_limits(fw_setup *s, char *err, size_t errlen)
{
    const fw_options *o = &s->opt;
    fw_ctrl_config *c = &s->cfg;
    const int n = s->model.n;
    c->arm_ticks = o->arm_ticks;
    c->joint_margin_rad = o->joint_margin_rad;
    c->velocity_margin = o->velocity_margin;
    c->torque_limit_ticks = (int)(o->torque_limit_ms * 1000.0 / o->period_us + 0.5);
    c->link_window_ticks = o->link_window_ticks;
    c->link_quality_min = o->link_quality_min;
    c->overrun_budget = o->overrun_budget == -2 ? -1 : o->overrun_budget;   /* auto: set after rt_setup */
    c->safe_ramp_ticks = o->safe_ramp_ticks;
    c->frozen_ticks = o->frozen_ticks;
    c->frozen_motion_rad = o->frozen_motion_rad;
    if (o->ntau_rate && o->ntau_rate != 1 && o->ntau_rate != n) {
        snprintf(err, errlen, "--torque-rate-max-nm-s has %d values; the robot has %d joints (give 1 or %d)", o->ntau_rate, n, n);
        return -1;
    }
    if (o->nsafe_damping && o->nsafe_damping != 1 && o->nsafe_damping != n) {
        snprintf(err, errlen, "--safe-damping-nm-s-rad has %d values; the robot has %d joints (give 1 or %d)", o->nsafe_damping, n, n);
        return -1;
    }
    const double d_default = s->model.kind == FW_ROBOT_ARM2 ? FW_DEFAULT_SAFE_DAMPING_ARM2
                           : s->model.kind == FW_ROBOT_SERIAL ? FW_DEFAULT_SAFE_DAMPING_SERIAL : 0.0;
    for (int i = 0; i < n; ++i) {
        c->tau_rate_max_nm_s[i] = o->ntau_rate ? o->tau_rate[o->ntau_rate == 1 ? 0 : i] : 0.0;
        c->safe_damping_nm_s_rad[i] = o->nsafe_damping ? o->safe_damping[o->nsafe_damping == 1 ? 0 : i] : d_default;
    }
    return 0;
}

/* The limits on CTRL_CONFIG, after the controller's own figures. */
static void limit_params(fw_setup *s)
{
    const fw_ctrl_config *c = &s->cfg;
    const int arm = c->kind != FW_CTRL_TENDON;
    fw_setup_param(s, "arm_ticks", 0, (double)c->arm_ticks);
    fw_setup_param(s, "torque_limit_ticks", 0, (double)c->torque_limit_ticks);
    fw_setup_param(s, "link_window_ticks", 0, (double)(c->link_window_ticks ? c->link_window_ticks : FW_LINK_WINDOW));
    fw_setup_param(s, "link_quality_min", 0, c->link_quality_min);
    fw_setup_param(s, "overrun_budget", 0, (double)c->overrun_budget);
    fw_setup_param(s, "overrun_window_ticks", 0, (double)FW_OVERRUN_WINDOW);
    fw_setup_param(s, "lost_packets_margin", 0, (double)FW_LOST_PACKETS);
    if (!arm) return;
    fw_setup_param(s, "joint_margin_rad", 0, c->joint_margin_rad);
    fw_setup_param(s, "velocity_margin", 0, c->velocity_margin);
    fw_setup_param(s, "safe_ramp_ticks", 0, (double)c->safe_ramp_ticks);
    fw_setup_param(s, "frozen_ticks", 0, (double)c->frozen_ticks);
    fw_setup_param(s, "frozen_motion_rad", 0, c->frozen_motion_rad);
    for (int i = 0; i < s->model.n; ++i) fw_setup_param(s, "tau_rate_max_nm_s", i + 1, c->tau_rate_max_nm_s[i]);
    for (int i = 0; i < s->model.n; ++i) fw_setup_param(s, "safe_damping_nm_s_rad", i + 1, c->safe_damping_nm_s_rad[i]);
    for (int i = 0; i < s->model.n; ++i) fw_setup_param(s, "qd_max_rad_s", i + 1, s->model.qd_max_rad_s[i]);
}

int fw_setup_build(fw_setup *s, char *err, size_t errlen)
{
    fw_options *o = &s->opt;
    const int n = s->model.n;
    fw_ctrl_config *c = &s->cfg;
    memset(c, 0, sizeof *c);
    c->model = &s->model;
    c->kind = FW_CTRL_SMC;
    c->period_s = o->period_us * 1e-6;
    c->stale_limit_ticks = o->stale_ticks;
    if (setup_limits(s, err, errlen)) return -1;
    if (s->model.kind == FW_ROBOT_ARM2) {   /* the paper's Section 4 end points */
        if (o->nfrom == 0 && !o->from_pose[0]) { o->from[0] = 0.0; o->from[1] = 0.3; o->nfrom = 2; o->from_xy = 1; }
        if (o->nto == 0 && !o->to_pose[0]) { o->to[0] = 0.3554; o->to[1] = 0.0; o->nto = 2; o->to_xy = 1; }
    }
    c->kind = !strcmp(o->controller, "ctc") ? FW_CTRL_CTC : !strncmp(o->controller, "tendon_", 7) ? FW_CTRL_TENDON : FW_CTRL_SMC;
    if ((c->kind == FW_CTRL_TENDON) != (s->model.kind == FW_ROBOT_XJOINT)) {
        snprintf(err, errlen, "controller %.31s does not fit robot %.31s (tendon_ctc is the X-joint robot's)", o->controller,
                 s->model.name);
        return -1;
    }
    if (c->kind == FW_CTRL_TENDON) {
        if (o->output >= n) { snprintf(err, errlen, "--output alpha%d: the robot has %d joints", o->output + 1, n); return -1; }
        if (!(o->f_max_n > o->f_min_n)) { snprintf(err, errlen, "--f-max must be above --f-min"); return -1; }
        if (o->nkp != 1 || o->nkd != 1) { snprintf(err, errlen, "tendon_ctc takes one --kp and one --kd"); return -1; }
        c->tendon.output = o->output;
        c->tendon.kp = o->kp[0];
        c->tendon.kd = o->kd[0];
        c->tendon.ki = o->ki_out;
        c->tendon.f_min_n = o->f_min_n;
        c->tendon.f_max_n = o->f_max_n;
        c->tendon.pin_limit_ticks = (int)(o->pin_ms * 1000.0 / o->period_us + 0.5);
        c->tendon.e_max_rad = o->e_max_deg * 3.14159265358979323846 / 180.0;
        c->tendon.Ts_s = c->period_s;
        c->tendon.open_loop = !strcmp(o->controller, "tendon_open_loop");
        if (c->tendon.open_loop) {
            if (o->ntensions != 2 && !o->excitation[0]) {
                snprintf(err, errlen, "tendon_open_loop needs --tensions fL,fR or --trajectory fourier --excitation FILE");
                return -1;
            }
            c->tendon.f_open_n[0] = o->tensions[0];
            c->tendon.f_open_n[1] = o->tensions[1];
            /* no trajectory to follow: hold the output at 0 (reported, not controlled) */
            if (o->nfrom == 0) { o->from[0] = 0.0; o->nfrom = 1; }
            if (o->nto == 0) { o->to[0] = 0.0; o->nto = 1; }
        }
    }
    if (per_joint("kp", o->kp, o->nkp, n, c->ctc.kp, err, errlen) || per_joint("kd", o->kd, o->nkd, n, c->ctc.kd, err, errlen))
        return -1;
    fw_smc_params *p = &c->smc;
    p->n = n;
    p->kind = !strcmp(o->controller, "smc_sgn") ? FW_SMC_SGN : !strcmp(o->controller, "smc_sat") ? FW_SMC_SAT : FW_SMC_PI_SAT;
    p->Ts_s = c->period_s;
    if (per_joint("C", o->C, o->nC, n, p->C, err, errlen) || per_joint("phi", o->Phi, o->nPhi, n, p->Phi, err, errlen) ||
        per_joint("ki", o->KI, o->nKI, n, p->KI, err, errlen))
        return -1;
    c->traj.n = c->kind == FW_CTRL_TENDON ? 1 : n;
    c->traj.tf_s = o->tf_s;
    c->traj.shape = o->traj[0] ? (!strcmp(o->traj, "quintic") ? FW_TRAJ_QUINTIC : FW_TRAJ_CUBIC)
                               : (s->model.kind == FW_ROBOT_SERIAL ? FW_TRAJ_QUINTIC : FW_TRAJ_CUBIC);
    const int fourier = !strcmp(o->traj, "fourier");
    if (fourier) {
        if (load_excitation(s, err, errlen)) return -1;
    } else if (o->excitation[0]) {
        snprintf(err, errlen, "--excitation needs --trajectory fourier");
        return -1;
    } else if (endpoint(s, "from", o->from, o->nfrom, o->from_xy, o->from_pose, c->traj.q0_rad, err, errlen) ||
               endpoint(s, "to", o->to, o->nto, o->to_xy, o->to_pose, c->traj.qf_rad, err, errlen)) {
        return -1;
    }

    if (c->kind == FW_CTRL_TENDON) {
        if (fw_ctrl_init(c, &s->data)) { snprintf(err, errlen, "controller configuration rejected"); return -1; }
        const fw_tendon_params *t = &c->tendon;
        s->pcount = 0;
        fw_setup_param(s, "period_s", 0, c->period_s);
        fw_setup_param(s, "output", 0, (double)t->output);
        fw_setup_param(s, "open_loop", 0, (double)t->open_loop);
        fw_setup_param(s, "f_open_n_1", 0, t->f_open_n[0]);
        fw_setup_param(s, "f_open_n_2", 0, t->f_open_n[1]);
        fw_setup_param(s, "kp", 0, t->kp);
        fw_setup_param(s, "kd", 0, t->kd);
        fw_setup_param(s, "ki", 0, t->ki);
        fw_setup_param(s, "f_min_n", 0, t->f_min_n);
        fw_setup_param(s, "f_max_n", 0, t->f_max_n);
        fw_setup_param(s, "pin_limit_ticks", 0, (double)t->pin_limit_ticks);
        fw_setup_param(s, "e_max_rad", 0, t->e_max_rad);
        fw_setup_param(s, "traj_tf_s", 0, o->tf_s);
        fw_setup_param(s, "traj_q0_rad", 0, c->traj.q0_rad[0]);
        fw_setup_param(s, "traj_qf_rad", 0, c->traj.qf_rad[0]);
        fw_setup_param(s, "stale_limit_ticks", 0, (double)c->stale_limit_ticks);
        fw_setup_param(s, "duration_s", 0, o->duration_s);
        if (t->f_series) excitation_params(s, t->f_series);
        limit_params(s);
        return 0;
    }

    /* Gain: the bound of eq. (13) over the payload box, and the sampled-data
     * check of the boundary layer at this tick period. */
    const double D = o->D_set ? o->D_bound : (s->model.kind == FW_ROBOT_ARM2 ? 0.5 * sqrt((double)n) : 0.0);
    /* A serial arm's nominal model leaves Coulomb friction out: it is bounded
     * by the robot file's |G| Tc and counted as disturbance. */
    double tau_c[FW_MAX_JOINTS];
    const double *unmodelled = NULL;
    if (s->model.kind == FW_ROBOT_SERIAL && !(s->model.rne_flags & FW_RNE_COULOMB)) {
        const fw_serial_model *sm = &s->model.u.serial;
        for (int i = 0; i < n; ++i)
            tau_c[i] = fabs(sm->G[i]) * fmax(fabs(sm->Tc_pos_nm[i]), fabs(sm->Tc_neg_nm[i]));
        unmodelled = tau_c;
    }
    fw_smc_bound b;
    if (fw_smc_bound_eq13(&s->model, &c->traj, o->alpha, D, unmodelled, 301, &b)) {
        snprintf(err, errlen, "cannot evaluate the gain bound (13) for %s (no payload model or singular H)", s->model.name);
        return -1;
    }
    double phi_min = p->Phi[0];
    for (int i = 1; i < n; ++i) if (p->Phi[i] < phi_min) phi_min = p->Phi[i];
    const int delay = o->delay_ticks >= 0 ? o->delay_ticks : (!strcmp(o->clock, "realtime") ? 1 : 0);
    const double limit = fw_smc_sampled_limit(delay);
    const double K_feas = fw_smc_feasible_gain(b.K_bound, p->Ts_s, phi_min, b.lambda_max, delay);
    const double K = o->gain_mode == GAIN_PAPER ? b.K_bound : o->gain_mode == GAIN_FEASIBLE ? K_feas : o->K_value;
    for (int i = 0; i < n; ++i) p->K[i] = K;
    const double margin = fw_smc_sampled_margin(K, p->Ts_s, phi_min, b.lambda_max);
    if (fw_ctrl_init(c, &s->data)) { snprintf(err, errlen, "controller configuration rejected"); return -1; }
    s->bound = b;
    s->delay_ticks = delay;
    s->K_feasible = K_feas;
    s->sampled_margin = margin;
    s->sampled_limit = limit;
    s->phi_min = phi_min;
    s->pcount = 0;
    fw_setup_param(s, "period_s", 0, c->period_s);
    fw_setup_param(s, "alpha", 0, o->alpha);
    for (int i = 0; i < n; ++i) fw_setup_param(s, "C", i + 1, p->C[i]);
    for (int i = 0; i < n; ++i) fw_setup_param(s, "Phi", i + 1, p->Phi[i]);
    for (int i = 0; i < n; ++i) fw_setup_param(s, "K_I", i + 1, p->kind == FW_SMC_PI_SAT ? p->KI[i] : 0.0);
    for (int i = 0; i < n; ++i) fw_setup_param(s, "K", i + 1, p->K[i]);
    for (int i = 0; i < n; ++i) fw_setup_param(s, "kp", i + 1, c->kind == FW_CTRL_CTC ? c->ctc.kp[i] : 0.0);
    for (int i = 0; i < n; ++i) fw_setup_param(s, "kd", i + 1, c->kind == FW_CTRL_CTC ? c->ctc.kd[i] : 0.0);
    fw_setup_param(s, "traj_quintic", 0, c->traj.shape == FW_TRAJ_QUINTIC ? 1.0 : 0.0);
    fw_setup_param(s, "K_bound_eq13", 0, b.K_bound);
    fw_setup_param(s, "K_sampled_max", 0, limit * phi_min / (p->Ts_s * b.lambda_max));
    fw_setup_param(s, "K_feasible", 0, K_feas);
    fw_setup_param(s, "beta", 0, b.beta_max);
    fw_setup_param(s, "delta_a_max_rad_s2", 0, b.delta_a_max);
    fw_setup_param(s, "D_rad_s2", 0, b.D_max);
    fw_setup_param(s, "u_eq_max_rad_s2", 0, b.u_eq_max);
    fw_setup_param(s, "lambda_max", 0, b.lambda_max);
    fw_setup_param(s, "sampled_margin", 0, margin);
    fw_setup_param(s, "sampled_limit", 0, limit);
    fw_setup_param(s, "delay_ticks", 0, (double)delay);
    fw_setup_param(s, "sampled_ok", 0, margin < limit ? 1.0 : 0.0);
    fw_setup_param(s, "gain_mode", 0, (double)o->gain_mode);
    fw_setup_param(s, "traj_tf_s", 0, c->traj.tf_s);
    for (int i = 0; i < n; ++i) fw_setup_param(s, "traj_q0_rad", i + 1, c->traj.q0_rad[i]);
    for (int i = 0; i < n; ++i) fw_setup_param(s, "traj_qf_rad", i + 1, c->traj.qf_rad[i]);
    for (int i = 0; i < n; ++i) fw_setup_param(s, "tau_max_nm", i + 1, s->model.tau_max_nm[i]);
    fw_setup_param(s, "stale_limit_ticks", 0, (double)c->stale_limit_ticks);
    fw_setup_param(s, "duration_s", 0, o->duration_s);
    excitation_params(s, &c->traj);
    limit_params(s);
    return 0;
}

fw_can_cfg fw_setup_can_config(const fw_setup *s, fw_can_variant variant)
{
    fw_can_cfg c;
    memset(&c, 0, sizeof c);
    c.robot = s->model.kind == FW_ROBOT_ARM2     ? FW_CAN_ROBOT_ARM2
            : s->model.kind == FW_ROBOT_XJOINT ? FW_CAN_ROBOT_XJOINT
                                               : FW_CAN_ROBOT_PUMA560;
    c.variant = variant;
    c.n_joints = s->model.n;
    c.n_tendons = s->model.kind == FW_ROBOT_XJOINT ? 2 : 0;
    c.period_s = s->cfg.period_s;
    return c;
}
