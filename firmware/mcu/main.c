/* The firmware as a bare-metal image: boots its configuration from the host
 * link (the options and the robot file's text, parsed and built by the same
 * platform-neutral code as rcs-fw), then runs the tick on every TICK message
 * of the link, which stands for the 1 kHz timer: the state's CAN frames that
 * arrived since the last tick are decoded, fw_ctrl_tick computes, the command
 * goes back as CAN frames. SysTick counts the tick and the codec. No heap, no
 * stdio on the tick's path: static buffers only. */
#include <stdio.h>
#include <string.h>

#include "fw_can.h"
#include "fw_controller.h"
#include "fw_link.h"
#include "fw_setup.h"
#include "mcu.h"
#include "robot_load.h"
#include "semihost.h"
#ifdef FW_MCU_LINK_UART
#include "uart.h"
#endif
#ifdef FW_MCU_LINK_ETH
#include "eth.h"
#endif
#if defined(FW_MCU_LINK_UART) || defined(FW_MCU_LINK_ETH)
#define FW_MCU_LINK_PERIPHERAL 1
#endif

static fw_setup g_s;
static fw_can_cfg g_can;
static fw_can_rx g_rx;
static uint8_t g_msg[FW_LINK_MAX_PAYLOAD + 1];
static char g_line[512];
#ifndef FW_MCU_LINK_PERIPHERAL
static int g_in = -1, g_out = -1;      /* the semihosting pipes */
#endif
static unsigned g_cmd_counter;

/* The link's bytes: semihosting pipes, or the board's UART (FW_MCU_LINK_UART)
 * or Ethernet (FW_MCU_LINK_ETH). */
static int link_write(const void *buf, size_t len)
{
#if defined(FW_MCU_LINK_UART)
    return fw_uart_write(buf, len);
#elif defined(FW_MCU_LINK_ETH)
    return fw_eth_write(buf, len);
#else
    return fw_sh_write(g_out, buf, len);
#endif
}

static int link_read(void *buf, size_t len)
{
#if defined(FW_MCU_LINK_UART)
    return fw_uart_read_all(buf, len);
#elif defined(FW_MCU_LINK_ETH)
    return fw_eth_read_all(buf, len);
#else
    return fw_sh_read_all(g_in, buf, len);
#endif
}

static int send_msg(int type, const void *payload, size_t len)
{
    uint8_t h[FW_LINK_HEADER] = {(uint8_t)type, (uint8_t)(len & 0xFF), (uint8_t)(len >> 8)};
    if (link_write(h, sizeof h)) return -1;
    return len ? link_write(payload, len) : 0;
}

static int recv_msg(int *type, size_t *len)
{
    uint8_t h[FW_LINK_HEADER];
    if (link_read(h, sizeof h)) return -1;
    *type = h[0];
    *len = (size_t)h[1] | (size_t)h[2] << 8;
    if (*len && link_read(g_msg, *len)) return -1;
    g_msg[*len] = 0;
    return 0;
}

static int fail_boot(const char *err)
{
    send_msg(FW_LINK_ERROR, err, strlen(err));
    return FW_MCU_EXIT_CONFIG;
}

/* `key = value` lines into the option table. */
static int apply_options(const char *text, char *err, size_t errlen)
{
    while (*text) {
        const char *eol = strchr(text, '\n');
        const size_t n = eol ? (size_t)(eol - text) : strlen(text);
        if (n >= sizeof g_line) { snprintf(err, errlen, "option line too long"); return -1; }
        memcpy(g_line, text, n);
        g_line[n] = 0;
        text += n + (eol ? 1 : 0);
        char *eq = strstr(g_line, " = ");
        if (!eq) continue;
        *eq = 0;
        const fw_option *row = fw_option_find(g_line);
        if (row && !(row->on & FW_ON_IMAGE)) { snprintf(err, errlen, "--%s is not an option of the image", g_line); return -1; }
        if (fw_setup_option(&g_s, g_line, eq + 3, err, errlen)) return -1;
    }
    return 0;
}

static int publish_params(void)
{
    static uint8_t p[8 + 32];
    for (int i = 0; i < g_s.pcount; ++i) {
        const size_t n = strlen(g_s.pnames[i]);
        memcpy(p, &g_s.pvalues[i], 8);
        memcpy(p + 8, g_s.pnames[i], n);
        if (send_msg(FW_LINK_PARAM, p, 8 + n)) return -1;
    }
    return 0;
}

static __attribute__((noinline)) int boot(void)
{
    char err[256];
    int type;
    size_t len;
    if (recv_msg(&type, &len) || type != FW_LINK_BOOT) return FW_MCU_EXIT_LINK;
    const size_t opt_len = strlen((const char *)g_msg);
    if (opt_len >= len) return fail_boot("boot message without a robot file");
    fw_setup_defaults(&g_s);
    if (apply_options((const char *)g_msg, err, sizeof err)) return fail_boot(err);
    const char *robot = (const char *)g_msg + opt_len + 1;
    if (fw_robot_parse(g_s.opt.robot, robot, len - opt_len - 1, &g_s.model, err, sizeof err)) return fail_boot(err);
    if (fw_setup_build(&g_s, err, sizeof err)) return fail_boot(err);
    g_can = fw_setup_can_config(&g_s, FW_CAN_FDBUS);
    if (fw_can_rx_init(&g_rx, &g_can)) return fail_boot("the robot has no CAN frame set");
    if (publish_params() || send_msg(FW_LINK_READY, NULL, 0)) return FW_MCU_EXIT_LINK;
    return 0;
}

static void frame_from_msg(const uint8_t *p, size_t len, fw_can_frame *f)
{
    memset(f, 0, sizeof *f);
    f->id = (uint32_t)p[0] | (uint32_t)p[1] << 8;
    f->fd = p[2];
    f->len = p[3] <= FW_CAN_MAX_LEN && (size_t)p[3] + 4 <= len ? p[3] : 0;
    memcpy(f->data, p + 4, f->len);
}

static int send_frame(const fw_can_frame *f)
{
    static uint8_t p[4 + FW_CAN_MAX_LEN];
    p[0] = (uint8_t)(f->id & 0xFF);
    p[1] = (uint8_t)(f->id >> 8);
    p[2] = f->fd;
    p[3] = f->len;
    memcpy(p + 4, f->data, f->len);
    return send_msg(FW_LINK_FRAME, p, 4u + f->len);
}

/* One tick: the law on the state collected (or none), the command as frames. */
static int tick(const fw_link_tick_in *in, const fw_state *fresh, uint32_t codec_in, fw_link_tick_out *o)
{
    fw_ctrl_config *c = &g_s.cfg;
    fw_ctrl_data *d = &g_s.data;
    fw_command cmd;
    for (int64_t r = 0; r < in->resets; ++r) fw_ctrl_reset(c, d);
    if (in->stale) fw_ctrl_fault(d, FW_FAULT_STALE_STATE);
    const uint32_t t0 = fw_mcu_systick();
    const int have = fw_ctrl_tick(c, d, in->stale ? NULL : fresh, &cmd);
    const uint32_t t1 = fw_mcu_systick();
    static fw_can_frame frames[FW_CAN_MAX_FRAMES];
    int count = 0;
    if (have && fw_can_encode_command(&g_can, &cmd, g_cmd_counter++, frames, FW_CAN_MAX_FRAMES, &count)) count = 0;
    const uint32_t t2 = fw_mcu_systick();
    for (int k = 0; k < count; ++k)
        if (send_frame(&frames[k])) return -1;
    memset(o, 0, sizeof *o);
    o->ticks = d->ticks;
    o->state = d->state;
    o->fault = d->fault;
    o->fault_tick = d->fault_tick;
    o->fresh_ticks = d->fresh_ticks;
    o->bridged_ticks = d->bridged_ticks;
    o->torque_clamps = d->torque_clamps;
    o->torque_rate_clamps = d->torque_rate_clamps;
    o->tension_saturations = d->tension_saturations;
    o->resets_accepted = d->resets_accepted;
    o->resets_refused = d->resets_refused;
    o->have_command = have && count > 0;
    o->states_received = g_rx.complete;
    o->frames_refused = g_rx.bad_id + g_rx.bad_dlc + g_rx.bad_range + g_rx.repeated + g_rx.stale;
    o->sets_dropped = g_rx.dropped;
    o->tick_systicks = fw_mcu_systick_elapsed(t0, t1);
    o->codec_systicks = codec_in + fw_mcu_systick_elapsed(t1, t2);
    o->cmd_state_seq = cmd.state_seq;
    o->cmd_mode = cmd.mode;
    o->cmd_n = cmd.n;
    o->cmd_num_tendons = cmd.num_tendons;
    o->cmd_t_s = cmd.t_s;
    o->link_quality = fw_ctrl_link_quality(d);
    for (int i = 0; i < FW_MAX_JOINTS; ++i) o->out[i] = cmd.num_tendons ? (i < FW_MAX_TENDONS ? cmd.tension_n[i] : 0.0)
                                                                        : cmd.tau_nm[i];
    if (!have) memset(o->out, 0, sizeof o->out);
    return send_msg(FW_LINK_TICK, o, sizeof *o);
}

static __attribute__((noinline)) int run(int64_t boot_stack)
{
    static fw_state state;
    static fw_link_tick_out out;
    fw_link_done done;
    memset(&done, 0, sizeof done);
    done.boot_stack_used_bytes = boot_stack;
    int fresh = 0;
    uint32_t codec = 0;
    for (;;) {
        int type;
        size_t len;
        if (recv_msg(&type, &len)) return FW_MCU_EXIT_LINK;
        if (type == FW_LINK_FRAME && len >= 4) {
            fw_can_frame f;
            frame_from_msg(g_msg, len, &f);
            const uint32_t t0 = fw_mcu_systick();
            const int r = fw_can_rx_state(&g_rx, &f, &state);
            codec += fw_mcu_systick_elapsed(t0, fw_mcu_systick());
            if (r > 0 && (r & FW_CAN_READY)) fresh = 1;
        } else if (type == FW_LINK_STATE && len == sizeof(fw_link_state)) {
            fw_link_state ls;
            memcpy(&ls, g_msg, sizeof ls);
            memset(&state, 0, sizeof state);
            state.seq = ls.seq;
            state.t_s = ls.t_s;
            state.n = (int)ls.n;
            memcpy(state.q_rad, ls.q_rad, sizeof state.q_rad);
            memcpy(state.qd_rad_s, ls.qd_rad_s, sizeof state.qd_rad_s);
            fresh = 1;
        } else if (type == FW_LINK_TICK && len == sizeof(fw_link_tick_in)) {
            fw_link_tick_in in;
            memcpy(&in, g_msg, sizeof in);
            if (tick(&in, fresh ? &state : NULL, codec, &out)) return FW_MCU_EXIT_LINK;
            if (out.tick_systicks > done.max_tick_systicks) done.max_tick_systicks = out.tick_systicks;
            if (out.codec_systicks > done.max_codec_systicks) done.max_codec_systicks = out.codec_systicks;
            fresh = 0;
            codec = 0;
        } else if (type == FW_LINK_QUIT) {
            done.stack_used_bytes = (int64_t)fw_mcu_stack_used();
            done.stack_size_bytes = (int64_t)fw_mcu_stack_size();
            done.calib_instructions = 200000;
            done.calib_systicks = fw_mcu_systick_calibrate();
            send_msg(FW_LINK_DONE, &done, sizeof done);
#ifdef FW_MCU_LINK_ETH
            fw_eth_flush();
#endif
            return FW_MCU_EXIT_OK;
        }
    }
}

#ifdef FW_MCU_HEAP_PROBE
#include <stdlib.h>
volatile size_t fw_mcu_probe_bytes = 16;
#endif

int fw_mcu_main(void)
{
    static char cmdline[512];
    if (fw_sh_cmdline(cmdline, sizeof cmdline)) return FW_MCU_EXIT_LINK;
    /* the command line: the image's name, then the link's two host paths */
    char *in = strchr(cmdline, ' ');
    char *out = in ? strchr(in + 1, ' ') : NULL;
    if (!in || !out) { fw_sh_puts("mcu: usage: IMAGE IN_PATH OUT_PATH (semihosting arguments)\n"); return FW_MCU_EXIT_LINK; }
    *in++ = 0;
    *out++ = 0;
#ifdef FW_MCU_HEAP_PROBE
    /* the positive control: a heap call must end the run in the trap */
    if (malloc(fw_mcu_probe_bytes)) fw_sh_puts("mcu: heap call returned\n");
    return FW_MCU_EXIT_OK;
#endif
#if defined(FW_MCU_LINK_UART)
    fw_uart_init();
#elif defined(FW_MCU_LINK_ETH)
    fw_eth_init();
    send_msg(FW_LINK_HELLO, NULL, 0);  /* a frame is lost if sent before QEMU's socket is up: the host waits */
    fw_eth_flush();
#else
    g_out = fw_sh_open(out, "wb");
    g_in = fw_sh_open(in, "rb");
    if (g_in < 0 || g_out < 0) { fw_sh_puts("mcu: cannot open the link\n"); return FW_MCU_EXIT_LINK; }
#endif
    const int r = boot();
    if (r) return r;
    const int64_t boot_stack = (int64_t)fw_mcu_stack_used();
    fw_mcu_paint_stack();
    return run(boot_stack);
}
