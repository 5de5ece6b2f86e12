/* fuzz_lcm_state: the firmware's decoding of received ARM_STATE messages,
 * fw_lcm_decode_state() (firmware/app/lcm_decode.c, what lcm_port.c runs on
 * every LCM receive buffer), and the core tick the accepted states go to.
 *
 * Input: byte 0 picks the robot's joint count n = 1 + b % 7; then messages,
 * each a 2-byte little-endian length and that many bytes (the last one takes
 * what is left). Each message is copied into a heap buffer of exactly its
 * length, as LCM hands it over, so ASan sees any read past it.
 *
 * Invariants (abort() on violation):
 *  - the result is OK, MALFORMED or REJECTED;
 *  - a refused message writes neither the output state nor the filter;
 *  - an accepted one has the exact encoded size of rcs_arm_state_t, n joints,
 *    a seq above every earlier accepted one, a finite time, and the decoded
 *    q/qd bit for bit;
 *  - for n = 2 the accepted states drive the SMC tick of the arm2 model
 *    (host/robots/arm2.robot): every command has mode torque or safe, n
 *    torques, all finite and within tau_max (non-finite states fault to safe).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fw_arm2.h"
#include "fw_controller.h"
#include "lcm_decode.h"
#include "rcs_arm_state_t.h"
#include "robot_load.h"

#define CHECK(c) \
    do { \
        if (!(c)) { \
            fprintf(stderr, "invariant failed: %s (%s:%d)\n", #c, __FILE__, __LINE__); \
            abort(); \
        } \
    } while (0)

static fw_model g_model;
static fw_ctrl_config g_cfg;
static int g_have_model;

/* The arm2 SMC set-up of tests/unit/test_fw_core.cpp (Tick). */
static void init_controller(void)
{
    char err[512];
    if (fw_robot_load(RCS_ROOT "/host/robots/arm2.robot", &g_model, err, sizeof err) != 0) {
        fprintf(stderr, "fuzz_lcm_state: %s\n", err);
        abort();
    }
    fw_ctrl_config *c = &g_cfg;
    c->model = &g_model;
    c->kind = FW_CTRL_SMC;
    c->period_s = 1e-3;
    c->stale_limit_ticks = 20;
    c->traj.n = 2;
    c->traj.tf_s = 3.0;
    CHECK(fw_arm2_ikine(&g_model.u.arm2, 0.0, 0.3, 1, c->traj.q0_rad) == 0);
    CHECK(fw_arm2_ikine(&g_model.u.arm2, 0.3554, 0.0, 1, c->traj.qf_rad) == 0);
    c->smc.n = 2;
    c->smc.kind = FW_SMC_PI_SAT;
    c->smc.Ts_s = 1e-3;
    for (int i = 0; i < 2; ++i) {
        c->smc.C[i] = 5;
        c->smc.Phi[i] = 0.5;
        c->smc.KI[i] = 75;
        c->smc.K[i] = 500;
    }
    g_have_model = 1;
}

static void check_command(const fw_command *cmd)
{
    CHECK(cmd->mode == FW_MODE_TORQUE || cmd->mode == FW_MODE_SAFE);
    CHECK(cmd->n == 2);
    for (int i = 0; i < 2; ++i) {
        CHECK(isfinite(cmd->tau_nm[i]));
        CHECK(fabs(cmd->tau_nm[i]) <= g_model.tau_max_nm[i]);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    if (!g_have_model) init_controller();
    fw_lcm_state_filter flt = {.n = 1 + data[0] % 7, .have_any = 0, .newest_seq = 0};
    const int run_ctrl = flt.n == 2;
    static fw_ctrl_data d;
    if (run_ctrl) CHECK(fw_ctrl_init(&g_cfg, &d) == 0);
    static const rcs_arm_state_t zero;
    const uint32_t encoded = (uint32_t)rcs_arm_state_t_encoded_size(&zero);   /* fixed size */
    size_t at = 1;
    while (at < size) {
        size_t len = size - at;
        if (len >= 2) {
            const size_t want = (size_t)data[at] | (size_t)data[at + 1] << 8;
            at += 2;
            len = want < size - at ? want : size - at;
        } else {
            at += len;
            len = 0;
        }
        uint8_t *msg = malloc(len ? len : 1);
        CHECK(msg != NULL);
        memcpy(msg, data + at, len);
        at += len;

        fw_state out, before_out;
        memset(&out, 0xA5, sizeof out);
        before_out = out;
        const fw_lcm_state_filter before = flt;
        const int r = fw_lcm_decode_state(&flt, msg, (uint32_t)len, &out);
        CHECK(r == FW_LCM_STATE_OK || r == FW_LCM_STATE_MALFORMED || r == FW_LCM_STATE_REJECTED);
        if (r != FW_LCM_STATE_OK) {
            CHECK(memcmp(&out, &before_out, sizeof out) == 0);
            CHECK(flt.n == before.n && flt.have_any == before.have_any && flt.newest_seq == before.newest_seq);
        } else {
            CHECK(len == encoded);
            CHECK(out.n == flt.n);
            CHECK(!before.have_any || out.seq > before.newest_seq);
            CHECK(flt.have_any && flt.newest_seq == out.seq);
            CHECK(isfinite(out.t_s));
            rcs_arm_state_t m;
            CHECK(rcs_arm_state_t_decode(msg, 0, (int)len, &m) == (int)len);
            CHECK(memcmp(out.q_rad, m.q_rad, sizeof out.q_rad) == 0);
            CHECK(memcmp(out.qd_rad_s, m.qd_rad_s, sizeof out.qd_rad_s) == 0);
        }
        free(msg);
        if (run_ctrl) {
            fw_command cmd;
            if (fw_ctrl_tick(&g_cfg, &d, r == FW_LCM_STATE_OK ? &out : NULL, &cmd)) check_command(&cmd);
        }
    }
    return 0;
}
