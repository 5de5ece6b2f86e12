/* The board's CMSDK APB UART0 (MPS2: 0x40004000) as the host link, polled:
 * the same byte stream as the semihosting pipes (fw_link.h). */
#ifndef FW_UART_H
#define FW_UART_H

#include <stddef.h>

void fw_uart_init(void);
/* Reads exactly len bytes (busy-waits); 0. */
int fw_uart_read_all(void *buf, size_t len);
/* Writes len bytes; 0. */
int fw_uart_write(const void *buf, size_t len);

#endif
