/* The two clocks of rcs-fw: lockstep (the arrival of state k is the clock;
 * the run ends on the state that carries the plant's end time) and realtime
 * (1 kHz on absolute CLOCK_MONOTONIC deadlines), around one tick. */
#ifdef __linux__
#define _GNU_SOURCE
#endif
#include "fw_app.h"

#include <errno.h>
#include <time.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif

#include "lcm_port.h"

#define WARMUP_TICKS 200
#define STATUS_EVERY_TICKS 100
#define CONFIG_EVERY_TICKS 1000

volatile unsigned long long rcs_fw_tick;
volatile int rcs_fw_steady;

int64_t fw_app_now_ns(void)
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

int fw_app_tick(fw_app *a, const fw_state *fresh, int64_t wake_ns)
{
    fw_command cmd;
    const fw_run_state before = a->s.data.state;
    const int64_t refused = a->s.data.resets_refused;
    /* an explicit reset (CTRL_RESET) acts before this tick's state */
    for (int r = fw_lcm_take_resets(a->over_can); r > 0; --r) fw_ctrl_reset(&a->s.cfg, &a->s.data);
    const fw_run_state after_reset = a->s.data.state;
    /* the transport's controller went bus-off since the last tick (CAN error
     * frame): latched before the law runs, this tick already answers safe */
    if (a->port.c.bus_off_events > a->bus_off_seen) {
        a->bus_off_seen = a->port.c.bus_off_events;
        fw_ctrl_fault(&a->s.data, FW_FAULT_BUS_OFF);
    }
    const int have = fw_ctrl_tick(&a->s.cfg, &a->s.data, fresh, &cmd);
    if (have) {
        a->port.send_command(&a->port, &cmd);
        if (a->s.cfg.kind == FW_CTRL_TENDON) fw_lcm_publish_tendon_setpoint(&a->s.data, a->s.cfg.tendon.output);
        else fw_lcm_publish_setpoint(&a->s.data, a->s.model.n);
    }
    if (a->s.opt.inject_compute_us > 0.0) {   /* test hook: burn compute time */
        const int64_t until = wake_ns + (int64_t)(a->s.opt.inject_compute_us * 1e3);
        while (fw_app_now_ns() < until) {}
    }
    fw_hist_add(&a->compute_hist, (double)(fw_app_now_ns() - wake_ns) * 1e-3);
    rcs_fw_tick = (unsigned long long)a->s.data.ticks;
    rcs_fw_steady = a->s.data.state == FW_RUN_RUNNING && a->s.data.ticks > WARMUP_TICKS;
    if (a->s.data.state != before || after_reset != before || a->s.data.resets_refused != refused ||
        a->s.data.ticks % STATUS_EVERY_TICKS == 0)
        fw_app_publish_status(a);
    if (a->s.data.ticks % CONFIG_EVERY_TICKS == 0) fw_app_publish_config(a);
    return have && fw_ctrl_plant_time_reached(fresh, a->s.opt.duration_s);
}

/* Waits for the first state, announcing the configuration every 100 ms (the
 * simulator starts when it sees CTRL_CONFIG). */
static int wait_first_state(fw_app *a, fw_state *s)
{
    const int64_t t_end = fw_app_now_ns() + (int64_t)(a->s.opt.wait_state_s * 1e9);
    while (fw_app_now_ns() < t_end) {
        fw_app_publish_config(a);
        fw_app_publish_status(a);
        if (a->port.poll_state(&a->port, s, 100000)) return 1;
    }
    return 0;
}

int fw_app_run_lockstep(fw_app *a)
{
    fw_state s;
    if (!wait_first_state(a, &s)) return -1;
    int64_t wake = fw_app_now_ns();
    for (;;) {
        if (fw_app_tick(a, &s, wake)) return 0;
        int got = 0;
        const int64_t deadline = fw_app_now_ns() + (int64_t)(a->s.opt.lockstep_timeout_s * 1e9);
        while (!got && fw_app_now_ns() < deadline) got = a->port.poll_state(&a->port, &s, 100000);
        wake = fw_app_now_ns();
        if (!got) {                      /* the plant is gone: latch, answer once, stop */
            fw_ctrl_fault(&a->s.data, FW_FAULT_STALE_STATE);
            fw_app_tick(a, NULL, wake);
            return 0;
        }
    }
}

int fw_app_run_realtime(fw_app *a)
{
    fw_state s;
    const int64_t period = (int64_t)a->s.opt.period_us * 1000;
#ifdef __linux__
    /* The default 50 us timer slack of a normal thread would be added to every wake-up. */
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
#endif
    if (!wait_first_state(a, &s)) return -1;
    /* Tick half a period after the states arrive: the most room for jitter on
     * either side when the plant ticks on its own 1 kHz clock. */
    const int64_t t0 = fw_app_now_ns() + period / 2;
    int64_t k = 0;
    int have = 1;
    for (;;) {
        const int64_t deadline = t0 + k * period;
        sleep_until(deadline);
        const int64_t wake = fw_app_now_ns();
        fw_hist_add(&a->period_hist, (double)(wake - deadline) * 1e-3);
        if (k > 0) have = a->port.poll_state(&a->port, &s, 0);
        fw_app_tick(a, have ? &s : NULL, wake);
        if ((double)(wake - t0) * 1e-9 >= a->s.opt.duration_s) return 0;
        ++k;
        const int64_t end = fw_app_now_ns();
        if (end >= t0 + (k + 1) * period) {   /* missed a whole period: skip to the next deadline */
            a->overruns++;
            const fw_run_state st = a->s.data.state;
            fw_ctrl_overrun(&a->s.cfg, &a->s.data);    /* overrun_budget: counted in a 1000-tick window */
            if (a->s.data.state != st) fw_app_publish_status(a);
            k = (end - t0) / period + 1;
        }
    }
}
