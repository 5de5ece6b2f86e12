#include "lcm_port.h"

#include <errno.h>
#include <lcm/lcm.h>
#include <math.h>
#include <poll.h>
#include <string.h>
#include <time.h>

#include "lcm_decode.h"
#include "udpm_rx.h"
#include "rcs_arm_command_t.h"
#include "rcs_arm_setpoint_t.h"
#include "rcs_controller_status_t.h"
#include "rcs_ctrl_reset_t.h"
#include "rcs_param_set_t.h"
#include "rcs_tendon_command_t.h"
#include "rcs_tendon_setpoint_t.h"

/* States and resets come in through udpm_rx on a udpm:// URL (LCM's default):
 * liblcm 1.3.1 would give a subscribing instance a receive thread that wakes
 * on every message of the group and hands each to lcm_handle through a pipe.
 * The lcm_t then only publishes (no subscription, so no thread). Any other
 * provider subscribes through liblcm. */
typedef struct {
    lcm_t *lcm;
    udpm_rx *rx;                 /* udpm: states and resets, read here */
    int hear_states;
    fw_lcm_state_filter filter;  /* joints, newest seq accepted */
    int have_pending;
    fw_state pending;            /* newest state received since the last poll */
    int64_t status_seq, setpoint_seq, command_seq;
    int resets_pending;          /* CTRL_RESET messages since the last take */
    int64_t resets_malformed;
    fw_lcm_sink sink;            /* set: the messages go there, not to LCM (fw_lcm_open_sink) */
    void *sink_user;
    int spin_us;                 /* busy polling before each wait (udpm_rx_spin) */
} lcm_impl;

static lcm_impl g;
static uint8_t g_buf[8192];
static fw_port *g_port;

/* Every message out: to LCM, or to the sink of a process that carries them itself. */
static int publish(const char *channel, int len)
{
    if (len < 0) return -1;
    if (g.sink) {
        g.sink(channel, g_buf, (uint32_t)len, g.sink_user);
        return 0;
    }
    return lcm_publish(g.lcm, channel, g_buf, (unsigned)len);
}

static int state_is_finite(const fw_state *s)
{
    if (!isfinite(s->t_s)) return 0;
    for (int i = 0; i < s->n && i < FW_MAX_JOINTS; ++i)
        if (!isfinite(s->q_rad[i]) || !isfinite(s->qd_rad_s[i])) return 0;
    return 1;
}

void fw_lcm_feed_state(const void *data, uint32_t size)
{
    fw_state s;
    const int r = fw_lcm_decode_state(&g.filter, data, size, &s);
    if (r == FW_LCM_STATE_MALFORMED) {
        g_port->c.states_malformed++;
        return;
    }
    if (r != FW_LCM_STATE_OK) {
        g_port->c.states_rejected++;
        return;
    }
    g_port->c.states_received++;
    /* A non-finite state is delivered even when a newer one follows within
     * the same tick: the firmware must see it (fault nonfinite_state). */
    if (g.have_pending && !state_is_finite(&g.pending)) return;
    g.pending = s;
    g.have_pending = 1;
}

static void on_state(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    (void)user;
    fw_lcm_feed_state(rbuf->data, rbuf->data_size);
}

/* CTRL_RESET: fixed-size fields, decoded into a stack struct (no allocation). */
static void take_reset(const void *data, uint32_t size)
{
    rcs_ctrl_reset_t m;
    const int used = rcs_ctrl_reset_t_decode(data, 0, (int)size, &m);
    if (used < 0 || (uint32_t)used != size) {
        g.resets_malformed++;
        return;
    }
    g.resets_pending++;
}

static void on_reset(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    (void)user;
    take_reset(rbuf->data, rbuf->data_size);
}

/* udpm: every message of the group comes here; the two the firmware hears. */
static void on_datagram(const char *channel, const uint8_t *data, uint32_t size, int64_t recv_utime, void *user)
{
    (void)recv_utime;
    (void)user;
    if (g.hear_states && strcmp(channel, "ARM_STATE") == 0)
        fw_lcm_feed_state(data, size);
    else if (strcmp(channel, "CTRL_RESET") == 0)
        take_reset(data, size);
}

/* Everything queued (udpm) or up to 1000 messages (liblcm), without waiting. */
static void drain_now(void)
{
    if (g.rx) {
        udpm_rx_drain(g.rx, on_datagram, NULL);
        return;
    }
    struct pollfd pfd = {.fd = lcm_get_fileno(g.lcm), .events = POLLIN, .revents = 0};
    for (int i = 0; i < 1000; ++i) {
        if (poll(&pfd, 1, 0) <= 0 || !(pfd.revents & POLLIN)) break;
        if (lcm_handle(g.lcm) != 0) break;
    }
}

static int64_t now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static int take_pending(fw_state *out)
{
    if (!g.have_pending) return 0;
    *out = g.pending;
    g.have_pending = 0;
    return 1;
}

static int poll_state(fw_port *p, fw_state *out, int64_t timeout_us)
{
    (void)p;
    if (!g.lcm) return take_pending(out);
    int timeout_ms = (int)((timeout_us + 999) / 1000);
    if (g.rx) {
        struct pollfd pfd = {.fd = udpm_rx_fd(g.rx), .events = POLLIN, .revents = 0};
        if (g.spin_us > 0) udpm_rx_spin(g.rx, g.spin_us, &g.have_pending, on_datagram, NULL);
        else udpm_rx_drain(g.rx, on_datagram, NULL);
        /* a reset (or a fragment, which the filter passes) wakes the poll
         * too: wait until a state came or the timeout is over */
        const int64_t end_ms = now_ms() + timeout_ms;
        for (int left = timeout_ms; !g.have_pending && left > 0; left = (int)(end_ms - now_ms())) {
            if (poll(&pfd, 1, left) <= 0) break;
            udpm_rx_drain(g.rx, on_datagram, NULL);
        }
        return take_pending(out);
    }
    struct pollfd pfd = {.fd = lcm_get_fileno(g.lcm), .events = POLLIN, .revents = 0};
    /* Drain: LCM's receive queue drops the newest message when it is full. */
    for (int i = 0; i < 10000; ++i) {
        int r = poll(&pfd, 1, (i == 0 && !g.have_pending) ? timeout_ms : 0);
        if (r <= 0 || !(pfd.revents & POLLIN)) break;
        if (lcm_handle(g.lcm) != 0) break;
    }
    return take_pending(out);
}

/* Rounded to the microsecond and clamped to int64 (a state's time comes off
 * the wire, and a cast of an out-of-range double is undefined). */
static int64_t to_us(double t_s)
{
    const double us = t_s * 1e6 + (t_s >= 0 ? 0.5 : -0.5);
    if (!(us > -9.2233720368547758e18)) return INT64_MIN;   /* also NaN */
    if (us >= 9.2233720368547758e18) return INT64_MAX;
    return (int64_t)us;
}

static int send_tendon_command(fw_port *p, const fw_command *cmd)
{
    rcs_tendon_command_t m;
    memset(&m, 0, sizeof m);
    m.seq = g.command_seq++;
    m.state_seq = cmd->state_seq;
    m.t_us = to_us(cmd->t_s);
    m.num_tendons = cmd->num_tendons;
    m.mode = cmd->mode == FW_MODE_SAFE ? RCS_TENDON_COMMAND_T_MODE_SAFE : RCS_TENDON_COMMAND_T_MODE_TENSION;
    for (int i = 0; i < FW_MAX_TENDONS; ++i) m.tension_n[i] = cmd->tension_n[i];
    const int len = rcs_tendon_command_t_encode(g_buf, 0, (int)sizeof g_buf, &m);
    if (publish("TENDON_COMMAND", len) != 0) {
        p->c.send_errors++;
        return -1;
    }
    p->c.commands_sent++;
    return 0;
}

static int send_command(fw_port *p, const fw_command *cmd)
{
    if (cmd->num_tendons > 0) return send_tendon_command(p, cmd);
    rcs_arm_command_t m;
    memset(&m, 0, sizeof m);
    m.seq = g.command_seq++;
    m.state_seq = cmd->state_seq;
    m.t_us = to_us(cmd->t_s);
    m.num_joints = cmd->n;
    m.mode = cmd->mode == FW_MODE_SAFE ? RCS_ARM_COMMAND_T_MODE_SAFE : RCS_ARM_COMMAND_T_MODE_TORQUE;
    for (int i = 0; i < FW_MAX_JOINTS; ++i) m.tau_nm[i] = cmd->tau_nm[i];
    const int len = rcs_arm_command_t_encode(g_buf, 0, (int)sizeof g_buf, &m);
    if (publish("ARM_COMMAND", len) != 0) {
        p->c.send_errors++;
        return -1;
    }
    p->c.commands_sent++;
    return 0;
}

static void fill_port(fw_port *port)
{
    memset(port, 0, sizeof *port);
    port->impl = &g;
    port->poll_state = poll_state;
    port->send_command = send_command;
    g_port = port;
}

int fw_lcm_open(const char *url, int num_joints, fw_port *port)
{
    memset(&g, 0, sizeof g);
    g.filter.n = num_joints;
    g.lcm = lcm_create(url);
    if (!g.lcm) return -1;
    g.hear_states = port != NULL;
    if (udpm_rx_handles(url)) {
        char why[160];
        g.rx = udpm_rx_open(url, why, sizeof why);
        if (!g.rx) return -1;
        /* the kernel drops the group's other messages (the firmware's own
         * included) before they wake this process */
        static const char *const heard[] = {"CTRL_RESET", "ARM_STATE"};
        if (udpm_rx_keep(g.rx, heard, g.hear_states ? 2 : 1, why, sizeof why) != 0) return -1;
    } else {
        if (!lcm_subscribe(g.lcm, "CTRL_RESET", on_reset, NULL)) return -1;
        if (port && !lcm_subscribe(g.lcm, "ARM_STATE", on_state, NULL)) return -1;
    }
    if (port) fill_port(port);
    return 0;
}

void fw_lcm_set_spin(int spin_us) { g.spin_us = spin_us; }

int fw_lcm_open_sink(fw_lcm_sink sink, void *user, int num_joints, fw_port *port)
{
    memset(&g, 0, sizeof g);
    g.filter.n = num_joints;
    g.sink = sink;
    g.sink_user = user;
    fill_port(port);
    return 0;
}

int fw_lcm_take_resets(int drain)
{
    if (drain && g.lcm) drain_now();
    const int r = g.resets_pending;
    g.resets_pending = 0;
    return r;
}

void fw_lcm_close(void)
{
    if (g.rx) udpm_rx_close(g.rx);
    g.rx = NULL;
    if (g.lcm) lcm_destroy(g.lcm);
    g.lcm = NULL;
}


void fw_lcm_publish_tendon_setpoint(const fw_ctrl_data *d, int output)
{
    rcs_tendon_setpoint_t m;
    memset(&m, 0, sizeof m);
    m.seq = g.setpoint_seq++;
    m.state_seq = d->last.seq;
    m.t_us = to_us(d->sp.t_s);
    m.output = (int8_t)output;
    m.q_d_rad = d->sp.q_rad[0];
    m.qd_d_rad_s = d->sp.qd_rad_s[0];
    m.qdd_d_rad_s2 = d->sp.qdd_rad_s2[0];
    m.q_rad = d->tendon.q;
    m.w_rad_s2 = d->tendon.w;
    m.w_c = d->tendon.w_c;
    m.lambda_n = d->tendon.f.lambda_n;
    for (int i = 0; i < FW_MAX_TENDONS; ++i) m.tension_raw_n[i] = d->tendon.f.f_raw_n[i];
    m.saturated = (int8_t)d->tendon.f.saturated;
    const int len = rcs_tendon_setpoint_t_encode(g_buf, 0, (int)sizeof g_buf, &m);
    if (len > 0) publish("TENDON_SETPOINT", len);
}

void fw_lcm_publish_setpoint(const fw_ctrl_data *d, int n)
{
    rcs_arm_setpoint_t m;
    memset(&m, 0, sizeof m);
    m.seq = g.setpoint_seq++;
    m.state_seq = d->last.seq;
    m.t_us = to_us(d->sp.t_s);
    m.num_joints = n;
    for (int i = 0; i < n; ++i) {
        m.q_rad[i] = d->sp.q_rad[i];
        m.qd_rad_s[i] = d->sp.qd_rad_s[i];
        m.qdd_rad_s2[i] = d->sp.qdd_rad_s2[i];
        m.s[i] = d->S[i];
        m.rho[i] = d->rho[i];
    }
    const int len = rcs_arm_setpoint_t_encode(g_buf, 0, (int)sizeof g_buf, &m);
    if (len > 0) publish("ARM_SETPOINT", len);
}

void fw_lcm_publish_status(const fw_ctrl_data *d, const fw_port *p, const fw_status_extra *x)
{
    rcs_controller_status_t m;
    memset(&m, 0, sizeof m);
    m.seq = g.status_seq++;
    m.t_us = to_us(d->last.t_s);
    m.wall_us = x->wall_us;
    m.state = (int8_t)d->state;
    m.state_name = (char *)fw_run_state_name(d->state);
    m.fault_reason = (char *)fw_fault_name(d->fault);
    m.robot = (char *)x->robot;
    m.controller = (char *)x->controller;
    m.clock_mode = (char *)x->clock_mode;
    m.ticks = d->ticks;
    m.fresh_ticks = d->fresh_ticks;
    m.bridged_ticks = d->bridged_ticks;
    m.states_received = p->c.states_received;
    m.states_malformed = p->c.states_malformed;
    m.states_rejected = p->c.states_rejected;
    m.commands_sent = p->c.commands_sent;
    m.frames_bad_id = p->c.frames_bad_id;
    m.frames_bad_dlc = p->c.frames_bad_dlc;
    m.frames_bad_range = p->c.frames_bad_range;
    m.frames_repeated = p->c.frames_repeated;
    m.frames_stale = p->c.frames_stale;
    m.frames_other = p->c.frames_other;
    m.frames_lost_kernel = p->c.frames_lost_kernel;
    m.sets_dropped = p->c.sets_dropped;
    m.torque_clamps = d->torque_clamps;
    m.tension_saturations = d->tension_saturations;
    m.link_quality = fw_ctrl_link_quality(d);
    m.overruns = x->overruns;
    m.period_err_p50_us = x->period_p50_us;
    m.period_err_p99_us = x->period_p99_us;
    m.period_err_p999_us = x->period_p999_us;
    m.period_err_max_us = x->period_max_us;
    m.compute_p50_us = x->compute_p50_us;
    m.compute_p99_us = x->compute_p99_us;
    m.compute_max_us = x->compute_max_us;
    m.compute_p999_us = x->compute_p999_us;
    m.torque_rate_clamps = d->torque_rate_clamps;
    m.resets_accepted = d->resets_accepted;
    m.resets_refused = d->resets_refused;
    m.fault_tick = d->state == FW_RUN_FAULT ? d->fault_tick : 0;
    m.overruns_window = d->overrun.ones;
    const int len = rcs_controller_status_t_encode(g_buf, 0, (int)sizeof g_buf, &m);
    if (len > 0) publish("CTRL_STATUS", len);
}

void fw_lcm_publish_config(const char *robot, const char *kind, int count, const char *const *names,
                           const double *values, double t_s)
{
    rcs_param_set_t m;
    memset(&m, 0, sizeof m);
    m.t_us = to_us(t_s);
    m.source = (char *)"firmware";
    m.robot = (char *)robot;
    m.kind = (char *)kind;
    m.num_params = count;
    m.names = (char **)names;
    m.values = (double *)values;
    const int len = rcs_param_set_t_encode(g_buf, 0, (int)sizeof g_buf, &m);
    if (len > 0) publish("CTRL_CONFIG", len);
}
