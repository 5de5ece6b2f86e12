/* rcs-logger: records every LCM message into an lcm-logger event log (the
 * same file format, readable by lcm-logplayer, lcm-spy and our tools), and
 * keeps them all under load.
 *
 * Why not lcm-logger: LCM 1.3.1's lcm-logger subscribes with the default
 * queue of 30 messages per subscription, and its receive thread drops the
 * newest message once that queue is full. A lockstep run publishes ~30,000
 * messages/s, so a logger descheduled for a millisecond loses some (measured:
 * 0-3.6 % of the states of a busy run). Here the queue holds up to
 * --queue messages (default 1,000,000) and the socket asks for a large
 * receive buffer (recv_buf_size on the URL). At exit it prints what it
 * wrote; host/tools/analyze_run.py checks the sequence counters for gaps. */
#define _DEFAULT_SOURCE
#include <inttypes.h>
#include <lcm/lcm.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static volatile sig_atomic_t g_stop;

static int64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}
static void on_signal(int sig) { (void)sig; g_stop = 1; }

static lcm_eventlog_t *g_log;
static int64_t g_events, g_bytes, g_write_errors;

static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)user;
    lcm_eventlog_event_t ev;
    memset(&ev, 0, sizeof ev);
    ev.timestamp = rbuf->recv_utime;
    ev.channellen = (int32_t)strlen(channel);
    ev.datalen = (int32_t)rbuf->data_size;
    ev.channel = (char *)channel;
    ev.data = rbuf->data;
    if (lcm_eventlog_write_event(g_log, &ev) != 0) {
        g_write_errors++;
        return;
    }
    g_events++;
    g_bytes += rbuf->data_size;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: rcs-logger [--lcm-url URL] [--queue N] [--quiet] FILE\n"
            "Records every LCM message into FILE (lcm-logger's event-log format) until\n"
            "SIGINT or SIGTERM, with a subscription queue of N messages (default\n"
            "1000000; lcm-logger has 30) so nothing is dropped while it is busy.\n"
            "  --lcm-url URL  LCM provider (default: $LCM_DEFAULT_URL or LCM's default);\n"
            "                 add recv_buf_size=4194304 for bursts\n"
            "  --queue N      messages held between the receive thread and the writer\n"
            "  --quiet        no summary at exit\n"
            "Exit: 0 ok, 1 runtime error (LCM, file), 2 bad arguments.\n");
}

int main(int argc, char **argv)
{
    const char *url = NULL, *path = NULL;
    long queue = 1000000;
    int quiet = 0;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "--quiet") || !strcmp(argv[i], "-q")) {
            quiet = 1;
        } else if (!strcmp(argv[i], "--lcm-url") && i + 1 < argc) {
            url = argv[++i];
        } else if (!strcmp(argv[i], "--queue") && i + 1 < argc) {
            char *end = NULL;
            queue = strtol(argv[++i], &end, 10);
            if (!end || *end || queue < 1 || queue > 100000000) {
                fprintf(stderr, "rcs-logger: --queue must be an integer in [1, 1e8], not '%s'\n", argv[i]);
                return 2;
            }
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "rcs-logger: unknown option '%s' (see --help)\n", argv[i]);
            return 2;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "rcs-logger: one FILE only (see --help)\n");
            return 2;
        }
    }
    if (!path) {
        usage(stderr);
        return 2;
    }
    g_log = lcm_eventlog_create(path, "w");
    if (!g_log) {
        fprintf(stderr, "rcs-logger: cannot create %s\n", path);
        return 1;
    }
    lcm_t *lcm = lcm_create(url);
    if (!lcm) {
        fprintf(stderr, "rcs-logger: cannot open LCM (%s)\n", url ? url : "default URL");
        lcm_eventlog_destroy(g_log);
        return 1;
    }
    lcm_subscription_t *sub = lcm_subscribe(lcm, ".*", on_message, NULL);
    if (!sub || lcm_subscription_set_queue_capacity(sub, (int)queue) != 0) {
        fprintf(stderr, "rcs-logger: cannot subscribe\n");
        return 1;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    /* Woken by the first message, it takes everything queued behind it, then
     * sleeps a little so that the next wake finds a batch: one wake and one
     * flush per batch rather than per message (on a lockstep run under TCG,
     * where a wake costs most, this halves the logger's share of a tick).
     * The queue holds what arrives meanwhile; files grow every 20 ms. */
    int64_t flushed = 0, last_flush_us = 0;
    while (!g_stop) {
        int r = lcm_handle_timeout(lcm, 50);
        for (int n = 0; r > 0 && n < 100000; ++n)
            r = lcm_handle_timeout(lcm, 0);
        if (r < 0) {
            if (!g_stop)   /* not the select() a stop signal interrupted */
                fprintf(stderr, "rcs-logger: lcm_handle failed\n");
            break;
        }
        const int64_t now = now_us();
        if (g_events > flushed && now - last_flush_us >= 20000) {
            fflush(g_log->f);
            flushed = g_events;
            last_flush_us = now;
        }
        const struct timespec nap = {0, 2000000};
        nanosleep(&nap, NULL);
    }
    /* Drain what the receive thread already queued. */
    while (lcm_handle_timeout(lcm, 0) > 0) {
    }
    lcm_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
    lcm_eventlog_destroy(g_log);
    if (!quiet)
        fprintf(stderr, "rcs-logger: %" PRId64 " events, %" PRId64 " bytes of data to %s%s\n", g_events, g_bytes,
                path, g_write_errors ? " (WRITE ERRORS)" : "");
    return g_write_errors ? 1 : 0;
}
