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
 * wrote; host/tools/analyze_run.py checks the sequence counters for gaps.
 *
 * On a udpm:// URL (LCM's default) it reads the multicast socket itself, a
 * batch per wake (udpm_rx.h: liblcm's receive thread costs a wake per
 * message); any other provider goes through liblcm. */
#define _DEFAULT_SOURCE
#include <inttypes.h>
#include <lcm/lcm.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <poll.h>
#include <time.h>

#include "udpm_rx.h"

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

static void write_event(const char *channel, const uint8_t *data, uint32_t size, int64_t recv_utime, void *user)
{
    (void)user;
    lcm_eventlog_event_t ev;
    memset(&ev, 0, sizeof ev);
    ev.timestamp = recv_utime;
    ev.channellen = (int32_t)strlen(channel);
    ev.datalen = (int32_t)size;
    ev.channel = (char *)channel;
    ev.data = (void *)data;
    if (lcm_eventlog_write_event(g_log, &ev) != 0) {
        g_write_errors++;
        return;
    }
    g_events++;
    g_bytes += size;
}

static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    write_event(channel, rbuf->data, rbuf->data_size, rbuf->recv_utime, user);
}

static int64_t g_flushed, g_last_flush_us;

/* The file grows every 20 ms, not per batch. */
static void maybe_flush(void)
{
    const int64_t now = now_us();
    if (g_events > g_flushed && now - g_last_flush_us >= 20000) {
        fflush(g_log->f);
        g_flushed = g_events;
        g_last_flush_us = now;
    }
}

/* Woken by the first message, each loop takes everything queued behind it,
 * then sleeps a little so that the next wake finds a batch: one wake and one
 * flush per batch rather than per message (on a lockstep run under TCG, where
 * a wake costs most, 5 ms against 2 ms took the logger's share of 4,000 arm2
 * ticks over vcan from 2.4 s to 1 s). A full batch naps 1 ms: the socket
 * buffer (recv_buf_size) must hold what comes during the nap. */
static const struct timespec k_nap = {0, 5000000}, k_short_nap = {0, 1000000};

/* The log file is created once the receiver listens, so that a script can
 * start the publishers as soon as FILE exists. */
static int open_log(const char *path)
{
    g_log = lcm_eventlog_create(path, "w");
    if (!g_log) {
        fprintf(stderr, "rcs-logger: cannot create %s\n", path);
        return 1;
    }
    return 0;
}

/* udpm: the socket's queue, drained by recvmmsg. */
static int record_udpm(udpm_rx *rx)
{
    struct pollfd pfd = {.fd = udpm_rx_fd(rx), .events = POLLIN, .revents = 0};
    while (!g_stop) {
        int n = 0;
        if (poll(&pfd, 1, 50) > 0 && (n = udpm_rx_drain(rx, write_event, NULL)) < 0) {
            fprintf(stderr, "rcs-logger: receive failed\n");
            return 1;
        }
        maybe_flush();
        nanosleep(n >= 256 ? &k_short_nap : &k_nap, NULL);
    }
    return udpm_rx_drain(rx, write_event, NULL) < 0;
}

/* Any other provider: liblcm's queue of --queue messages. */
static int record_lcm(const char *url, long queue, const char *path)
{
    lcm_t *lcm = lcm_create(url);
    if (!lcm) {
        fprintf(stderr, "rcs-logger: cannot open LCM (%s)\n", url ? url : "default URL");
        return 1;
    }
    lcm_subscription_t *sub = lcm_subscribe(lcm, ".*", on_message, NULL);
    if (!sub || lcm_subscription_set_queue_capacity(sub, (int)queue) != 0) {
        fprintf(stderr, "rcs-logger: cannot subscribe\n");
        lcm_destroy(lcm);
        return 1;
    }
    if (open_log(path) != 0) {
        lcm_destroy(lcm);
        return 1;
    }
    int rc = 0;
    while (!g_stop) {
        int r = lcm_handle_timeout(lcm, 50);
        for (int n = 0; r > 0 && n < 100000; ++n)
            r = lcm_handle_timeout(lcm, 0);
        if (r < 0) {
            if (!g_stop) {  /* not the select() a stop signal interrupted */
                fprintf(stderr, "rcs-logger: lcm_handle failed\n");
                rc = 1;
            }
            break;
        }
        maybe_flush();
        nanosleep(&k_nap, NULL);
    }
    /* Drain what the receive thread already queued. */
    while (lcm_handle_timeout(lcm, 0) > 0) {
    }
    lcm_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
    return rc;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: rcs-logger [--lcm-url URL] [--queue N] [--quiet] FILE\n"
            "Records every LCM message into FILE (lcm-logger's event-log format) until\n"
            "SIGINT or SIGTERM, so that nothing is dropped while it is busy: on udpm://\n"
            "(LCM's default) the socket's buffer holds what comes meanwhile, on other\n"
            "providers a subscription queue of N messages (lcm-logger has 30). FILE is\n"
            "created once the logger listens: a script can start publishing when it exists.\n"
            "  --lcm-url URL  LCM provider (default: $LCM_DEFAULT_URL or LCM's default);\n"
            "                 add recv_buf_size=4194304 for bursts\n"
            "  --queue N      other providers: messages held between liblcm's receive\n"
            "                 thread and the writer (default 1000000)\n"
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
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    int rc;
    if (udpm_rx_handles(url)) {
        char why[256];
        udpm_rx *rx = udpm_rx_open(url, why, sizeof why);
        if (!rx) {
            fprintf(stderr, "rcs-logger: cannot open LCM: %s\n", why);
            return 1;
        }
        if (open_log(path) != 0) {
            udpm_rx_close(rx);
            return 1;
        }
        rc = record_udpm(rx);
        if (udpm_rx_bad(rx) && !quiet)
            fprintf(stderr, "rcs-logger: %" PRId64 " datagrams were not LCM messages\n", udpm_rx_bad(rx));
        if (udpm_rx_dropped(rx)) /* even with --quiet: the log is incomplete */
            fprintf(stderr, "rcs-logger: the kernel dropped %" PRId64 " datagrams (receive buffer full; raise "
                    "recv_buf_size on the URL)\n", udpm_rx_dropped(rx));
        udpm_rx_close(rx);
    } else {
        rc = record_lcm(url, queue, path);
        if (!g_log) return 1;
    }
    lcm_eventlog_destroy(g_log);
    if (!quiet)
        fprintf(stderr, "rcs-logger: %" PRId64 " events, %" PRId64 " bytes of data to %s%s\n", g_events, g_bytes,
                path, g_write_errors ? " (WRITE ERRORS)" : "");
    return (rc || g_write_errors) ? 1 : 0;
}
