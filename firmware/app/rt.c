/* --rt, --cpu: real-time scheduling asked of the kernel and what it granted. */
#ifdef __linux__
#define _GNU_SOURCE                  /* sched_setaffinity, CPU_SET */
#endif
#include "fw_app.h"

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>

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

static void param_update(fw_app *a, const char *name, double v)
{
    for (int i = 0; i < a->s.pcount; ++i)
        if (!strcmp(a->s.pnames[i], name)) a->s.pvalues[i] = v;
}

int fw_app_rt_setup(fw_app *a, char *report, size_t len)
{
    const fw_options *o = &a->s.opt;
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
    fw_setup_param(&a->s, "rt_requested", 0, o->rt ? 1.0 : 0.0);
    fw_setup_param(&a->s, "rt_priority", 0, o->rt ? (double)o->rt_priority : 0.0);
    fw_setup_param(&a->s, "rt_fifo_granted", 0, (double)fifo);
    fw_setup_param(&a->s, "rt_mlockall_granted", 0, (double)lock);
    fw_setup_param(&a->s, "rt_cpu", 0, (double)o->cpu);
    fw_setup_param(&a->s, "rt_affinity_granted", 0, (double)aff);
    fw_setup_param(&a->s, "rt_all_granted", 0, (o->rt || o->cpu >= 0) && all ? 1.0 : 0.0);
    /* a real-time thread however it became one (--rt, or started under SCHED_FIFO/RR) */
    const int policy = sched_getscheduler(0);
    const int rt_thread = policy == SCHED_FIFO || policy == SCHED_RR;
    fw_setup_param(&a->s, "rt_thread", 0, rt_thread ? 1.0 : 0.0);
    if (o->overrun_budget == -2) {           /* a deadline budget needs a real-time thread */
        a->s.cfg.overrun_budget = rt_thread ? FW_DEFAULT_OVERRUN_BUDGET : -1;
        param_update(a, "overrun_budget", (double)a->s.cfg.overrun_budget);
    }
    return all ? 0 : -1;
}
