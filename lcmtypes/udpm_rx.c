/* LCM's UDP multicast protocol, received in batches (udpm_rx.h). The socket
 * is set up as liblcm's udpm provider sets up its own: SO_REUSEADDR, bound to
 * the port on any address, the group joined, SO_RCVBUF from recv_buf_size,
 * SO_TIMESTAMP for the receive time. */
#define _GNU_SOURCE
#include "udpm_rx.h"

#include <arpa/inet.h>
#include <errno.h>
#include <linux/filter.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#define MAGIC_SHORT 0x4c433032u /* "LC02" */
#define MAGIC_LONG 0x4c433033u  /* "LC03" */
#define BATCH 32                /* datagrams per recvmmsg */
#define DGRAM_MAX 65536
#define CHANNEL_MAX 63          /* LCM_MAX_CHANNEL_NAME_LENGTH */
#define MESSAGE_MAX (1 << 28)   /* LCM_MAX_MESSAGE_SIZE */
#define PARTIALS 16             /* long messages being put together at once */

typedef struct {
    int used;
    struct sockaddr_in from;
    uint32_t seqno, size, remaining;
    int64_t recv_utime, age;
    char channel[CHANNEL_MAX + 1];
    uint8_t *data;
} partial;

struct udpm_rx {
    int fd;
    int64_t bad, age;
    uint32_t dropped;  /* SO_RXQ_OVFL: datagrams the kernel dropped, the socket's buffer full */
    partial parts[PARTIALS];
    uint8_t bufs[BATCH][DGRAM_MAX];
    struct sockaddr_in from[BATCH];
    char ctl[BATCH][CMSG_SPACE(sizeof(struct timeval)) + CMSG_SPACE(sizeof(uint32_t))];
    struct iovec iov[BATCH];
    struct mmsghdr msgs[BATCH];
};

static uint32_t be32(const uint8_t *p) { return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]; }
static uint16_t be16(const uint8_t *p) { return (uint16_t)(p[0] << 8 | p[1]); }

static const char *default_url(const char *url)
{
    if (!url || !*url)
        url = getenv("LCM_DEFAULT_URL");
    return (url && *url) ? url : "udpm://239.255.76.67:7667";
}

int udpm_rx_handles(const char *url) { return strncmp(default_url(url), "udpm://", 7) == 0; }

/* "ADDR:PORT?k=v&k=v" of a udpm URL: group, port, recv_buf_size. */
static int parse_url(const char *url, struct in_addr *group, uint16_t *port, int *rcvbuf, char *why, size_t n)
{
    const char *p = default_url(url) + 7;
    char addr[64] = "239.255.76.67";
    long port_num = 7667;
    const char *q = strchr(p, '?');
    const size_t head = q ? (size_t)(q - p) : strlen(p);
    if (head > 0) {
        const char *colon = memchr(p, ':', head);
        const size_t alen = colon ? (size_t)(colon - p) : head;
        if (alen == 0 || alen >= sizeof addr) {
            snprintf(why, n, "bad multicast address in '%s'", url);
            return -1;
        }
        memcpy(addr, p, alen);
        addr[alen] = 0;
        if (colon) {
            char *end = NULL;
            port_num = strtol(colon + 1, &end, 10);
            if (end != p + head || port_num <= 0 || port_num > 65535) {
                snprintf(why, n, "bad multicast port in '%s'", url);
                return -1;
            }
        }
    }
    if (inet_aton(addr, group) == 0) {
        snprintf(why, n, "bad multicast address '%s'", addr);
        return -1;
    }
    *port = (uint16_t)port_num;
    *rcvbuf = 4 << 20; /* unless the URL says: the buffer is the queue between naps */
    for (const char *kv = q; kv && *kv; kv = strchr(kv + 1, '&')) {
        if (!strncmp(kv + 1, "recv_buf_size=", 14))
            *rcvbuf = atoi(kv + 15);
    }
    return 0;
}

udpm_rx *udpm_rx_open(const char *url, char *why, size_t why_size)
{
    struct in_addr group;
    uint16_t port;
    int rcvbuf;
    if (parse_url(url, &group, &port, &rcvbuf, why, why_size) != 0)
        return NULL;
    udpm_rx *rx = calloc(1, sizeof *rx);
    if (!rx) {
        snprintf(why, why_size, "out of memory");
        return NULL;
    }
    rx->fd = socket(AF_INET, SOCK_DGRAM, 0);
    const int one = 1;
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    a.sin_port = htons(port);
    struct ip_mreq mreq;
    mreq.imr_multiaddr = group;
    mreq.imr_interface.s_addr = htonl(INADDR_ANY);
    const char *step = NULL;
    if (rx->fd < 0)
        step = "socket";
    else if (setsockopt(rx->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0)
        step = "SO_REUSEADDR";
    else if (bind(rx->fd, (struct sockaddr *)&a, sizeof a) < 0)
        step = "bind";
    /* SO_RCVBUFFORCE (root) is not capped by net.core.rmem_max */
    else if (rcvbuf > 0 && setsockopt(rx->fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf) < 0 &&
             setsockopt(rx->fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf) < 0)
        step = "SO_RCVBUF";
    else if (setsockopt(rx->fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) < 0)
        step = "IP_ADD_MEMBERSHIP (is there a multicast route?)";
    else if (setsockopt(rx->fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one) < 0)
        step = "SO_TIMESTAMP";
    else if (setsockopt(rx->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0)
        step = "SO_RXQ_OVFL";
    if (step) {
        snprintf(why, why_size, "udpm %s:%u: %s: %s", inet_ntoa(group), port, step, strerror(errno));
        udpm_rx_close(rx);
        return NULL;
    }
    for (int i = 0; i < BATCH; ++i) {
        rx->iov[i].iov_base = rx->bufs[i];
        rx->iov[i].iov_len = DGRAM_MAX - 1; /* a NUL always follows the datagram */
    }
    return rx;
}

int udpm_rx_fd(const udpm_rx *rx) { return rx->fd; }
int64_t udpm_rx_bad(const udpm_rx *rx) { return rx->bad; }
int64_t udpm_rx_dropped(const udpm_rx *rx) { return rx->dropped; }

void udpm_rx_close(udpm_rx *rx)
{
    if (!rx)
        return;
    for (int i = 0; i < PARTIALS; ++i)
        free(rx->parts[i].data);
    if (rx->fd >= 0)
        close(rx->fd);
    free(rx);
}

/* The datagram's receive time (us since the epoch); notes the kernel's drop count. */
static int64_t recv_time_us(udpm_rx *rx, struct msghdr *h)
{
    int64_t t = -1;
    for (struct cmsghdr *c = CMSG_FIRSTHDR(h); c; c = CMSG_NXTHDR(h, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP) {
            struct timeval tv;
            memcpy(&tv, CMSG_DATA(c), sizeof tv);
            t = (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
        } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
            memcpy(&rx->dropped, CMSG_DATA(c), sizeof rx->dropped);
        }
    }
    if (t < 0) {
        struct timeval tv;
        gettimeofday(&tv, NULL);
        t = (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
    }
    return t;
}

/* The channel at p (NUL within max bytes and at most CHANNEL_MAX long): its length, or -1. */
static int channel_len(const uint8_t *p, size_t max)
{
    const uint8_t *nul = memchr(p, 0, max);
    if (!nul || nul == p || nul - p > CHANNEL_MAX)
        return -1;
    return (int)(nul - p);
}

static partial *find_partial(udpm_rx *rx, const struct sockaddr_in *from, uint32_t seqno)
{
    for (int i = 0; i < PARTIALS; ++i) {
        partial *p = &rx->parts[i];
        if (p->used && p->seqno == seqno && p->from.sin_addr.s_addr == from->sin_addr.s_addr &&
            p->from.sin_port == from->sin_port)
            return p;
    }
    return NULL;
}

static void drop_partial(partial *p)
{
    free(p->data);
    memset(p, 0, sizeof *p);
}

/* A fragment: into its message; the message to fn when it is complete. */
static int take_fragment(udpm_rx *rx, const uint8_t *b, size_t n, const struct sockaddr_in *from, int64_t t,
                         udpm_rx_fn fn, void *user)
{
    if (n < 20)
        return -1;
    const uint32_t seqno = be32(b + 4), size = be32(b + 8), offset = be32(b + 12);
    const uint16_t frag_no = be16(b + 16), frags = be16(b + 18);
    const uint8_t *data = b + 20;
    size_t len = n - 20;
    partial *p = find_partial(rx, from, seqno);
    if (p && p->size != size) {
        drop_partial(p); /* stale fragments of an older message of that sender */
        p = NULL;
    }
    if (!p) {
        if (size == 0 || size > MESSAGE_MAX || frags == 0)
            return -1;
        partial *slot = NULL;
        for (int i = 0; i < PARTIALS; ++i) {
            if (!rx->parts[i].used) {
                slot = &rx->parts[i];
                break;
            }
            if (!slot || rx->parts[i].age < slot->age)
                slot = &rx->parts[i]; /* all in use: the oldest is given up */
        }
        if (slot->used) {
            drop_partial(slot);
            rx->bad++;
        }
        slot->data = malloc(size);
        if (!slot->data)
            return -1;
        slot->used = 1;
        slot->from = *from;
        slot->seqno = seqno;
        slot->size = size;
        slot->remaining = frags;
        slot->age = ++rx->age;
        p = slot;
    }
    if (frag_no == 0) {
        const int cl = channel_len(data, len);
        if (cl < 0) {
            drop_partial(p);
            return -1;
        }
        memcpy(p->channel, data, (size_t)cl + 1);
        data += cl + 1;
        len -= (size_t)cl + 1;
    }
    if ((uint64_t)offset + len > p->size) {
        drop_partial(p);
        return -1;
    }
    memcpy(p->data + offset, data, len);
    p->recv_utime = t;
    if (--p->remaining > 0)
        return 0;
    int done = 0;
    if (p->channel[0]) {
        fn(p->channel, p->data, p->size, p->recv_utime, user);
        done = 1;
    } else {
        rx->bad++;  /* fragment 0 never came */
    }
    drop_partial(p);
    return done;
}

/* One datagram: the number of complete messages it gave (0 or 1), -1 if not LCM. */
static int take_datagram(udpm_rx *rx, uint8_t *b, size_t n, const struct sockaddr_in *from, int64_t t,
                         udpm_rx_fn fn, void *user)
{
    if (n < 8)
        return -1;
    b[n] = 0;
    const uint32_t magic = be32(b);
    if (magic == MAGIC_SHORT) {
        const int cl = channel_len(b + 8, n - 8);
        if (cl < 0)
            return -1;
        const size_t off = 8 + (size_t)cl + 1;
        fn((const char *)b + 8, b + off, (uint32_t)(n - off), t, user);
        return 1;
    }
    if (magic == MAGIC_LONG)
        return take_fragment(rx, b, n, from, t, fn, user);
    return -1;
}

int udpm_rx_drain(udpm_rx *rx, udpm_rx_fn fn, void *user)
{
    int messages = 0;
    for (;;) {
        for (int i = 0; i < BATCH; ++i) {
            struct msghdr *h = &rx->msgs[i].msg_hdr;
            memset(h, 0, sizeof *h);
            h->msg_name = &rx->from[i];
            h->msg_namelen = sizeof rx->from[i];
            h->msg_iov = &rx->iov[i];
            h->msg_iovlen = 1;
            h->msg_control = rx->ctl[i];
            h->msg_controllen = sizeof rx->ctl[i];
        }
        const int got = recvmmsg(rx->fd, rx->msgs, BATCH, MSG_DONTWAIT, NULL);
        if (got < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK)
                return messages;
            if (errno == EINTR)
                return messages;
            return -1;
        }
        for (int i = 0; i < got; ++i) {
            const int r = take_datagram(rx, rx->bufs[i], rx->msgs[i].msg_len, &rx->from[i],
                                        recv_time_us(rx, &rx->msgs[i].msg_hdr), fn, user);
            if (r < 0)
                rx->bad++;
            else
                messages += r;
        }
        if (got < BATCH)
            return messages;
    }
}

static int64_t monotonic_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int udpm_rx_spin(udpm_rx *rx, int64_t spin_us, const int *done, udpm_rx_fn fn, void *user)
{
    int messages = 0;
    const int64_t end = monotonic_us() + spin_us;
    do {
        const int r = udpm_rx_drain(rx, fn, user);
        if (r < 0)
            return -1;
        messages += r;
    } while (!*done && monotonic_us() < end);
    return messages;
}

/* The classic BPF program of udpm_rx_keep. A UDP socket's filter sees the
 * datagram from its UDP header: the LCM payload starts at byte 8, a short
 * message's channel at byte 16 ("LC02", the sequence number, the channel). */
enum { UDP_HDR = 8, LC02_CHANNEL = UDP_HDR + 8, MAX_INSNS = 256 };

/* The bytes of a name one load compares: a word, a half word, a byte. */
static size_t chunk(size_t left) { return left >= 4 ? 4 : left >= 2 ? 2 : 1; }

int udpm_rx_keep(udpm_rx *rx, const char *const *channels, int count, char *why, size_t why_size)
{
    struct sock_filter prog[MAX_INSNS];
    int n = 0;
    const uint32_t keep_all = 0xFFFFFFFFu;
    /* anything but a short message (fragments of a long one) goes through */
    prog[n++] = (struct sock_filter)BPF_STMT(BPF_LD | BPF_W | BPF_ABS, UDP_HDR);
    prog[n++] = (struct sock_filter)BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, 0x4C433032u /* "LC02" */, 1, 0);
    prog[n++] = (struct sock_filter)BPF_STMT(BPF_RET | BPF_K, keep_all);
    for (int c = 0; c < count; ++c) {
        const size_t len = strlen(channels[c]) + 1; /* with its NUL: no longer name matches */
        const uint8_t *name = (const uint8_t *)channels[c];
        /* the loads and compares of this name, then its accept */
        int compares = 0;
        for (size_t at = 0; at < len; at += chunk(len - at))
            ++compares;
        if (n + 2 * compares + 2 > MAX_INSNS || 2 * compares + 1 > 255) {
            snprintf(why, why_size, "too many or too long channel names for the socket filter");
            return -1;
        }
        int left = 2 * compares; /* instructions of this name before its accept */
        for (size_t at = 0; at < len;) {
            const size_t w = chunk(len - at);
            uint32_t k = 0;
            for (size_t i = 0; i < w; ++i)
                k = k << 8 | name[at + i];
            const uint16_t size = w == 4 ? BPF_W : w == 2 ? BPF_H : BPF_B;
            prog[n++] = (struct sock_filter)BPF_STMT(BPF_LD | size | BPF_ABS, (uint32_t)(LC02_CHANNEL + at));
            left -= 2;
            /* mismatch: past the rest of this name and its accept */
            prog[n++] = (struct sock_filter)BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, k, 0, (uint8_t)(left + 1));
            at += w;
        }
        prog[n++] = (struct sock_filter)BPF_STMT(BPF_RET | BPF_K, keep_all);
    }
    prog[n++] = (struct sock_filter)BPF_STMT(BPF_RET | BPF_K, 0);
    const struct sock_fprog fprog = {.len = (unsigned short)n, .filter = prog};
    if (setsockopt(rx->fd, SOL_SOCKET, SO_ATTACH_FILTER, &fprog, sizeof fprog) < 0) {
        snprintf(why, why_size, "SO_ATTACH_FILTER: %s", strerror(errno));
        return -1;
    }
    return 0;
}
