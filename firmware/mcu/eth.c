#include "eth.h"

#include <stdint.h>
#include <string.h>

#define ETH_BASE 0xA0000000u
#define REG(off) (*(volatile uint32_t *)(ETH_BASE + (off)))
#define RX_DATA_FIFO 0x00u
#define TX_DATA_FIFO 0x20u
#define RX_STATUS_FIFO 0x40u
#define TX_STATUS_FIFO 0x48u
#define TX_CFG 0x70u
#define RX_FIFO_INF 0x7Cu
#define TX_FIFO_INF 0x80u
#define MAC_CSR_CMD 0xA4u
#define MAC_CSR_DATA 0xA8u
#define MAC_CR 1u
#define MAC_CR_TXEN 0x8u
#define MAC_CR_RXEN 0x4u
#define MAC_CR_PRMS 0x40000u
#define TX_CFG_TX_ON 0x2u
#define TX_CMD_A_FIRST 0x2000u
#define TX_CMD_A_LAST 0x1000u

static uint8_t g_rx[2048], g_tx[14 + FW_ETH_MAX_PAYLOAD];
static size_t g_rx_len, g_rx_pos, g_tx_len;

static void mac_write(uint32_t reg, uint32_t val)
{
    REG(MAC_CSR_DATA) = val;
    REG(MAC_CSR_CMD) = 0x80000000u | reg;          /* busy, write */
    while (REG(MAC_CSR_CMD) & 0x80000000u) {}
}

void fw_eth_init(void)
{
    mac_write(MAC_CR, MAC_CR_TXEN | MAC_CR_RXEN | MAC_CR_PRMS);
    REG(TX_CFG) = TX_CFG_TX_ON;
    /* the frame header: broadcast to the host, from a local address */
    memset(g_tx, 0xFF, 6);
    const uint8_t src[6] = {0x02, 0x00, 0x00, 0x00, 0x00, 0x01};
    memcpy(g_tx + 6, src, 6);
    g_tx[12] = (uint8_t)(FW_ETH_TYPE >> 8);
    g_tx[13] = (uint8_t)(FW_ETH_TYPE & 0xFF);
    g_tx_len = 14;
}

void fw_eth_flush(void)
{
    if (g_tx_len <= 14) return;
    const uint32_t len = (uint32_t)(g_tx_len < 60 ? 60 : g_tx_len);   /* the minimum frame */
    if (g_tx_len < 60) memset(g_tx + g_tx_len, 0, 60 - g_tx_len);
    REG(TX_DATA_FIFO) = TX_CMD_A_FIRST | TX_CMD_A_LAST | len;
    REG(TX_DATA_FIFO) = len;                        /* TX command B: tag 0, the frame's length */
    for (uint32_t i = 0; i < len; i += 4) {
        uint32_t w = 0;
        memcpy(&w, g_tx + i, len - i >= 4 ? 4 : len - i);
        REG(TX_DATA_FIFO) = w;
    }
    while ((REG(TX_FIFO_INF) >> 16) & 0xFFu) (void)REG(TX_STATUS_FIFO);   /* drain the TX status */
    g_tx_len = 14;
}

/* The next frame of ours into g_rx (payload length in its first 2 bytes: the
 * padding of short frames is not data). */
static void receive(void)
{
    for (;;) {
        while (!((REG(RX_FIFO_INF) >> 16) & 0xFFu)) {}
        const uint32_t status = REG(RX_STATUS_FIFO);
        const uint32_t len = (status >> 16) & 0x3FFFu;    /* with the 4-byte FCS */
        const uint32_t words = (len + 3) / 4;
        for (uint32_t i = 0; i < words; ++i) {
            const uint32_t w = REG(RX_DATA_FIFO);
            if (i * 4 < sizeof g_rx) memcpy(g_rx + i * 4, &w, 4);
        }
        if (len >= 14 + 2 + 4 && len <= sizeof g_rx && g_rx[12] == (FW_ETH_TYPE >> 8) && g_rx[13] == (FW_ETH_TYPE & 0xFF)) {
            const size_t n = (size_t)g_rx[14] | (size_t)g_rx[15] << 8;
            if (n + 16 + 4 <= len) {
                g_rx_pos = 16;
                g_rx_len = 16 + n;
                return;
            }
        }
    }
}

int fw_eth_read_all(void *buf, size_t len)
{
    uint8_t *p = buf;
    while (len) {
        if (g_rx_pos >= g_rx_len) {
            fw_eth_flush();                           /* about to wait: send what is pending */
            receive();
        }
        size_t n = g_rx_len - g_rx_pos;
        if (n > len) n = len;
        memcpy(p, g_rx + g_rx_pos, n);
        g_rx_pos += n;
        p += n;
        len -= n;
    }
    return 0;
}

int fw_eth_write(const void *buf, size_t len)
{
    const uint8_t *p = buf;
    while (len) {
        if (g_tx_len == 14) g_tx_len = 16;            /* room for the payload length */
        size_t n = sizeof g_tx - g_tx_len;
        if (n > len) n = len;
        memcpy(g_tx + g_tx_len, p, n);
        g_tx_len += n;
        p += n;
        len -= n;
        const size_t payload = g_tx_len - 16;
        g_tx[14] = (uint8_t)(payload & 0xFF);
        g_tx[15] = (uint8_t)(payload >> 8);
        if (g_tx_len == sizeof g_tx) fw_eth_flush();
    }
    return 0;
}
