/* The firmware side of one control tick's CAN traffic, for the codec
 * benchmarks on the host (bench_can.c) and on an emulated Cortex-M7
 * (bench_can_m7.c). Public fw_can.h API only, so it links against any
 * version of the codec. Freestanding: no stdio. */
#ifndef BENCH_CAN_TICK_H
#define BENCH_CAN_TICK_H

#include <stdint.h>

#include "fw_can.h"

/* xorshift64*: the same sequence on every machine. */
extern uint64_t bench_rng_state;
uint64_t bench_rng_u64(void);
double bench_rng_uniform(double lo, double hi);
int bench_rng_int(int n);

fw_can_cfg bench_cfg(int robot, int variant, int n);

enum { BENCH_SETS = 16 };

typedef struct {
    fw_can_cfg cfg;
    fw_can_frame state[BENCH_SETS][FW_CAN_MAX_FRAMES];   /* the plant's frames of tick k % BENCH_SETS */
    int nstate;
    fw_command cmd[BENCH_SETS];                          /* the commands answering them */
    fw_state states[BENCH_SETS];                         /* the plant's states */
    fw_can_rx rx;                                        /* the firmware's state receiver */
    fw_can_rx plant_rx;                                  /* the plant's command receiver */
    fw_can_frame out[FW_CAN_MAX_FRAMES];
    uint64_t check;                                      /* keeps the results alive */
} bench_tick;

/* 0, or -1 for a configuration fw_can refuses. */
int bench_tick_setup(bench_tick *t, int robot, int variant, int n);

/* One tick: the state frames of tick k in (fw_can_rx_state), the command
 * out (fw_can_encode_command). 0, or -1 if the codec refused anything. */
int bench_codec_tick(bench_tick *t, unsigned k);

/* Both ends of the link: the plant encodes the state of tick k, the
 * firmware decodes it and encodes the command, the plant decodes that. */
int bench_link_tick(bench_tick *t, unsigned k);

/* Ticks k0 .. k0 + iters - 1 of bench_codec_tick (link = 0) or
 * bench_link_tick (link = 1); 0 or -1. */
int bench_run_ticks(bench_tick *t, unsigned k0, unsigned iters, int link);

#endif
