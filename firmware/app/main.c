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
#include "lcm_link.h"
#include "param_file.h"
#include "robot_load.h"

/* Read by tests/unit/heap_probe.c (LD_PRELOAD) through the dynamic symbol
 * table: heap calls are counted only while rcs_fw_steady is set. */
volatile unsigned long long rcs_fw_tick;
volatile int rcs_fw_steady;

#define WARMUP_TICKS 200
#define STATUS_EVERY_TICKS 100
#define CONFIG_EVERY_TICKS 1000

enum { GAIN_PAPER = 0, GAIN_FEASIBLE = 1, GAIN_VALUE = 2 };

typedef struct {
    char robot[256];
    char controller[32];
    double alpha, C[FW_MAX_JOINTS], Phi[FW_MAX_JOINTS], KI[FW_MAX_JOINTS];
    int nC, nPhi, nKI;
    double kp[FW_MAX_JOINTS], kd[FW_MAX_JOINTS];
    int nkp, nkd;
    double ki_out;                   /* tendon_ctc: integral gain of eq. (7) */
    int output;                      /* tendon_ctc: FW_TENDON_GAMMA or joint index */
    double f_min_n, f_max_n, pin_ms, e_max_deg;
    double tensions[FW_MAX_JOINTS];  /* tendon_open_loop */
    int ntensions;
    char traj[16];
    char excitation[256];            /* --trajectory fourier: the .exc file */
    int cycles;                      /* periods of the excitation played */
    int duration_set;
    char from_pose[32], to_pose[32];
    int gain_mode;
    double K_value;
    double D_bound;
    int D_set;
    double from[FW_MAX_JOINTS], to[FW_MAX_JOINTS];
    int nfrom, nto, from_xy, to_xy, elbow_positive;
    double tf_s;
    char clock[16];
    double duration_s;
    int stale_ticks;
    int delay_ticks;                 /* -1: by clock (0 lockstep, 1 realtime) */
    double wait_state_s;
    double lockstep_timeout_s;
    int period_us;
    char lcm_url[256];
    char transport[8], iface[32], can_variant[8];
    int quiet;
    /* faults and limits (fw_limits.h) */
    int arm_ticks;
    double joint_margin_rad, velocity_margin, torque_limit_ms;
    double tau_rate[FW_MAX_JOINTS];
    int ntau_rate;                   /* 0: the default */
    int link_window_ticks;
    double link_quality_min;
    int overrun_budget;
    int frozen_ticks;
    double frozen_motion_rad;
    int safe_ramp_ticks;
    double safe_damping[FW_MAX_JOINTS];
    int nsafe_damping;               /* 0: the robot's default */
    /* real time */
    int rt, require_rt, rt_priority, cpu;
    double inject_compute_us;        /* test hook: busy time added to every tick */
    char timing_out[256];            /* --timing-out FILE: the histograms as JSON at exit */
} options;

static options g_opt;
static fw_model g_model;
static fw_ctrl_config g_cfg;
static fw_ctrl_data g_data;
static fw_port g_port;
static fw_hist g_period_hist, g_compute_hist;
static int64_t g_overruns;
static int64_t g_bus_off_seen;        /* bus_off_events already faulted on */
static fw_pf g_config_pf;
static fw_traj g_exc_tension;        /* tendon robot: the tension series (kind = tension) */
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
        "  --duration S            run length in plant seconds after the first state (default 4)\n"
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

/* "a,b,c" into v (at most FW_MAX_JOINTS finite numbers). */
static int parse_list(const char *s, double *v, int *count)
{
    int k = 0;
    const char *p = s;
    while (*p) {
        if (k == FW_MAX_JOINTS) return -1;
        char *end = NULL;
        errno = 0;
        double x = strtod(p, &end);
        if (end == p || errno == ERANGE || !isfinite(x)) return -1;
        v[k++] = x;
        if (*end == ',') p = end + 1;
        else if (*end == '\0') p = end;
        else return -1;
        if (*end == ',' && *p == '\0') return -1;
    }
    *count = k;
    return k > 0 ? 0 : -1;
}

static int parse_number(const char *s, double *x)
{
    int k = 0;
    double v[FW_MAX_JOINTS];
    if (parse_list(s, v, &k) || k != 1) return -1;
    *x = v[0];
    return 0;
}

/* One option, from the command line or the config file. */
static int set_option(const char *key, const char *val, char *err, size_t errlen)
{
    options *o = &g_opt;
    double x = 0.0;
#define BAD(what) do { snprintf(err, errlen, "bad value '%s' for --%s: %s", val, key, what); return -1; } while (0)
    if (!strcmp(key, "robot")) snprintf(o->robot, sizeof o->robot, "%s", val);
    else if (!strcmp(key, "controller")) {
        if (strcmp(val, "smc_sgn") && strcmp(val, "smc_sat") && strcmp(val, "smc_pi_sat") && strcmp(val, "ctc") &&
            strcmp(val, "tendon_ctc") && strcmp(val, "tendon_open_loop"))
            BAD("expected smc_sgn, smc_sat, smc_pi_sat, ctc, tendon_ctc or tendon_open_loop");
        snprintf(o->controller, sizeof o->controller, "%s", val);
    } else if (!strcmp(key, "alpha")) {
        if (parse_number(val, &o->alpha) || !(o->alpha > 0)) BAD("expected a number > 0");
    } else if (!strcmp(key, "C")) {
        if (parse_list(val, o->C, &o->nC)) BAD("expected numbers a,b,..");
    } else if (!strcmp(key, "phi")) {
        if (parse_list(val, o->Phi, &o->nPhi)) BAD("expected numbers a,b,..");
    } else if (!strcmp(key, "ki")) {
        if (parse_list(val, o->KI, &o->nKI)) BAD("expected numbers a,b,..");
    } else if (!strcmp(key, "kp")) {
        if (parse_list(val, o->kp, &o->nkp)) BAD("expected numbers a,b,..");
    } else if (!strcmp(key, "kd")) {
        if (parse_list(val, o->kd, &o->nkd)) BAD("expected numbers a,b,..");
    } else if (!strcmp(key, "output")) {
        if (!strcmp(val, "gamma")) o->output = FW_TENDON_GAMMA;
        else if (!strncmp(val, "alpha", 5) && val[5] >= '1' && val[5] <= '7' && val[6] == '\0') o->output = val[5] - '1';
        else BAD("expected alpha1 .. alpha7 or gamma");
    } else if (!strcmp(key, "tensions")) {
        if (parse_list(val, o->tensions, &o->ntensions) || o->ntensions != 2 || !(o->tensions[0] >= 0) ||
            !(o->tensions[1] >= 0))
            BAD("expected two tensions >= 0 (tendons only pull)");
    } else if (!strcmp(key, "ki-out") || !strcmp(key, "ki_out")) {
        if (parse_number(val, &o->ki_out) || !(o->ki_out >= 0)) BAD("expected a number >= 0");
    } else if (!strcmp(key, "f-min") || !strcmp(key, "f_min")) {
        if (parse_number(val, &o->f_min_n) || !(o->f_min_n >= 0)) BAD("expected a number >= 0");
    } else if (!strcmp(key, "f-max") || !strcmp(key, "f_max")) {
        if (parse_number(val, &o->f_max_n) || !(o->f_max_n > 0)) BAD("expected a number > 0");
    } else if (!strcmp(key, "pin-ms") || !strcmp(key, "pin_ms")) {
        if (parse_number(val, &o->pin_ms) || !(o->pin_ms >= 0)) BAD("expected a number >= 0");
    } else if (!strcmp(key, "e-max-deg") || !strcmp(key, "e_max_deg")) {
        if (parse_number(val, &o->e_max_deg) || !(o->e_max_deg > 0)) BAD("expected a number > 0");
    } else if (!strcmp(key, "traj") || !strcmp(key, "trajectory")) {
        if (strcmp(val, "cubic") && strcmp(val, "quintic") && strcmp(val, "fourier")) BAD("expected cubic, quintic or fourier");
        snprintf(o->traj, sizeof o->traj, "%s", val);
    } else if (!strcmp(key, "excitation")) {
        if (!val[0] || strlen(val) >= sizeof o->excitation) BAD("expected a file name");
        snprintf(o->excitation, sizeof o->excitation, "%s", val);
    } else if (!strcmp(key, "cycles")) {
        if (parse_number(val, &x) || x < 1 || x > 100000 || x != floor(x)) BAD("expected an integer in [1, 100000]");
        o->cycles = (int)x;
    } else if (!strcmp(key, "from-pose") || !strcmp(key, "from_pose")) {
        snprintf(o->from_pose, sizeof o->from_pose, "%s", val);
        o->nfrom = 0;
    } else if (!strcmp(key, "to-pose") || !strcmp(key, "to_pose")) {
        snprintf(o->to_pose, sizeof o->to_pose, "%s", val);
        o->nto = 0;
    } else if (!strcmp(key, "gain")) {
        if (!strcmp(val, "paper")) o->gain_mode = GAIN_PAPER;
        else if (!strcmp(val, "feasible")) o->gain_mode = GAIN_FEASIBLE;
        else if (!parse_number(val, &o->K_value) && o->K_value > 0) o->gain_mode = GAIN_VALUE;
        else BAD("expected paper, feasible or a number > 0");
    } else if (!strcmp(key, "d-bound") || !strcmp(key, "d_bound")) {
        if (parse_number(val, &o->D_bound) || !(o->D_bound >= 0)) BAD("expected a number >= 0");
        o->D_set = 1;
    } else if (!strcmp(key, "from-xy") || !strcmp(key, "from_xy") || !strcmp(key, "from-q") || !strcmp(key, "from_q")) {
        if (parse_list(val, o->from, &o->nfrom)) BAD("expected numbers a,b,..");
        o->from_xy = strstr(key, "xy") != NULL;
        o->from_pose[0] = '\0';
    } else if (!strcmp(key, "to-xy") || !strcmp(key, "to_xy") || !strcmp(key, "to-q") || !strcmp(key, "to_q")) {
        if (parse_list(val, o->to, &o->nto)) BAD("expected numbers a,b,..");
        o->to_xy = strstr(key, "xy") != NULL;
        o->to_pose[0] = '\0';
    } else if (!strcmp(key, "elbow")) {
        if (!strcmp(val, "pos")) o->elbow_positive = 1;
        else if (!strcmp(val, "neg")) o->elbow_positive = 0;
        else BAD("expected pos or neg");
    } else if (!strcmp(key, "tf")) {
        if (parse_number(val, &o->tf_s) || !(o->tf_s > 0)) BAD("expected a number > 0");
    } else if (!strcmp(key, "clock")) {
        if (strcmp(val, "lockstep") && strcmp(val, "realtime")) BAD("expected lockstep or realtime");
        snprintf(o->clock, sizeof o->clock, "%s", val);
    } else if (!strcmp(key, "duration")) {
        if (parse_number(val, &o->duration_s) || !(o->duration_s > 0) || o->duration_s > 86400) BAD("expected 0 < S <= 86400");
        o->duration_set = 1;
    } else if (!strcmp(key, "stale-ticks") || !strcmp(key, "stale_ticks")) {
        if (parse_number(val, &x) || x < 0 || x > 10000 || x != floor(x)) BAD("expected an integer in [0, 10000]");
        o->stale_ticks = (int)x;
    } else if (!strcmp(key, "delay-ticks") || !strcmp(key, "delay_ticks")) {
        if (parse_number(val, &x) || x < 0 || x > 10 || x != floor(x)) BAD("expected an integer in [0, 10]");
        o->delay_ticks = (int)x;
    } else if (!strcmp(key, "wait-state") || !strcmp(key, "wait_state")) {
        if (parse_number(val, &o->wait_state_s) || !(o->wait_state_s > 0)) BAD("expected a number > 0");
    } else if (!strcmp(key, "lockstep-timeout") || !strcmp(key, "lockstep_timeout")) {
        if (parse_number(val, &o->lockstep_timeout_s) || !(o->lockstep_timeout_s > 0)) BAD("expected a number > 0");
    } else if (!strcmp(key, "period-us") || !strcmp(key, "period_us")) {
        if (parse_number(val, &x) || x < 100 || x > 100000 || x != floor(x)) BAD("expected an integer in [100, 100000]");
        o->period_us = (int)x;
    } else if (!strcmp(key, "lcm-url") || !strcmp(key, "lcm_url")) snprintf(o->lcm_url, sizeof o->lcm_url, "%s", val);
    else if (!strcmp(key, "transport")) {
        if (strcmp(val, "lcm") && strcmp(val, "can")) BAD("expected lcm or can");
        snprintf(o->transport, sizeof o->transport, "%s", val);
    } else if (!strcmp(key, "iface")) {
        if (!val[0] || strlen(val) >= sizeof o->iface) BAD("expected an interface name");
        snprintf(o->iface, sizeof o->iface, "%s", val);
    } else if (!strcmp(key, "can")) {
        if (strcmp(val, "classic") && strcmp(val, "fd")) BAD("expected classic or fd");
        snprintf(o->can_variant, sizeof o->can_variant, "%s", val);
    } else if (!strcmp(key, "arm-ticks") || !strcmp(key, "arm_ticks")) {
        if (parse_number(val, &x) || x < 0 || x > 100000 || x != floor(x)) BAD("expected an integer in [0, 100000]");
        o->arm_ticks = (int)x;
    } else if (!strcmp(key, "joint-margin-rad") || !strcmp(key, "joint_margin_rad")) {
        if (parse_number(val, &o->joint_margin_rad) || !(o->joint_margin_rad >= 0)) BAD("expected a number >= 0");
    } else if (!strcmp(key, "velocity-margin") || !strcmp(key, "velocity_margin")) {
        if (parse_number(val, &o->velocity_margin) || !(o->velocity_margin >= 0)) BAD("expected a number >= 0");
    } else if (!strcmp(key, "torque-limit-ms") || !strcmp(key, "torque_limit_ms")) {
        if (parse_number(val, &o->torque_limit_ms) || !(o->torque_limit_ms > 0)) BAD("expected a number > 0");
    } else if (!strcmp(key, "torque-rate-max-nm-s") || !strcmp(key, "torque_rate_max_nm_s")) {
        if (parse_list(val, o->tau_rate, &o->ntau_rate)) BAD("expected numbers a,b,..");
        for (int i = 0; i < o->ntau_rate; ++i) if (!(o->tau_rate[i] >= 0)) BAD("expected numbers >= 0 (0: off)");
    } else if (!strcmp(key, "link-window-ticks") || !strcmp(key, "link_window_ticks")) {
        if (parse_number(val, &x) || x < 1 || x > FW_WINDOW_MAX || x != floor(x)) BAD("expected an integer in [1, 16384]");
        o->link_window_ticks = (int)x;
    } else if (!strcmp(key, "link-quality-min") || !strcmp(key, "link_quality_min")) {
        if (parse_number(val, &o->link_quality_min) || !(o->link_quality_min >= 0) || o->link_quality_min > 1)
            BAD("expected a share in [0, 1]");
    } else if (!strcmp(key, "overrun-budget") || !strcmp(key, "overrun_budget")) {
        if (parse_number(val, &x) || x < -1 || x > FW_OVERRUN_WINDOW || x != floor(x)) BAD("expected an integer in [-1, 1000]");
        o->overrun_budget = (int)x;
    } else if (!strcmp(key, "frozen-ticks") || !strcmp(key, "frozen_ticks")) {
        if (parse_number(val, &x) || x != floor(x) || x < 0 || x > 100000) BAD("expected an integer in [0, 100000]");
        o->frozen_ticks = (int)x;
    } else if (!strcmp(key, "frozen-motion-rad") || !strcmp(key, "frozen_motion_rad")) {
        if (parse_number(val, &o->frozen_motion_rad) || !(o->frozen_motion_rad > 0) || !isfinite(o->frozen_motion_rad))
            BAD("expected a number > 0");
    } else if (!strcmp(key, "safe-ramp-ticks") || !strcmp(key, "safe_ramp_ticks")) {
        if (parse_number(val, &x) || x < 0 || x > 100000 || x != floor(x)) BAD("expected an integer in [0, 100000]");
        o->safe_ramp_ticks = (int)x;
    } else if (!strcmp(key, "safe-damping-nm-s-rad") || !strcmp(key, "safe_damping_nm_s_rad")) {
        if (parse_list(val, o->safe_damping, &o->nsafe_damping)) BAD("expected numbers a,b,..");
        for (int i = 0; i < o->nsafe_damping; ++i) if (!(o->safe_damping[i] >= 0)) BAD("expected numbers >= 0");
    } else if (!strcmp(key, "rt") || !strcmp(key, "require-rt") || !strcmp(key, "require_rt")) {
        int on;
        if (!strcmp(val, "1") || !strcmp(val, "true") || !strcmp(val, "yes")) on = 1;
        else if (!strcmp(val, "0") || !strcmp(val, "false") || !strcmp(val, "no")) on = 0;
        else BAD("expected 1 or 0");
        if (!strcmp(key, "rt")) o->rt = on;
        else o->require_rt = on;
    } else if (!strcmp(key, "rt-priority") || !strcmp(key, "rt_priority")) {
        if (parse_number(val, &x) || x < 1 || x > 99 || x != floor(x)) BAD("expected an integer in [1, 99]");
        o->rt_priority = (int)x;
    } else if (!strcmp(key, "cpu")) {
        if (parse_number(val, &x) || x < 0 || x > 1023 || x != floor(x)) BAD("expected a CPU number in [0, 1023]");
        o->cpu = (int)x;
    } else if (!strcmp(key, "timing-out") || !strcmp(key, "timing_out")) {
        if (!val[0] || strlen(val) >= sizeof o->timing_out) BAD("expected a file name");
        snprintf(o->timing_out, sizeof o->timing_out, "%s", val);
    } else if (!strcmp(key, "inject-compute-us") || !strcmp(key, "inject_compute_us")) {
        if (parse_number(val, &o->inject_compute_us) || !(o->inject_compute_us >= 0) || o->inject_compute_us > 1e6)
            BAD("expected microseconds in [0, 1e6]");
    }
    else {
        snprintf(err, errlen, "unknown option --%s (see --help)", key);
        return -1;
    }
    return 0;
#undef BAD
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
        if (!strcmp(e->key, "config") || set_option(e->key, val, what, sizeof what)) {
            snprintf(err, errlen, "%s:%d: %s", path, e->line, !strcmp(e->key, "config") ? "config files do not nest" : what);
            return -1;
        }
    }
    return 0;
}

static void defaults(void)
{
    options *o = &g_opt;
    memset(o, 0, sizeof *o);
    snprintf(o->controller, sizeof o->controller, "smc_pi_sat");
    o->alpha = 0.1;
    o->C[0] = 5.0; o->nC = 1;
    o->Phi[0] = 0.5; o->nPhi = 1;
    o->KI[0] = 75.0; o->nKI = 1;
    o->gain_mode = GAIN_FEASIBLE;
    o->kp[0] = 400.0; o->nkp = 1;
    o->kd[0] = 40.0; o->nkd = 1;
    o->output = 1;
    o->f_min_n = 10.0;
    o->f_max_n = 60.0;
    o->pin_ms = 50.0;
    o->e_max_deg = 30.0;
    o->elbow_positive = 1;
    o->tf_s = 3.0;
    snprintf(o->clock, sizeof o->clock, "lockstep");
    o->duration_s = 4.0;
    o->cycles = 1;
    o->stale_ticks = 20;
    o->delay_ticks = -1;
    o->wait_state_s = 10.0;
    o->lockstep_timeout_s = 2.0;
    o->period_us = 1000;
    snprintf(o->transport, sizeof o->transport, "lcm");
    snprintf(o->iface, sizeof o->iface, "vcan0");
    snprintf(o->can_variant, sizeof o->can_variant, "fd");
    o->arm_ticks = FW_DEFAULT_ARM_TICKS;
    o->joint_margin_rad = FW_DEFAULT_JOINT_MARGIN_RAD;
    o->velocity_margin = FW_DEFAULT_VELOCITY_MARGIN;
    o->torque_limit_ms = FW_DEFAULT_TORQUE_LIMIT_MS;
    o->link_window_ticks = FW_DEFAULT_LINK_WINDOW_TICKS;
    o->link_quality_min = FW_DEFAULT_LINK_QUALITY_MIN;
    o->frozen_ticks = FW_DEFAULT_FROZEN_TICKS;
    o->frozen_motion_rad = FW_DEFAULT_FROZEN_MOTION_RAD;
    o->overrun_budget = -2;              /* auto: FW_DEFAULT_OVERRUN_BUDGET under SCHED_FIFO, else off */
    o->safe_ramp_ticks = FW_DEFAULT_SAFE_RAMP_TICKS;
    o->rt_priority = 80;
    o->cpu = -1;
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

static int endpoint(const char *name, const double *v, int count, int is_xy, const char *pose, double *q,
                    char *err, size_t errlen)
{
    const int n = !strncmp(g_opt.controller, "tendon_", 7) ? 1 : g_model.n;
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
        if (g_model.kind != FW_ROBOT_ARM2 || count != 2) {
            snprintf(err, errlen, "--%s-xy needs the planar 2-link arm and 2 numbers", name);
            return -1;
        }
        if (fw_arm2_ikine(&g_model.u.arm2, v[0], v[1], g_opt.elbow_positive, q)) {
            snprintf(err, errlen, "--%s-xy %g,%g is out of reach of %s", name, v[0], v[1], g_model.name);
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
#define MAX_PARAMS 192
static const char *g_pnames[MAX_PARAMS];
static double g_pvalues[MAX_PARAMS];
static char g_pname_store[MAX_PARAMS][32];
static int g_pcount;

static void param(const char *name, int joint, double v)
{
    if (g_pcount == MAX_PARAMS) return;
    if (joint > 0) snprintf(g_pname_store[g_pcount], 32, "%s_%d", name, joint);
    else snprintf(g_pname_store[g_pcount], 32, "%s", name);
    g_pnames[g_pcount] = g_pname_store[g_pcount];
    g_pvalues[g_pcount++] = v;
}

/* --trajectory fourier: an arm tracks the series from q(0); the tendon robot
 * plays it as tensions in open loop (its output setpoint held at 0). */
static int load_excitation(char *err, size_t errlen)
{
    options *o = &g_opt;
    fw_ctrl_config *c = &g_cfg;
    int is_tension = 0;
    if (!o->excitation[0]) { snprintf(err, errlen, "--trajectory fourier needs --excitation FILE.exc"); return -1; }
    fw_traj *tr = c->kind == FW_CTRL_TENDON ? &g_exc_tension : &c->traj;
    if (fw_excitation_load(o->excitation, &g_model, o->cycles, tr, &is_tension, err, errlen)) return -1;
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
    if (!o->quiet)
        fprintf(stderr, "rcs-fw: %s excitation %s: %d series x %d harmonics, period %g s, %d cycle(s), run %g s\n",
                is_tension ? "tension" : "joint", o->excitation, tr->n, tr->fourier.harmonics,
                2.0 * 3.14159265358979323846 / tr->fourier.wf_rad_s, tr->fourier.cycles, o->duration_s);
    return 0;
}

/* Excitation figures for CTRL_CONFIG (after the controller's own). */
static void excitation_params(const fw_traj *tr)
{
    if (tr->shape != FW_TRAJ_FOURIER) return;
    fw_setpoint s0;
    fw_traj_eval(tr, 0.0, &s0);
    param("traj_fourier", 0, 1.0);
    param("exc_harmonics", 0, (double)tr->fourier.harmonics);
    param("exc_base_frequency_hz", 0, tr->fourier.wf_rad_s / (2.0 * 3.14159265358979323846));
    param("exc_cycles", 0, (double)tr->fourier.cycles);
    for (int i = 0; i < tr->n; ++i) param("exc_start", i + 1, s0.q_rad[i]);
}

/* The limits and the state machine's settings (fw_limits.h) into g_cfg. */
static int setup_limits(char *err, size_t errlen)
{
    const options *o = &g_opt;
    fw_ctrl_config *c = &g_cfg;
    const int n = g_model.n;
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
    const double d_default = g_model.kind == FW_ROBOT_ARM2 ? FW_DEFAULT_SAFE_DAMPING_ARM2
                           : g_model.kind == FW_ROBOT_SERIAL ? FW_DEFAULT_SAFE_DAMPING_SERIAL : 0.0;
    for (int i = 0; i < n; ++i) {
        c->tau_rate_max_nm_s[i] = o->ntau_rate ? o->tau_rate[o->ntau_rate == 1 ? 0 : i] : 0.0;
        c->safe_damping_nm_s_rad[i] = o->nsafe_damping ? o->safe_damping[o->nsafe_damping == 1 ? 0 : i] : d_default;
    }
    return 0;
}

/* The limits on CTRL_CONFIG, after the controller's own figures. */
static void limit_params(void)
{
    const fw_ctrl_config *c = &g_cfg;
    const int arm = c->kind != FW_CTRL_TENDON;
    param("arm_ticks", 0, (double)c->arm_ticks);
    param("torque_limit_ticks", 0, (double)c->torque_limit_ticks);
    param("link_window_ticks", 0, (double)(c->link_window_ticks ? c->link_window_ticks : FW_LINK_WINDOW));
    param("link_quality_min", 0, c->link_quality_min);
    param("overrun_budget", 0, (double)c->overrun_budget);
    param("overrun_window_ticks", 0, (double)FW_OVERRUN_WINDOW);
    param("lost_packets_margin", 0, (double)FW_LOST_PACKETS);
    if (!arm) return;
    param("joint_margin_rad", 0, c->joint_margin_rad);
    param("velocity_margin", 0, c->velocity_margin);
    param("safe_ramp_ticks", 0, (double)c->safe_ramp_ticks);
    param("frozen_ticks", 0, (double)c->frozen_ticks);
    param("frozen_motion_rad", 0, c->frozen_motion_rad);
    for (int i = 0; i < g_model.n; ++i) param("tau_rate_max_nm_s", i + 1, c->tau_rate_max_nm_s[i]);
    for (int i = 0; i < g_model.n; ++i) param("safe_damping_nm_s_rad", i + 1, c->safe_damping_nm_s_rad[i]);
    for (int i = 0; i < g_model.n; ++i) param("qd_max_rad_s", i + 1, g_model.qd_max_rad_s[i]);
}

static int setup(char *err, size_t errlen)
{
    options *o = &g_opt;
    if (!o->robot[0]) { snprintf(err, errlen, "--robot FILE is required (see --help)"); return -1; }
    if (fw_robot_load(o->robot, &g_model, err, errlen)) return -1;
    const int n = g_model.n;
    fw_ctrl_config *c = &g_cfg;
    memset(c, 0, sizeof *c);
    c->model = &g_model;
    c->kind = FW_CTRL_SMC;
    c->period_s = o->period_us * 1e-6;
    c->stale_limit_ticks = o->stale_ticks;
    if (setup_limits(err, errlen)) return -1;
    if (g_model.kind == FW_ROBOT_ARM2) {   /* the paper's Section 4 end points */
        if (o->nfrom == 0 && !o->from_pose[0]) { o->from[0] = 0.0; o->from[1] = 0.3; o->nfrom = 2; o->from_xy = 1; }
        if (o->nto == 0 && !o->to_pose[0]) { o->to[0] = 0.3554; o->to[1] = 0.0; o->nto = 2; o->to_xy = 1; }
    }
    c->kind = !strcmp(o->controller, "ctc") ? FW_CTRL_CTC : !strncmp(o->controller, "tendon_", 7) ? FW_CTRL_TENDON : FW_CTRL_SMC;
    if ((c->kind == FW_CTRL_TENDON) != (g_model.kind == FW_ROBOT_XJOINT)) {
        snprintf(err, errlen, "controller %.31s does not fit robot %.31s (tendon_ctc is the X-joint robot's)", o->controller,
                 g_model.name);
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
                               : (g_model.kind == FW_ROBOT_SERIAL ? FW_TRAJ_QUINTIC : FW_TRAJ_CUBIC);
    const int fourier = !strcmp(o->traj, "fourier");
    if (fourier) {
        if (load_excitation(err, errlen)) return -1;
    } else if (o->excitation[0]) {
        snprintf(err, errlen, "--excitation needs --trajectory fourier");
        return -1;
    } else if (endpoint("from", o->from, o->nfrom, o->from_xy, o->from_pose, c->traj.q0_rad, err, errlen) ||
               endpoint("to", o->to, o->nto, o->to_xy, o->to_pose, c->traj.qf_rad, err, errlen)) {
        return -1;
    }

    if (c->kind == FW_CTRL_TENDON) {
        if (fw_ctrl_init(c, &g_data)) { snprintf(err, errlen, "controller configuration rejected"); return -1; }
        const fw_tendon_params *t = &c->tendon;
        if (!o->quiet)
            fprintf(stderr, "rcs-fw: %s %s of %s%d, kp %.1f kd %.1f ki %.1f, tensions in [%g, %g] N, "
                    "fault after %d saturated ticks or |e| > %g deg\n", g_model.name, o->controller,
                    t->output == FW_TENDON_GAMMA ? "gamma" : "alpha", t->output == FW_TENDON_GAMMA ? 0 : t->output + 1,
                    t->kp, t->kd, t->ki, t->f_min_n, t->f_max_n, t->pin_limit_ticks, o->e_max_deg);
        g_pcount = 0;
        param("period_s", 0, c->period_s);
        param("output", 0, (double)t->output);
        param("open_loop", 0, (double)t->open_loop);
        param("f_open_n_1", 0, t->f_open_n[0]);
        param("f_open_n_2", 0, t->f_open_n[1]);
        param("kp", 0, t->kp);
        param("kd", 0, t->kd);
        param("ki", 0, t->ki);
        param("f_min_n", 0, t->f_min_n);
        param("f_max_n", 0, t->f_max_n);
        param("pin_limit_ticks", 0, (double)t->pin_limit_ticks);
        param("e_max_rad", 0, t->e_max_rad);
        param("traj_tf_s", 0, o->tf_s);
        param("traj_q0_rad", 0, c->traj.q0_rad[0]);
        param("traj_qf_rad", 0, c->traj.qf_rad[0]);
        param("stale_limit_ticks", 0, (double)c->stale_limit_ticks);
        param("duration_s", 0, o->duration_s);
        if (t->f_series) excitation_params(t->f_series);
        limit_params();
        return 0;
    }

    /* Gain: the bound of eq. (13) over the payload box, and the sampled-data
     * check of the boundary layer at this tick period. */
    const double D = o->D_set ? o->D_bound : (g_model.kind == FW_ROBOT_ARM2 ? 0.5 * sqrt((double)n) : 0.0);
    /* A serial arm's nominal model leaves Coulomb friction out: it is bounded
     * by the robot file's |G| Tc and counted as disturbance. */
    double tau_c[FW_MAX_JOINTS];
    const double *unmodelled = NULL;
    if (g_model.kind == FW_ROBOT_SERIAL && !(g_model.rne_flags & FW_RNE_COULOMB)) {
        const fw_serial_model *sm = &g_model.u.serial;
        for (int i = 0; i < n; ++i)
            tau_c[i] = fabs(sm->G[i]) * fmax(fabs(sm->Tc_pos_nm[i]), fabs(sm->Tc_neg_nm[i]));
        unmodelled = tau_c;
    }
    fw_smc_bound b;
    if (fw_smc_bound_eq13(&g_model, &c->traj, o->alpha, D, unmodelled, 301, &b)) {
        snprintf(err, errlen, "cannot evaluate the gain bound (13) for %s (no payload model or singular H)", g_model.name);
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
    if (fw_ctrl_init(c, &g_data)) { snprintf(err, errlen, "controller configuration rejected"); return -1; }
    if (!o->quiet && c->kind == FW_CTRL_CTC)
        fprintf(stderr, "rcs-fw: %s ctc, kp %.1f kd %.1f (joint 1), %s trajectory over %g s\n", g_model.name,
                c->ctc.kp[0], c->ctc.kd[0], c->traj.shape == FW_TRAJ_QUINTIC ? "quintic" : c->traj.shape == FW_TRAJ_FOURIER ? "fourier" : "cubic",
                c->traj.tf_s);
    else if (!o->quiet) {
        fprintf(stderr, "rcs-fw: %s %s, K bound (13) = %.1f rad/s^2 (beta %.3f, da_max %.2f, |u_eq| %.2f, D %.3f)\n",
                g_model.name, o->controller, b.K_bound, b.beta_max, b.delta_a_max, b.u_eq_max, b.D_max);
        fprintf(stderr, "rcs-fw: sampled-data check at Ts = %g s, delay %d tick(s): K = %.1f gives Ts K lambda_max / Phi "
                "= %.3f, limit %.3f (%s; lambda_max(H^-1 H^) = %.3f, stable below K = %.1f)\n", p->Ts_s, delay, K,
                margin, limit, margin < limit ? "stable" : "UNSTABLE: the boundary layer will chatter", b.lambda_max,
                limit * phi_min / (p->Ts_s * b.lambda_max));
    }
    g_pcount = 0;
    param("period_s", 0, c->period_s);
    param("alpha", 0, o->alpha);
    for (int i = 0; i < n; ++i) param("C", i + 1, p->C[i]);
    for (int i = 0; i < n; ++i) param("Phi", i + 1, p->Phi[i]);
    for (int i = 0; i < n; ++i) param("K_I", i + 1, p->kind == FW_SMC_PI_SAT ? p->KI[i] : 0.0);
    for (int i = 0; i < n; ++i) param("K", i + 1, p->K[i]);
    for (int i = 0; i < n; ++i) param("kp", i + 1, c->kind == FW_CTRL_CTC ? c->ctc.kp[i] : 0.0);
    for (int i = 0; i < n; ++i) param("kd", i + 1, c->kind == FW_CTRL_CTC ? c->ctc.kd[i] : 0.0);
    param("traj_quintic", 0, c->traj.shape == FW_TRAJ_QUINTIC ? 1.0 : 0.0);
    param("K_bound_eq13", 0, b.K_bound);
    param("K_sampled_max", 0, limit * phi_min / (p->Ts_s * b.lambda_max));
    param("K_feasible", 0, K_feas);
    param("beta", 0, b.beta_max);
    param("delta_a_max_rad_s2", 0, b.delta_a_max);
    param("D_rad_s2", 0, b.D_max);
    param("u_eq_max_rad_s2", 0, b.u_eq_max);
    param("lambda_max", 0, b.lambda_max);
    param("sampled_margin", 0, margin);
    param("sampled_limit", 0, limit);
    param("delay_ticks", 0, (double)delay);
    param("sampled_ok", 0, margin < limit ? 1.0 : 0.0);
    param("gain_mode", 0, (double)o->gain_mode);
    param("traj_tf_s", 0, c->traj.tf_s);
    for (int i = 0; i < n; ++i) param("traj_q0_rad", i + 1, c->traj.q0_rad[i]);
    for (int i = 0; i < n; ++i) param("traj_qf_rad", i + 1, c->traj.qf_rad[i]);
    for (int i = 0; i < n; ++i) param("tau_max_nm", i + 1, g_model.tau_max_nm[i]);
    param("stale_limit_ticks", 0, (double)c->stale_limit_ticks);
    param("duration_s", 0, o->duration_s);
    excitation_params(&c->traj);
    limit_params();
    return 0;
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
        .robot = g_model.name, .controller = g_opt.controller, .clock_mode = g_opt.clock,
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
    fw_lcm_publish_status(&g_data, &g_port, &x);
}

static void publish_config(void)
{
    fw_lcm_publish_config(g_model.name, g_opt.controller, g_pcount, g_pnames, g_pvalues, g_data.last.t_s);
}

/* Everything a tick does after the state is in hand. Returns 1 when the run is over. */
static int tick(const fw_state *fresh, int64_t wake_ns)
{
    fw_command cmd;
    const fw_run_state before = g_data.state;
    const int64_t refused = g_data.resets_refused;
    /* an explicit reset (CTRL_RESET) acts before this tick's state */
    for (int r = fw_lcm_take_resets(g_over_can); r > 0; --r) fw_ctrl_reset(&g_cfg, &g_data);
    const fw_run_state after_reset = g_data.state;
    /* the transport's controller went bus-off since the last tick (CAN error
     * frame): latched before the law runs, this tick already answers safe */
    if (g_port.c.bus_off_events > g_bus_off_seen) {
        g_bus_off_seen = g_port.c.bus_off_events;
        fw_ctrl_fault(&g_data, FW_FAULT_BUS_OFF);
    }
    const int have = fw_ctrl_tick(&g_cfg, &g_data, fresh, &cmd);
    if (have) {
        g_port.send_command(&g_port, &cmd);
        if (g_cfg.kind == FW_CTRL_TENDON) fw_lcm_publish_tendon_setpoint(&g_data, g_cfg.tendon.output);
        else fw_lcm_publish_setpoint(&g_data, g_model.n);
    }
    if (g_opt.inject_compute_us > 0.0) {   /* test hook: burn compute time */
        const int64_t until = wake_ns + (int64_t)(g_opt.inject_compute_us * 1e3);
        while (now_ns() < until) {}
    }
    fw_hist_add(&g_compute_hist, (double)(now_ns() - wake_ns) * 1e-3);
    rcs_fw_tick = (unsigned long long)g_data.ticks;
    rcs_fw_steady = g_data.state == FW_RUN_RUNNING && g_data.ticks > WARMUP_TICKS;
    if (g_data.state != before || after_reset != before || g_data.resets_refused != refused ||
        g_data.ticks % STATUS_EVERY_TICKS == 0)
        publish_status();
    if (g_data.ticks % CONFIG_EVERY_TICKS == 0) publish_config();
    return have && (g_data.last.t_s - g_data.t_start_s) >= g_opt.duration_s - 1e-9;
}

/* Waits for the first state, announcing the configuration every 100 ms (the
 * simulator starts when it sees CTRL_CONFIG). */
static int wait_first_state(fw_state *s)
{
    const int64_t t_end = now_ns() + (int64_t)(g_opt.wait_state_s * 1e9);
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
        const int64_t deadline = now_ns() + (int64_t)(g_opt.lockstep_timeout_s * 1e9);
        while (!got && now_ns() < deadline) got = g_port.poll_state(&g_port, &s, 100000);
        wake = now_ns();
        if (!got) {                      /* the plant is gone: latch, answer once, stop */
            fw_ctrl_fault(&g_data, FW_FAULT_STALE_STATE);
            tick(NULL, wake);
            return 0;
        }
    }
}

static int run_realtime(void)
{
    fw_state s;
    const int64_t period = (int64_t)g_opt.period_us * 1000;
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
        if ((double)(wake - t0) * 1e-9 >= g_opt.duration_s) return 0;
        ++k;
        const int64_t end = now_ns();
        if (end >= t0 + (k + 1) * period) {   /* missed a whole period: skip to the next deadline */
            g_overruns++;
            const fw_run_state st = g_data.state;
            fw_ctrl_overrun(&g_cfg, &g_data);    /* overrun_budget: counted in a 1000-tick window */
            if (g_data.state != st) publish_status();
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
    for (int i = 0; i < g_pcount; ++i)
        if (!strcmp(g_pnames[i], name)) g_pvalues[i] = v;
}

static int rt_setup(char *report, size_t len)
{
    const options *o = &g_opt;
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
    param("rt_requested", 0, o->rt ? 1.0 : 0.0);
    param("rt_priority", 0, o->rt ? (double)o->rt_priority : 0.0);
    param("rt_fifo_granted", 0, (double)fifo);
    param("rt_mlockall_granted", 0, (double)lock);
    param("rt_cpu", 0, (double)o->cpu);
    param("rt_affinity_granted", 0, (double)aff);
    param("rt_all_granted", 0, (o->rt || o->cpu >= 0) && all ? 1.0 : 0.0);
    /* a real-time thread however it became one (--rt, or started under SCHED_FIFO/RR) */
    const int policy = sched_getscheduler(0);
    const int rt_thread = policy == SCHED_FIFO || policy == SCHED_RR;
    param("rt_thread", 0, rt_thread ? 1.0 : 0.0);
    if (o->overrun_budget == -2) {           /* a deadline budget needs a real-time thread */
        g_cfg.overrun_budget = rt_thread ? FW_DEFAULT_OVERRUN_BUDGET : -1;
        param_update("overrun_budget", (double)g_cfg.overrun_budget);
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
    FILE *f = fopen(g_opt.timing_out, "w");
    if (!f) { fprintf(stderr, "rcs-fw: cannot write %s: %s\n", g_opt.timing_out, strerror(errno)); return; }
    fprintf(f, "{\n  \"robot\": \"%s\", \"controller\": \"%s\", \"clock\": \"%s\", \"period_us\": %d,\n",
            g_model.name, g_opt.controller, g_opt.clock, g_opt.period_us);
    fprintf(f, "  \"rt\": \"%s\",\n  \"state\": \"%s\", \"fault_reason\": \"%s\", \"fault_tick\": %lld, "
            "\"overrun_budget\": %d,\n", rt_report, fw_run_state_name(g_data.state), fw_fault_name(g_data.fault),
            g_data.state == FW_RUN_FAULT ? (long long)g_data.fault_tick : 0LL, g_cfg.overrun_budget);
    fprintf(f, "  \"ticks\": %lld, \"fresh_ticks\": %lld, \"bridged_ticks\": %lld, \"overruns\": %lld, "
            "\"link_quality_last_window\": %.6f, \"link_quality_run\": %.6f,\n",
            (long long)g_data.ticks, (long long)g_data.fresh_ticks, (long long)g_data.bridged_ticks,
            (long long)g_overruns, fw_ctrl_link_quality(&g_data),
            g_data.ticks ? (double)g_data.fresh_ticks / (double)g_data.ticks : 1.0);
    fprintf(f, "  \"states_received\": %lld, \"commands_sent\": %lld, \"torque_clamps\": %lld, "
            "\"torque_rate_clamps\": %lld,\n", (long long)g_port.c.states_received, (long long)g_port.c.commands_sent,
            (long long)g_data.torque_clamps, (long long)g_data.torque_rate_clamps);
    hist_json(f, "period_err_us", &g_period_hist);
    fprintf(f, ",\n");
    hist_json(f, "compute_us", &g_compute_hist);
    fprintf(f, "\n}\n");
    fclose(f);
}

int main(int argc, char **argv)
{
    char err[512];
    defaults();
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
        if (!strcmp(key, "quiet")) { g_opt.quiet = 1; continue; }
        if (!strcmp(key, "rt")) { g_opt.rt = 1; continue; }
        if (!strcmp(key, "require-rt")) { g_opt.require_rt = 1; continue; }
        if (i + 1 >= argc) { snprintf(err, sizeof err, "--%s needs a value", key); return die(err); }
        if (set_option(key, argv[++i], err, sizeof err)) return die(err);
    }
    if (setup(err, sizeof err)) return die(err);
    if (g_opt.require_rt) g_opt.rt = 1;
    static char rt[256];
    if (g_opt.rt || g_opt.cpu >= 0) {
        const int ok = rt_setup(rt, sizeof rt) == 0;
        if (!g_opt.quiet || (!ok && g_opt.require_rt)) fprintf(stderr, "rcs-fw: rt: %s\n", rt);
        if (!ok && g_opt.require_rt) {
            fprintf(stderr, "rcs-fw: --require-rt: real time not granted, not starting (run as root, or give the "
                    "process CAP_SYS_NICE and CAP_IPC_LOCK, or rtprio/memlock limits in limits.conf)\n");
            return 5;
        }
    } else {
        rt_setup(rt, sizeof rt);             /* publishes rt_requested = 0 */
    }
    const int over_can = !strcmp(g_opt.transport, "can");
    g_over_can = over_can;
    if (fw_lcm_open(g_opt.lcm_url[0] ? g_opt.lcm_url : NULL, g_model.n, over_can ? NULL : &g_port)) {
        fprintf(stderr, "rcs-fw: cannot open LCM (%s)\n", g_opt.lcm_url[0] ? g_opt.lcm_url : "default URL");
        return 4;
    }
    if (over_can) {
        fw_can_cfg cc;
        memset(&cc, 0, sizeof cc);
        cc.robot = g_model.kind == FW_ROBOT_ARM2 ? FW_CAN_ROBOT_ARM2
                 : g_model.kind == FW_ROBOT_XJOINT ? FW_CAN_ROBOT_XJOINT : FW_CAN_ROBOT_PUMA560;
        cc.variant = !strcmp(g_opt.can_variant, "fd") ? FW_CAN_FDBUS : FW_CAN_CLASSIC;
        cc.n_joints = g_model.n;
        cc.n_tendons = g_model.kind == FW_ROBOT_XJOINT ? 2 : 0;
        cc.period_s = g_cfg.period_s;
        if (fw_can_port_open(g_opt.iface, &cc, &g_port, err, sizeof err)) {
            fprintf(stderr, "rcs-fw: %s\n", err);
            fw_lcm_close();
            return 4;
        }
    }
    fw_hist_reset(&g_period_hist);
    fw_hist_reset(&g_compute_hist);
    const int r = !strcmp(g_opt.clock, "lockstep") ? run_lockstep() : run_realtime();
    rcs_fw_steady = 0;
    if (r != 0) {
        fprintf(stderr, "rcs-fw: no state on ARM_STATE within %g s\n", g_opt.wait_state_s);
        fw_lcm_close();
        return 3;
    }
    publish_config();
    publish_status();
    if (g_opt.timing_out[0]) write_timing(rt);
    if (!g_opt.quiet)
        fprintf(stderr, "rcs-fw: %s after %lld ticks (%lld fresh, %lld bridged), states %lld ok / %lld malformed / "
                "%lld rejected, %lld torque clamps, %lld torque rate clamps, period error p50 %.1f p99 %.1f p99.9 %.1f "
                "max %.1f us, compute p50 %.1f p99 %.1f p99.9 %.1f max %.1f us, overruns %lld, resets %lld accepted / "
                "%lld refused%s%s\n",
                fw_run_state_name(g_data.state), (long long)g_data.ticks, (long long)g_data.fresh_ticks,
                (long long)g_data.bridged_ticks, (long long)g_port.c.states_received,
                (long long)g_port.c.states_malformed, (long long)g_port.c.states_rejected,
                (long long)g_data.torque_clamps, (long long)g_data.torque_rate_clamps,
                fw_hist_quantile(&g_period_hist, 0.5), fw_hist_quantile(&g_period_hist, 0.99),
                fw_hist_quantile(&g_period_hist, 0.999), g_period_hist.max_us,
                fw_hist_quantile(&g_compute_hist, 0.5), fw_hist_quantile(&g_compute_hist, 0.99),
                fw_hist_quantile(&g_compute_hist, 0.999), g_compute_hist.max_us, (long long)g_overruns,
                (long long)g_data.resets_accepted, (long long)g_data.resets_refused,
                g_data.state == FW_RUN_FAULT ? ", fault " : "", fw_fault_name(g_data.fault));
    if (!g_opt.quiet && over_can)
        fprintf(stderr, "rcs-fw: CAN frames refused: %lld bad ID, %lld bad DLC, %lld bad range, %lld repeated, "
                "%lld stale, %lld other; %lld lost in the kernel, %lld incomplete sets\n",
                (long long)g_port.c.frames_bad_id, (long long)g_port.c.frames_bad_dlc,
                (long long)g_port.c.frames_bad_range, (long long)g_port.c.frames_repeated,
                (long long)g_port.c.frames_stale, (long long)g_port.c.frames_other,
                (long long)g_port.c.frames_lost_kernel, (long long)g_port.c.sets_dropped);
    fw_lcm_close();
    return g_data.state == FW_RUN_FAULT ? 3 : 0;
}
