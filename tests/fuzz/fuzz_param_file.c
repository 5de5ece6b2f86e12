/* fuzz_param_file: the firmware's parameter-file reader (fw_pf_parse,
 * fw_pf_load, the typed getters; firmware/common/param_file.c) and its robot-file
 * loader (fw_robot_from_pf, fw_robot_load, fw_robot_pose; robot_load.c) on
 * arbitrary file content, then the core model built from an accepted file.
 *
 * The input is parsed from an exact-size heap copy (ASan sees any read past
 * it) and also written to a temporary file for the path-based loader, which
 * is what rcs-fw runs on --robot and --config.
 *
 * Invariants (abort() on violation):
 *  - parse and load return 0 or -1; on -1 the message is a non-empty string
 *    starting with the path;
 *  - a parsed file has at most FW_PF_MAX_ENTRIES distinct, non-empty,
 *    NUL-terminated keys; words are NUL-terminated; numbers are finite, one
 *    for a scalar, at most FW_PF_MAX_VALUES for a list;
 *  - loading from the buffer and from the file agree: the same result, the
 *    same message and the same model;
 *  - an accepted robot has a known kind, 1 <= n <= FW_MAX_JOINTS, a name,
 *    q_min < q_max and finite positive tau_max / qd_max (arms); the model's
 *    H, h and inverse dynamics evaluate without undefined behaviour at the
 *    middle of the joint range and at the file's poses.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fw_model.h"
#include "param_file.h"
#include "robot_load.h"

#define CHECK(c) \
    do { \
        if (!(c)) { \
            fprintf(stderr, "invariant failed: %s (%s:%d)\n", #c, __FILE__, __LINE__); \
            abort(); \
        } \
    } while (0)

static char g_path[64];
static fw_pf g_pf;   /* large: static, as in the firmware */

static void write_file(const uint8_t *data, size_t size)
{
    if (!g_path[0]) {
        snprintf(g_path, sizeof g_path, "/tmp/fuzz_param_file.XXXXXX");
        int fd = mkstemp(g_path);
        CHECK(fd >= 0);
        close(fd);
    }
    FILE *f = fopen(g_path, "wb");
    CHECK(f != NULL);
    CHECK(fwrite(data, 1, size, f) == size);
    CHECK(fclose(f) == 0);
}

static int cstr_in(const char *s, size_t cap)
{
    return memchr(s, '\0', cap) != NULL;
}

static void check_error(int r, const char *err)
{
    CHECK(r == 0 || r == -1);
    if (r) CHECK(err[0] != '\0' && strncmp(err, g_path, strlen(g_path)) == 0);
}

static void check_parsed(const fw_pf *pf)
{
    CHECK(pf->count >= 0 && pf->count <= FW_PF_MAX_ENTRIES);
    for (int i = 0; i < pf->count; ++i) {
        const fw_pf_entry *e = &pf->e[i];
        CHECK(cstr_in(e->key, sizeof e->key) && e->key[0] != '\0');
        for (int k = 0; k < i; ++k) CHECK(strcmp(pf->e[k].key, e->key) != 0);
        if (e->is_string) {
            CHECK(cstr_in(e->str, sizeof e->str) && e->str[0] != '\0' && e->count == 0);
        } else {
            CHECK(e->count >= (e->is_vector ? 0 : 1) && e->count <= (e->is_vector ? FW_PF_MAX_VALUES : 1));
            for (int k = 0; k < e->count; ++k) CHECK(isfinite(e->v[k]));
        }
    }
}

static void exercise(const fw_model *m, const double *q)
{
    double qd[FW_MAX_JOINTS], qdd[FW_MAX_JOINTS], H[FW_MAX_DOF2], h[FW_MAX_JOINTS], tau[FW_MAX_JOINTS];
    for (int i = 0; i < FW_MAX_JOINTS; ++i) {
        qd[i] = 0.5;
        qdd[i] = -1.0;
    }
    if (m->kind == FW_ROBOT_XJOINT) {
        double M[FW_MAX_DOF2], hx[FW_MAX_JOINTS], Z[2 * FW_MAX_JOINTS], l[2];
        fw_xjoint_dynamics(&m->u.xjoint, q, qd, M, hx, Z);
        fw_xjoint_lengths(&m->u.xjoint, q, l);
        return;
    }
    fw_model_inertia(m, q, H);
    fw_model_bias(m, q, qd, h);
    fw_model_inverse_dynamics(m, q, qd, qdd, tau);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FW_PF_MAX_TEXT + 1) return 0;
    write_file(data, size);
    char *text = malloc(size ? size : 1);
    CHECK(text != NULL);
    memcpy(text, data, size);

    char err[512] = "", err2[512] = "";
    int r = fw_pf_parse(&g_pf, g_path, text, size, err, sizeof err);
    free(text);
    check_error(r, err);
    static fw_model m, m2;
    int rm = -1;
    if (r == 0) {
        check_parsed(&g_pf);
        rm = fw_robot_from_pf(&g_pf, &m, err, sizeof err);
        check_error(rm, err);
    }
    const int rl = fw_robot_load(g_path, &m2, err2, sizeof err2);
    check_error(rl, err2);
    if (size <= FW_PF_MAX_TEXT) {
        CHECK(rl == rm);
        CHECK(strcmp(err, err2) == 0);
        if (rm == 0) CHECK(memcmp(&m, &m2, sizeof m) == 0);
    } else {
        CHECK(rl == -1);   /* file too large */
    }
    if (rm != 0) return 0;

    CHECK(m.kind == FW_ROBOT_ARM2 || m.kind == FW_ROBOT_SERIAL || m.kind == FW_ROBOT_XJOINT);
    CHECK(m.n >= 1 && m.n <= FW_MAX_JOINTS);
    CHECK(cstr_in(m.name, sizeof m.name) && m.name[0] != '\0');
    double q[FW_MAX_JOINTS] = {0};
    if (m.kind != FW_ROBOT_XJOINT) {
        for (int i = 0; i < m.n; ++i) {
            CHECK(m.q_min_rad[i] < m.q_max_rad[i]);
            CHECK(isfinite(m.tau_max_nm[i]) && m.tau_max_nm[i] > 0.0);
            CHECK(isfinite(m.qd_max_rad_s[i]) && m.qd_max_rad_s[i] > 0.0);
            q[i] = 0.5 * m.q_min_rad[i] + 0.5 * m.q_max_rad[i];
        }
    }
    exercise(&m, q);
    static const char *const poses[] = {"qz", "qr", "qs", "qn"};
    for (int i = 0; i < 4; ++i) {
        double p[FW_MAX_JOINTS] = {0};
        const int rp = fw_robot_pose(poses[i], m.n, p);
        CHECK(rp == 0 || rp == -1);
        if (rp == 0) exercise(&m, p);
    }
    return 0;
}
