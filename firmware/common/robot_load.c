#include "robot_load.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static fw_pf g_robot_pf;

static int positive(const char *path, const char *key, int n, const double *v, int allow_zero, char *err, size_t errlen)
{
    for (int i = 0; i < n; ++i)
        if (allow_zero ? !(v[i] >= 0.0) : !(v[i] > 0.0)) {
            snprintf(err, errlen, "%s: %s[%d] = %g must be %s", path, key, i, v[i], allow_zero ? ">= 0" : "> 0");
            return -1;
        }
    return 0;
}

static int load_arm2(fw_pf *pf, fw_model *m, char *err, size_t errlen)
{
    fw_arm2_model *a = &m->u.arm2;
    double dummy = 0.0, fr[2];
    if (fw_pf_number(pf, "gravity_m_s2", &a->g_m_s2, err, errlen) ||
        fw_pf_vector(pf, "link_length_m", 2, a->l_m, err, errlen) ||
        fw_pf_vector(pf, "com_distance_m", 2, a->lg_m, err, errlen) ||
        fw_pf_vector(pf, "mass_kg", 2, a->m_kg, err, errlen) ||
        fw_pf_vector(pf, "inertia_com_kgm2", 2, a->J_kgm2, err, errlen) ||
        fw_pf_number(pf, "payload_mass_kg", &a->payload_m_kg, err, errlen) ||
        fw_pf_number(pf, "payload_inertia_kgm2", &a->payload_J_kgm2, err, errlen) ||
        fw_pf_number(pf, "payload_mass_max_kg", &a->payload_m_max_kg, err, errlen) ||
        fw_pf_number(pf, "payload_inertia_max_kgm2", &a->payload_J_max_kgm2, err, errlen) ||
        /* friction is the plant's: the nominal SMC model has none (read to validate) */
        fw_pf_vector(pf, "viscous_nm_s_rad", 2, fr, err, errlen) ||
        fw_pf_vector(pf, "coulomb_nm", 2, fr, err, errlen) ||
        fw_pf_number(pf, "coulomb_vel_scale_rad_s", &dummy, err, errlen))
        return -1;
    if (positive(pf->path, "link_length_m", 2, a->l_m, 0, err, errlen) ||
        positive(pf->path, "com_distance_m", 2, a->lg_m, 1, err, errlen) ||
        positive(pf->path, "mass_kg", 2, a->m_kg, 0, err, errlen) ||
        positive(pf->path, "inertia_com_kgm2", 2, a->J_kgm2, 1, err, errlen) ||
        positive(pf->path, "payload_mass_kg", 1, &a->payload_m_kg, 1, err, errlen) ||
        positive(pf->path, "payload_inertia_kgm2", 1, &a->payload_J_kgm2, 1, err, errlen) ||
        positive(pf->path, "payload_mass_max_kg", 1, &a->payload_m_max_kg, 1, err, errlen) ||
        positive(pf->path, "payload_inertia_max_kgm2", 1, &a->payload_J_max_kgm2, 1, err, errlen))
        return -1;
    return 0;
}

static int load_serial(fw_pf *pf, fw_model *m, int n, char *err, size_t errlen)
{
    fw_serial_model *s = &m->u.serial;
    char conv[FW_PF_STR_LEN];
    double pris[FW_MAX_JOINTS], com[3 * FW_MAX_JOINTS], inertia[6 * FW_MAX_JOINTS];
    double dummy[4 * FW_MAX_JOINTS];
    s->n = n;
    if (fw_pf_string(pf, "convention", conv, sizeof conv, err, errlen) ||
        fw_pf_vector(pf, "gravity_vector_m_s2", 3, s->gravity_m_s2, err, errlen) ||
        fw_pf_vector(pf, "joint_prismatic", n, pris, err, errlen) ||
        fw_pf_vector(pf, "dh_a_m", n, s->a_m, err, errlen) ||
        fw_pf_vector(pf, "dh_d_m", n, s->d_m, err, errlen) ||
        fw_pf_vector(pf, "dh_alpha_rad", n, s->alpha_rad, err, errlen) ||
        fw_pf_vector(pf, "dh_offset", n, s->offset, err, errlen) ||
        fw_pf_vector(pf, "mass_kg", n, s->mass_kg, err, errlen) ||
        fw_pf_vector(pf, "com_m", 3 * n, com, err, errlen) ||
        fw_pf_vector(pf, "inertia_kgm2", 6 * n, inertia, err, errlen) ||
        fw_pf_vector(pf, "motor_inertia_kgm2", n, s->Jm_kgm2, err, errlen) ||
        fw_pf_vector(pf, "gear_ratio", n, s->G, err, errlen) ||
        fw_pf_vector(pf, "viscous_motor_nm_s_rad", n, s->B_nms, err, errlen) ||
        fw_pf_vector(pf, "coulomb_pos_motor_nm", n, s->Tc_pos_nm, err, errlen) ||
        fw_pf_vector(pf, "coulomb_neg_motor_nm", n, s->Tc_neg_nm, err, errlen) ||
        fw_pf_number(pf, "payload_mass_max_kg", &s->payload_mass_max_kg, err, errlen) ||
        fw_pf_vector(pf, "payload_com_m", 3, s->payload_com_m, err, errlen))
        return -1;
    /* named poses are the host's: read to accept them */
    const char *poses[] = {"pose_qz", "pose_qr", "pose_qs", "pose_qn"};
    for (int i = 0; i < 4; ++i) {
        const fw_pf_entry *e = fw_pf_find(pf, poses[i]);
        if (e && fw_pf_vector(pf, poses[i], n, dummy, err, errlen)) return -1;
    }
    if (!strcmp(conv, "standard")) s->modified = 0;
    else if (!strcmp(conv, "modified")) s->modified = 1;
    else {
        snprintf(err, errlen, "%s: convention must be standard or modified, not '%s'", pf->path, conv);
        return -1;
    }
    for (int i = 0; i < n; ++i) {
        if (pris[i] != 0.0 && pris[i] != 1.0) {
            snprintf(err, errlen, "%s: joint_prismatic[%d] must be 0 or 1", pf->path, i);
            return -1;
        }
        s->prismatic[i] = pris[i] == 1.0;
        for (int k = 0; k < 3; ++k) s->com_m[i][k] = com[3 * i + k];
        /* Ixx Iyy Izz Ixy Iyz Ixz -> symmetric 3x3 */
        const double *v = &inertia[6 * i];
        double *I = s->I_kgm2[i];
        I[0] = v[0]; I[4] = v[1]; I[8] = v[2];
        I[1] = I[3] = v[3];
        I[5] = I[7] = v[4];
        I[2] = I[6] = v[5];
    }
    if (positive(pf->path, "mass_kg", n, s->mass_kg, 1, err, errlen) ||
        positive(pf->path, "motor_inertia_kgm2", n, s->Jm_kgm2, 1, err, errlen) ||
        positive(pf->path, "viscous_motor_nm_s_rad", n, s->B_nms, 1, err, errlen) ||
        positive(pf->path, "payload_mass_max_kg", 1, &s->payload_mass_max_kg, 1, err, errlen))
        return -1;
    fw_serial_prepare(s);
    /* The firmware's nominal model: rigid body, motor inertia and viscous
     * friction; Coulomb friction and the payload are left to the robust law. */
    m->rne_flags = FW_RNE_MOTOR_INERTIA | FW_RNE_VISCOUS;
    return 0;
}

/* The X-joint tendon robot (host/robots/xjoint2.robot, rcs/tendon.hpp). Its
 * file has no torque or joint limits: the tendon law limits tensions. */
static int load_xjoint(fw_pf *pf, fw_model *m, int n, char *err, size_t errlen)
{
    static const struct {
        const char *field, *key;
    } names[] = {{"n", "num_joints"},
                 {"b_m", "bar_length_m"},
                 {"L_m", "diagonal_length_m"},
                 {"r_m", "pulley_radius_m"},
                 {"m_top_kg", "top_bar_mass_kg"},
                 {"m_diag_kg", "diagonal_bar_mass_kg"},
                 {"k_n_m", "spring_stiffness_n_m"},
                 {"l0_m", "spring_rest_length_m"},
                 {"fv_nms_rad", "pivot_viscous_nm_s_rad"},
                 {"gravity_m_s2", "gravity_m_s2"}};
    fw_xjoint_model *x = &m->u.xjoint;
    x->n = n;
    if (fw_pf_number(pf, "bar_length_m", &x->b_m, err, errlen) ||
        fw_pf_number(pf, "diagonal_length_m", &x->L_m, err, errlen) ||
        fw_pf_number(pf, "pulley_radius_m", &x->r_m, err, errlen) ||
        fw_pf_number(pf, "top_bar_mass_kg", &x->m_top_kg, err, errlen) ||
        fw_pf_number(pf, "diagonal_bar_mass_kg", &x->m_diag_kg, err, errlen) ||
        fw_pf_number(pf, "spring_stiffness_n_m", &x->k_n_m, err, errlen) ||
        fw_pf_number(pf, "pivot_viscous_nm_s_rad", &x->fv_nms_rad, err, errlen) ||
        fw_pf_number(pf, "gravity_m_s2", &x->gravity_m_s2, err, errlen))
        return -1;
    /* a length, or the word `straight`: the lateral side at alpha = 0, h */
    const fw_pf_entry *l0 = fw_pf_find(pf, "spring_rest_length_m");
    if (l0 && l0->is_string) {
        if (strcmp(l0->str, "straight") != 0) {
            snprintf(err, errlen, "%s:%d: spring_rest_length_m must be a length in m or the word straight, not '%s'",
                     pf->path, l0->line, l0->str);
            return -1;
        }
        const double h2 = x->L_m * x->L_m - x->b_m * x->b_m;
        x->l0_m = h2 > 0.0 ? sqrt(h2) : 0.0;
    } else if (fw_pf_number(pf, "spring_rest_length_m", &x->l0_m, err, errlen)) {
        return -1;
    }
    /* the paper's open-loop step: optional, the host's defaults */
    const double before[2] = {10.0, 10.0}, after[2] = {20.0, 10.0}, steady[2] = {14.0, 12.4};
    memcpy(x->step_before_n, before, sizeof before);
    memcpy(x->step_after_n, after, sizeof after);
    memcpy(x->step_steady_deg, steady, sizeof steady);
    const char *steps[] = {"step_tension_before_n", "step_tension_after_n", "step_steady_state_deg"};
    double *dst[] = {x->step_before_n, x->step_after_n, x->step_steady_deg};
    for (int i = 0; i < 3; ++i) {
        if (!fw_pf_find(pf, steps[i])) continue;
        if (fw_pf_vector(pf, steps[i], 2, dst[i], err, errlen)) return -1;
        if (i < 2 && positive(pf->path, steps[i], 2, dst[i], 1, err, errlen)) return -1;
    }
    const char *field = NULL;
    if (fw_xjoint_check(x, &field)) {
        const char *key = field;
        for (size_t i = 0; i < sizeof names / sizeof names[0]; ++i)
            if (!strcmp(names[i].field, field)) key = names[i].key;
        const fw_pf_entry *e = fw_pf_find(pf, key);
        snprintf(err, errlen, "%s:%d: %s is not physical (need 0 < b < L, 0 <= r < sqrt(L^2 - b^2)/2, masses and "
                 "k > 0, l0, f_v, gravity >= 0)", pf->path, e ? e->line : 0, key);
        return -1;
    }
    fw_xjoint_prepare(x);
    return 0;
}

int fw_robot_from_pf(fw_pf *pf, fw_model *m, char *err, size_t errlen)
{
    char model[FW_PF_STR_LEN];
    double n = 0.0;
    memset(m, 0, sizeof(*m));
    if (fw_pf_string(pf, "robot", m->name, sizeof m->name, err, errlen) ||
        fw_pf_string(pf, "model", model, sizeof model, err, errlen) ||
        fw_pf_number(pf, "num_joints", &n, err, errlen))
        return -1;
    (void)fw_pf_find(pf, "sim_integrator");  /* the simulator's integrator: not the controller's */
    (void)fw_pf_find(pf, "sim_substeps");
    if (strcmp(model, "planar2r") == 0) {
        if (n != 2.0) {
            snprintf(err, errlen, "%s: model planar2r has 2 joints, num_joints = %g", pf->path, n);
            return -1;
        }
        m->kind = FW_ROBOT_ARM2;
        m->n = 2;
        if (load_arm2(pf, m, err, errlen)) return -1;
    } else if (strcmp(model, "serial_dh") == 0) {
        if (n != floor(n) || n < 1 || n > FW_MAX_JOINTS) {
            snprintf(err, errlen, "%s: num_joints = %g must be an integer in [1, %d]", pf->path, n, FW_MAX_JOINTS);
            return -1;
        }
        m->kind = FW_ROBOT_SERIAL;
        m->n = (int)n;
        if (load_serial(pf, m, m->n, err, errlen)) return -1;
    } else if (strcmp(model, "xjoint") == 0) {
        if (n != floor(n) || n < 2 || n > FW_XJOINT_MAX_JOINTS) {
            snprintf(err, errlen, "%s: num_joints = %g must be an integer in [2, %d]", pf->path, n, FW_XJOINT_MAX_JOINTS);
            return -1;
        }
        m->kind = FW_ROBOT_XJOINT;
        m->n = (int)n;
        if (load_xjoint(pf, m, m->n, err, errlen)) return -1;
        return fw_pf_check_all_used(pf, err, errlen);
    } else {
        snprintf(err, errlen, "%s: model '%s' is not supported by the firmware", pf->path, model);
        return -1;
    }
    if (fw_pf_vector(pf, "tau_max_nm", m->n, m->tau_max_nm, err, errlen) ||
        fw_pf_vector(pf, "qd_max_rad_s", m->n, m->qd_max_rad_s, err, errlen) ||
        fw_pf_vector(pf, "q_min_rad", m->n, m->q_min_rad, err, errlen) ||
        fw_pf_vector(pf, "q_max_rad", m->n, m->q_max_rad, err, errlen))
        return -1;
    for (int i = 0; i < m->n; ++i)
        if (!(m->q_min_rad[i] < m->q_max_rad[i])) {
            snprintf(err, errlen, "%s: q_min_rad[%d] must be below q_max_rad[%d]", pf->path, i, i);
            return -1;
        }
    if (positive(pf->path, "tau_max_nm", m->n, m->tau_max_nm, 0, err, errlen) ||
        positive(pf->path, "qd_max_rad_s", m->n, m->qd_max_rad_s, 0, err, errlen))
        return -1;
    return fw_pf_check_all_used(pf, err, errlen);
}

int fw_robot_parse(const char *name, const char *text, size_t len, fw_model *m, char *err, size_t errlen)
{
    if (fw_pf_parse(&g_robot_pf, name, text, len, err, errlen)) return -1;
    return fw_robot_from_pf(&g_robot_pf, m, err, errlen);
}

fw_pf *fw_robot_file(void)
{
    return &g_robot_pf;
}

int fw_robot_pose(const char *name, int n, double *q)
{
    char key[FW_PF_KEY_LEN], err[128];
    snprintf(key, sizeof key, "pose_%s", name);
    return fw_pf_vector(&g_robot_pf, key, n, q, err, sizeof err);
}
