// Identification models: the inverse dynamics written linear in a parameter
// vector theta (standard inertial parameters, then friction),
//   tau = Y(q, qd, qdd) theta + tau_known(q, qd, qdd),
// for the robots of host/robots/:
//
// arm2 (model = planar2r; the payload is folded into link 2). Per link, about
// the joint axis: ZZ_i = J_i + m_i lg_i^2, MX_i = m_i lg_i, M_i = m_i (the
// COM lies on the link axis, so MY_i = 0 by the model's structure). With
// link 2 + payload: ZZ2 = J2 + m2 lg2^2 + J_t + m_t l2^2, MX2 = m2 lg2 + m_t l2,
// M2 = m2 + m_t. From T and V (Lagrange; independent of host/src/arm2.cpp):
//   H11 = ZZ1 + M2 l1^2 + ZZ2 + 2 MX2 l1 c2,  H12 = ZZ2 + MX2 l1 c2,  H22 = ZZ2
//   C qd = MX2 l1 s2 [-(2 qd1 qd2 + qd2^2), qd1^2]
//   g = g [(MX1 + M2 l1) c1 + MX2 c12, MX2 c12]
//
// serial (model = serial_dh, e.g. the Puma 560): per link j, in link frame
// {j} (the frame the robot file gives r and I in), Khalil's order
//   [XX XY XZ YY YZ ZZ  MX MY MZ  M]
// with the inertia about the frame origin, I_O = I_c + m (|r|^2 1 - r r^T), and
// the first moments m r; then Ia_j = G_j^2 Jm_j (the toolbox's link-referred
// motor inertia, on qdd_j only). The regressor comes from the RNE structure:
// the forward recursion gives each link's w, wd and origin acceleration a
// (gravity as an upward base acceleration), and the link's wrench about its
// origin is linear in its 10 parameters (Newton-Euler):
//   f = M a + wd x MC + w x (w x MC),   n_O = I_O wd + w x (I_O w) + MC x a;
// tau_k is the projection on joint k's axis of the wrenches of links j >= k
// moved to a point of that axis. Checked against rcs::rne in the tests.
//
// tendon (model = xjoint): tau = Z f (the tendon torques the plant reports)
//   = M(a) add + c(a, ad) + k g_1(a) + f_v D_1(a) ad,
// theta = [k, f_v], with g_1 the spring term of k = 1 N/m and D_1 the friction
// coefficients of f_v = 1 N m s/rad (eq. 1 of the tendon paper); M add + c
// (+ gravity) is tau_known, from the robot file.
//
// Friction per joint j, the torque the drive spends (sign of the robot files):
//   symmetric (arm2):  fv_j qd + fc_j tanh(qd / v_s)
//   asymmetric (serial, the toolbox's Tc+ / Tc-):  fv_j qd + fcp_j max(t, 0) + fcn_j max(-t, 0),
//                      t = tanh(qd / v_s), fcn_j <= 0 (the toolbox's Tc-, link side)
//   optional Stribeck: + fs_j exp(-(qd / v_str)^2) tanh(qd / v_s)
// v_s is the stated smoothing velocity (arm2: the file's coulomb_vel_scale_rad_s;
// serial: 0.01 rad/s, the simulator's --coulomb-smoothing default).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "rcs/arm2.hpp"
#include "rcs/robot_file.hpp"
#include "rcs/serial_link.hpp"
#include "rcs/tendon.hpp"
#include "rcs_ident/signals.hpp"

namespace rcs_ident {

enum class ModelKind { Arm2, Serial, Tendon };

struct ModelOptions {
  double coulomb_vel_scale = 0;  // rad/s; 0: the robot file's (arm2) or 0.01 (serial)
  double stribeck_vel = 0;       // rad/s; > 0 adds a Stribeck column per joint
};

class IdentModel {
 public:
  // Reads the robot file (model = planar2r, serial_dh or xjoint).
  static IdentModel load(const std::string& path, const ModelOptions& opt = {});

  ModelKind kind() const { return kind_; }
  const std::string& robot() const { return robot_; }
  const std::string& path() const { return path_; }
  int n() const { return n_; }                     // joints
  int num_params() const { return static_cast<int>(names_.size()); }
  const std::vector<std::string>& names() const { return names_; }
  int first_friction() const { return first_friction_; }  // index of the first friction parameter
  // theta of the robot file (the truth of a simulated run).
  const Eigen::VectorXd& theta_file() const { return theta_file_; }
  double coulomb_vel_scale() const { return vs_; }
  double stribeck_vel() const { return vstr_; }

  // Y (n x num_params) at one state. `switching` (4 per joint, as
  // Samples::coulomb) replaces the friction's tanh terms computed from qd.
  void regressor(const double* q, const double* qd, const double* qdd, Eigen::Ref<Eigen::MatrixXd> Y,
                 const double* switching = nullptr) const;
  Eigen::MatrixXd regressor(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd) const;
  // The part of tau not in Y theta (tendon: M add + c + gravity; else zero).
  Eigen::VectorXd known(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd) const;
  // Tendon robot: the joint torque Z(q) u of the tensions u (N).
  Eigen::VectorXd input_torque(const Eigen::VectorXd& q, const Eigen::VectorXd& u) const;
  // How to read and filter a run of this robot: torque source (tension for
  // the tendon robot, with TENDON_COMMAND; else the state's tau_applied_nm),
  // the friction's velocity scales, Z(q).
  void configure(struct ReadOptions* ro, struct FilterOptions* fo) const;
  // Inverse dynamics with a given theta.
  Eigen::VectorXd torque(const Eigen::VectorXd& theta, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                         const Eigen::VectorXd& qdd) const;

  // Joint limits of the robot file (tendon: +-pi/2, as the simulator).
  Eigen::VectorXd q_min, q_max, qd_max;

  // The loaded host models (the one of kind()).
  rcs::Arm2Model arm2;
  rcs::SerialLink serial;
  rcs::XJointRobot xjoint;

 private:
  ModelKind kind_ = ModelKind::Arm2;
  std::string robot_, path_;
  int n_ = 0, first_friction_ = 0;
  std::vector<std::string> names_;
  Eigen::VectorXd theta_file_;
  double vs_ = 0.01, vstr_ = 0;
};

// The rigid-body and motor-inertia columns of a serial arm: Y is n x 11n
// ([10 per link] then Ia_1..Ia_n), fully overwritten.
void serial_rigid_regressor(const rcs::SerialLink& s, const double* q, const double* qd, const double* qdd,
                            Eigen::Ref<Eigen::MatrixXd> Y);

// Standard parameters of one serial link from m, r, I_c (link frame).
Eigen::Matrix<double, 10, 1> serial_standard_params(const rcs::Link& l);

}  // namespace rcs_ident
