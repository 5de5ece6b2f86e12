// Synthetic runs with known truth, written as real LCM logs (the tests and
// `rcs-ident synth`; the real runs come from rcs-sim + rcs-fw). The plant is
// the host library's model of the truth robot file (arm2: rcs::fdyn_accel;
// serial: rcs::accel with the simulator's friction, Coulomb smoothed by
// tanh(qd / 0.01); tendon: rcs::forward_dynamics), integrated by RK4 with the
// input held over each 1 ms period (zero-order hold), as rcs-sim does.
// Arms track the excitation with inverse-dynamics feedforward of the truth
// (host functions, not the identification regressor) plus PD at 5 Hz
// bandwidth; the tendon robot gets the tension series open loop.
// Sensor model (ARM_STATE): q rounded to 2 pi / encoder_counts (0: exact) plus
// optional Gaussian q noise; tau_applied_nm = the torque of the previous period
// (tendon: Z(q) f) plus Gaussian noise of tau_noise_rel times each joint's
// torque RMS over the run; seeded. ARM_TRUTH carries the true state. The
// tendon robot's TENDON_COMMAND tensions carry the same relative noise, of
// the RMS of each tension's varying part (as a tension measurement would), the
// plant gets the exact ones.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rcs_ident/excitation.hpp"
#include "rcs_ident/model.hpp"

namespace rcs_ident {

struct SynthOptions {
  double duration_s = 20;
  double period_s = 1e-3;
  int substeps = 2;
  long encoder_counts = 0;      // 0: no quantization
  double q_noise_rad = 0;
  double tau_noise_rel = 0;     // of each joint's torque RMS
  uint64_t seed = 1;
  std::vector<std::pair<int64_t, int64_t>> drop_seq;  // [first, last] state seqs not logged (gaps)
};

struct SynthResult {
  std::vector<uint8_t> log;
  Eigen::VectorXd tau_rms;      // per joint, noise-free
  double max_tracking_error = 0;  // rad
};

SynthResult synthesize(const IdentModel& truth, const Excitation& exc, const SynthOptions& opt);

void tendon_response(const IdentModel& m, const Excitation& e, double duration, double dt, Eigen::MatrixXd* Q,
                     Eigen::MatrixXd* QD, Eigen::MatrixXd* QDD);

}  // namespace rcs_ident
