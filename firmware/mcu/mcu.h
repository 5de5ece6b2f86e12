/* What the image's platform code offers its main loop. */
#ifndef FW_MCU_H
#define FW_MCU_H

#include <stddef.h>
#include <stdint.h>

enum {
    FW_MCU_EXIT_OK = 0,
    FW_MCU_EXIT_CONFIG = 2,      /* bad options or robot file */
    FW_MCU_EXIT_LINK = 4,        /* the host link failed */
    FW_MCU_EXIT_HEAP = 69,       /* a heap call reached the trap */
    FW_MCU_EXIT_FAULT = 70       /* a processor fault */
};

int fw_mcu_main(void);
/* SysTick: a 24-bit down-counter on the core clock. */
uint32_t fw_mcu_systick(void);
uint32_t fw_mcu_systick_elapsed(uint32_t from, uint32_t to);
/* SysTick counts of 200000 instructions. */
uint32_t fw_mcu_systick_calibrate(void);
/* Paints the free stack below the caller's frame. */
void fw_mcu_paint_stack(void);
/* Bytes of the stack ever written (painted at reset) and the stack's size. */
size_t fw_mcu_stack_used(void);
size_t fw_mcu_stack_size(void);
/* Ends the run: a heap call was made (heap_trap.c). */
void fw_mcu_heap_trap(const char *fn) __attribute__((noreturn));

#endif
