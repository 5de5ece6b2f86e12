/* rcs-fw's parts: the run's state (options, model, configuration and data of
 * fw_setup, the transport's port, the timing histograms) and the files that
 * act on it: loops.c (the lockstep and realtime clocks around one tick),
 * telemetry.c (LCM status and config, stderr summaries, --timing-out),
 * rt.c (--rt), usage.c (--help), args.c (the command line); main.c strings
 * them together. rcs-batch (host/batch) runs the same parts with the plant
 * in its own process. */
#ifndef FW_APP_H
#define FW_APP_H

#include <stdint.h>
#include <stdio.h>

#include "fw_setup.h"
#include "fw_timing.h"
#include "port.h"

typedef struct {
    fw_setup s;                  /* options, model, configuration, data, CTRL_CONFIG figures */
    fw_port port;                /* states in, commands out (LCM or SocketCAN) */
    fw_hist period_hist, compute_hist;
    int64_t overruns;
    int64_t bus_off_seen;        /* bus_off_events already faulted on */
    int over_can;                /* state and commands over SocketCAN: LCM polled for CTRL_RESET */
} fw_app;

/* Read by tests/unit/heap_probe.c (LD_PRELOAD) through the dynamic symbol
 * table: heap calls are counted only while rcs_fw_steady is set. */
extern volatile unsigned long long rcs_fw_tick;
extern volatile int rcs_fw_steady;

void fw_app_usage(FILE *f);
int64_t fw_app_now_ns(void);

/* The command line (argv[0] skipped): 0, 1 after --help, -1 with a
 * one-line message in err. */
int fw_app_parse_args(fw_setup *s, int argc, char **argv, char *err, size_t errlen);
/* The robot file, then the configuration from the options; -1 with a message. */
int fw_app_setup(fw_setup *s, char *err, size_t errlen);

/* One tick once the state is in hand (fresh NULL: none came): resets, the
 * law, the command to the port, the setpoint, status and config telemetry.
 * Returns 1 when the run is over (the state of the plant's end time answered). */
int fw_app_tick(fw_app *a, const fw_state *fresh, int64_t wake_ns);

/* The run until its end: 0, or -1 when no first state came within --wait-state. */
int fw_app_run_lockstep(fw_app *a);
int fw_app_run_realtime(fw_app *a);

void fw_app_print_setup(const fw_app *a);
void fw_app_print_summary(const fw_app *a);
void fw_app_publish_status(fw_app *a);
void fw_app_publish_config(const fw_app *a);
void fw_app_write_timing(const fw_app *a, const char *rt_report);

/* --rt / --cpu as asked; the report says what was granted (also on
 * CTRL_CONFIG as rt_*). 0 when all of it was granted. */
int fw_app_rt_setup(fw_app *a, char *report, size_t len);

#endif
