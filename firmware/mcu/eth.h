/* The board's LAN9118 Ethernet controller (MPS2 AN500: 0xA0000000) as the
 * host link, polled: the link's byte stream (fw_link.h) in the payload of raw
 * Ethernet frames (EtherType 0x88B5, local experimental). Output is buffered
 * and sent as one frame when the image is about to wait for input, so a tick's
 * answer is one frame. */
#ifndef FW_ETH_H
#define FW_ETH_H

#include <stddef.h>

#define FW_ETH_TYPE 0x88B5u
#define FW_ETH_MAX_PAYLOAD 1400

void fw_eth_init(void);
int fw_eth_read_all(void *buf, size_t len);
int fw_eth_write(const void *buf, size_t len);
/* Sends what fw_eth_write buffered (also done before every wait for input). */
void fw_eth_flush(void);

#endif
