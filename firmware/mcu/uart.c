#include "uart.h"

#include <stdint.h>

#define UART0_BASE 0x40004000u
#define UART_DATA (*(volatile uint32_t *)(UART0_BASE + 0x00u))
#define UART_STATE (*(volatile uint32_t *)(UART0_BASE + 0x04u))
#define UART_CTRL (*(volatile uint32_t *)(UART0_BASE + 0x08u))
#define UART_BAUDDIV (*(volatile uint32_t *)(UART0_BASE + 0x10u))
#define STATE_TX_FULL 0x1u
#define STATE_RX_FULL 0x2u

void fw_uart_init(void)
{
    UART_BAUDDIV = 16u;                  /* the smallest divider the UART accepts */
    UART_CTRL = 0x3u;                    /* TX and RX enabled, no interrupts */
}

int fw_uart_read_all(void *buf, size_t len)
{
    uint8_t *p = buf;
    for (size_t i = 0; i < len; ++i) {
        while (!(UART_STATE & STATE_RX_FULL)) {}
        p[i] = (uint8_t)UART_DATA;
    }
    return 0;
}

int fw_uart_write(const void *buf, size_t len)
{
    const uint8_t *p = buf;
    for (size_t i = 0; i < len; ++i) {
        while (UART_STATE & STATE_TX_FULL) {}
        UART_DATA = p[i];
    }
    return 0;
}
