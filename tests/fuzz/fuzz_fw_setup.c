/* fuzz_fw_setup: the firmware's option table and configuration builder
 * (fw_setup_option, fw_setup_build; firmware/common/fw_options.c and
 * fw_setup.c) on arbitrary option lists, for the 2-link arm of host/robots/arm2.robot (loaded once).
 * The input is lines of `key value` (the first space splits them), as rcs-fw
 * and the microcontroller image get them from the command line or a config
 * file; then the configuration is built from what was accepted.
 *
 * Invariants (abort() on violation):
 *  - fw_setup_option and fw_setup_build return 0 or -1; on -1 the message is
 *    one non-empty line, and a refused option left the options unchanged;
 *  - a built configuration is initialised (fw_ctrl_init accepted it: data
 *    configured), its trajectory has the robot's joints and finite end points,
 *    an SMC gain is finite and positive on every joint, the CTRL_CONFIG
 *    figures fit their table.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fw_setup.h"
#include "robot_load.h"

#ifndef RCS_ROOT
#define RCS_ROOT "."
#endif

#define CHECK(c) do { if (!(c)) abort(); } while (0)

static fw_setup g_template, g_s;
static fw_options g_before;
static int g_loaded;

static void check_message(int rc, const char *err)
{
    CHECK(rc == 0 || rc == -1);
    if (rc == -1) CHECK(err[0] != '\0' && strchr(err, '\n') == NULL);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[512];
    if (!g_loaded) {
        fw_setup_defaults(&g_template);
        if (fw_robot_load(RCS_ROOT "/host/robots/arm2.robot", &g_template.model, err, sizeof err)) abort();
        g_loaded = 1;
    }
    if (size > 4096) return 0;
    memcpy(&g_s, &g_template, sizeof g_s);
    char line[512];
    size_t i = 0;
    while (i < size) {
        size_t n = 0;
        while (i < size && data[i] != '\n') {
            if (n + 1 < sizeof line) line[n++] = (char)data[i];
            ++i;
        }
        ++i;
        line[n] = '\0';
        if (memchr(line, '\0', n)) continue;   /* (a NUL inside the line ends the key or value early: fine) */
        char *sp = strchr(line, ' ');
        const char *val = "";
        if (sp) { *sp = '\0'; val = sp + 1; }
        if (!line[0]) continue;
        err[0] = '\0';
        g_before = g_s.opt;
        const int rc = fw_setup_option(&g_s, line, val, err, sizeof err);
        check_message(rc, err);
        if (rc) CHECK(memcmp(&g_before, &g_s.opt, sizeof g_before) == 0);
    }
    err[0] = '\0';
    const int rc = fw_setup_build(&g_s, err, sizeof err);
    check_message(rc, err);
    if (rc == 0) {
        const fw_ctrl_config *c = &g_s.cfg;
        CHECK(g_s.data.configured == 1);
        CHECK(c->model && c->traj.n == g_s.model.n);
        for (int j = 0; j < c->traj.n; ++j) CHECK(isfinite(c->traj.q0_rad[j]) && isfinite(c->traj.qf_rad[j]));
        if (c->kind == FW_CTRL_SMC)
            for (int j = 0; j < g_s.model.n; ++j) CHECK(isfinite(c->smc.K[j]) && c->smc.K[j] > 0.0);
        CHECK(g_s.pcount >= 0 && g_s.pcount <= FW_SETUP_MAX_PARAMS);
    }
    return 0;
}
