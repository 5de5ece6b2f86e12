/* See bench_can_tick.h. */
#include "bench_can_tick.h"

#include <string.h>

uint64_t bench_rng_state = 1;

uint64_t bench_rng_u64(void)
{
    bench_rng_state ^= bench_rng_state >> 12;
    bench_rng_state ^= bench_rng_state << 25;
    bench_rng_state ^= bench_rng_state >> 27;
    return bench_rng_state * 2685821657736338717ull;
}

double bench_rng_uniform(double lo, double hi)
{
    return lo + (hi - lo) * (double)(bench_rng_u64() >> 11) * 0x1p-53;
}

int bench_rng_int(int n)
{
    return (int)(bench_rng_u64() % (uint64_t)n);
}

fw_can_cfg bench_cfg(int robot, int variant, int n)
{
    fw_can_cfg c;
    memset(&c, 0, sizeof c);
    c.robot = (fw_can_robot)robot;
    c.variant = (fw_can_variant)variant;
    c.n_joints = n;
    c.n_tendons = robot == FW_CAN_ROBOT_XJOINT ? FW_MAX_TENDONS : 0;
    c.period_s = 1e-3;
    return c;
}

int bench_tick_setup(bench_tick *t, int robot, int variant, int n)
{
    memset(t, 0, sizeof *t);
    t->cfg = bench_cfg(robot, variant, n);
    if (fw_can_rx_init(&t->rx, &t->cfg) || fw_can_rx_init(&t->plant_rx, &t->cfg))
        return -1;
    bench_rng_state = 11;
    for (int k = 0; k < BENCH_SETS; ++k) {
        fw_state *s = &t->states[k];
        s->n = n;
        s->seq = k;
        for (int j = 0; j < n; ++j) {
            s->q_rad[j] = bench_rng_uniform(-3.0, 3.0);
            s->qd_rad_s[j] = bench_rng_uniform(-10.0, 10.0);
        }
        if (fw_can_encode_state(&t->cfg, s, t->state[k], FW_CAN_MAX_FRAMES, &t->nstate))
            return -1;
        fw_command *m = &t->cmd[k];
        memset(m, 0, sizeof *m);
        m->state_seq = k;
        m->mode = FW_MODE_TORQUE;
        if (robot == FW_CAN_ROBOT_XJOINT) {
            m->num_tendons = FW_MAX_TENDONS;
            for (int i = 0; i < FW_MAX_TENDONS; ++i)
                m->tension_n[i] = bench_rng_uniform(0.0, 600.0);
        } else {
            m->n = n;
            for (int j = 0; j < n; ++j)
                m->tau_nm[j] = bench_rng_uniform(-300.0, 300.0);
        }
    }
    return 0;
}

__attribute__((noinline)) int bench_codec_tick(bench_tick *t, unsigned k)
{
    fw_state s;
    int rc = 0, count = 0;
    const fw_can_frame *in = t->state[k % BENCH_SETS];
    for (int i = 0; i < t->nstate; ++i)
        rc = fw_can_rx_state(&t->rx, &in[i], &s);
    if (!(rc > 0 && (rc & FW_CAN_READY)))
        return -1;
    if (fw_can_encode_command(&t->cfg, &t->cmd[k % BENCH_SETS], k, t->out, FW_CAN_MAX_FRAMES, &count))
        return -1;
    t->check = t->check * 31u + (uint64_t)s.seq + t->out[0].data[2];
    return 0;
}

__attribute__((noinline)) int bench_link_tick(bench_tick *t, unsigned k)
{
    fw_can_frame in[FW_CAN_MAX_FRAMES];
    fw_state s;
    fw_command c;
    int rc = 0, count = 0, n_in = 0;
    t->states[k % BENCH_SETS].seq = k;
    t->cmd[k % BENCH_SETS].state_seq = k;
    if (fw_can_encode_state(&t->cfg, &t->states[k % BENCH_SETS], in, FW_CAN_MAX_FRAMES, &n_in))
        return -1;
    for (int i = 0; i < n_in; ++i)
        rc = fw_can_rx_state(&t->rx, &in[i], &s);
    if (!(rc > 0 && (rc & FW_CAN_READY)))
        return -1;
    if (fw_can_encode_command(&t->cfg, &t->cmd[k % BENCH_SETS], k, t->out, FW_CAN_MAX_FRAMES, &count))
        return -1;
    for (int i = 0; i < count; ++i)
        rc = fw_can_rx_command(&t->plant_rx, &t->out[i], (int64_t)k, &c);
    if (!(rc > 0 && (rc & FW_CAN_READY)))
        return -1;
    t->check = t->check * 31u + (uint64_t)s.seq + (uint64_t)c.state_seq + t->out[0].data[2];
    return 0;
}

int bench_run_ticks(bench_tick *t, unsigned k0, unsigned iters, int link)
{
    for (unsigned k = k0; k < k0 + iters; ++k)
        if (link ? bench_link_tick(t, k) : bench_codec_tick(t, k))
            return -1;
    return 0;
}
