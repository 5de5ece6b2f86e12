/* rcs-fw: the controller firmware's POSIX app. Loads the robot file and the
 * controller configuration once, then runs the tick: read state, check
 * freshness, compute, saturate, send, account timing (fw_controller.h holds
 * the transport-free part). Two clocks: `realtime` ticks at 1 kHz on absolute
 * CLOCK_MONOTONIC deadlines; `lockstep` lets the arrival of state k be the
 * clock (deterministic, as fast as the machines allow). The parts: fw_app.h. */
#include <stdio.h>
#include <string.h>

#include "can_port.h"
#include "excitation_load.h"
#include "fw_app.h"
#include "lcm_port.h"
#include "param_file.h"
#include "robot_load.h"

volatile unsigned long long rcs_fw_tick;
volatile int rcs_fw_steady;

static fw_app g_app;
static fw_pf g_config_pf;

static int die(const char *msg)
{
    fprintf(stderr, "rcs-fw: %s\n", msg);
    return 2;
}

/* A config file holds the same options: numbers, [lists] or words. */
static int load_config(fw_setup *s, const char *path, char *err, size_t errlen)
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
        if (fw_setup_option(s, e->key, val, what, sizeof what)) {   /* a `config` key: they do not nest */
            snprintf(err, errlen, "%s:%d: %s", path, e->line, what);
            return -1;
        }
    }
    return 0;
}

/* Whether arg is --NAME of a row of the option table of the given kind. */
static int is_kind(const char *arg, fw_option_kind kind)
{
    const fw_option *row = !strncmp(arg, "--", 2) ? fw_option_find(arg + 2) : NULL;
    return row && row->kind == kind;
}

/* The command line (a --config file first, the rest overrides it; flags take
 * no value); 1 after --help, -1 with a message in err. */
static int parse_args(fw_setup *s, int argc, char **argv, char *err, size_t errlen)
{
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) return 1;
        if (is_kind(argv[i], FW_OPT_FILE)) {
            if (i + 1 >= argc) { snprintf(err, errlen, "%s needs a FILE", argv[i]); return -1; }
            if (load_config(s, argv[++i], err, errlen)) return -1;
        }
    }
    for (int i = 1; i < argc; ++i) {
        if (strncmp(argv[i], "--", 2) != 0) { snprintf(err, errlen, "unexpected argument '%s' (see --help)", argv[i]); return -1; }
        const char *key = argv[i] + 2;
        if (is_kind(argv[i], FW_OPT_FILE)) { ++i; continue; }
        const char *val = is_kind(argv[i], FW_OPT_FLAG) ? "1" : i + 1 < argc ? argv[++i] : NULL;
        if (!val) { snprintf(err, errlen, "--%s needs a value", key); return -1; }
        if (fw_setup_option(s, key, val, err, errlen)) return -1;
    }
    return 0;
}

/* The robot file, then the configuration from the options. */
static int setup(fw_setup *s, char *err, size_t errlen)
{
    if (!s->opt.robot[0]) { snprintf(err, errlen, "--robot FILE is required (see --help)"); return -1; }
    if (fw_robot_load(s->opt.robot, &s->model, err, errlen)) return -1;
    return fw_setup_build(s, err, errlen);
}

/* --rt / --cpu, or the figures that say none was asked; 5 when --require-rt
 * was not granted, else 0. */
static int real_time(fw_app *a, char *rt, size_t len)
{
    const fw_options *o = &a->s.opt;
    if (!o->rt && o->cpu < 0) {
        fw_app_rt_setup(a, rt, len);         /* publishes rt_requested = 0 */
        return 0;
    }
    const int ok = fw_app_rt_setup(a, rt, len) == 0;
    if (!o->quiet || (!ok && o->require_rt)) fprintf(stderr, "rcs-fw: rt: %s\n", rt);
    if (ok || !o->require_rt) return 0;
    fprintf(stderr, "rcs-fw: --require-rt: real time not granted, not starting (run as root, or give the "
            "process CAP_SYS_NICE and CAP_IPC_LOCK, or rtprio/memlock limits in limits.conf)\n");
    return 5;
}

/* LCM always (status, setpoint, config, CTRL_RESET), and the state/command
 * port on LCM or SocketCAN; 0, or 4 with the reason on stderr. */
static int open_transport(fw_app *a)
{
    const fw_setup *s = &a->s;
    char err[512];
    const char *url = s->opt.lcm_url[0] ? s->opt.lcm_url : NULL;
    a->over_can = !strcmp(s->opt.transport, "can");
    if (fw_lcm_open(url, s->model.n, a->over_can ? NULL : &a->port)) {
        fprintf(stderr, "rcs-fw: cannot open LCM (%s)\n", url ? url : "default URL");
        return 4;
    }
    if (!a->over_can) return 0;
    const fw_can_cfg cc = fw_setup_can_config(s, !strcmp(s->opt.can_variant, "fd") ? FW_CAN_FDBUS : FW_CAN_CLASSIC);
    if (fw_can_port_open(s->opt.iface, &cc, &a->port, err, sizeof err)) {
        fprintf(stderr, "rcs-fw: %s\n", err);
        fw_lcm_close();
        return 4;
    }
    return 0;
}

int main(int argc, char **argv)
{
    fw_app *a = &g_app;
    char err[512];
    static char rt[256];
    fw_setup_defaults(&a->s);
    a->s.load_excitation = fw_excitation_load;
    const int parsed = parse_args(&a->s, argc, argv, err, sizeof err);
    if (parsed > 0) { fw_app_usage(stdout); return 0; }
    if (parsed < 0 || setup(&a->s, err, sizeof err)) return die(err);
    if (!a->s.opt.quiet) fw_app_print_setup(a);
    if (a->s.opt.require_rt) a->s.opt.rt = 1;
    int rc = real_time(a, rt, sizeof rt);
    if (rc || (rc = open_transport(a))) return rc;
    fw_hist_reset(&a->period_hist);
    fw_hist_reset(&a->compute_hist);
    const int r = !strcmp(a->s.opt.clock, "lockstep") ? fw_app_run_lockstep(a) : fw_app_run_realtime(a);
    rcs_fw_steady = 0;
    if (r != 0) {
        fprintf(stderr, "rcs-fw: no state on ARM_STATE within %g s\n", a->s.opt.wait_state_s);
        fw_lcm_close();
        return 3;
    }
    fw_app_publish_config(a);
    fw_app_publish_status(a);
    if (a->s.opt.timing_out[0]) fw_app_write_timing(a, rt);
    if (!a->s.opt.quiet) fw_app_print_summary(a);
    fw_lcm_close();
    return a->s.data.state == FW_RUN_FAULT ? 3 : 0;
}
