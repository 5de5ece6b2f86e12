/* struct ifreq and SIOCGIFINDEX are outside POSIX */
#define _DEFAULT_SOURCE
#include "can_port.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

typedef struct {
    int fd;
    fw_can_cfg cfg;
    fw_can_rx rx;
    unsigned counter;            /* our rolling command counter */
    int have_pending;
    fw_state pending;
} can_impl;

static can_impl g_can = {.fd = -1};

/* Copies the codec's refusal counts into the port's (reported on CTRL_STATUS). */
static void sync_counts(fw_port *p)
{
    p->c.frames_bad_id = g_can.rx.bad_id;
    p->c.frames_bad_dlc = g_can.rx.bad_dlc;
    p->c.frames_bad_range = g_can.rx.bad_range;
    p->c.frames_repeated = g_can.rx.repeated;
    p->c.frames_stale = g_can.rx.stale;
    p->c.sets_dropped = g_can.rx.dropped;
}

/* One frame from the socket: its size (CAN_MTU, CANFD_MTU), or <= 0 when
 * drained. recvmsg for SO_RXQ_OVFL: the kernel's count of frames it dropped
 * for this socket because its receive queue was full. */
static ssize_t read_frame(fw_port *p, struct canfd_frame *cf)
{
    struct iovec iov = {.iov_base = cf, .iov_len = sizeof *cf};
    union {
        char buf[CMSG_SPACE(sizeof(uint32_t))];
        struct cmsghdr align;
    } ctl;
    struct msghdr msg;
    memset(&msg, 0, sizeof msg);
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = ctl.buf;
    msg.msg_controllen = sizeof ctl.buf;
    const ssize_t r = recvmsg(g_can.fd, &msg, 0);
    if (r <= 0) return r;
    for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
            uint32_t dropped;
            memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
            p->c.frames_lost_kernel = dropped;   /* cumulative since the socket opened */
        }
    }
    return r;
}

static int poll_state(fw_port *p, fw_state *out, int64_t timeout_us)
{
    struct pollfd pfd = {.fd = g_can.fd, .events = POLLIN, .revents = 0};
    const int timeout_ms = (int)((timeout_us + 999) / 1000);
    /* Drain everything pending (bounded: a junk burst cannot hold the tick
     * longer than this many reads), keep the newest complete state. */
    for (int i = 0; i < 4096; ++i) {
        if (i == 0 && !g_can.have_pending && timeout_ms > 0) {
            if (poll(&pfd, 1, timeout_ms) <= 0) break;
        }
        struct canfd_frame cf;
        const ssize_t r = read_frame(p, &cf);
        if (r < 0) break;                          /* EAGAIN: drained */
        fw_can_frame f;
        f.id = cf.can_id & CAN_SFF_MASK;
        f.fd = r == CANFD_MTU;
        f.len = cf.len;
        if ((r != CAN_MTU && r != CANFD_MTU) || (cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) ||
            f.len > FW_CAN_MAX_LEN) {
            /* not a state: counted malformed and other (the sums on CTRL_STATUS) */
            if ((cf.can_id & CAN_ERR_FLAG) && (cf.can_id & CAN_ERR_BUSOFF)) p->c.bus_off_events++;
            p->c.states_malformed++;
            p->c.frames_other++;
            continue;
        }
        memcpy(f.data, cf.data, f.len);
        fw_state s;
        const int res = fw_can_rx_state(&g_can.rx, &f, &s);
        if (res == FW_CAN_E_REPEATED || res == FW_CAN_E_STALE) {
            p->c.states_rejected++;                /* stale or repeated rolling counter */
        } else if (res < 0) {
            p->c.states_malformed++;               /* wrong DLC, unknown ID, out of range */
        } else if (res & FW_CAN_READY) {
            g_can.pending = s;
            g_can.have_pending = 1;
            p->c.states_received++;
        }
    }
    sync_counts(p);
    if (!g_can.have_pending) return 0;
    *out = g_can.pending;
    g_can.have_pending = 0;
    return 1;
}

static int send_command(fw_port *p, const fw_command *cmd)
{
    fw_can_frame frames[FW_CAN_MAX_FRAMES];
    int count = 0;
    if (fw_can_encode_command(&g_can.cfg, cmd, g_can.counter++ & 15u, frames, FW_CAN_MAX_FRAMES, &count) != 0) {
        p->c.send_errors++;
        return -1;
    }
    for (int i = 0; i < count; ++i) {
        struct canfd_frame cf;
        memset(&cf, 0, sizeof cf);
        cf.can_id = frames[i].id;
        cf.len = frames[i].len;
        if (frames[i].fd) cf.flags = CANFD_BRS;
        memcpy(cf.data, frames[i].data, frames[i].len);
        const size_t mtu = frames[i].fd ? CANFD_MTU : CAN_MTU;
        if (write(g_can.fd, &cf, mtu) != (ssize_t)mtu) {
            p->c.send_errors++;                    /* e.g. ENOBUFS when the bus is off or full */
            return -1;
        }
    }
    p->c.commands_sent++;
    return 0;
}

int fw_can_port_open(const char *iface, const fw_can_cfg *cfg, fw_port *port, char *err, size_t errlen)
{
    memset(port, 0, sizeof *port);
    if (fw_can_rx_init(&g_can.rx, cfg) != 0) {
        snprintf(err, errlen, "CAN: this robot has no frame set");
        return -1;
    }
    g_can.cfg = *cfg;
    g_can.fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (g_can.fd < 0) {
        snprintf(err, errlen, "CAN: socket(PF_CAN): %s (does this kernel have CAN?)", strerror(errno));
        return -1;
    }
    if (cfg->variant == FW_CAN_FDBUS) {
        const int on = 1;
        if (setsockopt(g_can.fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) {
            snprintf(err, errlen, "CAN: CAN_RAW_FD_FRAMES: %s", strerror(errno));
            return -1;
        }
    }
    /* Kernel receive filters: the robot's two blocks of plant -> firmware IDs
     * (classic STATE_j base + 0x20.., CAN FD STATE_FD base + 0x50..), 16 IDs
     * each, standard data frames only. The rest of the bus never wakes us; an
     * ID of these blocks outside the robot's frame set reaches the codec and
     * is counted (frames_bad_id), so a misconfigured plant shows up. */
    const uint32_t base = fw_can_base_id(cfg->robot);
    const uint32_t mask = (CAN_SFF_MASK & ~0xFu) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    struct can_filter flt[2] = {{.can_id = base + FW_CAN_OFS_STATE, .can_mask = mask},
                                {.can_id = base + FW_CAN_OFS_STATE_FD, .can_mask = mask}};
    if (setsockopt(g_can.fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt, sizeof flt) != 0) {
        snprintf(err, errlen, "CAN: receive filter: %s", strerror(errno));
        return -1;
    }
    /* Error frames of the controller (bus-off, error passive, restarted) are
     * delivered past the ID filters and counted in frames_other; a bus-off
     * (CAN_ERR_BUSOFF) also in bus_off_events, which faults bus_off at the
     * next tick: no command can reach the drives, whatever the states do. */
    const can_err_mask_t err_mask = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_RESTARTED;
    if (setsockopt(g_can.fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0) {
        snprintf(err, errlen, "CAN: CAN_RAW_ERR_FILTER: %s", strerror(errno));
        return -1;
    }
    /* Room for a burst of junk: 1 MiB of receive queue (SO_RCVBUFFORCE when
     * privileged, else SO_RCVBUF up to rmem_max); drops are counted anyway. */
    const int rcvbuf = 1 << 20, on_ovfl = 1;
    if (setsockopt(g_can.fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf) != 0)
        (void)setsockopt(g_can.fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    if (setsockopt(g_can.fd, SOL_SOCKET, SO_RXQ_OVFL, &on_ovfl, sizeof on_ovfl) != 0) {
        snprintf(err, errlen, "CAN: SO_RXQ_OVFL: %s", strerror(errno));
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", iface);
    if (ioctl(g_can.fd, SIOCGIFINDEX, &ifr) != 0) {
        snprintf(err, errlen, "CAN: interface %s: %s", iface, strerror(errno));
        return -1;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(g_can.fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        snprintf(err, errlen, "CAN: bind %s: %s", iface, strerror(errno));
        return -1;
    }
    if (fcntl(g_can.fd, F_SETFL, O_NONBLOCK) != 0) {
        snprintf(err, errlen, "CAN: O_NONBLOCK: %s", strerror(errno));
        return -1;
    }
    port->impl = &g_can;
    port->poll_state = poll_state;
    port->send_command = send_command;
    return 0;
}
