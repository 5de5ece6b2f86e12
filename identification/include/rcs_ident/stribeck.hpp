// Friction from joint-by-joint constant-velocity sweeps (rcs-ident excite
// --sweep, identify --friction stribeck).
//
// The sweep (played by rcs-fw --trajectory fourier --excitation FILE, kind =
// sweep, firmware/core/fw_traj.h): for each joint, for each speed of a
// geometric ladder, a sweep at +v then one at -v (back to the start), the
// velocity ramped in and out by a smoothstep; the other joints hold.
//
// The fit: in the middle of each cruise (its first `skip_share` and last
// 10 % left out: the controller's transient) the mean velocity is the
// travelled angle over the time (quantization averages out) and the mean
// friction torque is the mean of tau_j minus the robot file's rigid-body
// torque at the sensed q, that velocity and qdd = 0 (gravity; no velocity
// products with one joint moving). Per joint, Ceres fits the plateaus with
// (Armstrong-Helouvry; the simulator's model, host/sim/plant.hpp)
//   tau_f(v) = f_v v + (F_c + (F_s - F_c) exp(-(v / v_str)^2)) tanh(v / v_s),
// v_s the file's Coulomb smoothing, v_str = exp(w) > 0; standard deviations
// from ceres::Covariance scaled by the residuals' reduced chi^2.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "rcs_ident/model.hpp"
#include "rcs_ident/signals.hpp"

namespace rcs_ident {

struct SweepOptions {
  double v_min = 0.02, v_max = 0;   // rad/s; v_max 0: 0.5 qd_max of each joint
  int levels = 8;
  double ramp_s = 0.2, dwell_s = 0.2, cruise_max_s = 2.0, cruise_min_s = 0.5;
  double travel_max_rad = 1e9;      // per sweep (default: the range minus the margin)
  double margin = 0.05;             // share of each joint's range kept free at both ends
};

struct SweepDesign {
  std::string robot;
  int n = 0;
  Eigen::VectorXd q0;
  double ramp_s = 0, dwell_s = 0;
  std::vector<int> joint;           // 0-based
  std::vector<double> vel, cruise;
  double duration_s() const;
  double start_s(int k) const;      // plant time the sweep starts
};

SweepDesign design_sweep(const IdentModel& m, const SweepOptions& o);
std::string format_sweep(const SweepDesign& d, const std::string& comment);
SweepDesign read_sweep(const std::string& path);   // kind = sweep files; throws with file: reason

struct StribeckJoint {
  double fv = 0, fc = 0, fs = 0, vstr = 0;
  double sd_fv = 0, sd_fc = 0, sd_fs = 0, sd_vstr = 0;
  Eigen::VectorXd v, tau;           // the plateaus: mean velocity, mean friction torque
  double rms_residual = 0;
};

struct StribeckFit {
  std::vector<StribeckJoint> joints;
  int plateaus_used = 0;
};

StribeckFit fit_stribeck(const IdentModel& m, const SweepDesign& d, const RunLog& run, double skip_share = 0.3);

}  // namespace rcs_ident
