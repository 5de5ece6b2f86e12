/* The option table and what it drives: the parser (value into a temporary,
 * checked, then stored), the defaults and the option lines of --help. */
#include "fw_options.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fw_limits.h"
#include "fw_number.h"
#include "fw_tendon.h"

#define STR_(x) #x
#define STR(x) STR_(x)
#define F(member) .field = offsetof(fw_options, member), .size = sizeof(((fw_options *)0)->member)
#define AT(member) offsetof(fw_options, member)
#ifdef FW_OPTIONS_NO_HELP            /* the image: no --help, no text for it in flash */
#define HELP(value_, text_) .value = NULL, .help = NULL
#else
#define HELP(value_, text_) .value = value_, .help = text_
#endif

enum { SEC_RUN, SEC_LIMITS, SEC_RT, SEC_COUNT };

/* ------------------------------------------------------------ parsing by kind */

/* "a,b,c": 1..FW_MAX_JOINTS finite numbers. */
static int parse_list(const char *s, fw_option_value *out)
{
    int k = 0;
    const char *p = s;
    while (*p) {
        if (k == FW_MAX_JOINTS) return -1;
        const char *end = NULL;
        double x = 0.0;
        while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r' || *p == '\f' || *p == '\v') ++p;
        if (fw_parse_double(p, &end, &x)) return -1;
        out->v[k++] = x;
        if (*end == ',') p = end + 1;
        else if (*end == '\0') p = end;
        else return -1;
        if (*end == ',' && *p == '\0') return -1;
    }
    out->count = k;
    return k > 0 ? 0 : -1;
}

static int in_range(const fw_option *row, double x)
{
    if ((row->range & FW_LO_OPEN) && !(x > row->lo)) return 0;
    if ((row->range & FW_LO) && !(x >= row->lo)) return 0;
    if ((row->range & FW_HI) && !(x <= row->hi)) return 0;
    return 1;
}

/* "a number > 0", "numbers in [0, 1]", ... */
static void range_text(const fw_option *row, const char *noun, char *what, size_t len)
{
    const char lo_mark = (row->range & FW_LO_OPEN) ? '(' : '[';
    if ((row->range & (FW_LO | FW_LO_OPEN)) && (row->range & FW_HI))
        snprintf(what, len, "expected %s in %c%g, %g]", noun, lo_mark, row->lo, row->hi);
    else if (row->range & (FW_LO | FW_LO_OPEN))
        snprintf(what, len, "expected %s %s %g", noun, (row->range & FW_LO_OPEN) ? ">" : ">=", row->lo);
    else if (row->range & FW_HI)
        snprintf(what, len, "expected %s <= %g", noun, row->hi);
    else
        snprintf(what, len, "expected %s", noun);
}

/* "a, b or c" */
static void choices_text(const fw_option *row, char *what, size_t len)
{
    size_t k = (size_t)snprintf(what, len, "expected");
    for (int i = 0; row->choices[i] && k < len; ++i)
        k += (size_t)snprintf(what + k, len - k, "%s%s", i == 0 ? " " : row->choices[i + 1] ? ", " : " or ",
                              row->choices[i]);
}

static int parse_by_kind(const fw_option *row, const char *val, fw_option_value *out, char *what, size_t len)
{
    switch (row->kind) {
    case FW_OPT_FLAG:
        if (!strcmp(val, "1") || !strcmp(val, "true") || !strcmp(val, "yes")) out->index = 1;
        else if (!strcmp(val, "0") || !strcmp(val, "false") || !strcmp(val, "no")) out->index = 0;
        else { snprintf(what, len, "expected 1 or 0"); return -1; }
        return 0;
    case FW_OPT_STRING: {
        const size_t n = strlen(val);
        if (n < (size_t)row->lo || n >= row->size) {
            snprintf(what, len, "expected %s of %d to %d characters", row->value ? row->value : "a value", (int)row->lo,
                     (int)row->size - 1);
            return -1;
        }
        out->text = val;
        return 0;
    }
    case FW_OPT_WORD:
    case FW_OPT_ENUM:
        for (int i = 0; row->choices[i]; ++i)
            if (!strcmp(val, row->choices[i])) { out->index = i; out->text = row->choices[i]; return 0; }
        choices_text(row, what, len);
        return -1;
    case FW_OPT_NUMBER:
        if (parse_list(val, out) || out->count != 1 || !in_range(row, out->v[0])) {
            range_text(row, "a number", what, len);
            return -1;
        }
        return 0;
    case FW_OPT_INT:
        if (parse_list(val, out) || out->count != 1 || !(out->v[0] >= row->lo && out->v[0] <= row->hi) ||
            out->v[0] != floor(out->v[0])) {
            snprintf(what, len, "expected an integer in [%g, %g]", row->lo, row->hi);
            return -1;
        }
        return 0;
    case FW_OPT_LIST:
        if (parse_list(val, out)) { snprintf(what, len, "expected numbers a,b,.."); return -1; }
        for (int i = 0; i < out->count; ++i)
            if (!in_range(row, out->v[i])) { range_text(row, "numbers", what, len); return -1; }
        return 0;
    case FW_OPT_FILE: break;
    }
    snprintf(what, len, "expected no value");
    return -1;
}

static void store_by_kind(const fw_option *row, const fw_option_value *v, fw_options *o)
{
    char *field = (char *)o + row->field;
    switch (row->kind) {
    case FW_OPT_FLAG:
    case FW_OPT_ENUM: *(int *)field = v->index; break;
    case FW_OPT_STRING:
    case FW_OPT_WORD: snprintf(field, row->size, "%s", v->text); break;
    case FW_OPT_NUMBER: *(double *)field = v->v[0]; break;
    case FW_OPT_INT: *(int *)field = (int)v->v[0]; break;
    case FW_OPT_LIST:
        for (int i = 0; i < v->count; ++i) ((double *)field)[i] = v->v[i];
        *(int *)((char *)o + row->count) = v->count;
        break;
    case FW_OPT_FILE: break;
    }
}

/* ------------------------------------------------------------ the special rows */

/* --output alphaK|gamma: the joint index, or FW_TENDON_GAMMA */
static int parse_output(const fw_option *row, const char *val, fw_option_value *out, char *what, size_t len)
{
    (void)row;
    out->count = 1;
    if (!strcmp(val, "gamma")) out->v[0] = FW_TENDON_GAMMA;
    else if (!strncmp(val, "alpha", 5) && val[5] >= '1' && val[5] <= '0' + FW_MAX_JOINTS && val[6] == '\0')
        out->v[0] = val[5] - '1';
    else { snprintf(what, len, "expected alpha1 .. alpha%d or gamma", FW_MAX_JOINTS); return -1; }
    return 0;
}

/* --gain paper|feasible|K */
static int parse_gain(const fw_option *row, const char *val, fw_option_value *out, char *what, size_t len)
{
    (void)row;
    if (!strcmp(val, "paper")) out->index = GAIN_PAPER;
    else if (!strcmp(val, "feasible")) out->index = GAIN_FEASIBLE;
    else if (!parse_list(val, out) && out->count == 1 && out->v[0] > 0) out->index = GAIN_VALUE;
    else { snprintf(what, len, "expected paper, feasible or a number > 0"); return -1; }
    return 0;
}

static void store_gain(const fw_option *row, const fw_option_value *v, fw_options *o)
{
    (void)row;
    o->gain_mode = v->index;
    if (v->index == GAIN_VALUE) o->K_value = v->v[0];
}

/* --tensions fL,fR: two, and tendons only pull */
static int parse_tensions(const fw_option *row, const char *val, fw_option_value *out, char *what, size_t len)
{
    (void)row;
    if (parse_list(val, out) || out->count != 2 || !(out->v[0] >= 0) || !(out->v[1] >= 0)) {
        snprintf(what, len, "expected two tensions >= 0 (tendons only pull)");
        return -1;
    }
    return 0;
}

/* The trajectory's end points: joint angles, a point in the plane (arm2) or
 * a pose of the robot file; the last one given wins. */
enum { END_Q, END_XY, END_POSE };
static void end_point(fw_options *o, int to, int how, const fw_option_value *v)
{
    double *q = to ? o->to : o->from;
    int *n = to ? &o->nto : &o->nfrom;
    char *pose = to ? o->to_pose : o->from_pose;
    if (how == END_POSE) {
        snprintf(pose, sizeof o->from_pose, "%s", v->text);
        *n = 0;
        return;
    }
    for (int i = 0; i < v->count; ++i) q[i] = v->v[i];
    *n = v->count;
    *(to ? &o->to_xy : &o->from_xy) = how == END_XY;
    pose[0] = '\0';
}
#define END_STORE(fn, to, how) \
    static void fn(const fw_option *row, const fw_option_value *v, fw_options *o) { (void)row; end_point(o, to, how, v); }
END_STORE(store_from_xy, 0, END_XY)
END_STORE(store_from_q, 0, END_Q)
END_STORE(store_from_pose, 0, END_POSE)
END_STORE(store_to_xy, 1, END_XY)
END_STORE(store_to_q, 1, END_Q)
END_STORE(store_to_pose, 1, END_POSE)

/* ------------------------------------------------------------ the table */

static const char *const k_controllers[] = {"smc_sgn", "smc_sat", "smc_pi_sat", "ctc", "tendon_ctc", "tendon_open_loop", NULL};
static const char *const k_trajs[] = {"cubic", "quintic", "fourier", NULL};
static const char *const k_elbows[] = {"neg", "pos", NULL};     /* the index is elbow_positive */
static const char *const k_clocks[] = {"lockstep", "realtime", NULL};
static const char *const k_transports[] = {"lcm", "can", NULL};
static const char *const k_can_variants[] = {"classic", "fd", NULL};

const fw_option fw_option_table[] = {
    {.name = "robot", .kind = FW_OPT_STRING, .on = FW_ON_ALL, F(robot), .lo = 1,
     HELP("FILE", "robot parameter file (host/robots/*.robot)")},
    {.name = "config", .kind = FW_OPT_FILE, .on = FW_ON_APP,
     HELP("FILE", "options as `key = value` lines (keys as below without --, '-' written '_'); the command line "
                  "overrides the file")},
    {.name = "controller", .kind = FW_OPT_WORD, .on = FW_ON_ALL, F(controller), .choices = k_controllers,
     .def = "smc_pi_sat",
     HELP("KIND", "smc_sgn | smc_sat | smc_pi_sat | ctc (computed torque + PD) | tendon_ctc (tendon robot: computed "
                  "torque of one output, eqs. 6-9) | tendon_open_loop (tendon robot: constant --tensions fL,fR)")},
    {.name = "output", .kind = FW_OPT_INT, .on = FW_ON_ALL, F(output), .def = "alpha2", .parse = parse_output,
     HELP("alphaK|gamma", "tendon_ctc: the controlled output")},
    {.name = "ki-out", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, F(ki_out), .range = FW_LO, .lo = 0, .def = "0",
     HELP("K", "tendon_ctc: integral gain of eq. (7); kp, kd: --kp, --kd")},
    {.name = "f-min", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, F(f_min_n), .range = FW_LO, .lo = 0, .def = "10",
     HELP("N", "tendon_ctc: lower tension limit")},
    {.name = "f-max", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, F(f_max_n), .range = FW_LO_OPEN, .lo = 0, .def = "60",
     HELP("N", "tendon_ctc: upper tension limit")},
    {.name = "pin-ms", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, F(pin_ms), .range = FW_LO, .lo = 0, .def = "50",
     HELP("MS", "tendon_ctc: saturation acting this long is fault tension_limit")},
    {.name = "e-max-deg", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, F(e_max_deg), .range = FW_LO_OPEN, .lo = 0,
     .def = "30", HELP("D", "tendon_ctc: output error beyond this is fault output_error")},
    {.name = "tensions", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(tensions), .count = AT(ntensions),
     .parse = parse_tensions, HELP("fL,fR", "tendon_open_loop: the two constant tensions in N (>= 0)")},
    {.name = "alpha", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, F(alpha), .range = FW_LO_OPEN, .lo = 0, .def = "0.1",
     HELP("A", "sliding condition margin of eq. (6b)")},
    {.name = "C", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(C), .count = AT(nC), .def = "5",
     HELP("c[,c..]", "sliding surface slopes, eq. (5)")},
    {.name = "phi", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(Phi), .count = AT(nPhi), .def = "0.5",
     HELP("p[,p..]", "boundary layer thickness, eq. (14)")},
    {.name = "ki", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(KI), .count = AT(nKI), .def = "75",
     HELP("k[,k..]", "PI integral gain, eq. (16)")},
    {.name = "kp", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(kp), .count = AT(nkp), .def = "400",
     HELP("k[,k..]", "ctc: proportional gain in 1/s^2 (tendon_ctc: one value)")},
    {.name = "kd", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(kd), .count = AT(nkd), .def = "40",
     HELP("k[,k..]", "ctc: derivative gain in 1/s (tendon_ctc: one value)")},
    {.name = "gain", .kind = FW_OPT_ENUM, .on = FW_ON_ALL, F(gain_mode), .def = "feasible", .parse = parse_gain,
     .store = store_gain,
     HELP("paper|feasible|K", "switching gain: the bound of eq. (13), the largest 1 kHz-stable choice, or a value "
                              "in rad/s^2")},
    {.name = "d-bound", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, F(D_bound), .given = AT(D_set), .range = FW_LO,
     .lo = 0,
     HELP("D", "disturbance bound |d| in rad/s^2 for eq. (13) (d_i = 0.5 sin(20 t) on each joint of the paper's "
               "arm2) (default 0.5*sqrt(n) for arm2, 0 otherwise)")},
    {.name = "from-xy", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(from), .count = AT(nfrom), .store = store_from_xy,
     HELP("X,Y", "trajectory start in the plane (arm2; default 0,0.3)")},
    {.name = "from-q", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(from), .count = AT(nfrom), .store = store_from_q,
     HELP("q1,q2..", "trajectory start in joint angles")},
    {.name = "from-pose", .kind = FW_OPT_STRING, .on = FW_ON_ALL, F(from_pose), .lo = 1, .store = store_from_pose,
     HELP("NAME", "trajectory start: the pose_NAME of the robot file")},
    {.name = "to-xy", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(to), .count = AT(nto), .store = store_to_xy,
     HELP("X,Y", "trajectory end in the plane (arm2; default 0.3554,0)")},
    {.name = "to-q", .kind = FW_OPT_LIST, .on = FW_ON_ALL, F(to), .count = AT(nto), .store = store_to_q,
     HELP("q1,q2..", "trajectory end in joint angles")},
    {.name = "to-pose", .kind = FW_OPT_STRING, .on = FW_ON_ALL, F(to_pose), .lo = 1, .store = store_to_pose,
     HELP("NAME", "trajectory end: the pose_NAME of the robot file")},
    {.name = "traj", .alias = "trajectory", .kind = FW_OPT_WORD, .on = FW_ON_ALL, F(traj), .choices = k_trajs,
     HELP(NULL, "time law (default cubic for arm2, quintic (jtraj) otherwise)")},
    {.name = "excitation", .kind = FW_OPT_STRING, .on = FW_ON_APP, F(excitation), .lo = 1,
     HELP("FILE.exc", "fourier: the excitation (host/robots/*.exc); arms track it (kind = joint, from q(0): start "
                      "the plant there at rest); the tendon robot plays its tensions with tendon_open_loop (kind = "
                      "tension), clipped to [--f-min, --f-max] and counted")},
    {.name = "cycles", .kind = FW_OPT_INT, .on = FW_ON_ALL, F(cycles), .lo = 1, .hi = 100000, .def = "1",
     HELP("C", "fourier: periods played, then held at q(0); --duration defaults to C periods")},
    {.name = "elbow", .kind = FW_OPT_ENUM, .on = FW_ON_ALL, F(elbow_positive), .choices = k_elbows, .def = "pos",
     HELP(NULL, "IK branch for xy end points (pos: q2 > 0)")},
    {.name = "tf", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, F(tf_s), .range = FW_LO_OPEN, .lo = 0, .def = "3",
     HELP("S", "duration of the move")},
    {.name = "clock", .kind = FW_OPT_WORD, .on = FW_ON_ALL, F(clock), .choices = k_clocks, .def = "lockstep",
     HELP(NULL, "lockstep: each state is a tick; realtime: 1 kHz on CLOCK_MONOTONIC")},
    {.name = "duration", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, F(duration_s), .given = AT(duration_set),
     .range = FW_LO_OPEN | FW_HI, .lo = 0, .hi = 86400, .def = "4",
     HELP("S", "run length: lockstep ends on the first state whose plant time reaches S, realtime S seconds after "
               "the first state")},
    {.name = "stale-ticks", .kind = FW_OPT_INT, .on = FW_ON_ALL, F(stale_ticks), .lo = 0, .hi = 10000, .def = "20",
     HELP("N", "missed states bridged before fault stale_state")},
    {.name = "delay-ticks", .kind = FW_OPT_INT, .on = FW_ON_ALL, F(delay_ticks), .lo = 0, .hi = 10, .unset = -1,
     HELP("D", "sample-to-actuation delay assumed by the sampled-data check and the feasible gain (default 0 in "
               "lockstep, 1 in realtime)")},
    {.name = "wait-state", .kind = FW_OPT_NUMBER, .on = FW_ON_HOST, F(wait_state_s), .range = FW_LO_OPEN, .lo = 0,
     .def = "10", HELP("S", "how long to wait for the first state")},
    {.name = "lockstep-timeout", .kind = FW_OPT_NUMBER, .on = FW_ON_HOST, F(lockstep_timeout_s),
     .range = FW_LO_OPEN, .lo = 0, .def = "2", HELP("S", "lockstep: no state for S wall seconds -> stale_state")},
    {.name = "spin-us", .kind = FW_OPT_INT, .on = FW_ON_HOST, F(spin_us), .lo = 0, .hi = 1000000, .def = "0",
     HELP("US", "over LCM: poll for a state busily for US before sleeping (a core each; lockstep runs faster)")},
    {.name = "period-us", .kind = FW_OPT_INT, .on = FW_ON_ALL, F(period_us), .lo = 100, .hi = 100000, .def = "1000",
     HELP("US", "tick period")},
    {.name = "lcm-url", .kind = FW_OPT_STRING, .on = FW_ON_HOST, F(lcm_url), .lo = 0,
     HELP("URL", "LCM provider (default: $LCM_DEFAULT_URL or LCM's default)")},
    {.name = "transport", .kind = FW_OPT_WORD, .on = FW_ON_HOST, F(transport), .choices = k_transports, .def = "lcm",
     HELP(NULL, "state and commands over LCM or SocketCAN; status, setpoint and config always go out on LCM")},
    {.name = "iface", .kind = FW_OPT_STRING, .on = FW_ON_HOST, F(iface), .lo = 1, .def = "vcan0",
     HELP("NAME", "CAN interface")},
    {.name = "can", .kind = FW_OPT_WORD, .on = FW_ON_HOST, F(can_variant), .choices = k_can_variants, .def = "fd",
     HELP(NULL, "CAN frame set (firmware/can/rcs.dbc)")},

    {.name = "arm-ticks", .kind = FW_OPT_INT, .on = FW_ON_ALL, .section = SEC_LIMITS, F(arm_ticks), .lo = 0,
     .hi = 100000, .def = STR(FW_DEFAULT_ARM_TICKS), HELP("N", "consecutive fresh ticks in armed before running")},
    {.name = "joint-margin-rad", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, .section = SEC_LIMITS, F(joint_margin_rad),
     .range = FW_LO, .lo = 0, .def = STR(FW_DEFAULT_JOINT_MARGIN_RAD),
     HELP("M", "joint_limit beyond [q_min - M, q_max + M]")},
    {.name = "velocity-margin", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, .section = SEC_LIMITS, F(velocity_margin),
     .range = FW_LO, .lo = 0, .def = STR(FW_DEFAULT_VELOCITY_MARGIN),
     HELP("F", "velocity_limit beyond qd_max (1 + F)")},
    {.name = "torque-limit-ms", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, .section = SEC_LIMITS, F(torque_limit_ms),
     .range = FW_LO_OPEN, .lo = 0, .def = STR(FW_DEFAULT_TORQUE_LIMIT_MS),
     HELP("MS", "torque_limit when the tau_max clamp acts on a joint longer")},
    {.name = "torque-rate-max-nm-s", .kind = FW_OPT_LIST, .on = FW_ON_ALL, .section = SEC_LIMITS, F(tau_rate),
     .count = AT(ntau_rate), .range = FW_LO, .lo = 0,
     HELP("R[,R..]", "torque rate limit, clamped and counted (default 0: off; e.g. 2000 for arm2 = tau_max / 25 "
                     "ms)")},
    {.name = "link-window-ticks", .kind = FW_OPT_INT, .on = FW_ON_ALL, .section = SEC_LIMITS, F(link_window_ticks),
     .lo = 1, .hi = FW_WINDOW_MAX, .def = STR(FW_DEFAULT_LINK_WINDOW_TICKS), HELP("N", "link-quality window")},
    {.name = "link-quality-min", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, .section = SEC_LIMITS, F(link_quality_min),
     .range = FW_LO | FW_HI, .lo = 0, .hi = 1, .def = STR(FW_DEFAULT_LINK_QUALITY_MIN),
     HELP("Q", "link_quality when the share of fresh states over the full window is below Q (0: off)")},
    {.name = "overrun-budget", .kind = FW_OPT_INT, .on = FW_ON_ALL, .section = SEC_LIMITS, F(overrun_budget),
     .lo = -1, .hi = FW_OVERRUN_WINDOW, .unset = -2,
     HELP("N", "overrun_budget beyond N overruns in " STR(FW_OVERRUN_WINDOW) " ticks (-1: off; default "
               STR(FW_DEFAULT_OVERRUN_BUDGET) " for a real-time thread (SCHED_FIFO/RR: --rt granted, or started so), "
               "off for a normal thread, whose overruns are still counted)")},
    {.name = "frozen-ticks", .kind = FW_OPT_INT, .on = FW_ON_ALL, .section = SEC_LIMITS, F(frozen_ticks), .lo = 0,
     .hi = 100000, .def = STR(FW_DEFAULT_FROZEN_TICKS),
     HELP("N", "frozen_state when N states in a row carry a bit-identical q while the measured qd integrates to more "
               "than --frozen-motion-rad over them (0: off)")},
    {.name = "frozen-motion-rad", .kind = FW_OPT_NUMBER, .on = FW_ON_ALL, .section = SEC_LIMITS,
     F(frozen_motion_rad), .range = FW_LO_OPEN, .lo = 0, .def = STR(FW_DEFAULT_FROZEN_MOTION_RAD),
     HELP("RAD", "the motion of --frozen-ticks")},
    {.name = "safe-ramp-ticks", .kind = FW_OPT_INT, .on = FW_ON_ALL, .section = SEC_LIMITS, F(safe_ramp_ticks),
     .lo = 0, .hi = 100000, .def = STR(FW_DEFAULT_SAFE_RAMP_TICKS),
     HELP("N", "arms: the fault ramps the torque to zero over N ticks")},
    {.name = "safe-damping-nm-s-rad", .kind = FW_OPT_LIST, .on = FW_ON_ALL, .section = SEC_LIMITS, F(safe_damping),
     .count = AT(nsafe_damping), .range = FW_LO, .lo = 0,
     HELP("D[,D..]", "arms: damping -D qd during the ramp (default " STR(FW_DEFAULT_SAFE_DAMPING_ARM2) " for arm2, "
                     STR(FW_DEFAULT_SAFE_DAMPING_SERIAL) " for serial arms)")},

    {.name = "rt", .kind = FW_OPT_FLAG, .on = FW_ON_APP, .section = SEC_RT, F(rt),
     HELP(NULL, "SCHED_FIFO at --rt-priority, mlockall, affinity --cpu; what was granted is printed and published "
                "on CTRL_CONFIG (rt_*)")},
    {.name = "rt-priority", .kind = FW_OPT_INT, .on = FW_ON_HOST, .section = SEC_RT, F(rt_priority), .lo = 1,
     .hi = 99, .def = "80", HELP("P", "SCHED_FIFO priority")},
    {.name = "cpu", .kind = FW_OPT_INT, .on = FW_ON_HOST, .section = SEC_RT, F(cpu), .lo = 0, .hi = 1023,
     .unset = -1, HELP("N", "pin to CPU N")},
    {.name = "require-rt", .kind = FW_OPT_FLAG, .on = FW_ON_APP, .section = SEC_RT, F(require_rt),
     HELP(NULL, "refuse to start (exit 5) unless all of it was granted (implies --rt)")},
    {.name = "inject-compute-us", .kind = FW_OPT_NUMBER, .on = FW_ON_HOST, .section = SEC_RT, F(inject_compute_us),
     .range = FW_LO | FW_HI, .lo = 0, .hi = 1e6, .def = "0",
     HELP("US", "test hook: busy-wait US microseconds in every tick")},
    {.name = "timing-out", .kind = FW_OPT_STRING, .on = FW_ON_HOST, .section = SEC_RT, F(timing_out), .lo = 1,
     HELP("FILE", "write the period-error and compute histograms (1 us bins) and the run's figures as JSON at exit "
                  "(make soak)")},
    {.name = "quiet", .kind = FW_OPT_FLAG, .on = FW_ON_HOST, .section = SEC_RT, F(quiet),
     HELP(NULL, "no summary on stderr")},
};

const int fw_option_count = (int)(sizeof fw_option_table / sizeof fw_option_table[0]);

/* ------------------------------------------------------------ lookup, set, defaults */

int fw_option_name_eq(const char *a, const char *b)
{
    for (;; ++a, ++b) {
        const char x = *a == '_' ? '-' : *a, y = *b == '_' ? '-' : *b;
        if (x != y) return 0;
        if (!x) return 1;
    }
}

const fw_option *fw_option_find(const char *key)
{
    for (int i = 0; i < fw_option_count; ++i) {
        const fw_option *row = &fw_option_table[i];
        if (fw_option_name_eq(key, row->name) || (row->alias && fw_option_name_eq(key, row->alias))) return row;
    }
    return NULL;
}

static int parse_row(const fw_option *row, const char *val, fw_option_value *v, char *what, size_t len)
{
    memset(v, 0, sizeof *v);
    return row->parse ? row->parse(row, val, v, what, len) : parse_by_kind(row, val, v, what, len);
}

static void store_row(const fw_option *row, const fw_option_value *v, fw_options *o)
{
    if (row->store) row->store(row, v, o);
    else store_by_kind(row, v, o);
}

int fw_options_set(fw_options *o, const char *key, const char *val, char *err, size_t errlen)
{
    const fw_option *row = fw_option_find(key);
    if (!row) {
        snprintf(err, errlen, "unknown option --%s (see --help)", key);
        return -1;
    }
    if (row->kind == FW_OPT_FILE) {          /* read by the platform, so this call came from such a file */
        snprintf(err, errlen, "config files do not nest");
        return -1;
    }
    fw_option_value v;
    char what[160];
    if (parse_row(row, val, &v, what, sizeof what)) {
        snprintf(err, errlen, "bad value '%s' for --%s: %s", val, key, what);
        return -1;
    }
    store_row(row, &v, o);
    if (row->given) *(int *)((char *)o + row->given) = 1;
    return 0;
}

void fw_options_defaults(fw_options *o)
{
    memset(o, 0, sizeof *o);
    for (int i = 0; i < fw_option_count; ++i) {
        const fw_option *row = &fw_option_table[i];
        fw_option_value v;
        char what[160];
        if (row->def && parse_row(row, row->def, &v, what, sizeof what) == 0) store_row(row, &v, o);
        else if (!row->def && row->kind == FW_OPT_INT) *(int *)((char *)o + row->field) = row->unset;
    }
}

/* ------------------------------------------------------------ --help */

#ifdef FW_OPTIONS_NO_HELP
size_t fw_options_help(char *buf, size_t cap, unsigned on)
{
    (void)on;
    if (cap) buf[0] = '\0';
    return 0;
}
#else
enum { HELP_COLUMN = 26, HELP_WIDTH = 100 };

static const char *const k_section_title[SEC_COUNT] = {NULL, "Faults and limits (firmware/core/fw_limits.h):",
                                                       "Real time (realtime clock):"};
static const char *const k_section_end[SEC_COUNT] = {
    NULL, "  A latched fault is left only by a message on CTRL_RESET (rcs.ctrl_reset_t).", NULL};

typedef struct {
    char *buf;
    size_t cap, len;             /* len: of the whole text, written or not */
} help_out;

static void emit(help_out *w, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    const size_t room = w->len < w->cap ? w->cap - w->len : 0;
    const int n = vsnprintf(room ? w->buf + w->len : NULL, room, fmt, ap);
    va_end(ap);
    if (n > 0) w->len += (size_t)n;
}

/* "  --name VALUE" then the text from HELP_COLUMN, wrapped at HELP_WIDTH. */
static void help_row(help_out *w, const fw_option *row)
{
    char head[96], text[768];
    int col = snprintf(head, sizeof head, "  --%s", row->name);
    if (row->value) col += snprintf(head + col, sizeof head - (size_t)col, " %s", row->value);
    else if (row->choices)
        for (int i = 0; row->choices[i]; ++i)
            col += snprintf(head + col, sizeof head - (size_t)col, "%c%s", i ? '|' : ' ', row->choices[i]);
    size_t k = (size_t)snprintf(text, sizeof text, "%s", row->help);
    if (row->def && k < sizeof text) k += (size_t)snprintf(text + k, sizeof text - k, " (default %s)", row->def);
    if (row->alias && k < sizeof text) snprintf(text + k, sizeof text - k, " (--%s is the same option)", row->alias);
    emit(w, "%s", head);
    if (col > HELP_COLUMN - 2) { emit(w, "  "); col += 2; }
    else { emit(w, "%*s", HELP_COLUMN - col, ""); col = HELP_COLUMN; }
    const char *p = text;
    int first = 1;
    while (*p) {
        size_t n = strcspn(p, " ");
        if (!first && col + 1 + (int)n > HELP_WIDTH) { emit(w, "\n%*s", HELP_COLUMN, ""); col = HELP_COLUMN; first = 1; }
        emit(w, "%s%.*s", first ? "" : " ", (int)n, p);
        col += (first ? 0 : 1) + (int)n;
        first = 0;
        p += n;
        while (*p == ' ') ++p;
    }
    emit(w, "\n");
}

size_t fw_options_help(char *buf, size_t cap, unsigned on)
{
    help_out w = {buf, cap, 0};
    if (cap) buf[0] = '\0';
    for (int sec = 0; sec < SEC_COUNT; ++sec) {
        int any = 0;
        for (int i = 0; i < fw_option_count; ++i) {
            const fw_option *row = &fw_option_table[i];
            if (row->section != sec || !(row->on & on)) continue;
            if (!any && k_section_title[sec]) emit(&w, "%s\n", k_section_title[sec]);
            any = 1;
            help_row(&w, row);
        }
        if (any && k_section_end[sec]) emit(&w, "%s\n", k_section_end[sec]);
    }
    return w.len;
}
#endif
