/* rcs-fw: the controller firmware's POSIX app. Loads the robot file and the
 * controller configuration once, then runs the tick: read state, check
 * freshness, compute, saturate, send, account timing (fw_controller.h holds
 * the transport-free part). Two clocks: `realtime` ticks at 1 kHz on absolute
 * CLOCK_MONOTONIC deadlines; `lockstep` lets the arrival of state k be the
 * clock (deterministic, as fast as the machines allow). */
#ifdef __linux__
#define _GNU_SOURCE                  /* sched_setaffinity, CPU_SET */
#endif
#include <errno.h>
#include <math.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sched.h>
#include <sys/mman.h>

#include "can_port.h"
#include "excitation_load.h"
#include "fw_controller.h"
#include "fw_limits.h"
#include "fw_smc.h"
#include "fw_timing.h"
#include "lcm_port.h"
#include "fw_setup.h"
#include "param_file.h"
#include "robot_load.h"

/* Read by tests/unit/heap_probe.c (LD_PRELOAD) through the dynamic symbol
 * table: heap calls are counted only while rcs_fw_steady is set. */
volatile unsigned long long rcs_fw_tick;
volatile int rcs_fw_steady;

#define WARMUP_TICKS 200
#define STATUS_EVERY_TICKS 100
#define CONFIG_EVERY_TICKS 1000


static fw_setup g_s;                 /* options, model, configuration, data, CTRL_CONFIG figures */
static fw_port g_port;
static fw_hist g_period_hist, g_compute_hist;
static int64_t g_overruns;
static int64_t g_bus_off_seen;        /* bus_off_events already faulted on */
static fw_pf g_config_pf;
static int g_over_can;               /* state and commands over SocketCAN: LCM polled for CTRL_RESET */

static void usage(FILE *f)
{
    fprintf(f,
        "usage: rcs-fw --robot FILE [options]\n"
        "Controller firmware: sliding-mode control (Nguyen, Ha, Nguyen) of the robot in FILE,\n"
        "talking to the plant over LCM (ARM_STATE in; ARM_COMMAND, ARM_SETPOINT, CTRL_STATUS,\n"
        "CTRL_CONFIG out).\n\n"
        "  --robot FILE            robot parameter file (host/robots/*.robot)\n"
        "  --config FILE           options as `key = value` lines (keys as below without --,\n"
        "                          '-' written '_'); the command line overrides the file\n"
        "  --controller KIND       smc_sgn | smc_sat | smc_pi_sat (default) | ctc (computed torque + PD)\n"
        "                          | tendon_ctc (tendon robot: computed torque of one output, eqs. 6-9)\n"
        "                          | tendon_open_loop (tendon robot: constant --tensions fL,fR)\n"
        "  --output alphaK|gamma   tendon_ctc: the controlled output (default alpha2)\n"
        "  --ki-out K              tendon_ctc: integral gain of eq. (7) (default 0); kp, kd: --kp, --kd\n"
        "  --f-min N --f-max N     tendon_ctc: tension limits (default 10 and 60)\n"
        "  --pin-ms MS             tendon_ctc: saturation acting this long is fault tension_limit (default 50)\n"
        "  --e-max-deg D           tendon_ctc: output error beyond this is fault output_error (default 30)\n"
        "  --alpha A               sliding condition margin of eq. (6b) (default 0.1)\n"
        "  --C c[,c..]             sliding surface slopes, eq. (5) (default 5)\n"
        "  --phi p[,p..]           boundary layer thickness, eq. (14) (default 0.5)\n"
        "  --ki k[,k..]            PI integral gain, eq. (16) (default 75)\n"
        "  --kp k[,k..] --kd k[,k..]   ctc gains in 1/s^2 and 1/s (default 400 and 40)\n"
        "  --gain paper|feasible|K switching gain: the bound of eq. (13), the largest\n"
        "                          1 kHz-stable choice (default), or a value in rad/s^2\n"
        "  --d-bound D             disturbance bound |d| in rad/s^2 for eq. (13)\n"
        "                          (d_i = 0.5 sin(20 t) on each joint of the paper's arm2)\n"
        "                          (default 0.5*sqrt(n) for arm2, 0 otherwise)\n"
        "  --from-xy X,Y | --from-q q1,q2.. | --from-pose NAME   trajectory start\n"
        "                          (arm2 default: xy 0,0.3; NAME: a pose_NAME of the robot file)\n"
        "  --to-xy X,Y   | --to-q q1,q2..   | --to-pose NAME     trajectory end\n"
        "                          (arm2 default: xy 0.3554,0)\n"
        "  --traj cubic|quintic|fourier   time law (default cubic for arm2, quintic (jtraj) otherwise;\n"
        "                          --trajectory is the same option)\n"
        "  --excitation FILE.exc   fourier: the excitation (host/robots/*.exc); arms track it (kind =\n"
        "                          joint, from q(0): start the plant there at rest); the tendon robot\n"
        "                          plays its tensions with tendon_open_loop (kind = tension), clipped\n"
        "                          to [--f-min, --f-max] and counted\n"
        "  --cycles C              fourier: periods played, then held at q(0) (default 1); --duration\n"
        "                          defaults to C periods\n"
        "  --elbow pos|neg         IK branch for xy end points (default pos: q2 > 0)\n"
        "  --tf S                  duration of the cubic move (default 3)\n"
        "  --clock lockstep|realtime   (default lockstep)\n"
        "  --duration S            run length: lockstep ends on the first state whose plant time\n"
        "                          reaches S, realtime S seconds after the first state (default 4)\n"
        "  --stale-ticks N         missed states bridged before fault stale_state (default 20)\n"
        "  --delay-ticks D         sample-to-actuation delay assumed by the sampled-data check and\n"
        "                          the feasible gain (default 0 in lockstep, 1 in realtime)\n"
        "  --wait-state S          how long to wait for the first state (default 10)\n"
        "  --lockstep-timeout S    lockstep: no state for S wall seconds -> stale_state (default 2)\n"
        "  --period-us US          tick period (default 1000)\n"
        "  --lcm-url URL           LCM provider (default: $LCM_DEFAULT_URL or LCM's default)\n"
        "  --transport lcm|can     state and commands over LCM (default) or SocketCAN; status,\n"
        "                          setpoint and config always go out on LCM\n"
        "  --iface NAME            CAN interface (default vcan0)\n"
        "  --can classic|fd        CAN frame set (default fd; firmware/can/rcs.dbc)\n"
        "Faults and limits (firmware/core/fw_limits.h):\n"
        "  --arm-ticks N           consecutive fresh ticks in armed before running (default 10)\n"
        "  --joint-margin-rad M    joint_limit beyond [q_min - M, q_max + M] (default 0.05)\n"
        "  --velocity-margin F     velocity_limit beyond qd_max (1 + F) (default 0.1)\n"
        "  --torque-limit-ms MS    torque_limit when the tau_max clamp acts on a joint longer (default 50)\n"
        "  --torque-rate-max-nm-s R[,R..]  torque rate limit, clamped and counted (default 0: off;\n"
        "                          e.g. 2000 for arm2 = tau_max / 25 ms)\n"
        "  --link-window-ticks N   link-quality window (default 1000)\n"
        "  --link-quality-min Q    link_quality when the share of fresh states over the full\n"
        "                          window is below Q (default 0.5; 0: off)\n"
        "  --overrun-budget N      overrun_budget beyond N overruns in 1000 ticks (-1: off; default 10\n"
        "                          for a real-time thread (SCHED_FIFO/RR: --rt granted, or started\n"
        "                          so), off for a normal thread, whose overruns are still counted)\n"
        "  --frozen-ticks N        frozen_state when N states in a row carry a bit-identical q while\n"
        "                          the measured qd integrates to more than --frozen-motion-rad over\n"
        "                          them (defaults 20 and 0.001 rad; 0: off)\n"
        "  --safe-ramp-ticks N     arms: the fault ramps the torque to zero over N ticks (default 100)\n"
        "  --safe-damping-nm-s-rad D[,D..]  arms: damping -D qd during the ramp (default 0.5 for\n"
        "                          arm2, 20 for serial arms)\n"
        "  A latched fault is left only by a message on CTRL_RESET (rcs.ctrl_reset_t).\n"
        "Real time (realtime clock):\n"
        "  --rt                    SCHED_FIFO at --rt-priority, mlockall, affinity --cpu; what was\n"
        "                          granted is printed and published on CTRL_CONFIG (rt_*)\n"
        "  --rt-priority P         SCHED_FIFO priority (default 80)\n"
        "  --cpu N                 pin to CPU N\n"
        "  --require-rt            refuse to start (exit 5) unless all of it was granted (implies --rt)\n"
        "  --inject-compute-us US  test hook: busy-wait US microseconds in every tick (default 0)\n"
        "  --timing-out FILE       write the period-error and compute histograms (1 us bins) and the\n"
        "                          run's figures as JSON at exit (make soak)\n"
        "  --quiet                 no summary on stderr\n"
        "Exit status: 0 run completed without fault, 2 bad arguments or files, 3 fault, 4 LCM error,\n"
        "5 --require-rt and real time not granted.\n");
}

static int die(const char *msg)
{
    fprintf(stderr, "rcs-fw: %s\n", msg);
    return 2;
}

/* A config file holds the same options: numbers, [lists] or words. */
static int load_config(const char *path, char *err, size_t errlen)
{
    if (fw_pf_load(&g_config_pf, path, err, errlen)) return -1;
    for (int i = 0; i < g_config_pf.count; ++i) {
        const fw_pf_entry *e = &g_config_pf.e[i];
        char val[200] = "", what[256];
        if (e->is_string) snprintf(val, sizeof val, "%s", e->str);
        else
            for (int k = 0; k < e->count; ++k) {
                size_t len = strlen(val);
                snprintf(val + len, sizeof val - len, "%s%.17g", k ? "," : "", e->v[k]);
            }
        if (!strcmp(e->key, "config") || fw_setup_option(&g_s, e->key, val, what, sizeof what)) {
            snprintf(err, errlen, "%s:%d: %s", path, e->line, !strcmp(e->key, "config") ? "config files do not nest" : what);
            return -1;
        }
    }
    return 0;
}

/* The robot file, then the configuration from the options. */
static int setup(char *err, size_t errlen)
{
    if (!g_s.opt.robot[0]) { snprintf(err, errlen, "--robot FILE is required (see --help)"); return -1; }
    if (fw_robot_load(g_s.opt.robot, &g_s.model, err, errlen)) return -1;
    return fw_setup_build(&g_s, err, errlen);
}

/* The summary on stderr: what the configuration and the gain design found. */
static void print_setup(void)
{
    const fw_options *o = &g_s.opt;
    const fw_ctrl_config *c = &g_s.cfg;
    const fw_traj *tr = g_s.exc;
    if (tr)
        fprintf(stderr, "rcs-fw: %s excitation %s: %d series x %d harmonics, period %g s, %d cycle(s), run %g s\n",
                g_s.exc_is_tension ? "tension" : "joint", o->excitation, tr->n, tr->fourier.harmonics,
                2.0 * 3.14159265358979323846 / tr->fourier.wf_rad_s, tr->fourier.cycles, o->duration_s);
    if (c->kind == FW_CTRL_TENDON) {
        const fw_tendon_params *t = &c->tendon;
        fprintf(stderr, "rcs-fw: %s %s of %s%d, kp %.1f kd %.1f ki %.1f, tensions in [%g, %g] N, "
                "fault after %d saturated ticks or |e| > %g deg\n", g_s.model.name, o->controller,
                t->output == FW_TENDON_GAMMA ? "gamma" : "alpha", t->output == FW_TENDON_GAMMA ? 0 : t->output + 1,
                t->kp, t->kd, t->ki, t->f_min_n, t->f_max_n, t->pin_limit_ticks, o->e_max_deg);
        return;
    }
    const fw_smc_params *p = &c->smc;
    const fw_smc_bound *b = &g_s.bound;
    if (c->kind == FW_CTRL_CTC) {
        fprintf(stderr, "rcs-fw: %s ctc, kp %.1f kd %.1f (joint 1), %s trajectory over %g s\n", g_s.model.name,
                c->ctc.kp[0], c->ctc.kd[0], c->traj.shape == FW_TRAJ_QUINTIC ? "quintic" : c->traj.shape == FW_TRAJ_FOURIER ? "fourier" : "cubic",
                c->traj.tf_s);
        return;
    }
    const double K = p->K[0], margin = g_s.sampled_margin, limit = g_s.sampled_limit;
    fprintf(stderr, "rcs-fw: %s %s, K bound (13) = %.1f rad/s^2 (beta %.3f, da_max %.2f, |u_eq| %.2f, D %.3f)\n",
            g_s.model.name, o->controller, b->K_bound, b->beta_max, b->delta_a_max, b->u_eq_max, b->D_max);
    fprintf(stderr, "rcs-fw: sampled-data check at Ts = %g s, delay %d tick(s): K = %.1f gives Ts K lambda_max / Phi "
            "= %.3f, limit %.3f (%s; lambda_max(H^-1 H^) = %.3f, stable below K = %.1f)\n", p->Ts_s, g_s.delay_ticks, K,
            margin, limit, margin < limit ? "stable" : "UNSTABLE: the boundary layer will chatter", b->lambda_max,
            limit * g_s.phi_min / (p->Ts_s * b->lambda_max));
}

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void sleep_until(int64_t t_ns)
{
    struct timespec ts = {.tv_sec = (time_t)(t_ns / 1000000000LL), .tv_nsec = (long)(t_ns % 1000000000LL)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {}
}

static void publish_status(void)
{
    fw_status_extra x = {
        .robot = g_s.model.name, .controller = g_s.opt.controller, .clock_mode = g_s.opt.clock,
        .wall_us = now_ns() / 1000, .overruns = g_overruns,
        .period_p50_us = fw_hist_quantile(&g_period_hist, 0.5),
        .period_p99_us = fw_hist_quantile(&g_period_hist, 0.99),
        .period_p999_us = fw_hist_quantile(&g_period_hist, 0.999),
        .period_max_us = g_period_hist.max_us,
        .compute_p50_us = fw_hist_quantile(&g_compute_hist, 0.5),
        .compute_p99_us = fw_hist_quantile(&g_compute_hist, 0.99),
        .compute_p999_us = fw_hist_quantile(&g_compute_hist, 0.999),
        .compute_max_us = g_compute_hist.max_us,
    };
    fw_lcm_publish_status(&g_s.data, &g_port, &x);
}

static void publish_config(void)
{
    fw_lcm_publish_config(g_s.model.name, g_s.opt.controller, g_s.pcount, g_s.pnames, g_s.pvalues, g_s.data.last.t_s);
}

/* Everything a tick does after the state is in hand. Returns 1 when the run is over. */
static int tick(const fw_state *fresh, int64_t wake_ns)
{
    fw_command cmd;
    const fw_run_state before = g_s.data.state;
    const int64_t refused = g_s.data.resets_refused;
    /* an explicit reset (CTRL_RESET) acts before this tick's state */
    for (int r = fw_lcm_take_resets(g_over_can); r > 0; --r) fw_ctrl_reset(&g_s.cfg, &g_s.data);
    const fw_run_state after_reset = g_s.data.state;
    /* the transport's controller went bus-off since the last tick (CAN error
     * frame): latched before the law runs, this tick already answers safe */
    if (g_port.c.bus_off_events > g_bus_off_seen) {
        g_bus_off_seen = g_port.c.bus_off_events;
        fw_ctrl_fault(&g_s.data, FW_FAULT_BUS_OFF);
    }
    const int have = fw_ctrl_tick(&g_s.cfg, &g_s.data, fresh, &cmd);
    if (have) {
        g_port.send_command(&g_port, &cmd);
        if (g_s.cfg.kind == FW_CTRL_TENDON) fw_lcm_publish_tendon_setpoint(&g_s.data, g_s.cfg.tendon.output);
        else fw_lcm_publish_setpoint(&g_s.data, g_s.model.n);
    }
    if (g_s.opt.inject_compute_us > 0.0) {   /* test hook: burn compute time */
        const int64_t until = wake_ns + (int64_t)(g_s.opt.inject_compute_us * 1e3);
        while (now_ns() < until) {}
    }
    fw_hist_add(&g_compute_hist, (double)(now_ns() - wake_ns) * 1e-3);
    rcs_fw_tick = (unsigned long long)g_s.data.ticks;
    rcs_fw_steady = g_s.data.state == FW_RUN_RUNNING && g_s.data.ticks > WARMUP_TICKS;
    if (g_s.data.state != before || after_reset != before || g_s.data.resets_refused != refused ||
        g_s.data.ticks % STATUS_EVERY_TICKS == 0)
        publish_status();
    if (g_s.data.ticks % CONFIG_EVERY_TICKS == 0) publish_config();
    return have && fw_ctrl_plant_time_reached(fresh, g_s.opt.duration_s);
}

/* Waits for the first state, announcing the configuration every 100 ms (the
 * simulator starts when it sees CTRL_CONFIG). */
static int wait_first_state(fw_state *s)
{
    const int64_t t_end = now_ns() + (int64_t)(g_s.opt.wait_state_s * 1e9);
    while (now_ns() < t_end) {
        publish_config();
        publish_status();
        if (g_port.poll_state(&g_port, s, 100000)) return 1;
    }
    return 0;
}

static int run_lockstep(void)
{
    fw_state s;
    if (!wait_first_state(&s)) return -1;
    int64_t wake = now_ns();
    for (;;) {
        if (tick(&s, wake)) return 0;
        int got = 0;
        const int64_t deadline = now_ns() + (int64_t)(g_s.opt.lockstep_timeout_s * 1e9);
        while (!got && now_ns() < deadline) got = g_port.poll_state(&g_port, &s, 100000);
        wake = now_ns();
        if (!got) {                      /* the plant is gone: latch, answer once, stop */
            fw_ctrl_fault(&g_s.data, FW_FAULT_STALE_STATE);
            tick(NULL, wake);
            return 0;
        }
    }
}

static int run_realtime(void)
{
    fw_state s;
    const int64_t period = (int64_t)g_s.opt.period_us * 1000;
#ifdef __linux__
    /* The default 50 us timer slack of a normal thread would be added to every wake-up. */
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
#endif
    if (!wait_first_state(&s)) return -1;
    /* Tick half a period after the states arrive: the most room for jitter on
     * either side when the plant ticks on its own 1 kHz clock. */
    const int64_t t0 = now_ns() + period / 2;
    int64_t k = 0;
    int have = 1;
    for (;;) {
        const int64_t deadline = t0 + k * period;
        sleep_until(deadline);
        const int64_t wake = now_ns();
        fw_hist_add(&g_period_hist, (double)(wake - deadline) * 1e-3);
        if (k > 0) have = g_port.poll_state(&g_port, &s, 0);
        tick(have ? &s : NULL, wake);
        if ((double)(wake - t0) * 1e-9 >= g_s.opt.duration_s) return 0;
        ++k;
        const int64_t end = now_ns();
        if (end >= t0 + (k + 1) * period) {   /* missed a whole period: skip to the next deadline */
            g_overruns++;
            const fw_run_state st = g_s.data.state;
            fw_ctrl_overrun(&g_s.cfg, &g_s.data);    /* overrun_budget: counted in a 1000-tick window */
            if (g_s.data.state != st) publish_status();
            k = (end - t0) / period + 1;
        }
    }
}

/* --rt: what was asked and what the kernel granted (published on CTRL_CONFIG
 * as rt_*: 1 granted, -errno denied, 0 not asked). */
static const char *errno_name(int e)
{
    switch (e) {
    case EPERM: return "EPERM";
    case EINVAL: return "EINVAL";
    case ENOMEM: return "ENOMEM";
    case EAGAIN: return "EAGAIN";
    case ESRCH: return "ESRCH";
    case ENOSYS: return "ENOSYS";
    default: return "error";
    }
}

static void param_update(const char *name, double v)
{
    for (int i = 0; i < g_s.pcount; ++i)
        if (!strcmp(g_s.pnames[i], name)) g_s.pvalues[i] = v;
}

static int rt_setup(char *report, size_t len)
{
    const fw_options *o = &g_s.opt;
    int fifo = 0, lock = 0, aff = 0, all = 1;
    size_t k = 0;
    report[0] = '\0';
    if (o->rt) {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = o->rt_priority;
        fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0 ? 1 : -errno;
        k += (size_t)snprintf(report + k, len - k, "SCHED_FIFO %d %s%s", o->rt_priority, fifo > 0 ? "granted" : "denied: ",
                              fifo > 0 ? "" : errno_name(-fifo));
        lock = mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 1 : -errno;
        if (k < len) k += (size_t)snprintf(report + k, len - k, ", mlockall %s%s", lock > 0 ? "granted" : "denied: ",
                                           lock > 0 ? "" : errno_name(-lock));
        all = fifo > 0 && lock > 0;
    }
    if (o->cpu >= 0) {
#ifdef __linux__
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(o->cpu, &set);
        aff = sched_setaffinity(0, sizeof set, &set) == 0 ? 1 : -errno;
#else
        aff = -ENOSYS;
#endif
        if (k < len) k += (size_t)snprintf(report + k, len - k, "%saffinity cpu %d %s%s", k ? ", " : "", o->cpu,
                                           aff > 0 ? "granted" : "denied: ", aff > 0 ? "" : errno_name(-aff));
        all = all && aff > 0;
    }
    if (!o->rt && o->cpu < 0) snprintf(report, len, "not requested (normal scheduling)");
    fw_setup_param(&g_s, "rt_requested", 0, o->rt ? 1.0 : 0.0);
    fw_setup_param(&g_s, "rt_priority", 0, o->rt ? (double)o->rt_priority : 0.0);
    fw_setup_param(&g_s, "rt_fifo_granted", 0, (double)fifo);
    fw_setup_param(&g_s, "rt_mlockall_granted", 0, (double)lock);
    fw_setup_param(&g_s, "rt_cpu", 0, (double)o->cpu);
    fw_setup_param(&g_s, "rt_affinity_granted", 0, (double)aff);
    fw_setup_param(&g_s, "rt_all_granted", 0, (o->rt || o->cpu >= 0) && all ? 1.0 : 0.0);
    /* a real-time thread however it became one (--rt, or started under SCHED_FIFO/RR) */
    const int policy = sched_getscheduler(0);
    const int rt_thread = policy == SCHED_FIFO || policy == SCHED_RR;
    fw_setup_param(&g_s, "rt_thread", 0, rt_thread ? 1.0 : 0.0);
    if (o->overrun_budget == -2) {           /* a deadline budget needs a real-time thread */
        g_s.cfg.overrun_budget = rt_thread ? FW_DEFAULT_OVERRUN_BUDGET : -1;
        param_update("overrun_budget", (double)g_s.cfg.overrun_budget);
    }
    return all ? 0 : -1;
}

static void hist_json(FILE *f, const char *name, const fw_hist *h)
{
    fprintf(f, "  \"%s\": {\"count\": %llu, \"p50\": %.3f, \"p99\": %.3f, \"p999\": %.3f, \"max\": %.3f, "
            "\"bin_us\": 1, \"bins\": [", name, (unsigned long long)h->count, fw_hist_quantile(h, 0.5),
            fw_hist_quantile(h, 0.99), fw_hist_quantile(h, 0.999), h->max_us);
    int first = 1;
    for (int b = 0; b <= FW_HIST_BINS; ++b) {
        if (!h->bin[b]) continue;
        fprintf(f, "%s[%d, %u]", first ? "" : ", ", b, (unsigned)h->bin[b]);
        first = 0;
    }
    fprintf(f, "]}");
}

/* --timing-out: what make soak reports, written once at exit. */
static void write_timing(const char *rt_report)
{
    FILE *f = fopen(g_s.opt.timing_out, "w");
    if (!f) { fprintf(stderr, "rcs-fw: cannot write %s: %s\n", g_s.opt.timing_out, strerror(errno)); return; }
    fprintf(f, "{\n  \"robot\": \"%s\", \"controller\": \"%s\", \"clock\": \"%s\", \"period_us\": %d,\n",
            g_s.model.name, g_s.opt.controller, g_s.opt.clock, g_s.opt.period_us);
    fprintf(f, "  \"rt\": \"%s\",\n  \"state\": \"%s\", \"fault_reason\": \"%s\", \"fault_tick\": %lld, "
            "\"overrun_budget\": %d,\n", rt_report, fw_run_state_name(g_s.data.state), fw_fault_name(g_s.data.fault),
            g_s.data.state == FW_RUN_FAULT ? (long long)g_s.data.fault_tick : 0LL, g_s.cfg.overrun_budget);
    fprintf(f, "  \"ticks\": %lld, \"fresh_ticks\": %lld, \"bridged_ticks\": %lld, \"overruns\": %lld, "
            "\"link_quality_last_window\": %.6f, \"link_quality_run\": %.6f,\n",
            (long long)g_s.data.ticks, (long long)g_s.data.fresh_ticks, (long long)g_s.data.bridged_ticks,
            (long long)g_overruns, fw_ctrl_link_quality(&g_s.data),
            g_s.data.ticks ? (double)g_s.data.fresh_ticks / (double)g_s.data.ticks : 1.0);
    fprintf(f, "  \"states_received\": %lld, \"commands_sent\": %lld, \"torque_clamps\": %lld, "
            "\"torque_rate_clamps\": %lld,\n", (long long)g_port.c.states_received, (long long)g_port.c.commands_sent,
            (long long)g_s.data.torque_clamps, (long long)g_s.data.torque_rate_clamps);
    hist_json(f, "period_err_us", &g_period_hist);
    fprintf(f, ",\n");
    hist_json(f, "compute_us", &g_compute_hist);
    fprintf(f, "\n}\n");
    fclose(f);
}

int main(int argc, char **argv)
{
    char err[512];
    fw_setup_defaults(&g_s);
    g_s.load_excitation = fw_excitation_load;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { usage(stdout); return 0; }
        if (!strcmp(argv[i], "--config")) {
            if (i + 1 >= argc) return die("--config needs a FILE");
            if (load_config(argv[++i], err, sizeof err)) return die(err);
        }
    }
    for (int i = 1; i < argc; ++i) {
        if (strncmp(argv[i], "--", 2) != 0) { snprintf(err, sizeof err, "unexpected argument '%s' (see --help)", argv[i]); return die(err); }
        const char *key = argv[i] + 2;
        if (!strcmp(key, "config")) { ++i; continue; }
        if (!strcmp(key, "quiet")) { g_s.opt.quiet = 1; continue; }
        if (!strcmp(key, "rt")) { g_s.opt.rt = 1; continue; }
        if (!strcmp(key, "require-rt")) { g_s.opt.require_rt = 1; continue; }
        if (i + 1 >= argc) { snprintf(err, sizeof err, "--%s needs a value", key); return die(err); }
        if (fw_setup_option(&g_s, key, argv[++i], err, sizeof err)) return die(err);
    }
    if (setup(err, sizeof err)) return die(err);
    if (!g_s.opt.quiet) print_setup();
    if (g_s.opt.require_rt) g_s.opt.rt = 1;
    static char rt[256];
    if (g_s.opt.rt || g_s.opt.cpu >= 0) {
        const int ok = rt_setup(rt, sizeof rt) == 0;
        if (!g_s.opt.quiet || (!ok && g_s.opt.require_rt)) fprintf(stderr, "rcs-fw: rt: %s\n", rt);
        if (!ok && g_s.opt.require_rt) {
            fprintf(stderr, "rcs-fw: --require-rt: real time not granted, not starting (run as root, or give the "
                    "process CAP_SYS_NICE and CAP_IPC_LOCK, or rtprio/memlock limits in limits.conf)\n");
            return 5;
        }
    } else {
        rt_setup(rt, sizeof rt);             /* publishes rt_requested = 0 */
    }
    const int over_can = !strcmp(g_s.opt.transport, "can");
    g_over_can = over_can;
    if (fw_lcm_open(g_s.opt.lcm_url[0] ? g_s.opt.lcm_url : NULL, g_s.model.n, over_can ? NULL : &g_port)) {
        fprintf(stderr, "rcs-fw: cannot open LCM (%s)\n", g_s.opt.lcm_url[0] ? g_s.opt.lcm_url : "default URL");
        return 4;
    }
    if (over_can) {
        fw_can_cfg cc;
        memset(&cc, 0, sizeof cc);
        cc.robot = g_s.model.kind == FW_ROBOT_ARM2 ? FW_CAN_ROBOT_ARM2
                 : g_s.model.kind == FW_ROBOT_XJOINT ? FW_CAN_ROBOT_XJOINT : FW_CAN_ROBOT_PUMA560;
        cc.variant = !strcmp(g_s.opt.can_variant, "fd") ? FW_CAN_FDBUS : FW_CAN_CLASSIC;
        cc.n_joints = g_s.model.n;
        cc.n_tendons = g_s.model.kind == FW_ROBOT_XJOINT ? 2 : 0;
        cc.period_s = g_s.cfg.period_s;
        if (fw_can_port_open(g_s.opt.iface, &cc, &g_port, err, sizeof err)) {
            fprintf(stderr, "rcs-fw: %s\n", err);
            fw_lcm_close();
            return 4;
        }
    }
    fw_hist_reset(&g_period_hist);
    fw_hist_reset(&g_compute_hist);
    const int r = !strcmp(g_s.opt.clock, "lockstep") ? run_lockstep() : run_realtime();
    rcs_fw_steady = 0;
    if (r != 0) {
        fprintf(stderr, "rcs-fw: no state on ARM_STATE within %g s\n", g_s.opt.wait_state_s);
        fw_lcm_close();
        return 3;
    }
    publish_config();
    publish_status();
    if (g_s.opt.timing_out[0]) write_timing(rt);
    if (!g_s.opt.quiet)
        fprintf(stderr, "rcs-fw: %s after %lld ticks (%lld fresh, %lld bridged), states %lld ok / %lld malformed / "
                "%lld rejected, %lld torque clamps, %lld torque rate clamps, period error p50 %.1f p99 %.1f p99.9 %.1f "
                "max %.1f us, compute p50 %.1f p99 %.1f p99.9 %.1f max %.1f us, overruns %lld, resets %lld accepted / "
                "%lld refused%s%s\n",
                fw_run_state_name(g_s.data.state), (long long)g_s.data.ticks, (long long)g_s.data.fresh_ticks,
                (long long)g_s.data.bridged_ticks, (long long)g_port.c.states_received,
                (long long)g_port.c.states_malformed, (long long)g_port.c.states_rejected,
                (long long)g_s.data.torque_clamps, (long long)g_s.data.torque_rate_clamps,
                fw_hist_quantile(&g_period_hist, 0.5), fw_hist_quantile(&g_period_hist, 0.99),
                fw_hist_quantile(&g_period_hist, 0.999), g_period_hist.max_us,
                fw_hist_quantile(&g_compute_hist, 0.5), fw_hist_quantile(&g_compute_hist, 0.99),
                fw_hist_quantile(&g_compute_hist, 0.999), g_compute_hist.max_us, (long long)g_overruns,
                (long long)g_s.data.resets_accepted, (long long)g_s.data.resets_refused,
                g_s.data.state == FW_RUN_FAULT ? ", fault " : "", fw_fault_name(g_s.data.fault));
    if (!g_s.opt.quiet && over_can)
        fprintf(stderr, "rcs-fw: CAN frames refused: %lld bad ID, %lld bad DLC, %lld bad range, %lld repeated, "
                "%lld stale, %lld other; %lld lost in the kernel, %lld incomplete sets\n",
                (long long)g_port.c.frames_bad_id, (long long)g_port.c.frames_bad_dlc,
                (long long)g_port.c.frames_bad_range, (long long)g_port.c.frames_repeated,
                (long long)g_port.c.frames_stale, (long long)g_port.c.frames_other,
                (long long)g_port.c.frames_lost_kernel, (long long)g_port.c.sets_dropped);
    fw_lcm_close();
    return g_s.data.state == FW_RUN_FAULT ? 3 : 0;
}
