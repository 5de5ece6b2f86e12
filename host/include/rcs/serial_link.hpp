// Serial-link manipulator model in the Model/Data style (the toolbox's
// SerialLink / DHRobot): `SerialLink` holds the constant description, the
// caller owns a `SerialLinkData` workspace that the kinematics and dynamics
// functions fill. Every array is fixed-size (n <= kMaxJoints), so the hot
// functions never touch the heap.
//
// The description is the toolbox's `dyn` matrix (paper, Table 1) split into
// named fields: per link the DH parameters, the link inertials (mass, COM r
// and inertia I about the COM, both in link frame {i}) and the drive (motor
// inertia Jm, gear ratio G, viscous B and Coulomb Tc+ / Tc- friction, all
// motor referred).
//
// DH conventions (the toolbox's):
//   standard: A_i = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i); joint i moves
//             about (along) z_{i-1}; link frame {i} sits at the far end of link i.
//   modified (Craig): A_i = Rx(alpha_i) Tx(a_i) Rz(q_i + offset_i) Tz(d_i), where
//             a_i, alpha_i are Craig's a_{i-1}, alpha_{i-1}; joint i moves about z_i.
// For a prismatic joint q_i + offset_i replaces d_i and theta_i is the fixed
// angle `theta` (0 unless set).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "rcs/robot_file.hpp"
#include "rcs/spatial.hpp"

namespace rcs {

constexpr int kMaxJoints = 7;

// Joint-space vectors and matrices: dynamic size, fixed maximum 7, so they
// live on the stack (no heap allocation when created, copied or resized).
using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxJoints, 1>;
using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxJoints, kMaxJoints>;
using Mat6N = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxJoints>;

enum class Convention { Standard, Modified };

struct Link {
  bool prismatic = false;
  double a = 0, d = 0, alpha = 0;  // m, m, rad
  double theta = 0;                // fixed joint angle of a prismatic joint, rad
  double offset = 0;               // added to q: rad (revolute) or m (prismatic)
  double qlim[2] = {-1e300, 1e300};
  double m = 0;                                         // kg
  Eigen::Vector3d r = Eigen::Vector3d::Zero();          // COM in link frame, m
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();          // about the COM, link frame, kg m^2
  double Jm = 0, G = 1, B = 0, Tc_pos = 0, Tc_neg = 0;  // drive, motor side
  // Derived by finalize(): cos/sin of alpha (and of theta for prismatic), the
  // link-referred G^2 Jm, G^2 B, |G| Tc+, |G| Tc-.
  double ca = 1, sa = 0, ct = 1, st = 0;
  double Jm_link = 0, B_link = 0, Tc_pos_link = 0, Tc_neg_link = 0;
};

struct SerialLink {
  std::string name;
  Convention convention = Convention::Standard;
  int n = 0;
  std::array<Link, kMaxJoints> links;
  Eigen::Vector3d gravity{0, 0, -9.81};  // gravity vector in the world frame, m/s^2
  Eigen::Matrix4d base = Eigen::Matrix4d::Identity();  // world <- frame 0
  Eigen::Matrix4d tool = Eigen::Matrix4d::Identity();  // frame n <- tool
  std::vector<std::pair<std::string, VecN>> poses;     // "qz", "qr", .. (file keys pose_*)
  VecN tau_max, qd_max;                                 // empty when not given
  // The controller's payload box (robot-file payload_mass_max_kg at
  // payload_com_m in frame n). Not part of the dynamics: see payload().
  double payload_mass_max = 0;
  Eigen::Vector3d payload_com = Eigen::Vector3d::Zero();
  // Findings that do not stop the load: an inertia tensor (m > 0) that breaks
  // the triangle inequalities of its principal moments, as link 3 of the
  // toolbox's Puma 560 does (Ixx + Izz = 0.0785 < Iyy = 0.086 kg m^2).
  std::vector<std::string> warnings;

  // The named pose (e.g. "qr"), or nullptr.
  const VecN* pose(const std::string& key) const;
  VecN qlim_min() const;
  VecN qlim_max() const;
  bool is_revolute(int j) const { return !links[j].prismatic; }
};

struct LoadOptions {
  // Triangle inequalities of the principal moments (I1 + I2 >= I3, ...) for a
  // link with m > 0: an error when strict, otherwise a line in `warnings`
  // (the toolbox's own Puma 560 breaks them on link 3).
  bool strict_inertia = false;
};

// Checks a hand-built model (1 <= n <= 7, finite values, m >= 0, inertia
// symmetric positive semidefinite, triangle inequalities as `opt` says, qlim
// ordered, G != 0, Jm, B, Tc+ >= 0, Tc- <= 0, rigid base/tool) and fills the
// derived fields. Throws std::invalid_argument naming the link. Every
// function below assumes a finalized model.
void finalize(SerialLink& model, const LoadOptions& opt = {});

// Reads a `model = serial_dh` robot file. Required keys, as in
// host/robots/puma560.robot: robot, model, convention (standard|modified),
// num_joints, gravity_vector_m_s2, joint_prismatic, dh_a_m, dh_d_m,
// dh_alpha_rad, dh_offset, q_min_rad, q_max_rad, mass_kg, com_m (3 per link),
// inertia_kgm2 (Ixx Iyy Izz Ixy Iyz Ixz per link), motor_inertia_kgm2,
// gear_ratio, viscous_motor_nm_s_rad, coulomb_pos_motor_nm,
// coulomb_neg_motor_nm, tau_max_nm, qd_max_rad_s. Optional: pose_<name> = [..]
// (named poses), dh_theta_rad (fixed angles of prismatic joints),
// base_transform / tool_transform = [16 numbers, row-major],
// payload_mass_max_kg, payload_com_m (the controller's payload box). Unknown keys,
// wrong lengths and non-physical values throw std::runtime_error("file:line: ..").
SerialLink load_serial_link(const RobotFile& file, const LoadOptions& opt = {});
SerialLink load_serial_link_file(const std::string& path, const LoadOptions& opt = {});

// Adds a point mass `mass` at p (frame n) to the last link, as the toolbox's
// payload(m, p): the link's mass, COM and inertia about the new COM change.
void payload(SerialLink& model, double mass, const Eigen::Vector3d& p);

// Per-call workspace; fields are valid after the call that fills them.
struct SerialLinkData {
  // Link transforms A_i = [R p; 0 1] (frame i-1 <- i), filled by every function.
  std::array<Eigen::Matrix3d, kMaxJoints> R;
  std::array<Eigen::Vector3d, kMaxJoints> p;
  // Frames 0..n in frame-0 coordinates (base not applied): T0_i = A_1 .. A_i.
  std::array<Eigen::Matrix3d, kMaxJoints + 1> R0;
  std::array<Eigen::Vector3d, kMaxJoints + 1> p0;
  // Newton-Euler recursion, link-frame quantities.
  std::array<Eigen::Vector3d, kMaxJoints> w, wd, vd, F, N;
  // World-frame (frame 0) spatial quantities of the CRBA and coriolis():
  // joint motion axes S = [omega; v_O], composite inertias about the origin
  // (rotational Ic, first moment hc, mass mc) and F_j = Ic_j S_j.
  std::array<Vector6d, kMaxJoints> S, Fc;
  std::array<Eigen::Matrix3d, kMaxJoints> Ic;
  std::array<Eigen::Vector3d, kMaxJoints> hc;
  std::array<double, kMaxJoints> mc;
  MatN M;                              // inertia matrix
  std::array<MatN, kMaxJoints> dM;     // dM/dq_k, by coriolis()
  VecN tmp;
};

}  // namespace rcs
