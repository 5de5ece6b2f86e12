/* Writes the fuzz targets' seed corpora (make fuzz-seeds): small real inputs
 * in each target's input format (see the targets' header comments).
 *   fuzz_lcm_state  ARM_STATE streams encoded by the generated rcs_arm_state_t
 *   fuzz_can_rx     state and command frames from fw_can_encode_state /
 *                   fw_can_encode_command, every robot and variant
 *   fuzz_param_file, fuzz_robot_file  the .robot files of host/robots and a config file
 *   fuzz_lcm_log    a small event log as lcm-logger writes it (ARM_STATE
 *                   events after liblcm's LCM_SELF_TEST) */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fw_can.h"
#include "rcs_arm_state_t.h"

static const char *g_out;

static void put(const char *target, const char *name, const uint8_t *data, size_t size)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", g_out, target);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/%s/%s", g_out, target, name);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0) {
        perror(path);
        exit(1);
    }
}

typedef struct {
    uint8_t b[8192];
    size_t n;
} buf;

static void add(buf *o, const void *p, size_t n)
{
    if (o->n + n > sizeof o->b) exit(2);
    memcpy(o->b + o->n, p, n);
    o->n += n;
}

static void add_u8(buf *o, unsigned v)
{
    uint8_t b = (uint8_t)v;
    add(o, &b, 1);
}

static void add_be(buf *o, uint64_t v, int bytes)
{
    for (int i = bytes - 1; i >= 0; --i) add_u8(o, (unsigned)(v >> (8 * i)));
}

static int encode_state(int64_t seq, int n, double q0, uint8_t *out, size_t cap)
{
    rcs_arm_state_t m;
    memset(&m, 0, sizeof m);
    m.seq = seq;
    m.t_us = seq * 1000;
    m.num_joints = n;
    for (int i = 0; i < n; ++i) {
        m.q_rad[i] = q0 + 0.1 * i + 1e-3 * (double)seq;
        m.qd_rad_s[i] = 0.05 * i;
        m.tau_applied_nm[i] = 0.5 * i;
    }
    return rcs_arm_state_t_encode(out, 0, (int)cap, &m);
}

static void lcm_state_seeds(void)
{
    static const struct {
        const char *name;
        int n;
        int64_t seqs[4];
        int msg_n[4];
        double q0;
    } cases[] = {
        {"arm2_run", 2, {0, 1, 2, 3}, {2, 2, 2, 2}, 1.0899},
        {"arm2_repeat_wrong_n", 2, {5, 5, 4, 6}, {2, 2, 2, 6}, 1.0},
        {"arm2_nan", 2, {0, 1, 2, 3}, {2, 2, 2, 2}, NAN},
        {"puma560_run", 6, {10, 11, 13, 14}, {6, 6, 6, 6}, 0.0},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        buf o = {.n = 0};
        add_u8(&o, (unsigned)(cases[c].n - 1));
        for (int k = 0; k < 4; ++k) {
            uint8_t msg[512];
            int len = encode_state(cases[c].seqs[k], cases[c].msg_n[k], cases[c].q0, msg, sizeof msg);
            if (len < 0) exit(3);
            add_u8(&o, (unsigned)len & 0xFF);
            add_u8(&o, (unsigned)len >> 8);
            add(&o, msg, (size_t)len);
        }
        put("fuzz_lcm_state", cases[c].name, o.b, o.n);
    }
    /* a short and a long message */
    uint8_t msg[512];
    int len = encode_state(0, 2, 0.5, msg, sizeof msg);
    buf o = {.n = 0};
    add_u8(&o, 1);
    add_u8(&o, (unsigned)(len - 1));
    add_u8(&o, 0);
    add(&o, msg, (size_t)len - 1);
    add_u8(&o, (unsigned)(len + 1));
    add_u8(&o, 0);
    add(&o, msg, (size_t)len);
    add_u8(&o, 0);
    put("fuzz_lcm_state", "arm2_short_long", o.b, o.n);
}

/* The configuration index of fuzz_can_rx's byte 0. */
static fw_can_cfg can_config(int k)
{
    fw_can_cfg c;
    memset(&c, 0, sizeof c);
    c.variant = k % 2 ? FW_CAN_FDBUS : FW_CAN_CLASSIC;
    c.period_s = 1e-3;
    if (k < 2) {
        c.robot = FW_CAN_ROBOT_ARM2;
        c.n_joints = 2;
    } else if (k < 4) {
        c.robot = FW_CAN_ROBOT_PUMA560;
        c.n_joints = 6;
    } else {
        c.robot = FW_CAN_ROBOT_XJOINT;
        c.n_joints = 2 + (k - 4) / 2;
        c.n_tendons = FW_MAX_TENDONS;
    }
    return c;
}

static void add_frames(buf *o, const fw_can_frame *f, int count)
{
    for (int i = 0; i < count; ++i) {
        add_u8(o, (unsigned)(f[i].fd ? 1 : 0) | ((f[i].id >> 8) & 7u) << 1);
        add_u8(o, f[i].id & 0xFF);
        add_u8(o, f[i].len);
        add(o, f[i].data, f[i].len);
    }
}

static void can_seeds(void)
{
    static const char *robots[] = {"arm2", "puma560", "xjoint"};
    for (int k = 0; k < 14; ++k) {
        const fw_can_cfg cfg = can_config(k);
        buf o = {.n = 0};
        add_u8(&o, (unsigned)k);
        for (int64_t seq = 0; seq < 3; ++seq) {
            fw_state s;
            memset(&s, 0, sizeof s);
            s.seq = seq;
            s.n = cfg.n_joints;
            for (int j = 0; j < s.n; ++j) {
                s.q_rad[j] = 0.3 * j - 0.5 + 0.01 * (double)seq;
                s.qd_rad_s[j] = -0.2 * j;
            }
            fw_can_frame f[FW_CAN_MAX_FRAMES];
            int count = 0;
            if (fw_can_encode_state(&cfg, &s, f, FW_CAN_MAX_FRAMES, &count)) exit(4);
            add_frames(&o, f, count);
            fw_command c;
            memset(&c, 0, sizeof c);
            c.state_seq = seq;
            c.mode = seq == 2 ? FW_MODE_SAFE : FW_MODE_TORQUE;
            if (cfg.robot == FW_CAN_ROBOT_XJOINT) {
                c.num_tendons = cfg.n_tendons;
                c.tension_n[0] = 10.0 + (double)seq;
                c.tension_n[1] = 12.5;
            } else {
                c.n = cfg.n_joints;
                for (int j = 0; j < c.n; ++j) c.tau_nm[j] = 1.5 * j - 2.0;
            }
            if (fw_can_encode_command(&cfg, &c, (unsigned)seq, f, FW_CAN_MAX_FRAMES, &count)) exit(5);
            add_frames(&o, f, count);
        }
        char name[64];
        snprintf(name, sizeof name, "%s_n%d_%s", robots[cfg.robot], cfg.n_joints,
                 cfg.variant == FW_CAN_FDBUS ? "fd" : "classic");
        put("fuzz_can_rx", name, o.b, o.n);
    }
}

static void copy_file(const char *target, const char *src, const char *name)
{
    static uint8_t b[65536];
    FILE *f = fopen(src, "rb");
    if (!f) {
        perror(src);
        exit(1);
    }
    const size_t n = fread(b, 1, sizeof b, f);
    fclose(f);
    put(target, name, b, n);
}

static void robot_seeds(void)
{
    static const char *files[] = {"arm2.robot", "puma560.robot", "puma560_1995.robot", "xjoint2.robot"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; ++i) {
        char src[512];
        snprintf(src, sizeof src, "%s/host/robots/%s", RCS_ROOT, files[i]);
        copy_file("fuzz_param_file", src, files[i]);
        copy_file("fuzz_robot_file", src, files[i]);
    }
    /* an rcs-fw --config file (main.c's options) */
    static const char config[] = "# rcs-fw options\ncontroller = smc_pi_sat\nC = [5, 5]\nphi = 0.5\n"
                                 "clock = lockstep\nduration = 1.5\nfrom_pose = qr\n";
    put("fuzz_param_file", "config.cfg", (const uint8_t *)config, sizeof config - 1);
}

static void log_event(buf *o, int64_t number, int64_t t_us, const char *channel, const uint8_t *data, size_t n)
{
    add_be(o, 0xEDA1DA01u, 4);
    add_be(o, (uint64_t)number, 8);
    add_be(o, (uint64_t)t_us, 8);
    add_be(o, strlen(channel), 4);
    add_be(o, n, 4);
    add(o, channel, strlen(channel));
    add(o, data, n);
}

static void log_seeds(void)
{
    buf o = {.n = 0};
    const uint8_t self_test[] = "self test";
    log_event(&o, 0, 1700000000000000, "LCM_SELF_TEST", self_test, sizeof self_test - 1);
    for (int64_t k = 0; k < 4; ++k) {
        uint8_t msg[512];
        const int len = encode_state(k, 2, 1.0899, msg, sizeof msg);
        if (len < 0) exit(6);
        log_event(&o, 1 + k + (k == 3), 1700000000001000 + 1000 * k, "ARM_STATE", msg, (size_t)len);
    }
    put("fuzz_lcm_log", "arm2_states.log", o.b, o.n);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: make_seeds CORPUS_DIR\n");
        return 2;
    }
    g_out = argv[1];
    mkdir(g_out, 0755);
    lcm_state_seeds();
    can_seeds();
    robot_seeds();
    log_seeds();
    return 0;
}
