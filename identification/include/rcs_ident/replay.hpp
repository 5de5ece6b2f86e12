// Validation by simulation (output error): a held-out run replayed in
// lockstep with the same firmware (rcs-fw, its robot file, controller and
// trajectory) against rcs-sim built from another robot file (the identified
// one, the true one, the nominal one), recorded by rcs-logger on a private
// LCM port; then q(t) and tau(t) of the replay against the held-out log.
// Both are compared on ARM_TRUTH (the exact state; tau_applied_nm is the
// torque the firmware commanded over the previous period), sample by sample
// on the same seq: the replay's sensor noise is another realization (its
// --seed), so even the true file's replay differs from the log by the noise
// the controller saw: that is the floor.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace rcs_ident {

struct ReplayOptions {
  std::string bin_dir;                  // rcs-fw, rcs-sim, rcs-logger
  std::string fw_robot, plant_robot;
  std::vector<std::string> fw_args, sim_args;
  double duration_s = 0;
  std::string log_path;                 // written
  std::string lcm_url;                  // empty: a port of our own
};

// Runs the replay; throws std::runtime_error with the failing program's last
// stderr line.
void replay(const ReplayOptions& o);

struct ReplayComparison {
  Eigen::VectorXd q_rms, q_max, tau_rms, tau_max;  // per joint: rad, N m
  Eigen::VectorXd t;                               // matched samples
  Eigen::MatrixXd q_ref, q, tau_ref, tau;          // N x n
  long matched = 0;
};

// Compares the ARM_TRUTH of two logs of an n-joint arm on their common seqs.
ReplayComparison compare_runs(const std::string& reference_log, const std::string& replay_log, int n);

}  // namespace rcs_ident
