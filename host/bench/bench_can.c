/* bench_can: the firmware's CAN codec (firmware/core/fw_can.h) through its
 * public API only, so the same file links against any version of fw_can.c.
 * host/bench/can_codec.py builds one binary with the current codec and one
 * with an older one, and compares the two.
 *
 *   bench_can dump SEED                 every encode and decode result of a
 *                                       seeded random run (all robots, joint
 *                                       counts, classic and FD, bad input too),
 *                                       as text: two codecs agree when the
 *                                       dumps are identical
 *   bench_can tick ROBOT VARIANT N ITERS  ITERS firmware-side codec ticks
 *                                       (bench_codec_tick: decode one state,
 *                                       encode one command), for callgrind
 *   bench_can link ROBOT VARIANT N ITERS  ITERS ticks of both ends of the link
 *                                       (bench_link_tick)
 *   bench_can time ROBOT VARIANT N ITERS REPS  median wall ns per tick
 *
 * ROBOT 0 arm2, 1 puma560, 2 xjoint; VARIANT 0 classic, 1 CAN FD. */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_can_tick.h"
#include "fw_can.h"

/* A value near v with a few special cases: range ends, steps halfway
 * between two raw values (rounding ties), non-finite. */
static double pick(double range, double res, long raw_max, int unsigned_)
{
    double lo = unsigned_ ? 0.0 : -range;
    switch (bench_rng_int(16)) {
    case 0: return (unsigned_ ? 1 : (bench_rng_int(2) ? 1 : -1)) * (double)raw_max * res;
    case 1: return (unsigned_ ? 1 : (bench_rng_int(2) ? 1 : -1)) * ((double)raw_max + 0.5) * res;
    case 2: return ((double)(bench_rng_int(2000) - (unsigned_ ? 0 : 1000)) + 0.5) * res;
    case 3: return nextafter(((double)bench_rng_int(2000) + 0.5) * res, bench_rng_int(2) ? INFINITY : -INFINITY);
    case 4: return bench_rng_int(2) ? NAN : (bench_rng_int(2) ? INFINITY : -INFINITY);
    case 5: return unsigned_ ? -bench_rng_uniform(0.0, 0.6) * res : 0.0;
    default: return bench_rng_uniform(lo, range);
    }
}

static void print_frames(const char *what, int rc, const fw_can_frame *f, int count)
{
    printf("%s rc %d count %d\n", what, rc, count);
    for (int i = 0; i < count; ++i) {
        printf("  %03" PRIx32 " %u %u ", f[i].id, f[i].len, f[i].fd);
        for (int b = 0; b < FW_CAN_MAX_LEN; ++b)
            printf("%02x", f[i].data[b]);
        printf("\n");
    }
}

static void print_rx(const fw_can_rx *rx)
{
    printf("  rx last %d %u coll %d %u mask %" PRIx32 " flags %d seq %" PRId64 " step %" PRId64
           " counts %ld %ld %ld %ld %ld %ld %ld %ld\n",
           rx->have_last, rx->last_counter, rx->collecting, rx->counter, rx->mask, rx->flags, rx->seq,
           rx->pending_step, rx->complete, rx->repeated, rx->stale, rx->missed, rx->dropped, rx->bad_id,
           rx->bad_dlc, rx->bad_range);
}

static void random_state(const fw_can_cfg *c, fw_state *s)
{
    memset(s, 0, sizeof *s);
    s->n = bench_rng_int(20) ? c->n_joints : bench_rng_int(FW_MAX_JOINTS + 1);
    s->seq = bench_rng_int(4) ? (int64_t)bench_rng_int(1 << 20) : (int64_t)bench_rng_u64();
    for (int j = 0; j < c->n_joints; ++j) {
        s->q_rad[j] = pick(83.9, FW_CAN_Q_RES, FW_CAN_Q_RAW_MAX, 0);
        s->qd_rad_s[j] = pick(52.43, FW_CAN_QD_RES, FW_CAN_QD_RAW_MAX, 0);
    }
}

static void random_command(const fw_can_cfg *c, fw_command *m)
{
    memset(m, 0, sizeof *m);
    int tendon = c->robot == FW_CAN_ROBOT_XJOINT;
    m->n = tendon ? 0 : c->n_joints;
    m->num_tendons = tendon ? c->n_tendons : 0;
    if (!bench_rng_int(20))
        m->n = bench_rng_int(FW_MAX_JOINTS + 1);
    m->mode = (fw_command_mode)(bench_rng_int(10) ? bench_rng_int(2) : bench_rng_int(4) - 1);
    m->state_seq = bench_rng_int(4) ? (int64_t)bench_rng_int(1 << 20) : (int64_t)bench_rng_u64();
    for (int i = 0; i < FW_MAX_JOINTS; ++i)
        m->tau_nm[i] = pick(327.7, FW_CAN_TAU_RES, FW_CAN_TAU_RAW_MAX, 0);
    for (int i = 0; i < FW_MAX_TENDONS; ++i)
        m->tension_n[i] = pick(655.4, FW_CAN_TENSION_RES, FW_CAN_TENSION_RAW_MAX, 1);
}

/* A received frame: one of the encoded ones (possibly altered), or noise. */
static void random_rx_frame(const fw_can_frame *pool, int npool, fw_can_frame *g)
{
    *g = pool[bench_rng_int(npool)];
    switch (bench_rng_int(8)) {
    case 0: g->data[bench_rng_int(g->len ? g->len : 1)] ^= (uint8_t)(1u << bench_rng_int(8)); break;
    case 1: g->data[0] = (uint8_t)((g->data[0] & 0xF0u) | (unsigned)bench_rng_int(16)); break;
    case 2: g->len = (uint8_t)bench_rng_int(FW_CAN_MAX_LEN + 1); break;
    case 3: g->fd ^= 1u; break;
    case 4: g->id = (uint32_t)bench_rng_int(0x800); break;
    case 5:
        for (int b = 0; b < FW_CAN_MAX_LEN; ++b)
            g->data[b] = (uint8_t)bench_rng_u64();
        break;
    default: break;
    }
}

static void print_state(const fw_state *s)
{
    printf("  state n %d seq %" PRId64 " t %a", s->n, s->seq, s->t_s);
    for (int j = 0; j < s->n && j < FW_MAX_JOINTS; ++j)
        printf(" %a %a", s->q_rad[j], s->qd_rad_s[j]);
    printf("\n");
}

static void print_command(const fw_command *m)
{
    printf("  cmd n %d nt %d mode %d seq %" PRId64 " t %a", m->n, m->num_tendons, (int)m->mode, m->state_seq, m->t_s);
    for (int i = 0; i < m->n && i < FW_MAX_JOINTS; ++i)
        printf(" %a", m->tau_nm[i]);
    for (int i = 0; i < m->num_tendons && i < FW_MAX_TENDONS; ++i)
        printf(" %a", m->tension_n[i]);
    printf("\n");
}

enum { POOL = 64 };

static void dump_config(int robot, int variant, int n)
{
    fw_can_cfg c = bench_cfg(robot, variant, n);
    fw_can_frame spool[POOL * FW_CAN_MAX_FRAMES], cpool[POOL * FW_CAN_MAX_FRAMES], f[FW_CAN_MAX_FRAMES];
    int ns = 0, nc = 0;
    printf("config %d %d %d\n", robot, variant, n);
    for (int k = 0; k < 300; ++k) {
        fw_state s;
        fw_command m;
        int count = -1, rc;
        random_state(&c, &s);
        rc = fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &count);
        print_frames("state", rc, f, count);
        for (int i = 0; i < count && ns < POOL * FW_CAN_MAX_FRAMES; ++i)
            spool[ns++] = f[i];
        random_command(&c, &m);
        unsigned counter = (unsigned)bench_rng_u64();
        count = -1;
        rc = fw_can_encode_command(&c, &m, counter, f, FW_CAN_MAX_FRAMES, &count);
        print_frames("cmd", rc, f, count);
        for (int i = 0; i < count && nc < POOL * FW_CAN_MAX_FRAMES; ++i)
            cpool[nc++] = f[i];
    }
    fw_can_rx srx, crx;
    if (fw_can_rx_init(&srx, &c) || fw_can_rx_init(&crx, &c) || !ns || !nc) {
        printf("init failed\n");
        return;
    }
    int64_t ref_seq = 0;
    for (int k = 0; k < 1500; ++k) {
        fw_can_frame g;
        fw_state out;
        fw_command cmd;
        memset(&out, 0, sizeof out);
        memset(&cmd, 0, sizeof cmd);
        random_rx_frame(spool, ns, &g);
        int rc = fw_can_rx_state(&srx, &g, &out);
        printf("rx_state %d\n", rc);
        if (rc > 0 && (rc & FW_CAN_READY)) {
            print_state(&out);
            ref_seq = out.seq;
        }
        random_rx_frame(cpool, nc, &g);
        rc = fw_can_rx_command(&crx, &g, ref_seq + bench_rng_int(3), &cmd);
        printf("rx_cmd %d\n", rc);
        if (rc > 0 && (rc & FW_CAN_READY))
            print_command(&cmd);
    }
    print_rx(&srx);
    print_rx(&crx);
}

static int dump(uint64_t seed)
{
    bench_rng_state = seed ? seed : 1;
    for (int robot = 0; robot < 3; ++robot)
        for (int n = 1; n <= FW_MAX_JOINTS; ++n)
            for (int variant = 0; variant < 2; ++variant) {
                fw_can_cfg c = bench_cfg(robot, variant, n);
                if (fw_can_cfg_check(&c) == 0)
                    dump_config(robot, variant, n);
            }
    /* The public bit-field helpers. */
    for (int k = 0; k < 20000; ++k) {
        uint8_t d[FW_CAN_MAX_LEN];
        for (int b = 0; b < FW_CAN_MAX_LEN; ++b)
            d[b] = (uint8_t)bench_rng_u64();
        int len = bench_rng_int(36), start = bench_rng_int(8 * FW_CAN_MAX_LEN - 32);
        uint32_t v = (uint32_t)bench_rng_u64();
        printf("bits %d %d %08" PRIx32 " %08" PRIx32, start, len, v, fw_can_get_bits(d, start, len));
        fw_can_put_bits(d, start, len, v);
        for (int b = 0; b < FW_CAN_MAX_LEN; ++b)
            printf("%02x", d[b]);
        printf("\n");
    }
    return 0;
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static bench_tick g_tick;

int main(int argc, char **argv)
{
    if (argc == 3 && !strcmp(argv[1], "dump"))
        return dump(strtoull(argv[2], NULL, 10));
    int link = argc == 6 && !strcmp(argv[1], "link");
    if ((argc == 6 && !strcmp(argv[1], "tick")) || link || (argc == 7 && !strcmp(argv[1], "time"))) {
        unsigned iters = (unsigned)strtoul(argv[5], NULL, 10);
        if (bench_tick_setup(&g_tick, atoi(argv[2]), atoi(argv[3]), atoi(argv[4])) || iters == 0) {
            fprintf(stderr, "bench_can: bad configuration or ITERS\n");
            return 2;
        }
        if (argc == 6) {
            if (bench_run_ticks(&g_tick, 0, iters, link)) {
                fprintf(stderr, "bench_can: a tick failed\n");
                return 1;
            }
            printf("check %016" PRIx64 "\n", g_tick.check);
            return 0;
        }
        enum { MAX_REPS = 101 };
        int reps = atoi(argv[6]);
        if (reps < 1 || reps > MAX_REPS) {
            fprintf(stderr, "bench_can: REPS must be 1..%d\n", MAX_REPS);
            return 2;
        }
        double ns[MAX_REPS];
        unsigned k = 0;
        for (int r = 0; r < reps; ++r, k += iters) {
            double t0 = now_ns();
            if (bench_run_ticks(&g_tick, k, iters, 0))
                return 1;
            ns[r] = (now_ns() - t0) / iters;
        }
        qsort(ns, (size_t)reps, sizeof ns[0], cmp_double);
        printf("%.2f\n", ns[reps / 2]);
        return 0;
    }
    fprintf(stderr,
            "usage: bench_can dump SEED | tick|link ROBOT VARIANT N ITERS | time ROBOT VARIANT N ITERS REPS\n"
            "  ROBOT 0 arm2, 1 puma560, 2 xjoint; VARIANT 0 classic, 1 CAN FD\n");
    return 2;
}
