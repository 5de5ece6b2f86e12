// Rigid-body and drive dynamics of a SerialLink with the toolbox's names
// (paper, Section 5). The equation of motion, eq. (6):
//   Q = M(q) qdd + C(q, qd) qd + F(qd) + G(q)
// with, as the toolbox, the drives referred to the link side:
//   motor inertia  G^2 Jm on the diagonal of M (DynOptions::motor_inertia),
//   friction       F_j(qd) = G^2 B qd_j + |G| Tc+  (qd_j > 0)
//                                       + |G| Tc-  (qd_j < 0, Tc- is negative)
//                                       + 0        (qd_j == 0: no stiction)
//                  (DynOptions::friction). F is the torque the drive spends on
//                  friction: the toolbox's Link.friction() returns -F, the
//                  torque friction applies, and its rne subtracts that.
// Defaults are the toolbox's: rne, inertia and accel include G^2 Jm; rne and
// accel include friction. gravload and coriolis are rigid-body only.
//
// Functions taking a SerialLinkData never allocate on the heap; the
// overloads without one use a stack workspace and do not either.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "rcs/serial_link.hpp"

namespace rcs {

struct DynOptions {
  bool motor_inertia = true;  // add G^2 Jm qdd (rne) / G^2 Jm on M's diagonal (inertia, accel)
  bool friction = true;       // add F(qd) (rne, accel)
};

// Inverse dynamics by recursive Newton-Euler (Luh, Walker and Paul; the
// toolbox's rne), standard or modified DH, revolute and prismatic joints:
//   tau = M qdd + C qd + G(q) [+ G^2 Jm qdd] [+ F(qd)] + J_n^T w
// gravity: world-frame gravity vector (default the model's; the base applies
// an upward acceleration -gravity). wrench w = [f; m]: the force and moment
// the end effector exerts on the environment, in link frame n, the moment
// about frame n's origin (as the toolbox's fext; the tool is not applied).
VecN rne(const SerialLink& model, SerialLinkData& d, const VecN& q, const VecN& qd, const VecN& qdd,
         const DynOptions& opt = {});
VecN rne(const SerialLink& model, SerialLinkData& d, const VecN& q, const VecN& qd, const VecN& qdd,
         const Eigen::Vector3d& gravity, const Vector6d& wrench = Vector6d::Zero(), const DynOptions& opt = {});
VecN rne(const SerialLink& model, const VecN& q, const VecN& qd, const VecN& qdd, const DynOptions& opt = {});
VecN rne(const SerialLink& model, const VecN& q, const VecN& qd, const VecN& qdd, const Eigen::Vector3d& gravity,
         const Vector6d& wrench = Vector6d::Zero(), const DynOptions& opt = {});

// Joint-space inertia M(q) by the composite-rigid-body algorithm (in frame-0
// spatial coordinates), plus G^2 Jm on the diagonal when opt.motor_inertia
// (default, as the toolbox). opt.friction is irrelevant here.
MatN inertia(const SerialLink& model, SerialLinkData& d, const VecN& q, const DynOptions& opt = {});
MatN inertia(const SerialLink& model, const VecN& q, const DynOptions& opt = {});

// Coriolis/centripetal matrix in Christoffel form,
//   C_ij = sum_k 0.5 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k,
// so that C qd = rne(q, qd, 0) - gravload(q) (rigid body: no friction; the
// motor inertia is constant and adds nothing) and dM/dt - 2C is
// skew-symmetric. dM/dq_k is computed analytically (exact, no finite
// differences) and left in d.dM[k].
MatN coriolis(const SerialLink& model, SerialLinkData& d, const VecN& q, const VecN& qd);
MatN coriolis(const SerialLink& model, const VecN& q, const VecN& qd);

// Gravity load G(q) = rne(q, 0, 0) (the model's gravity, or the one given).
VecN gravload(const SerialLink& model, SerialLinkData& d, const VecN& q);
VecN gravload(const SerialLink& model, SerialLinkData& d, const VecN& q, const Eigen::Vector3d& gravity);
VecN gravload(const SerialLink& model, const VecN& q);

// F(qd): see the top of this file.
VecN friction(const SerialLink& model, const VecN& qd);

// Forward dynamics, eq. (6) solved for qdd:
//   qdd = M^-1 (tau - C qd - G [- F(qd)])
// with M including G^2 Jm when opt.motor_inertia, F when opt.friction
// (defaults: both, as the toolbox's accel). M by CRBA, the bias by one RNE
// pass with qdd = 0, then an n x n LDL^T solve. Cheaper than the
// toolbox's Walker-Orin method 1 (n + 1 RNE calls), same result.
VecN accel(const SerialLink& model, SerialLinkData& d, const VecN& q, const VecN& qd, const VecN& tau,
           const DynOptions& opt = {});
VecN accel(const SerialLink& model, const VecN& q, const VecN& qd, const VecN& tau, const DynOptions& opt = {});

// Time integration of accel (the toolbox's fdyn) from (q0, qd0) over [0, T].
// torque(t, q, qd) gives the applied joint torque (empty: zero torque).
using TorqueFn = std::function<VecN(double t, const VecN& q, const VecN& qd)>;
enum class Integrator { RK4, RK45 };
struct FdynOptions {
  Integrator integrator = Integrator::RK45;  // RK45: adaptive Dormand-Prince 5(4), as ode45
  double step = 1e-3;   // RK4: the fixed step; RK45: the first step
  double rtol = 1e-8;   // RK45 error control per component: |err| <= atol + rtol |y|
  double atol = 1e-10;
  double max_step = 0;  // RK45: 0 = no limit
  long max_steps = 10000000;
  DynOptions dyn;       // what accel includes (default: motor inertia and friction)
};
struct FdynResult {
  std::vector<double> t;            // accepted steps, t[0] = 0, t.back() = T on success
  std::vector<VecN> q, qd;
  long accel_calls = 0;
  long steps = 0, rejected = 0;
  bool success = false;
  std::string reason;               // why not, when !success (step-size underflow, non-finite state, ..)
};
FdynResult fdyn(const SerialLink& model, double T, const VecN& q0, const VecN& qd0, const TorqueFn& torque = nullptr,
                const FdynOptions& opt = {});

}  // namespace rcs
