/* Reset and exceptions of the Cortex-M7 image: copies .data, zeroes .bss,
 * paints the stack (for the high-water mark), enables the FPU, starts SysTick
 * as a free-running counter, then runs fw_mcu_main. Any fault ends the
 * emulation with status 70 and the exception's number on the console. */
#include <stdint.h>
#include <string.h>

#include "mcu.h"
#include "semihost.h"

extern uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end, __stack_bottom, __stack_top;

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SCB_ICSR (*(volatile uint32_t *)0xE000ED04u)
#define STACK_PAINT 0xC0FFEE00u

void fw_mcu_reset(void) __attribute__((noreturn, naked));
static void fault(void);

/* Paints below the live frame (at reset the stack pointer is at the top; the
 * main loop repaints after boot so the mark is the tick loop's own). */
void fw_mcu_paint_stack(void)
{
    uint32_t *p = &__stack_bottom;
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    while (p < sp - 16) *p++ = STACK_PAINT;
}

size_t fw_mcu_stack_used(void)
{
    const uint32_t *p = &__stack_bottom;
    while (p < &__stack_top && *p == STACK_PAINT) ++p;
    return (size_t)((const uint8_t *)&__stack_top - (const uint8_t *)p);
}

size_t fw_mcu_stack_size(void)
{
    return (size_t)((const uint8_t *)&__stack_top - (const uint8_t *)&__stack_bottom);
}

/* SysTick on the core clock (CLKSOURCE = 1), 24-bit, counting down. */
static void systick_start(void)
{
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 0x5u;
}

uint32_t fw_mcu_systick(void)
{
    return SYST_CVR;
}

uint32_t fw_mcu_systick_elapsed(uint32_t from, uint32_t to)
{
    return (from - to) & 0xFFFFFFu;
}

/* SysTick counts of a loop of 2 x 100000 instructions (subs, bne): the
 * instructions per count, measured rather than assumed. */
uint32_t fw_mcu_systick_calibrate(void)
{
    uint32_t n = 100000;
    const uint32_t t0 = fw_mcu_systick();
    __asm__ volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n) : : "cc");
    return fw_mcu_systick_elapsed(t0, fw_mcu_systick());
}

static void start(void) __attribute__((noreturn, used));
static void start(void)
{
    memcpy(&__data_start, &__data_load, (size_t)((uint8_t *)&__data_end - (uint8_t *)&__data_start));
    memset(&__bss_start, 0, (size_t)((uint8_t *)&__bss_end - (uint8_t *)&__bss_start));
    SCB_CPACR |= 0xFu << 20;                  /* CP10, CP11: full access to the FPU */
    __asm__ volatile("dsb\n isb" ::: "memory");
    fw_mcu_paint_stack();
    systick_start();
    fw_sh_exit(fw_mcu_main());
}

void fw_mcu_reset(void)
{
    __asm__ volatile("ldr sp, =__stack_top\n b start");
}

static void fault(void)
{
    static char msg[] = "mcu: fault, exception 000\n";
    const uint32_t n = SCB_ICSR & 0x1FFu;
    msg[22] = (char)('0' + n / 100);
    msg[23] = (char)('0' + n / 10 % 10);
    msg[24] = (char)('0' + n % 10);
    fw_sh_puts(msg);
    fw_sh_exit(FW_MCU_EXIT_FAULT);
}

/* Initial SP, reset, then NMI .. SysTick: every exception but reset is a fault
 * (the image polls; it takes no interrupts). */
__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))&__stack_top, fw_mcu_reset, fault, fault, fault, fault, fault, 0, 0, 0, 0,
    fault, fault, 0, fault, fault,
};
