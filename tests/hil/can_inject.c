/* can_inject: bad frames on a SocketCAN bus against a running rcs-fw.
 * Frames are built with the firmware core's own codec
 * (fw_can_encode_state), then spoiled one way at a time.
 *
 *   can_inject --mode plant [--iface vcan0] [--good 700] [--silence-ms 400] [--bad 1]
 *     plays the 2-link arm's plant itself over CAN FD at 1 kHz (absolute
 *     deadlines): `good` valid state frames at a fixed pose, with (--bad 1)
 *     the bad frames of the schedule below after state 350 and the burst
 *     after state 400, then silence (state loss: silence-ms, and on until the
 *     firmware's first safe command, 5 s at most); with --resume N, N more
 *     good states after the silence, numbered on the plant's clock (the
 *     first is state good + silence-ms), then --tail-ms of silence.
 *     It reads the firmware's command frames all along.
 *   can_inject --mode junk [--iface vcan0] [--after-states 2000]
 *     joins a running closed loop: after `after-states` state frames of the
 *     plant were seen, the same bad frames once each (repeated and stale ones
 *     made from frames the plant just sent).
 *
 * Schedule (both modes), per robot arm2 / CAN FD (state frame 0x152, 16 B):
 *   wrong DLC      5 x 0x152 FD with 8 bytes, 5 x 0x152 classic (8 bytes)
 *   unknown ID     5 x 0x153 FD 16 B, 5 x 0x120 classic 6 B (a classic state
 *                  frame on an FD bus): in the firmware's filter block, counted;
 *                  5 x 0x7FF and 5 x extended 0x152: outside its kernel filter,
 *                  never delivered, so not counted
 *   repeated       the last state frame again, 5 times
 *   stale          the frames of the states 1..5 ticks before the last
 *   bad range      5 x 0x152 with the invalid raw Q (-2^23)
 *   burst          1,000 junk frames written back to back within one tick:
 *                  random IDs of the block but not 0x152, random lengths, or
 *                  0x152 with a wrong length
 * Prints one JSON object: what was sent per category and what came back. */
#define _GNU_SOURCE
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "fw_can.h"

#define STATE_ID 0x152u
#define STATE_LEN 16             /* 16-bit COUNTER + 2 x 44 bits, a CAN FD length */
#define Q1_BIT 16                /* Q_1's start bit */
#define CMD_ID 0x140u

static int g_sock = -1;
static fw_can_cfg g_cfg;

typedef struct {
    long wrong_dlc, unknown_id, filtered, repeated, stale, bad_range, burst_bad_id, burst_bad_dlc;
    long good_states, write_retries;
    double burst_s;
    long cmds, cmds_safe, cmds_safe_nonzero, cmds_bad;
    long plant_states_seen;
    long resumed_states;         /* good states after the silence (--resume) */
    long last_seq;               /* seq of the last good state sent */
} stats_t;

static stats_t st;

static int64_t now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static void sleep_until(int64_t t_ns)
{
    struct timespec t = {.tv_sec = t_ns / 1000000000LL, .tv_nsec = t_ns % 1000000000LL};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL) == EINTR) {
    }
}

static int open_bus(const char *iface)
{
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (s < 0) {
        perror("can_inject: socket(PF_CAN)");
        return -1;
    }
    int on = 1;
    if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) {
        perror("can_inject: CAN_RAW_FD_FRAMES");
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", iface);
    if (ioctl(s, SIOCGIFINDEX, &ifr) < 0) {
        fprintf(stderr, "can_inject: interface %s: %s\n", iface, strerror(errno));
        return -1;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(s, (struct sockaddr *)&addr, sizeof addr) < 0) {
        perror("can_inject: bind");
        return -1;
    }
    struct timeval tv = {.tv_sec = 0, .tv_usec = 1000};
    setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    return s;
}

/* Writes one frame; vcan has no queue of its own, so ENOBUFS (socket send
 * buffer full) is retried. */
static void put(uint32_t id, int fd, int len, const uint8_t *data)
{
    struct canfd_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = id;
    cf.len = (uint8_t)len;
    if (fd) cf.flags = CANFD_BRS;
    memcpy(cf.data, data, (size_t)len);
    const size_t mtu = fd ? CANFD_MTU : CAN_MTU;
    for (int tries = 0; tries < 10000; ++tries) {
        if (write(g_sock, &cf, mtu) == (ssize_t)mtu) return;
        if (errno != ENOBUFS && errno != EAGAIN) break;
        st.write_retries++;
        usleep(50);
    }
    fprintf(stderr, "can_inject: write id 0x%x: %s\n", id, strerror(errno));
    exit(1);
}

static void put_frame(const fw_can_frame *f)
{
    put(f->id, f->fd, f->len, f->data);
}

static fw_can_frame state_frame(int64_t seq)
{
    fw_state s;
    memset(&s, 0, sizeof s);
    s.n = 2;
    s.seq = seq;
    s.t_s = (double)seq * 1e-3;
    s.q_rad[0] = 1.0899;   /* the start pose of the seed scenario */
    s.q_rad[1] = 1.1448;
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    int n = 0;
    if (fw_can_encode_state(&g_cfg, &s, f, FW_CAN_MAX_FRAMES, &n) != 0 || n != 1) {
        fprintf(stderr, "can_inject: cannot encode state %lld\n", (long long)seq);
        exit(1);
    }
    return f[0];
}

/* Reads what is pending: commands of the firmware, states of a plant (the
 * last 8 in arrival order). */
static fw_can_frame g_seen[8];

static void drain(int block_first)
{
    for (int i = 0; i < 100000; ++i) {
        struct canfd_frame cf;
        const ssize_t r = recv(g_sock, &cf, sizeof cf, (i == 0 && block_first) ? 0 : MSG_DONTWAIT);
        if (r != CAN_MTU && r != CANFD_MTU) return;
        const uint32_t id = cf.can_id & CAN_SFF_MASK;
        if (id == CMD_ID && r == CANFD_MTU) {
            st.cmds++;
            const unsigned mode = fw_can_get_bits(cf.data, 8, 8);
            if (mode == FW_MODE_SAFE) {
                st.cmds_safe++;
                for (int j = 0; j < 2; ++j)
                    if (fw_can_get_bits(cf.data, 16 + 16 * j, 16) != 0) st.cmds_safe_nonzero++;
            } else if (mode != FW_MODE_TORQUE) {
                st.cmds_bad++;
            }
        } else if (id == STATE_ID && r == CANFD_MTU && cf.len == STATE_LEN) {
            fw_can_frame *f = &g_seen[st.plant_states_seen % 8];
            f->id = id;
            f->fd = 1;
            f->len = cf.len;
            memcpy(f->data, cf.data, cf.len);
            st.plant_states_seen++;
        }
    }
}

static uint32_t rng_state = 12345u;

static uint32_t rnd(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}

/* The schedule above but the burst. `last` is the newest good state frame,
 * `older(k)` the one k states before it. */
static void bad_frames(const fw_can_frame *last, const fw_can_frame *older[5])
{
    uint8_t z[64];
    memset(z, 0, sizeof z);
    for (int i = 0; i < 5; ++i) {
        put(STATE_ID, 1, 8, last->data);                 /* FD, 8 bytes instead of 16 */
        put(STATE_ID, 0, 8, last->data);                 /* classic */
        st.wrong_dlc += 2;
        put(STATE_ID + 1, 1, STATE_LEN, last->data);     /* 0x153: in the block, not ours */
        put(0x120, 0, 6, last->data);                    /* classic state frame on an FD bus */
        st.unknown_id += 2;
        put(0x7FF, 1, STATE_LEN, last->data);            /* outside the kernel filter */
        put(STATE_ID | CAN_EFF_FLAG, 1, STATE_LEN, last->data); /* extended: filtered */
        st.filtered += 2;
    }
    for (int i = 0; i < 5; ++i) {
        put_frame(last);
        st.repeated++;
    }
    for (int i = 0; i < 5; ++i) {
        put_frame(older[i]);
        st.stale++;
    }
    for (int i = 0; i < 5; ++i) {
        fw_can_frame f = *last;
        fw_can_put_bits(f.data, Q1_BIT, 24, 0x800000u); /* Q_1 = invalid raw */
        put_frame(&f);
        st.bad_range++;
    }
}

static void burst(const fw_can_frame *last)
{
    static const uint8_t fd_lens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    uint8_t data[64];
    const int64_t t0 = now_ns();
    for (int i = 0; i < 1000; ++i) {
        for (int b = 0; b < 64; ++b) data[b] = (uint8_t)rnd();
        const uint32_t pick = rnd() % 3;
        if (pick == 0) {           /* an ID of the FD block, not the state frame */
            uint32_t id = 0x150u + rnd() % 16u;
            if (id == STATE_ID) id = 0x15Fu;
            put(id, 1, fd_lens[rnd() % 16], data);
            st.burst_bad_id++;
        } else if (pick == 1) {    /* a classic ID of the block */
            put(0x120u + rnd() % 16u, 0, (int)(rnd() % 9), data);
            st.burst_bad_id++;
        } else {                   /* the state frame with a wrong length */
            int len = fd_lens[rnd() % 16];
            if (len == STATE_LEN) len = 20;
            memcpy(data, last->data, STATE_LEN);
            put(STATE_ID, 1, len, data);
            st.burst_bad_dlc++;
        }
    }
    st.burst_s = (double)(now_ns() - t0) * 1e-9;
}

static void print_json(void)
{
    printf("{\"wrong_dlc\": %ld, \"unknown_id\": %ld, \"filtered\": %ld, \"repeated\": %ld, \"stale\": %ld, "
           "\"bad_range\": %ld, \"burst_bad_id\": %ld, \"burst_bad_dlc\": %ld, \"burst_s\": %.6f, "
           "\"good_states\": %ld, \"write_retries\": %ld, \"cmds\": %ld, \"cmds_safe\": %ld, "
           "\"cmds_safe_nonzero\": %ld, \"cmds_bad_mode\": %ld, \"plant_states_seen\": %ld, \"resumed_states\": %ld, \"last_seq\": %ld}\n",
           st.wrong_dlc, st.unknown_id, st.filtered, st.repeated, st.stale, st.bad_range, st.burst_bad_id,
           st.burst_bad_dlc, st.burst_s, st.good_states, st.write_retries, st.cmds, st.cmds_safe,
           st.cmds_safe_nonzero, st.cmds_bad, st.plant_states_seen, st.resumed_states, st.last_seq);
    fflush(stdout);
}

static void quiet_ms(long ms)
{
    const int64_t t_end = now_ns() + ms * 1000000LL;
    while (now_ns() < t_end) drain(1);
}

/* The state loss: silence for ms and on until the firmware's first safe
 * command, at most 5 s more. Under TCG on a loaded host the firmware may run
 * fewer ticks than the wall clock's in ms; the silence must outlast its
 * freshness limit in its own ticks, and the states resumed after it stay
 * numbered on the plant's clock (good + ms) whatever its wall length. */
static void silence_until_fault(long ms)
{
    const int64_t t0 = now_ns(), t_end = t0 + ms * 1000000LL, t_max = t_end + 5000000000LL;
    for (int64_t t = t0; t < t_end || (st.cmds_safe == 0 && t < t_max); t = now_ns()) drain(1);
}

static int run_plant(long good, long silence_ms, int bad, long resume, long tail_ms)
{
    const int64_t period = 1000000;
    int64_t t = now_ns();
    fw_can_frame hist[8];
    for (long k = 0; k < good; ++k) {
        sleep_until(t);
        const fw_can_frame f = state_frame(k);
        put_frame(&f);
        st.good_states++;
        st.last_seq = k;
        hist[k % 8] = f;
        if (bad && k == 350) {
            const fw_can_frame *older[5];
            for (int i = 0; i < 5; ++i) older[i] = &hist[(k - 1 - i) % 8];
            bad_frames(&f, older);
        } else if (bad && k == 400) {
            burst(&f);
        }
        drain(0);
        t += period;
    }
    silence_until_fault(silence_ms);
    if (resume > 0) {
        t = now_ns();
        for (long i = 0; i < resume; ++i) {
            sleep_until(t);
            const fw_can_frame f = state_frame(good + silence_ms + i);
            put_frame(&f);
            st.resumed_states++;
            st.last_seq = good + silence_ms + i;
            drain(0);
            t += period;
        }
        quiet_ms(tail_ms);
    }
    print_json();
    return 0;
}

static int run_junk(long after_states, double timeout_s)
{
    const int64_t t_end = now_ns() + (int64_t)(timeout_s * 1e9);
    while (st.plant_states_seen < after_states) {
        if (now_ns() > t_end) {
            fprintf(stderr, "can_inject: saw %ld plant states in %.0f s, wanted %ld\n", st.plant_states_seen,
                    timeout_s, after_states);
            print_json();
            return 1;
        }
        drain(1);
    }
    /* In a running loop the plant may have sent newer states by the time these
     * go out, so a "repeated" frame can arrive as stale: only their sum is
     * exact (the firmware's counts are compared that way). */
    const long n = st.plant_states_seen;
    const fw_can_frame last = g_seen[(n - 1) % 8];
    const fw_can_frame *older[5];
    for (int i = 0; i < 5; ++i) older[i] = &g_seen[(n - 2 - i) % 8];
    bad_frames(&last, older);
    burst(&last);
    /* Follow the loop to its end: no plant frame for 1 s. */
    long seen = st.plant_states_seen;
    int64_t quiet_since = now_ns();
    while (now_ns() < t_end && now_ns() - quiet_since < 1000000000LL) {
        drain(1);
        if (st.plant_states_seen != seen) {
            seen = st.plant_states_seen;
            quiet_since = now_ns();
        }
    }
    print_json();
    return 0;
}

int main(int argc, char **argv)
{
    const char *iface = "vcan0", *mode = NULL;
    long good = 700, silence_ms = 400, after = 2000, bad = 1, resume = 0, tail_ms = -1;
    double timeout_s = 120;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            printf("usage: can_inject --mode plant|junk [--iface vcan0] [--good N] [--silence-ms MS] [--bad 0|1]\n"
                   "                  [--resume N] [--tail-ms MS] [--after-states N] [--timeout S]\n");
            return 0;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "can_inject: %s needs a value\n", argv[i]);
            return 2;
        }
        const char *v = argv[++i];
        if (!strcmp(argv[i - 1], "--mode")) mode = v;
        else if (!strcmp(argv[i - 1], "--iface")) iface = v;
        else if (!strcmp(argv[i - 1], "--good")) good = atol(v);
        else if (!strcmp(argv[i - 1], "--silence-ms")) silence_ms = atol(v);
        else if (!strcmp(argv[i - 1], "--after-states")) after = atol(v);
        else if (!strcmp(argv[i - 1], "--bad")) bad = atol(v);
        else if (!strcmp(argv[i - 1], "--resume")) resume = atol(v);
        else if (!strcmp(argv[i - 1], "--tail-ms")) tail_ms = atol(v);
        else if (!strcmp(argv[i - 1], "--timeout")) timeout_s = atof(v);
        else {
            fprintf(stderr, "can_inject: unknown option %s\n", argv[i - 1]);
            return 2;
        }
    }
    if (!mode || (strcmp(mode, "plant") && strcmp(mode, "junk")) || good < 500 || silence_ms < 0 || after < 10 ||
        resume < 0) {
        fprintf(stderr, "can_inject: --mode plant|junk required (--good >= 500, --after-states >= 10)\n");
        return 2;
    }
    g_cfg.robot = FW_CAN_ROBOT_ARM2;
    g_cfg.variant = FW_CAN_FDBUS;
    g_cfg.n_joints = 2;
    g_cfg.period_s = 1e-3;
    g_sock = open_bus(iface);
    if (g_sock < 0) return 1;
    return !strcmp(mode, "plant") ? run_plant(good, silence_ms, bad != 0, resume, tail_ms < 0 ? silence_ms : tail_ms) : run_junk(after, timeout_s);
}
