/* rcs-mcu: the firmware image on an emulated Cortex-M (QEMU's MPS2 boards)
 * as the controller of rcs-sim. Takes rcs-fw's options, starts QEMU with the
 * image (firmware/mcu), boots it with the options and the robot file over the
 * semihosting link (fw_link.h), then carries the DBC's CAN FD frames (fw_can)
 * between the image and the simulator's LCM channels, lockstep: every state is
 * one tick of the image's 1 kHz timer; states the plant did not deliver are
 * ticks without a state (the image bridges them and judges freshness itself).
 * The log gets the image's CTRL_CONFIG and its status counters like any run.
 * A native copy of the same core ticks on the same decoded states: the
 * image's commands are compared with it bit for bit. --mcu-report writes the
 * budgets (SysTick counts under -icount, stack high-water) and the comparison
 * as JSON. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <poll.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "excitation_load.h"
#include "fw_can.h"
#include "fw_controller.h"
#include "fw_link.h"
#include "fw_number.h"
#include "fw_setup.h"
#include "lcm_port.h"
#include "param_file.h"
#include "robot_load.h"

#define STATUS_EVERY_TICKS 100
#define CONFIG_EVERY_TICKS 1000
#define MAX_TICKS_KEPT 600000
#define MAX_GAP_TICKS 100000

typedef struct {
    char image[512], qemu[256], machine[32], report[512], link[16], port[16];
    char opts[16384];            /* the options for the image: `key = value` lines */
    size_t opts_len;
} bridge_opts;

static bridge_opts g_b;
static fw_setup g_s;                 /* the native copy: same options, same robot file */
static fw_can_cfg g_can;
static fw_can_rx g_state_rx, g_cmd_rx;
static fw_port g_port;
static pid_t g_qemu = -1;
static int g_to_mcu = -1, g_from_mcu = -1;
/* --port eth: the link's bytes in raw Ethernet frames on QEMU's UDP socket netdev */
#define ETH_TYPE 0x88B5u
#define ETH_MAX_PAYLOAD 1400
static struct sockaddr_in g_qemu_addr;
static uint8_t g_eth_tx[16 + ETH_MAX_PAYLOAD], g_eth_rx[2048];
static size_t g_eth_tx_len = 16, g_eth_rx_len, g_eth_rx_pos;
static char g_dir[256];
static uint8_t g_msg[FW_LINK_MAX_PAYLOAD + 1];
static uint8_t g_boot[FW_LINK_MAX_PAYLOAD];
/* the image's CTRL_CONFIG */
static int g_mcu_pcount;
static char g_mcu_pname[FW_SETUP_MAX_PARAMS][40];
static const char *g_mcu_pnames[FW_SETUP_MAX_PARAMS];
static double g_mcu_pvalues[FW_SETUP_MAX_PARAMS];
/* the image's last tick and the comparison with the native core */
static fw_link_tick_out g_last;
static fw_ctrl_data g_mirror;
static int64_t g_compared, g_equal, g_cmd_ticks;
static double g_max_rel_diff, g_max_abs_diff;
static int64_t g_loop_t0_ns, g_loop_t1_ns;      /* wall time of the lockstep loop */
static int32_t g_tick_counts[MAX_TICKS_KEPT], g_codec_counts[MAX_TICKS_KEPT];
static int64_t g_kept;

static void usage(FILE *f)
{
    char none[256] = "";             /* rcs-fw's options neither the image nor the bridge takes */
    size_t k = 0;
    for (int i = 0; i < fw_option_count && k < sizeof none; ++i)
        if (!(fw_option_table[i].on & (FW_ON_IMAGE | FW_ON_BRIDGE)))
            k += (size_t)snprintf(none + k, sizeof none - k, ", --%s", fw_option_table[i].name);
    fprintf(f,
        "usage: rcs-mcu --image ELF --robot FILE [rcs-fw options]\n"
        "The firmware image (make mcu) on QEMU's MPS2 board as the controller of rcs-sim over LCM,\n"
        "lockstep. The image gets the rcs-fw options and the robot file over the semihosting link\n"
        "and talks the DBC's CAN FD frames (firmware/can/rcs.dbc); rcs-fw --help lists the options\n"
        "(--clock lockstep only; not %s).\n"
        "  --image ELF             the image (build/mcu/m7/rcs-fw-mcu.elf)\n"
        "  --machine M             QEMU machine (default mps2-an500, the Cortex-M7; mps2-an386: M4F)\n"
        "  --qemu PATH             qemu-system-arm (default: on PATH)\n"
        "  --port semihosting|uart|eth   the image's link: semihosting on two named pipes (default),\n"
        "                          the board's CMSDK UART0 on a socket (image rcs-fw-mcu-uart.elf; QEMU\n"
        "                          passes the UART one byte per main-loop pass) or its LAN9118 Ethernet\n"
        "                          on a UDP socket, one frame per tick each way (rcs-fw-mcu-eth.elf)\n"
        "  --link can|double       states and commands as the DBC's CAN FD frames (default; their\n"
        "                          resolution: 1e-5 rad, 0.01 N m) or as doubles (the figures of\n"
        "                          rcs-fw over LCM; the image still encodes its frames, for the budget)\n"
        "  --mcu-report FILE       JSON: SysTick counts per tick and the instructions per count (a\n"
        "                          calibration loop; -icount shift=0: 40 on the 25 MHz core clock),\n"
        "                          stack high-water, the image's commands against the native core's\n"
        "Exit status: 0 run completed without fault, 2 bad arguments or files, 3 fault, 4 LCM or\n"
        "link error.\n", none + 2);
}

static int die(const char *msg)
{
    fprintf(stderr, "rcs-mcu: %s\n", msg);
    return 2;
}

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* ------------------------------------------------------------ the options */

/* A value for the image: numbers the image cannot parse exactly without
 * strtod (more than 15 significant digits) go as hex floats. */
static int add_option(const char *key, const char *val, char *err, size_t errlen)
{
    char out[1024];
    size_t k = 0;
    const char *p = val;
    while (*p && k + 40 < sizeof out) {
        const char *comma = strchr(p, ',');
        const size_t n = comma ? (size_t)(comma - p) : strlen(p);
        char tok[256];
        if (n >= sizeof tok) { snprintf(err, errlen, "--%s: value too long", key); return -1; }
        memcpy(tok, p, n);
        tok[n] = 0;
        const char *end = NULL;
        double x = 0.0;
        int digits = 0;
        for (size_t i = 0; i < n; ++i) digits += tok[i] >= '0' && tok[i] <= '9';
        if (digits > 15 && !fw_parse_double(tok, &end, &x) && *end == 0) k += (size_t)snprintf(out + k, sizeof out - k, "%a", x);
        else k += (size_t)snprintf(out + k, sizeof out - k, "%s", tok);
        p += n;
        if (*p == ',') { out[k++] = ','; out[k] = 0; ++p; }
    }
    const size_t need = strlen(key) + k + 5;
    if (g_b.opts_len + need >= sizeof g_b.opts) { snprintf(err, errlen, "too many options"); return -1; }
    g_b.opts_len += (size_t)snprintf(g_b.opts + g_b.opts_len, sizeof g_b.opts - g_b.opts_len, "%s = %s\n", key, out);
    return 0;
}

static int parse_args(int argc, char **argv, char *err, size_t errlen)
{
    fw_setup_defaults(&g_s);
    g_s.load_excitation = fw_excitation_load;
    snprintf(g_b.qemu, sizeof g_b.qemu, "qemu-system-arm");
    snprintf(g_b.machine, sizeof g_b.machine, "mps2-an500");
    snprintf(g_b.link, sizeof g_b.link, "can");
    snprintf(g_b.port, sizeof g_b.port, "semihosting");
    for (int i = 1; i < argc; ++i) {
        if (strncmp(argv[i], "--", 2) != 0) { snprintf(err, errlen, "unexpected argument '%s' (see --help)", argv[i]); return -1; }
        const char *key = argv[i] + 2;
        const fw_option *row = fw_option_find(key);      /* an rcs-fw option, or one of ours, or unknown */
        const int elsewhere = row && !(row->on & (FW_ON_IMAGE | FW_ON_BRIDGE));
        if (elsewhere && (row->kind == FW_OPT_FLAG || row->kind == FW_OPT_FILE)) {
            snprintf(err, errlen, "--%s is not an option of the image (see --help)", key);
            return -1;
        }
        if (row && row->kind == FW_OPT_FLAG) {            /* --quiet: the bridge's */
            if (fw_setup_option(&g_s, key, "1", err, errlen)) return -1;
            continue;
        }
        if (i + 1 >= argc) { snprintf(err, errlen, "--%s needs a value", key); return -1; }
        const char *val = argv[++i];
        char *dst = !strcmp(key, "image") ? g_b.image : !strcmp(key, "qemu") ? g_b.qemu
                  : !strcmp(key, "machine") ? g_b.machine : !strcmp(key, "mcu-report") ? g_b.report : NULL;
        if (dst) { snprintf(dst, 256, "%s", val); continue; }
        if (!strcmp(key, "port")) {
            if (strcmp(val, "semihosting") && strcmp(val, "uart") && strcmp(val, "eth")) {
                snprintf(err, errlen, "bad value '%s' for --port: expected semihosting, uart or eth", val);
                return -1;
            }
            snprintf(g_b.port, sizeof g_b.port, "%s", val);
            continue;
        }
        if (!strcmp(key, "link")) {
            if (strcmp(val, "can") && strcmp(val, "double")) { snprintf(err, errlen, "bad value '%s' for --link: expected can or double", val); return -1; }
            snprintf(g_b.link, sizeof g_b.link, "%s", val);
            continue;
        }
        if (fw_setup_option(&g_s, key, val, err, errlen)) return -1;
        if (!strcmp(row->name, "clock") && strcmp(val, "lockstep")) { snprintf(err, errlen, "--clock: the image runs lockstep only"); return -1; }
        if (row->on & FW_ON_BRIDGE) continue;            /* the bridge's own business, not the image's */
        if (elsewhere) { snprintf(err, errlen, "--%s: the image reads no files", key); return -1; }   /* --excitation (test_fw_setup) */
        if (add_option(key, val, err, errlen)) return -1;
    }
    if (!g_b.image[0]) { snprintf(err, errlen, "--image ELF is required (see --help)"); return -1; }
    if (!g_s.opt.robot[0]) { snprintf(err, errlen, "--robot FILE is required (see --help)"); return -1; }
    return 0;
}

/* The robot file as the image reads it: every number a hex float (exact). */
static int robot_text(char *out, size_t cap, size_t *len, char *err, size_t errlen)
{
    static fw_pf pf;
    if (fw_pf_load(&pf, g_s.opt.robot, err, errlen)) return -1;
    size_t k = 0;
    for (int i = 0; i < pf.count && k + 64 < cap; ++i) {
        const fw_pf_entry *e = &pf.e[i];
        k += (size_t)snprintf(out + k, cap - k, "%s = ", e->key);
        if (e->is_string) k += (size_t)snprintf(out + k, cap - k, "%s", e->str);
        else {
            if (e->is_vector) out[k++] = '[';
            for (int j = 0; j < e->count && k + 40 < cap; ++j) k += (size_t)snprintf(out + k, cap - k, "%s%a", j ? ", " : "", e->v[j]);
            if (e->is_vector && k + 2 < cap) out[k++] = ']';
        }
        if (k + 2 < cap) out[k++] = '\n';
    }
    if (k + 64 >= cap) { snprintf(err, errlen, "%s: too large for the boot message", g_s.opt.robot); return -1; }
    *len = k;
    return 0;
}

/* ------------------------------------------------------------ the link */

static int eth_flush(void)
{
    if (g_eth_tx_len <= 16) return 0;
    static const uint8_t hdr[14] = {0x02, 0, 0, 0, 0, 0x01, 0x02, 0, 0, 0, 0, 0x02, ETH_TYPE >> 8, ETH_TYPE & 0xFF};
    memcpy(g_eth_tx, hdr, 14);
    const size_t payload = g_eth_tx_len - 16;
    g_eth_tx[14] = (uint8_t)(payload & 0xFF);
    g_eth_tx[15] = (uint8_t)(payload >> 8);
    size_t len = g_eth_tx_len;
    if (len < 60) { memset(g_eth_tx + len, 0, 60 - len); len = 60; }
    const ssize_t w = sendto(g_to_mcu, g_eth_tx, len, 0, (const struct sockaddr *)&g_qemu_addr, sizeof g_qemu_addr);
    g_eth_tx_len = 16;
    return w == (ssize_t)len ? 0 : -1;
}

static int eth_write(const void *buf, size_t len)
{
    const uint8_t *p = buf;
    while (len) {
        size_t n = sizeof g_eth_tx - g_eth_tx_len;
        if (n > len) n = len;
        memcpy(g_eth_tx + g_eth_tx_len, p, n);
        g_eth_tx_len += n;
        p += n;
        len -= n;
        if (g_eth_tx_len == sizeof g_eth_tx && eth_flush()) return -1;
    }
    return 0;
}

/* The image's frames (its EtherType; the payload length leads the payload). */
static int eth_read_all(void *buf, size_t len)
{
    uint8_t *p = buf;
    while (len) {
        if (g_eth_rx_pos >= g_eth_rx_len) {
            if (eth_flush()) return -1;                  /* about to wait: send what is pending */
            struct pollfd pfd = {.fd = g_from_mcu, .events = POLLIN, .revents = 0};
            if (poll(&pfd, 1, 10000) <= 0) return -1;    /* the image is silent: gone */
            const ssize_t r = recv(g_from_mcu, g_eth_rx, sizeof g_eth_rx, 0);
            if (r < 16 || g_eth_rx[12] != (ETH_TYPE >> 8) || g_eth_rx[13] != (ETH_TYPE & 0xFF)) continue;
            const size_t n = (size_t)g_eth_rx[14] | (size_t)g_eth_rx[15] << 8;
            if (n + 16 > (size_t)r) continue;
            g_eth_rx_pos = 16;
            g_eth_rx_len = 16 + n;
        }
        size_t n = g_eth_rx_len - g_eth_rx_pos;
        if (n > len) n = len;
        memcpy(p, g_eth_rx + g_eth_rx_pos, n);
        g_eth_rx_pos += n;
        p += n;
        len -= n;
    }
    return 0;
}

static int write_all(int fd, const void *buf, size_t len)
{
    if (!strcmp(g_b.port, "eth")) return eth_write(buf, len);
    const uint8_t *p = buf;
    while (len) {
        const ssize_t w = write(fd, p, len);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return -1;
        p += w;
        len -= (size_t)w;
    }
    return 0;
}

static int read_all(int fd, void *buf, size_t len)
{
    if (!strcmp(g_b.port, "eth")) return eth_read_all(buf, len);
    uint8_t *p = buf;
    while (len) {
        const ssize_t r = read(fd, p, len);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return -1;
        p += r;
        len -= (size_t)r;
    }
    return 0;
}

static int send_msg(int type, const void *payload, size_t len)
{
    const uint8_t h[FW_LINK_HEADER] = {(uint8_t)type, (uint8_t)(len & 0xFF), (uint8_t)(len >> 8)};
    if (write_all(g_to_mcu, h, sizeof h)) return -1;
    return len ? write_all(g_to_mcu, payload, len) : 0;
}

static int recv_msg(int *type, size_t *len)
{
    uint8_t h[FW_LINK_HEADER];
    if (read_all(g_from_mcu, h, sizeof h)) return -1;
    *type = h[0];
    *len = (size_t)h[1] | (size_t)h[2] << 8;
    if (*len && read_all(g_from_mcu, g_msg, *len)) return -1;
    g_msg[*len] = 0;
    return 0;
}

static int send_frame(const fw_can_frame *f)
{
    uint8_t p[4 + FW_CAN_MAX_LEN];
    p[0] = (uint8_t)(f->id & 0xFF);
    p[1] = (uint8_t)(f->id >> 8);
    p[2] = f->fd;
    p[3] = f->len;
    memcpy(p + 4, f->data, f->len);
    return send_msg(FW_LINK_FRAME, p, 4u + f->len);
}

static void stop_qemu(void)
{
    if (g_qemu > 0) {
        kill(g_qemu, SIGTERM);
        waitpid(g_qemu, NULL, 0);
        g_qemu = -1;
    }
    if (g_dir[0]) {
        char p[300];
        snprintf(p, sizeof p, "%s/in", g_dir);
        unlink(p);
        snprintf(p, sizeof p, "%s/out", g_dir);
        unlink(p);
        snprintf(p, sizeof p, "%s/uart.sock", g_dir);
        unlink(p);
        rmdir(g_dir);
        g_dir[0] = 0;
    }
}

/* Two named pipes and QEMU with the image; its console goes to our stderr. */
static int start_qemu(char *err, size_t errlen)
{
    snprintf(g_dir, sizeof g_dir, "/tmp/rcs-mcu.XXXXXX");
    if (!mkdtemp(g_dir)) { snprintf(err, errlen, "mkdtemp: %s", strerror(errno)); g_dir[0] = 0; return -1; }
    char in[300], out[300], sh[700];
    snprintf(in, sizeof in, "%s/in", g_dir);
    snprintf(out, sizeof out, "%s/out", g_dir);
    if (mkfifo(in, 0600) || mkfifo(out, 0600)) { snprintf(err, errlen, "mkfifo: %s", strerror(errno)); return -1; }
    snprintf(sh, sizeof sh, "enable=on,target=native,arg=rcs-fw-mcu,arg=%s,arg=%s", in, out);
    const int uart = !strcmp(g_b.port, "uart"), eth = !strcmp(g_b.port, "eth");
    char nic[160];
    if (eth) {                           /* a UDP socket of ours, and a free port for QEMU's end */
        struct sockaddr_in a;
        socklen_t alen = sizeof a;
        memset(&a, 0, sizeof a);
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        const int q = socket(AF_INET, SOCK_DGRAM, 0);
        g_to_mcu = g_from_mcu = socket(AF_INET, SOCK_DGRAM, 0);
        if (q < 0 || g_to_mcu < 0 || bind(q, (struct sockaddr *)&a, sizeof a) || bind(g_to_mcu, (struct sockaddr *)&a, sizeof a)) {
            snprintf(err, errlen, "UDP socket: %s", strerror(errno));
            return -1;
        }
        getsockname(q, (struct sockaddr *)&g_qemu_addr, &alen);
        alen = sizeof a;
        getsockname(g_to_mcu, (struct sockaddr *)&a, &alen);
        close(q);
        snprintf(nic, sizeof nic, "socket,udp=127.0.0.1:%u,localaddr=127.0.0.1:%u", (unsigned)ntohs(a.sin_port),
                 (unsigned)ntohs(g_qemu_addr.sin_port));
    }
    char sock[300], chardev[400];
    snprintf(sock, sizeof sock, "%s/uart.sock", g_dir);
    snprintf(chardev, sizeof chardev, "socket,id=link,path=%s,server=on,wait=off", sock);
    g_qemu = fork();
    if (g_qemu < 0) { snprintf(err, errlen, "fork: %s", strerror(errno)); return -1; }
    if (g_qemu == 0) {
        dup2(2, 1);
        if (eth)
            execlp(g_b.qemu, g_b.qemu, "-M", g_b.machine, "-nographic", "-monitor", "none", "-serial", "none",
                   "-nic", nic, "-icount", "shift=0,align=off,sleep=off", "-semihosting-config", sh,
                   "-kernel", g_b.image, (char *)NULL);
        else if (uart)
            execlp(g_b.qemu, g_b.qemu, "-M", g_b.machine, "-nographic", "-monitor", "none", "-chardev", chardev,
                   "-serial", "chardev:link", "-icount", "shift=0,align=off,sleep=off", "-semihosting-config", sh,
                   "-kernel", g_b.image, (char *)NULL);
        else
            execlp(g_b.qemu, g_b.qemu, "-M", g_b.machine, "-nographic", "-monitor", "none", "-serial", "none",
                   "-icount", "shift=0,align=off,sleep=off", "-semihosting-config", sh, "-kernel", g_b.image, (char *)NULL);
        fprintf(stderr, "rcs-mcu: cannot run %s: %s\n", g_b.qemu, strerror(errno));
        _exit(127);
    }
    if (eth) {                           /* the image's HELLO: QEMU's end is up, the image listens */
        int type;
        size_t len;
        if (recv_msg(&type, &len) || type != FW_LINK_HELLO) { snprintf(err, errlen, "no HELLO from the image over Ethernet"); return -1; }
        return 0;
    }
    if (uart) {                          /* QEMU's socket: connect once it listens */
        struct sockaddr_un a;
        memset(&a, 0, sizeof a);
        a.sun_family = AF_UNIX;
        snprintf(a.sun_path, sizeof a.sun_path, "%.100s", sock);
        for (int i = 0; i < 200; ++i) {
            const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
            if (fd >= 0 && connect(fd, (struct sockaddr *)&a, sizeof a) == 0) { g_to_mcu = g_from_mcu = fd; return 0; }
            if (fd >= 0) close(fd);
            struct timespec ts = {0, 50000000};
            nanosleep(&ts, NULL);
        }
        snprintf(err, errlen, "QEMU's UART socket %s: %s", sock, strerror(errno));
        return -1;
    }
    /* O_RDWR: opening never blocks on the other end; the image's exit is seen by waitpid */
    g_to_mcu = open(in, O_RDWR);
    g_from_mcu = open(out, O_RDWR);
    if (g_to_mcu < 0 || g_from_mcu < 0) { snprintf(err, errlen, "open the link: %s", strerror(errno)); return -1; }
    return 0;
}

/* BOOT, then the image's CTRL_CONFIG figures and READY (or its error). */
static int boot(char *err, size_t errlen)
{
    size_t rlen = 0;
    if (g_b.opts_len + 1 >= sizeof g_boot) { snprintf(err, errlen, "options too long"); return -1; }
    memcpy(g_boot, g_b.opts, g_b.opts_len);
    g_boot[g_b.opts_len] = 0;
    if (robot_text((char *)g_boot + g_b.opts_len + 1, sizeof g_boot - g_b.opts_len - 1, &rlen, err, errlen)) return -1;
    if (send_msg(FW_LINK_BOOT, g_boot, g_b.opts_len + 1 + rlen)) { snprintf(err, errlen, "the image does not read its link"); return -1; }
    for (;;) {
        int type;
        size_t len;
        if (recv_msg(&type, &len)) { snprintf(err, errlen, "the image stopped during boot"); return -1; }
        if (type == FW_LINK_READY) return 0;
        if (type == FW_LINK_ERROR) { snprintf(err, errlen, "image: %.400s", (const char *)g_msg); return -1; }
        if (type == FW_LINK_PARAM && len > 8 && g_mcu_pcount < FW_SETUP_MAX_PARAMS) {
            memcpy(&g_mcu_pvalues[g_mcu_pcount], g_msg, 8);
            snprintf(g_mcu_pname[g_mcu_pcount], sizeof g_mcu_pname[0], "%.39s", (const char *)g_msg + 8);
            g_mcu_pnames[g_mcu_pcount] = g_mcu_pname[g_mcu_pcount];
            g_mcu_pcount++;
        }
    }
}

/* Figures of the image's CTRL_CONFIG that differ from the native build's. */
static int params_differ(void)
{
    int d = g_mcu_pcount != g_s.pcount;
    for (int i = 0; g_mcu_pcount == g_s.pcount && i < g_s.pcount; ++i)
        if (strcmp(g_mcu_pnames[i], g_s.pnames[i]) || memcmp(&g_mcu_pvalues[i], &g_s.pvalues[i], 8)) {
            if (!g_s.opt.quiet)
                fprintf(stderr, "rcs-mcu: CTRL_CONFIG %s: image %.17g, native %.17g\n", g_s.pnames[i], g_mcu_pvalues[i], g_s.pvalues[i]);
            d++;
        }
    return d;
}

static const double *mcu_param(const char *name)
{
    for (int i = 0; i < g_mcu_pcount; ++i)
        if (!strcmp(g_mcu_pnames[i], name)) return &g_mcu_pvalues[i];
    return NULL;
}

/* The native copy takes the image's trajectory end points and gains where its
 * libm gave other last bits (the arm's inverse kinematics, the bound of eq.
 * (13)): the comparison is then of the tick's arithmetic on the same
 * configuration; the configuration's own differences are reported above. */
static int adopt_image_config(void)
{
    fw_ctrl_config *c = &g_s.cfg;
    char name[40];
    for (int i = 0; i < c->traj.n; ++i) {
        const double *v;
        snprintf(name, sizeof name, c->kind == FW_CTRL_TENDON ? "traj_q0_rad" : "traj_q0_rad_%d", i + 1);
        if ((v = mcu_param(name)) && c->traj.shape != FW_TRAJ_FOURIER) c->traj.q0_rad[i] = *v;
        snprintf(name, sizeof name, c->kind == FW_CTRL_TENDON ? "traj_qf_rad" : "traj_qf_rad_%d", i + 1);
        if ((v = mcu_param(name)) && c->traj.shape != FW_TRAJ_FOURIER) c->traj.qf_rad[i] = *v;
    }
    if (c->kind == FW_CTRL_SMC)
        for (int i = 0; i < g_s.model.n; ++i) {
            const double *v;
            snprintf(name, sizeof name, "K_%d", i + 1);
            if ((v = mcu_param(name))) c->smc.K[i] = *v;
        }
    return fw_ctrl_init(c, &g_s.data);
}

/* ------------------------------------------------------------ telemetry */

/* The image's counters over the native copy's data (same law, same states:
 * the setpoint and the link window are the same; the counters are the image's). */
static void publish_status(void)
{
    g_mirror = g_s.data;
    g_mirror.state = (fw_run_state)g_last.state;
    g_mirror.fault = (fw_fault)g_last.fault;
    g_mirror.fault_tick = g_last.fault_tick;
    g_mirror.ticks = g_last.ticks;
    g_mirror.fresh_ticks = g_last.fresh_ticks;
    g_mirror.bridged_ticks = g_last.bridged_ticks;
    g_mirror.torque_clamps = g_last.torque_clamps;
    g_mirror.torque_rate_clamps = g_last.torque_rate_clamps;
    g_mirror.tension_saturations = g_last.tension_saturations;
    g_mirror.resets_accepted = g_last.resets_accepted;
    g_mirror.resets_refused = g_last.resets_refused;
    fw_port p = g_port;
    p.c.sets_dropped = g_last.sets_dropped;
    p.c.frames_repeated = g_last.frames_refused;
    fw_status_extra x = {.robot = g_s.model.name, .controller = g_s.opt.controller, .clock_mode = "lockstep",
                         .wall_us = now_ns() / 1000};
    fw_lcm_publish_status(&g_mirror, &p, &x);
}

static void publish_config(void)
{
    fw_lcm_publish_config(g_s.model.name, g_s.opt.controller, g_mcu_pcount, g_mcu_pnames, g_mcu_pvalues,
                          g_s.data.last.t_s);
}

/* ------------------------------------------------------------ one tick */

static void compare(const fw_command *native, int have)
{
    if (!have || !g_last.have_command) return;
    const int n = native->num_tendons ? native->num_tendons : native->n;
    const double *v = native->num_tendons ? native->tension_n : native->tau_nm;
    int equal = 1;
    double scale = 0.0, diff = 0.0;
    for (int i = 0; i < n; ++i) {
        if (memcmp(&v[i], &g_last.out[i], 8)) equal = 0;
        scale = fmax(scale, fabs(v[i]));
        diff = fmax(diff, fabs(v[i] - g_last.out[i]));
    }
    /* relative to the command's largest component (a component near zero
     * would turn one ulp of its neighbours' size into a large ratio) */
    if (diff > 0.0 && diff / fmax(scale, 1e-300) > g_max_rel_diff) g_max_rel_diff = diff / fmax(scale, 1e-300);
    if (diff > g_max_abs_diff) g_max_abs_diff = diff;
    g_compared++;
    g_equal += equal;
}

/* The image's tick (frames already sent), its command frames back, the native
 * copy on the same state. Returns 1 with *cmd when the image sent a command. */
static int mcu_tick(const fw_state *decoded, int resets, int stale, int64_t ref_seq, fw_command *cmd, char *err, size_t errlen)
{
    const fw_link_tick_in in = {.resets = resets, .stale = stale};
    if (send_msg(FW_LINK_TICK, &in, sizeof in)) { snprintf(err, errlen, "link to the image lost"); return -1; }
    int got = 0;
    for (;;) {
        int type;
        size_t len;
        if (recv_msg(&type, &len)) { snprintf(err, errlen, "the image stopped"); return -1; }
        if (type == FW_LINK_FRAME && len >= 4) {
            fw_can_frame f;
            memset(&f, 0, sizeof f);
            f.id = (uint32_t)g_msg[0] | (uint32_t)g_msg[1] << 8;
            f.fd = g_msg[2];
            f.len = g_msg[3] <= FW_CAN_MAX_LEN ? g_msg[3] : 0;
            memcpy(f.data, g_msg + 4, f.len);
            const int r = fw_can_rx_command(&g_cmd_rx, &f, ref_seq, cmd);
            if (r > 0 && (r & FW_CAN_READY)) got = 1;
        } else if (type == FW_LINK_TICK && len == sizeof g_last) {
            memcpy(&g_last, g_msg, sizeof g_last);
            break;
        }
    }
    if (!strcmp(g_b.link, "double")) {      /* the image's own doubles, not its frames */
        got = (int)g_last.have_command;
        memset(cmd, 0, sizeof *cmd);
        cmd->state_seq = g_last.cmd_state_seq;
        cmd->t_s = g_last.cmd_t_s;
        cmd->mode = (fw_command_mode)g_last.cmd_mode;
        cmd->n = (int)g_last.cmd_n;
        cmd->num_tendons = (int)g_last.cmd_num_tendons;
        for (int i = 0; i < FW_MAX_JOINTS; ++i) cmd->tau_nm[i] = cmd->num_tendons ? 0.0 : g_last.out[i];
        for (int i = 0; i < FW_MAX_TENDONS; ++i) cmd->tension_n[i] = cmd->num_tendons ? g_last.out[i] : 0.0;
    }
    if (g_kept < MAX_TICKS_KEPT) {
        g_tick_counts[g_kept] = (int32_t)g_last.tick_systicks;
        g_codec_counts[g_kept++] = (int32_t)g_last.codec_systicks;
    }
    fw_command native;
    for (int r = 0; r < resets; ++r) fw_ctrl_reset(&g_s.cfg, &g_s.data);
    if (stale) fw_ctrl_fault(&g_s.data, FW_FAULT_STALE_STATE);
    const int have = fw_ctrl_tick(&g_s.cfg, &g_s.data, stale ? NULL : decoded, &native);
    compare(&native, have);
    return got;
}

/* A state from the plant: its frames to the image, decoded here as the image
 * decodes them (the native copy's input). */
static int deliver_state(const fw_state *s, fw_state *decoded, int *ok)
{
    fw_can_frame frames[FW_CAN_MAX_FRAMES];
    int count = 0;
    *ok = 0;
    if (!strcmp(g_b.link, "double")) {
        fw_link_state ls;
        memset(&ls, 0, sizeof ls);
        ls.seq = s->seq;
        ls.n = s->n;
        ls.t_s = s->t_s;
        memcpy(ls.q_rad, s->q_rad, sizeof ls.q_rad);
        memcpy(ls.qd_rad_s, s->qd_rad_s, sizeof ls.qd_rad_s);
        *decoded = *s;
        *ok = 1;
        return send_msg(FW_LINK_STATE, &ls, sizeof ls);
    }
    if (fw_can_encode_state(&g_can, s, frames, FW_CAN_MAX_FRAMES, &count)) return 0;   /* not sendable: no state */
    for (int k = 0; k < count; ++k) {
        if (send_frame(&frames[k])) return -1;
        const int r = fw_can_rx_state(&g_state_rx, &frames[k], decoded);
        if (r > 0 && (r & FW_CAN_READY)) *ok = 1;
    }
    return 0;
}

static int status_due(fw_run_state before)
{
    return g_last.state != (int64_t)before || g_last.ticks % STATUS_EVERY_TICKS == 0;
}

/* One state of the plant: the image's ticks without state for the states it
 * did not get (its own 1 kHz timer ran on), then its tick on this state. */
static int on_state(const fw_state *s, int64_t *last_seq, int *done, char *err, size_t errlen)
{
    fw_command cmd;
    if (*last_seq >= 0 && s->seq > *last_seq + 1) {
        const int64_t gap = s->seq - *last_seq - 1;
        for (int64_t k = 0; k < gap && k < MAX_GAP_TICKS; ++k) {
            const fw_run_state before = (fw_run_state)g_last.state;
            if (mcu_tick(NULL, 0, 0, *last_seq, &cmd, err, errlen) < 0) return -1;
            if (status_due(before)) publish_status();
        }
    }
    if (s->seq > *last_seq) *last_seq = s->seq;
    fw_state decoded;
    int ok = 0;
    if (deliver_state(s, &decoded, &ok)) { snprintf(err, errlen, "link to the image lost"); return -1; }
    const fw_run_state before = (fw_run_state)g_last.state;
    const int resets = fw_lcm_take_resets(0);
    const int got = mcu_tick(ok ? &decoded : NULL, resets, 0, s->seq, &cmd, err, errlen);
    if (got < 0) return -1;
    if (got) {
        g_cmd_ticks++;
        g_port.send_command(&g_port, &cmd);
        if (g_s.cfg.kind == FW_CTRL_TENDON) fw_lcm_publish_tendon_setpoint(&g_s.data, g_s.cfg.tendon.output);
        else fw_lcm_publish_setpoint(&g_s.data, g_s.model.n);
    }
    if (status_due(before) || resets) publish_status();
    if (g_last.ticks % CONFIG_EVERY_TICKS == 0) publish_config();
    *done = got && fw_ctrl_plant_time_reached(s, g_s.opt.duration_s);
    return 0;
}

static int run_lockstep(char *err, size_t errlen)
{
    fw_state s;
    int64_t last_seq = -1;
    const int64_t t_wait = now_ns() + (int64_t)(g_s.opt.wait_state_s * 1e9);
    int got = 0;
    while (!got && now_ns() < t_wait) {
        publish_config();
        publish_status();
        got = g_port.poll_state(&g_port, &s, 100000);
    }
    if (!got) { snprintf(err, errlen, "no state on ARM_STATE within %g s", g_s.opt.wait_state_s); return 3; }
    g_loop_t0_ns = now_ns();
    for (;;) {
        int done = 0;
        if (on_state(&s, &last_seq, &done, err, errlen)) return 4;
        g_loop_t1_ns = now_ns();
        if (done) return 0;
        got = 0;
        const int64_t deadline = now_ns() + (int64_t)(g_s.opt.lockstep_timeout_s * 1e9);
        while (!got && now_ns() < deadline) got = g_port.poll_state(&g_port, &s, 100000);
        if (!got) {                      /* the plant is gone: the image latches stale_state, answers once */
            fw_command cmd;
            if (mcu_tick(NULL, 0, 1, last_seq, &cmd, err, errlen) < 0) return 4;
            g_port.send_command(&g_port, &cmd);
            publish_status();
            return 0;
        }
    }
}

/* ------------------------------------------------------------ the report */

static int cmp_i32(const void *a, const void *b)
{
    const int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return (x > y) - (x < y);
}

static void stats_json(FILE *f, const char *name, int32_t *v, int64_t n)
{
    if (n == 0) { fprintf(f, "  \"%s\": null,\n", name); return; }
    double sum = 0;
    for (int64_t i = 0; i < n; ++i) sum += v[i];
    qsort(v, (size_t)n, sizeof v[0], cmp_i32);
    fprintf(f, "  \"%s\": {\"median\": %d, \"p99\": %d, \"max\": %d, \"mean\": %.1f},\n", name, v[n / 2],
            v[(int64_t)(0.99 * (double)(n - 1))], v[n - 1], sum / (double)n);
}

static void write_report(const fw_link_done *done, int params_diff)
{
    FILE *f = fopen(g_b.report, "w");
    if (!f) { fprintf(stderr, "rcs-mcu: cannot write %s: %s\n", g_b.report, strerror(errno)); return; }
    /* the steady state: the ticks after the first 10 (first-touch effects) */
    const int64_t skip = g_kept > 20 ? 10 : 0;
    fprintf(f, "{\n  \"robot\": \"%s\", \"controller\": \"%s\", \"machine\": \"%s\", \"image\": \"%s\",\n", g_s.model.name,
            g_s.opt.controller, g_b.machine, g_b.image);
    fprintf(f, "  \"ticks\": %lld, \"final_state\": \"%s\", \"fault_reason\": \"%s\",\n", (long long)g_last.ticks,
            fw_run_state_name((fw_run_state)g_last.state), fw_fault_name((fw_fault)g_last.fault));
    fprintf(f, "  \"instructions_per_systick\": %.4f,\n",
            done->calib_systicks ? (double)done->calib_instructions / (double)done->calib_systicks : 0.0);
    stats_json(f, "tick_systicks", g_tick_counts + skip, g_kept - skip);
    stats_json(f, "codec_systicks", g_codec_counts + skip, g_kept - skip);
    fprintf(f, "  \"stack_used_bytes\": %lld, \"boot_stack_used_bytes\": %lld, \"stack_size_bytes\": %lld,\n",
            (long long)done->stack_used_bytes, (long long)done->boot_stack_used_bytes, (long long)done->stack_size_bytes);
    fprintf(f, "  \"link\": \"%s\", \"commands_compared\": %lld, \"commands_bit_equal\": %lld, \"max_rel_diff\": %.3e, "
            "\"max_abs_diff\": %.3e,\n", g_b.link, (long long)g_compared, (long long)g_equal, g_max_rel_diff, g_max_abs_diff);
    const double wall_s = (double)(g_loop_t1_ns - g_loop_t0_ns) * 1e-9;
    fprintf(f, "  \"loop_wall_s\": %.3f, \"ticks_per_wall_s\": %.0f,\n", wall_s, wall_s > 0 ? (double)g_last.ticks / wall_s : 0.0);
    fprintf(f, "  \"params\": %d, \"params_differ\": %d\n}\n", g_mcu_pcount, params_diff);
    fclose(f);
}

int main(int argc, char **argv)
{
    char err[512];
    for (int i = 1; i < argc; ++i)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { usage(stdout); return 0; }
    if (parse_args(argc, argv, err, sizeof err)) return die(err);
    if (fw_robot_load(g_s.opt.robot, &g_s.model, err, sizeof err) || fw_setup_build(&g_s, err, sizeof err)) return die(err);
    g_can = fw_setup_can_config(&g_s, FW_CAN_FDBUS);
    if (fw_can_rx_init(&g_state_rx, &g_can) || fw_can_rx_init(&g_cmd_rx, &g_can)) return die("the robot has no CAN frame set");
    signal(SIGPIPE, SIG_IGN);
    if (start_qemu(err, sizeof err)) { stop_qemu(); fprintf(stderr, "rcs-mcu: %s\n", err); return 4; }
    if (boot(err, sizeof err)) { stop_qemu(); return die(err); }
    const int pdiff = params_differ();
    if (adopt_image_config()) { stop_qemu(); return die("the image's configuration is rejected by the native core"); }
    const char *url = g_s.opt.lcm_url[0] ? g_s.opt.lcm_url : NULL;
    if (fw_lcm_open(url, g_s.model.n, &g_port)) {
        stop_qemu();
        fprintf(stderr, "rcs-mcu: cannot open LCM (%s)\n", url ? url : "default URL");
        return 4;
    }
    const int r = run_lockstep(err, sizeof err);
    fw_link_done done;
    memset(&done, 0, sizeof done);
    int type;
    size_t len;
    if (send_msg(FW_LINK_QUIT, NULL, 0) == 0 && recv_msg(&type, &len) == 0 && type == FW_LINK_DONE && len == sizeof done)
        memcpy(&done, g_msg, sizeof done);
    int status = 0;
    if (g_qemu > 0 && waitpid(g_qemu, &status, 0) == g_qemu) g_qemu = -1;
    stop_qemu();
    if (r) {
        fprintf(stderr, "rcs-mcu: %s\n", err);
        fw_lcm_close();
        return r == 3 ? 3 : 4;
    }
    publish_config();
    publish_status();
    if (g_b.report[0]) write_report(&done, pdiff);
    if (!g_s.opt.quiet)
        fprintf(stderr, "rcs-mcu: %s after %lld ticks (%lld fresh, %lld bridged), %lld commands, %lld torque clamps; "
                "commands equal to the native core's: %lld of %lld (max rel diff %.3g); CTRL_CONFIG %s; stack %lld of %lld "
                "bytes%s%s\n", fw_run_state_name((fw_run_state)g_last.state), (long long)g_last.ticks,
                (long long)g_last.fresh_ticks, (long long)g_last.bridged_ticks, (long long)g_cmd_ticks,
                (long long)g_last.torque_clamps, (long long)g_equal, (long long)g_compared, g_max_rel_diff,
                pdiff ? "differs" : "equal", (long long)done.stack_used_bytes, (long long)done.stack_size_bytes,
                g_last.state == FW_RUN_FAULT ? ", fault " : "", fw_fault_name((fw_fault)g_last.fault));
    fw_lcm_close();
    return g_last.state == FW_RUN_FAULT ? 3 : 0;
}
