#include "fw_controller.h"

#include <math.h>
#include <string.h>

#include "fw_linalg.h"

const char *fw_run_state_name(fw_run_state s)
{
    switch (s) {
    case FW_RUN_INIT: return "init";
    case FW_RUN_ARMED: return "armed";
    case FW_RUN_RUNNING: return "running";
    case FW_RUN_FAULT: return "fault";
    }
    return "unknown";
}

const char *fw_fault_name(fw_fault f)
{
    switch (f) {
    case FW_FAULT_NONE: return "";
    case FW_FAULT_STALE_STATE: return "stale_state";
    case FW_FAULT_NONFINITE_STATE: return "nonfinite_state";
    case FW_FAULT_NONFINITE_COMMAND: return "nonfinite_command";
    case FW_FAULT_TENSION_LIMIT: return "tension_limit";
    case FW_FAULT_OUTPUT_ERROR: return "output_error";
    case FW_FAULT_MODEL: return "model_degenerate";
    case FW_FAULT_JOINT_LIMIT: return "joint_limit";
    case FW_FAULT_VELOCITY_LIMIT: return "velocity_limit";
    case FW_FAULT_TORQUE_LIMIT: return "torque_limit";
    case FW_FAULT_LINK_QUALITY: return "link_quality";
    case FW_FAULT_OVERRUN_BUDGET: return "overrun_budget";
    case FW_FAULT_FROZEN_STATE: return "frozen_state";
    case FW_FAULT_BUS_OFF: return "bus_off";
    case FW_FAULT_COUNT: break;
    }
    return "unknown";
}

static int positive_finite(int n, const double *v)
{
    for (int i = 0; i < n; ++i) if (!(v[i] > 0.0) || !isfinite(v[i])) return 0;
    return 1;
}

static int nonnegative_finite(int n, const double *v)
{
    for (int i = 0; i < n; ++i) if (!(v[i] >= 0.0) || !isfinite(v[i])) return 0;
    return 1;
}

int fw_ctrl_init(const fw_ctrl_config *c, fw_ctrl_data *d)
{
    memset(d, 0, sizeof(*d));
    d->state = FW_RUN_INIT;
    const int n = c->model ? c->model->n : 0;
    if (n < 1 || n > FW_MAX_JOINTS || c->traj.n != (c->kind == FW_CTRL_TENDON ? 1 : n)) return -1;
    if (!(c->period_s > 0.0) || c->stale_limit_ticks < 0) return -1;
    if (c->arm_ticks < 0 || c->torque_limit_ticks < 0 || c->safe_ramp_ticks < 0 || c->link_window_ticks < 0 ||
        c->link_window_ticks > FW_WINDOW_MAX || !nonnegative_finite(1, &c->joint_margin_rad) ||
        !nonnegative_finite(1, &c->velocity_margin) || !nonnegative_finite(n, c->tau_rate_max_nm_s) ||
        !nonnegative_finite(n, c->safe_damping_nm_s_rad) || !(c->link_quality_min >= 0.0 && c->link_quality_min <= 1.0))
        return -1;
    if (c->kind == FW_CTRL_SMC) {
        if (c->smc.n != n || !positive_finite(n, c->smc.C) || !positive_finite(n, c->smc.K) ||
            !positive_finite(n, c->smc.Phi) || !positive_finite(1, &c->smc.Ts_s))
            return -1;
        if (c->smc.kind == FW_SMC_PI_SAT && !positive_finite(n, c->smc.KI)) return -1;
    } else if (c->kind == FW_CTRL_CTC) {
        if (!positive_finite(n, c->ctc.kp) || !positive_finite(n, c->ctc.kd)) return -1;
    } else if (c->kind == FW_CTRL_TENDON) {
        const fw_tendon_params *t = &c->tendon;
        if (c->model->kind != FW_ROBOT_XJOINT || t->output < FW_TENDON_GAMMA || t->output >= n) return -1;
        if (!positive_finite(1, &t->kp) || !positive_finite(1, &t->kd) || !(t->ki >= 0.0) ||
            !(t->f_min_n >= 0.0) || !(t->f_max_n > t->f_min_n) || !positive_finite(1, &t->e_max_rad) ||
            !positive_finite(1, &t->Ts_s) || t->pin_limit_ticks < 0)
            return -1;
    } else {
        return -1;
    }
    if (c->kind != FW_CTRL_TENDON && !positive_finite(n, c->model->tau_max_nm)) return -1;
    if (!(c->traj.tf_s > 0.0)) return -1;
    fw_window_init(&d->link, c->link_window_ticks > 0 ? c->link_window_ticks : FW_LINK_WINDOW);
    fw_window_init(&d->overrun, FW_OVERRUN_WINDOW);
    d->configured = 1;
    return 0;
}

void fw_ctrl_fault(fw_ctrl_data *d, fw_fault f)
{
    if (d->state == FW_RUN_FAULT) return;    /* latched: keep the first reason */
    d->state = FW_RUN_FAULT;
    d->fault = f;
    d->fault_tick = d->ticks;
    d->safe_cmds = 0;
    for (int i = 0; i < FW_MAX_JOINTS; ++i) d->tau_fault_nm[i] = d->have_cmd ? d->tau_cmd_nm[i] : 0.0;
}

double fw_ctrl_link_quality(const fw_ctrl_data *d)
{
    return fw_window_share(&d->link);
}

int fw_ctrl_plant_time_reached(const fw_state *s, double duration_s)
{
    return s && s->t_s >= duration_s - 1e-9;
}

static int state_finite(const fw_state *s)
{
    return isfinite(s->t_s) && fw_all_finite(s->n, s->q_rad) && fw_all_finite(s->n, s->qd_rad_s);
}

static int joints_inside(const fw_ctrl_config *c, const fw_state *s)
{
    const fw_model *m = c->model;
    for (int i = 0; i < m->n; ++i)
        if (s->q_rad[i] < m->q_min_rad[i] - c->joint_margin_rad || s->q_rad[i] > m->q_max_rad[i] + c->joint_margin_rad)
            return 0;
    return 1;
}

static int velocities_inside(const fw_ctrl_config *c, const fw_state *s)
{
    const fw_model *m = c->model;
    for (int i = 0; i < m->n; ++i)
        if (fabs(s->qd_rad_s[i]) > m->qd_max_rad_s[i] * (1.0 + c->velocity_margin)) return 0;
    return 1;
}

/* A frozen position sensor: an encoder that stops updating (a dead drive, a
 * stuck buffer) keeps sending the same q with new sequence numbers. Bit-
 * identical q over frozen_ticks states is normal at rest, so it counts only
 * while the velocity measurement says the joints moved by more than
 * frozen_motion_rad (several encoder counts) per frozen_ticks states on
 * average over the run (a mean speed, so qd noise during a long rest never
 * adds up to a fault). Updates the run for a new finite state s (d->last is
 * the previous one). */
static void frozen_update(const fw_ctrl_config *c, fw_ctrl_data *d, const fw_state *s)
{
    int same = d->have_state && d->last_finite;
    for (int i = 0; same && i < s->n; ++i) same = s->q_rad[i] == d->last.q_rad[i];
    if (!same) {
        d->frozen_run = 0;
        d->frozen_motion_rad = 0.0;
        return;
    }
    double moved = 0.0;
    for (int i = 0; i < s->n; ++i) moved += fabs(s->qd_rad_s[i]);
    /* s->seq > d->last.seq, but the int64 difference can overflow (any seq
     * arrives off the wire); the unsigned one is exact. */
    const uint64_t ticks = (uint64_t)s->seq - (uint64_t)d->last.seq;
    d->frozen_run++;
    d->frozen_motion_rad += moved * c->period_s * (double)ticks;
}

static int frozen(const fw_ctrl_config *c, const fw_ctrl_data *d)
{
    return c->frozen_ticks > 0 && d->frozen_run >= c->frozen_ticks &&
           d->frozen_motion_rad * (double)c->frozen_ticks > c->frozen_motion_rad * (double)d->frozen_run;
}

static int link_poor(const fw_ctrl_config *c, const fw_ctrl_data *d)
{
    return c->link_quality_min > 0.0 && fw_window_full(&d->link) && fw_window_share(&d->link) < c->link_quality_min;
}

void fw_ctrl_overrun(const fw_ctrl_config *c, fw_ctrl_data *d)
{
    d->overruns++;
    fw_window_mark_last(&d->overrun);
    if (c->overrun_budget >= 0 && d->overrun.ones > c->overrun_budget) fw_ctrl_fault(d, FW_FAULT_OVERRUN_BUDGET);
}

int fw_ctrl_fault_persists(const fw_ctrl_config *c, const fw_ctrl_data *d)
{
    const int arm = c->kind != FW_CTRL_TENDON;
    switch (d->fault) {
    case FW_FAULT_STALE_STATE:
    case FW_FAULT_BUS_OFF: return !d->have_state || d->misses > 0;   /* (back on the bus) states come in again */
    case FW_FAULT_NONFINITE_STATE: return !d->last_finite;
    case FW_FAULT_JOINT_LIMIT: return arm && !joints_inside(c, &d->last);
    case FW_FAULT_VELOCITY_LIMIT: return arm && !velocities_inside(c, &d->last);
    case FW_FAULT_LINK_QUALITY: return link_poor(c, d);
    case FW_FAULT_FROZEN_STATE: return d->frozen_run > 0;   /* q must have changed since */
    case FW_FAULT_OVERRUN_BUDGET: return c->overrun_budget >= 0 && d->overrun.ones > c->overrun_budget;
    default: return 0;   /* faults of the law's output: the reset restarts the law */
    }
}

int fw_ctrl_reset(const fw_ctrl_config *c, fw_ctrl_data *d)
{
    if (d->state != FW_RUN_FAULT || fw_ctrl_fault_persists(c, d)) {
        d->resets_refused++;
        return 0;
    }
    d->resets_accepted++;
    d->state = FW_RUN_ARMED;
    d->fault = FW_FAULT_NONE;
    d->armed_ticks = 0;
    d->hold = 1;
    if (c->kind == FW_CTRL_TENDON) d->hold_q[0] = d->tendon.q;
    else for (int i = 0; i < FW_MAX_JOINTS; ++i) d->hold_q[i] = d->last.q_rad[i];
    memset(&d->smc, 0, sizeof d->smc);       /* the law from rest, as after init */
    memset(&d->tendon, 0, sizeof d->tendon);
    for (int i = 0; i < FW_MAX_JOINTS; ++i) { d->clamp_run[i] = 0; d->S[i] = 0.0; d->rho[i] = 0.0; }
    return 1;
}

/* The one place a command is filled: mode and values (arms: n torques,
 * remembered as the last command; the tendon robot: its tensions), answering
 * the last state. */
static int emit(const fw_ctrl_config *c, fw_ctrl_data *d, fw_command_mode mode, const double *values,
                fw_command *cmd)
{
    const int tendon = c->kind == FW_CTRL_TENDON;
    const int n = c->model->n;
    cmd->state_seq = d->last.seq;
    cmd->t_s = d->last.t_s;
    cmd->mode = mode;
    cmd->n = tendon ? 0 : n;
    cmd->num_tendons = tendon ? FW_MAX_TENDONS : 0;
    for (int i = 0; i < FW_MAX_JOINTS; ++i) cmd->tau_nm[i] = 0.0;
    for (int i = 0; i < FW_MAX_TENDONS; ++i) cmd->tension_n[i] = tendon ? values[i] : 0.0;
    if (tendon) return 1;
    for (int i = 0; i < n; ++i) {
        cmd->tau_nm[i] = values[i];
        d->tau_cmd_nm[i] = values[i];
    }
    d->have_cmd = 1;
    return 1;
}

/* The safe reaction (fw_limits.h): an arm ramps the last command to zero
 * over safe_ramp_ticks with damping -D qd on ticks with a measured state; the
 * tendon robot holds the minimum tensions (tendons must stay taut). */
static int emit_safe(const fw_ctrl_config *c, fw_ctrl_data *d, const double *qd, fw_command *cmd)
{
    double u[FW_MAX_JOINTS];
    const int j = d->safe_cmds > 1000000 ? 1000000 : (int)d->safe_cmds;
    d->safe_cmds++;
    if (c->kind == FW_CTRL_TENDON) {
        for (int i = 0; i < FW_MAX_TENDONS; ++i) u[i] = c->tendon.f_min_n;
    } else {
        for (int i = 0; i < c->model->n; ++i)
            u[i] = fw_safe_ramp(j, c->safe_ramp_ticks, d->tau_fault_nm[i], c->safe_damping_nm_s_rad[i],
                                qd ? qd[i] : 0.0, c->model->tau_max_nm[i]);
    }
    return emit(c, d, FW_MODE_SAFE, u, cmd);
}

/* Phase 1, take the state: a fresh one (of the right size and newer than the
 * last) becomes the last state, a non-finite one latches nonfinite_state;
 * without one the last state is bridged by constant-velocity extrapolation
 * (stale_state beyond stale_limit_ticks). *x is the tick's state. Returns 1
 * when the tick has a fresh, finite state, 0 when it runs on a bridge or the
 * non-finite one, -1 when there is nothing to answer yet. */
static int take_state(const fw_ctrl_config *c, fw_ctrl_data *d, const fw_state *fresh, fw_state *x)
{
    int measured = 0;
    if (fresh && fresh->n == c->model->n && (!d->have_state || fresh->seq > d->last.seq)) {
        if (!state_finite(fresh)) {
            d->have_state = 1;           /* answer it with the safe command */
            d->last.seq = fresh->seq;
            d->last_finite = 0;
            fw_ctrl_fault(d, FW_FAULT_NONFINITE_STATE);
        } else {
            if (!d->have_state) d->t_start_s = fresh->t_s;
            frozen_update(c, d, fresh);
            d->last = *fresh;
            d->have_state = 1;
            d->last_finite = 1;
            measured = 1;
        }
        d->misses = 0;
        d->fresh_ticks++;
        fw_window_push(&d->link, 1);
        *x = d->last;
    } else {
        if (!d->have_state) return -1;
        d->misses++;
        fw_window_push(&d->link, 0);
        if (d->misses > c->stale_limit_ticks) fw_ctrl_fault(d, FW_FAULT_STALE_STATE);
        *x = d->last;
        const double dt = c->period_s * (double)d->misses;
        x->t_s += dt;
        for (int i = 0; i < c->model->n; ++i) x->q_rad[i] += x->qd_rad_s[i] * dt;
        if (d->state != FW_RUN_FAULT) d->bridged_ticks++;
    }
    fw_window_push(&d->overrun, 0);
    if (d->state == FW_RUN_INIT) { d->state = FW_RUN_ARMED; d->armed_ticks = 0; }
    return measured;
}

/* Phase 2, check it: the measured state against the limits, the link's
 * quality; then the arming count (armed -> running after arm_ticks fresh
 * ticks in a row). Returns 1 when the tick is in fault. */
static int check_state(const fw_ctrl_config *c, fw_ctrl_data *d, const fw_state *x, int measured)
{
    if (measured && c->kind != FW_CTRL_TENDON) {
        if (!joints_inside(c, x)) fw_ctrl_fault(d, FW_FAULT_JOINT_LIMIT);
        else if (!velocities_inside(c, x)) fw_ctrl_fault(d, FW_FAULT_VELOCITY_LIMIT);
    }
    if (measured && frozen(c, d)) fw_ctrl_fault(d, FW_FAULT_FROZEN_STATE);
    if (link_poor(c, d)) fw_ctrl_fault(d, FW_FAULT_LINK_QUALITY);
    if (d->state == FW_RUN_FAULT) return 1;
    if (d->state == FW_RUN_ARMED) {
        d->armed_ticks = measured ? d->armed_ticks + 1 : 0;
        if (d->armed_ticks > c->arm_ticks) d->state = FW_RUN_RUNNING;
    }
    return 0;
}

/* Phase 3, the setpoint at the tick's plant time. The trajectory's time
 * origin is the first state, and the armed ticks already track it: it starts
 * at rest at the plant's pose, so they hold the start (and every scenario's
 * figures stay those measured before the state machine). After a reset the
 * pose of the reset is held (ARMED and RUNNING). The tendon robot's open loop
 * plays its tensions by plant time. */
static void setpoint(const fw_ctrl_config *c, fw_ctrl_data *d, const fw_state *x)
{
    const double t_traj = x->t_s - d->t_start_s;
    const int open_loop = c->kind == FW_CTRL_TENDON && c->tendon.open_loop;
    if (!open_loop && d->hold) {
        fw_traj_eval(&c->traj, 0.0, &d->sp);
        for (int i = 0; i < c->traj.n; ++i) {
            d->sp.q_rad[i] = d->hold_q[i];
            d->sp.qd_rad_s[i] = 0.0;
            d->sp.qdd_rad_s2[i] = 0.0;
        }
        d->sp.t_s = t_traj;
    } else {
        fw_traj_eval(&c->traj, t_traj, &d->sp);
    }
}

/* Phase 4, the law of the tendon robot (eqs. 6-9 of its paper, fw_tendon.h):
 * the tensions in d->tendon.f, or the fault its verdict names (0 / 1). */
static int tendon_law(const fw_ctrl_config *c, fw_ctrl_data *d, const fw_state *x)
{
    const fw_tendon_verdict v = fw_tendon_law(&c->model->u.xjoint, &c->tendon, &d->tendon, x, &d->sp);
    if (d->tendon.f.saturated) d->tension_saturations++;
    if (v == FW_TENDON_OK && fw_all_finite(FW_MAX_TENDONS, d->tendon.f.f_n)) return 0;
    fw_ctrl_fault(d, v == FW_TENDON_PINNED ? FW_FAULT_TENSION_LIMIT
                     : v == FW_TENDON_OUTPUT_ERROR ? FW_FAULT_OUTPUT_ERROR
                     : v == FW_TENDON_SINGULAR ? FW_FAULT_MODEL : FW_FAULT_NONFINITE_COMMAND);
    return 1;
}

/* Phase 4, the law of an arm: a reference acceleration v (sliding mode,
 * fw_smc.h, or computed torque + PD), then u = H^ v + h^ by one
 * inverse-dynamics pass of the nominal model (RNE for serial arms) into
 * d->tau_raw_nm. */
static void arm_law(const fw_ctrl_config *c, fw_ctrl_data *d, const fw_state *x)
{
    double v[FW_MAX_JOINTS];
    if (c->kind == FW_CTRL_SMC) {
        fw_smc_reference(&c->smc, &d->smc, x, &d->sp, v, d->S, d->rho);
    } else {
        for (int i = 0; i < c->model->n; ++i) {
            const double e = d->sp.q_rad[i] - x->q_rad[i], ed = d->sp.qd_rad_s[i] - x->qd_rad_s[i];
            v[i] = d->sp.qdd_rad_s2[i] + c->ctc.kp[i] * e + c->ctc.kd[i] * ed;
            d->S[i] = 0.0;
            d->rho[i] = 0.0;
        }
    }
    fw_model_inverse_dynamics(c->model, x->q_rad, x->qd_rad_s, v, d->tau_raw_nm);
}

/* Phase 5, saturate: d->tau_raw_nm checked finite, clamped to tau_max and
 * rate-limited into tau; every clamp is counted. A non-finite torque or a
 * clamp acting longer than torque_limit_ticks is a fault (returns 1). */
static int saturate(const fw_ctrl_config *c, fw_ctrl_data *d, double *tau)
{
    const int n = c->model->n;
    if (!fw_all_finite(n, d->tau_raw_nm)) {
        fw_ctrl_fault(d, FW_FAULT_NONFINITE_COMMAND);
        return 1;
    }
    int pinned = 0;
    for (int i = 0; i < n; ++i) {
        const double lim = c->model->tau_max_nm[i];
        double t = d->tau_raw_nm[i];
        int clamped = 0;
        if (t > lim) { t = lim; clamped = 1; }
        if (t < -lim) { t = -lim; clamped = 1; }
        d->torque_clamps += clamped;
        d->clamp_run[i] = clamped ? d->clamp_run[i] + 1 : 0;
        if (c->torque_limit_ticks > 0 && d->clamp_run[i] > c->torque_limit_ticks) pinned = 1;
        if (d->have_cmd) {
            int limited = 0;
            t = fw_rate_limit(t, d->tau_cmd_nm[i], c->tau_rate_max_nm_s[i] * c->period_s, &limited);
            d->torque_rate_clamps += limited;
        }
        tau[i] = t;
    }
    if (pinned) fw_ctrl_fault(d, FW_FAULT_TORQUE_LIMIT);
    return pinned;
}

int fw_ctrl_tick(const fw_ctrl_config *c, fw_ctrl_data *d, const fw_state *fresh, fw_command *cmd)
{
    fw_state x;
    if (!d->configured) return 0;
    d->ticks++;
    const int measured = take_state(c, d, fresh, &x);
    if (measured < 0) return 0;                      /* nothing to answer yet */
    const double *qd = measured ? x.qd_rad_s : NULL; /* the safe ramp's damping input */
    if (check_state(c, d, &x, measured)) return emit_safe(c, d, qd, cmd);
    setpoint(c, d, &x);
    if (c->kind == FW_CTRL_TENDON) {
        if (tendon_law(c, d, &x)) return emit_safe(c, d, NULL, cmd);
        return emit(c, d, FW_MODE_TORQUE, d->tendon.f.f_n, cmd);
    }
    arm_law(c, d, &x);
    double tau[FW_MAX_JOINTS];
    if (saturate(c, d, tau)) return emit_safe(c, d, qd, cmd);
    return emit(c, d, FW_MODE_TORQUE, tau, cmd);
}
