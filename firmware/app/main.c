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

static fw_app g_app;

static int die(const char *msg)
{
    fprintf(stderr, "rcs-fw: %s\n", msg);
    return 2;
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
    fw_lcm_set_spin(s->opt.spin_us);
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
    const int parsed = fw_app_parse_args(&a->s, argc, argv, err, sizeof err);
    if (parsed > 0) { fw_app_usage(stdout); return 0; }
    if (parsed < 0 || fw_app_setup(&a->s, err, sizeof err)) return die(err);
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
