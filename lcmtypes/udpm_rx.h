/* A receiver of LCM's UDP multicast protocol (udpm:// URLs) that takes every
 * datagram queued on its socket in one recvmmsg call, with no thread.
 *
 * Why not liblcm's receive path: LCM 1.3.1 gives each instance a receive
 * thread that wakes on every datagram (select, recvmsg, a write to a notify
 * pipe) and lcm_handle reads that pipe once per message: about five syscalls
 * and a thread wake per message. A lockstep run sends a few messages per
 * tick, and under TCG, where a wake costs most, that was half of a tick over
 * vcan (measured: 4,000 arm2 ticks in 10.3 s with liblcm's receive, 5.0 s
 * with no logger, 6.0 to 6.7 s with this one). Here the kernel's socket
 * buffer is the queue, and a wake every few ms drains it: the messages are
 * the same, with the kernel's SO_TIMESTAMP receive time as liblcm gives it,
 * and the kernel's count of datagrams dropped on a full buffer (SO_RXQ_OVFL).
 *
 * The wire format (LCM's UDP multicast protocol): a short message is
 * "LC02", u32 sequence number, the channel NUL-terminated, the payload; a
 * long one is split into "LC03" fragments: u32 sequence number, u32 message
 * size, u32 fragment offset, u16 fragment number, u16 fragment count, and the
 * channel NUL-terminated at the start of fragment 0. All big-endian. */
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct udpm_rx udpm_rx;

/* One complete message: channel, payload, receive time (us since the epoch). */
typedef void (*udpm_rx_fn)(const char *channel, const uint8_t *data, uint32_t size, int64_t recv_utime,
                           void *user);

/* 1 when url names the udpm provider (NULL and "" mean LCM's default). */
int udpm_rx_handles(const char *url);

/* Joins the group of url ("udpm://ADDR:PORT?recv_buf_size=N&ttl=T"; NULL: the
 * default 239.255.76.67:7667), with a receive buffer of N bytes (default
 * 4 MiB; as root not capped by net.core.rmem_max). NULL with a one-line
 * reason in why. */
udpm_rx *udpm_rx_open(const char *url, char *why, size_t why_size);

int udpm_rx_fd(const udpm_rx *rx);

/* Everything queued on the socket now, each complete message to fn; the
 * number of messages, or -1 on a socket error. */
int udpm_rx_drain(udpm_rx *rx, udpm_rx_fn fn, void *user);

/* Only these channels (and every fragment of a long message) reach the
 * socket: a socket filter in the kernel drops the group's other short
 * messages before they are queued, so they neither wake the reader nor cost
 * a receive. 0, or -1 with a one-line reason in why. */
int udpm_rx_keep(udpm_rx *rx, const char *const *channels, int count, char *why, size_t why_size);

/* Busy polling: udpm_rx_drain without sleeping until *done (which fn sets)
 * is nonzero or spin_us microseconds have passed; the messages taken, or -1.
 * In lockstep the peer answers within tens of microseconds, about what it
 * costs to wake a thread that sleeps in poll(); spinning keeps a core busy
 * meanwhile. */
int udpm_rx_spin(udpm_rx *rx, int64_t spin_us, const int *done, udpm_rx_fn fn, void *user);

/* Datagrams that were not LCM, or fragments that did not fit a message. */
int64_t udpm_rx_bad(const udpm_rx *rx);

/* Datagrams the kernel dropped because the socket's buffer was full. */
int64_t udpm_rx_dropped(const udpm_rx *rx);

void udpm_rx_close(udpm_rx *rx);

#ifdef __cplusplus
}
#endif
