/* Serial-link arm from a Denavit-Hartenberg table (standard or modified),
 * revolute and prismatic joints, with the Robotics Toolbox's drive model
 * (motor inertia Jm, gear ratio G, viscous B and Coulomb Tc+/Tc- friction,
 * all motor side). Allocation-free recursive Newton-Euler: static arrays,
 * loops bounded by FW_MAX_JOINTS, no recursion. */
#ifndef FW_SERIAL_H
#define FW_SERIAL_H

#include "fw_types.h"

typedef struct {
    int n;
    int modified;                       /* 0: standard DH, 1: modified (Craig) */
    int prismatic[FW_MAX_JOINTS];
    double a_m[FW_MAX_JOINTS], d_m[FW_MAX_JOINTS], alpha_rad[FW_MAX_JOINTS], offset[FW_MAX_JOINTS];
    double mass_kg[FW_MAX_JOINTS];
    double com_m[FW_MAX_JOINTS][3];     /* centre of mass in link frame */
    double I_kgm2[FW_MAX_JOINTS][9];    /* inertia about the COM, link frame, row-major */
    double Jm_kgm2[FW_MAX_JOINTS], G[FW_MAX_JOINTS], B_nms[FW_MAX_JOINTS];
    double Tc_pos_nm[FW_MAX_JOINTS], Tc_neg_nm[FW_MAX_JOINTS];
    double gravity_m_s2[3];
    double payload_mass_max_kg;         /* payload box of the gain bound: a point mass */
    double payload_com_m[3];            /* at this point of the last link frame */
    double ca[FW_MAX_JOINTS], sa[FW_MAX_JOINTS];   /* cos, sin alpha: filled by fw_serial_prepare */
} fw_serial_model;

enum {
    FW_RNE_MOTOR_INERTIA = 1,           /* add G^2 Jm qdd (the toolbox's rne does) */
    FW_RNE_VISCOUS = 2,                 /* add G^2 B qd */
    FW_RNE_COULOMB = 4,                 /* add |G| Tc+ (qd > 0) or |G| Tc- (qd < 0) */
    FW_RNE_FRICTION = FW_RNE_VISCOUS | FW_RNE_COULOMB
};

/* Fills the derived constants (call once after loading). */
void fw_serial_prepare(fw_serial_model *m);

/* Inverse dynamics tau = M(q) qdd + C(q, qd) qd + g(q) (+ drive terms by
 * flags). gravity: NULL for the model's. A zero qd and qdd with gravity gives
 * the gravity load; zero gravity, qd = 0, qdd = e_j gives column j of M. */
void fw_serial_rne(const fw_serial_model *m, const double *q, const double *qd, const double *qdd,
                   const double *gravity, int flags, double *tau);

/* Joint-space inertia M(q) (n x n, row-major) from n RNE recursions on one
 * set of link transforms (FW_RNE_MOTOR_INERTIA adds G^2 Jm to the diagonal). */
void fw_serial_inertia(const fw_serial_model *m, const double *q, int flags, double *M);

/* The model with a point mass (kg) rigidly added at payload_com_m of the last link. */
void fw_serial_add_payload(const fw_serial_model *m, double mass_kg, fw_serial_model *out);

/* Tool-flange position in the base frame (forward kinematics, translation). */
void fw_serial_fkine_pos(const fw_serial_model *m, const double *q, double p[3]);

#endif
