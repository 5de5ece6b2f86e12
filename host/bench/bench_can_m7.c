/* The codec tick of bench_can_tick.h on a bare-metal Cortex-M7 (QEMU
 * mps2-an500), counted in instructions: run under
 *   qemu-system-arm -M mps2-an500 -icount shift=0,align=off,sleep=off
 *                   -semihosting -nographic -kernel bench_can_m7.elf
 * one instruction advances the virtual clock by 1 ns, and SysTick counts that
 * clock. The ratio of SysTick counts to instructions comes from a loop of a
 * known instruction count, so the figures do not assume the board's clock.
 * Prints "robot variant n codec_tick link_tick" lines (instructions per
 * bench_codec_tick and per bench_link_tick) over semihosting.
 * A benchmark harness, not the MCU firmware: only the vector table, the FPU
 * and SysTick. */
#include <stdint.h>

#include "bench_can_tick.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define CPACR (*(volatile uint32_t *)0xE000ED88u)
#define SYST_MAX 0xFFFFFFu

extern uint32_t __bss_start__, __bss_end__, __stack_top__;
int main(void);

static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static void put_str(const char *s) { semihost(0x04, s); }   /* SYS_WRITE0 */

static void put_uint(uint64_t v)
{
    char buf[24];
    int i = (int)sizeof buf - 1;
    buf[i] = 0;
    do {
        buf[--i] = (char)('0' + v % 10);
        v /= 10;
    } while (v && i > 0);
    put_str(buf + i);
}

__attribute__((noreturn)) static void exit_qemu(int code)
{
    /* SYS_EXIT: QEMU exits 0 on ADP_Stopped_ApplicationExit, 1 otherwise. */
    semihost(0x18, (const void *)(uintptr_t)(code == 0 ? 0x20026u : 0x20023u));
    for (;;) {
    }
}

__attribute__((noreturn)) void reset_handler(void)
{
    for (uint32_t *p = &__bss_start__; p < &__bss_end__; ++p)
        *p = 0;
    CPACR |= 0xFu << 20;   /* CP10, CP11: the FPU */
    __asm__ volatile("dsb\n isb" ::: "memory");
    exit_qemu(main());
}

__attribute__((section(".vectors"), used)) static const void *const vectors[2] = {&__stack_top__, (const void *)reset_handler};

static uint32_t systick_now(void) { return SYST_CVR; }

static uint32_t systick_since(uint32_t t0) { return (t0 - systick_now()) & SYST_MAX; }

/* 2 * n instructions: subs, bne. */
__attribute__((noinline)) static void known_loop(uint32_t n)
{
    __asm__ volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n) : : "cc");
}

static bench_tick g_tick;

int main(void)
{
    SYST_RVR = SYST_MAX;
    SYST_CVR = 0;
    SYST_CSR = 5u;   /* enabled, processor clock, no interrupt */
    enum { CAL_LOOPS = 2000000, ITERS = 2000 };
    uint32_t t0 = systick_now();
    known_loop(CAL_LOOPS);
    uint32_t cal = systick_since(t0);   /* ticks per 2 * CAL_LOOPS instructions */
    put_str("calibration ");
    put_uint(cal);
    put_str(" systicks per ");
    put_uint(2u * CAL_LOOPS);
    put_str(" instructions\n");
    static const int cfgs[][3] = {{1, 1, 6}, {1, 0, 6}, {0, 1, 2}, {0, 0, 2}, {2, 1, 2}, {2, 0, 2}, {2, 1, 6}};
    for (unsigned c = 0; c < sizeof cfgs / sizeof cfgs[0]; ++c) {
        for (int k = 0; k < 3; ++k) {
            put_uint((uint64_t)cfgs[c][k]);
            put_str(" ");
        }
        for (int link = 0; link < 2; ++link) {
            if (bench_tick_setup(&g_tick, cfgs[c][0], cfgs[c][1], cfgs[c][2]))
                return 1;
            if (bench_run_ticks(&g_tick, 0, BENCH_SETS, link))   /* the receivers past their first set */
                return 1;
            t0 = systick_now();
            if (bench_run_ticks(&g_tick, BENCH_SETS, ITERS, link))
                return 1;
            uint32_t dt = systick_since(t0);
            /* instructions per tick, to 0.1: dt * (2 CAL_LOOPS / cal) / ITERS */
            uint64_t tenths =
                ((uint64_t)dt * 2u * CAL_LOOPS * 10u + (uint64_t)cal * ITERS / 2u) / ((uint64_t)cal * ITERS);
            put_uint(tenths / 10u);
            put_str(".");
            put_uint(tenths % 10u);
            put_str(link ? "\n" : " ");
        }
    }
    return 0;
}
