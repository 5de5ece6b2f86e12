// From an LCM log of a run to the samples the identification fits.
//
// Input: the sensed state (arm_state_t, default channel ARM_STATE): q_rad and
// tau_applied_nm, the torque the plant applied over the previous period
// [t_{k-1}, t_k] (zero-order hold; for the tendon robot Z(q) f). qd_rad_s of
// the log is not used: velocities and accelerations come from q.
//
// Sample alignment (explicit): state k is at t_k; the torque that acted over
// [t_{k-1}, t_k] is on state k (torque source `state`), or, source `command`,
// the arm_command_t answering state k-1 (state_seq = k-1, applied over the
// following period). The torque assigned to t_k is the mean over
// [t_{k-1}, t_{k+1}], (tau_k + tau_{k+1}) / 2, which is centred on t_k.
// Tendon robot, source `tension` (its default): the tensions of the
// tendon_command_t answering states k-1 and k (TENDON_COMMAND), averaged the
// same way and mapped by Z(q(t_k)) at the filtered q: the simulator's
// tau_applied_nm is Z(q(t_{k-1})) f, Z taken at the start of the period, which
// lags by half a period and biases f_v by about 1%.
//
// Gaps: states are ordered by seq; a jump in seq splits the run into
// segments, each processed on its own (reported, never bridged). A repeated
// seq (the lockstep simulator's re-sends) is dropped.
//
// Filter: q and the aligned torque go through the same zero-phase low-pass
// (parallel filtering, so both see the same distortion): a 4th-order
// Butterworth (two biquads, Q = 0.5412 and 1.3066, bilinear transform with
// pre-warping, cutoff fc) run forward and backward (filtfilt: zero phase,
// |H|^2 = 1 / (1 + (f/fc)^8), -6 dB at fc), with odd-reflection padding of
// 3/fc s at both ends. The 4th order matters: differentiating twice multiplies
// the noise spectrum by (2 pi f)^4, and a 2nd-order filtfilt (1/(1+(f/fc)^4))
// would leave the acceleration noise of encoder quantization white up to
// fs/2. Then central differences:
//   qd_k = (q_{k+1} - q_{k-1}) / (2 dt),  qdd_k = (q_{k+1} - 2 q_k + q_{k-1}) / dt^2.
// Parallel filtering of the friction's switching terms: tanh(qd / v_s) (and
// its positive and negative parts, and the Stribeck factor) change within
// milliseconds at a velocity reversal, far faster than fc. Their regressor
// columns are therefore computed at the full rate from the filtered qd and
// then filtered like the torque, so both see the same smoothing at reversals
// (computing them from the filtered qd alone leaves a bias of several percent
// on the Coulomb coefficients).
// That is first order only: at a reversal the true qd has a fast transient
// (the friction torque flips within v_s / qdd, a few ms) that the filtered qd
// does not follow, so the rows of joint j within `reversal_guard_s` of a
// velocity reversal of joint j are left out of the fit (row mask; the
// mismatch is in row j only, the rest of the dynamics holds at every instant).
// 1/fc s at each segment end are dropped (filter end effects), then every
// D-th sample is kept, D = fs / (2 fc) by default: the filtered noise has a
// bandwidth of about fc, so samples 1/(2 fc) apart are nearly independent and
// the least-squares covariance holds.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace rcs_ident {

struct Segment {
  int64_t seq0 = 0;
  Eigen::VectorXd t;    // s, plant time
  Eigen::MatrixXd q;    // N x n, rad
  Eigen::MatrixXd tau;  // N x n, N m: torque over [t_{k-1}, t_k] (source tension: N x 2 tensions, N)
};

struct Gap {
  int64_t seq_before = 0, seq_after = 0;
  double t_before = 0, t_after = 0;  // s
};

struct RunLog {
  std::string name;
  int n = 0;
  double dt = 0;                 // s, sample period (median)
  std::vector<Segment> segments;
  std::vector<Gap> gaps;
  long states = 0, duplicates = 0;
  long event_number_gaps = 0;    // of the log file (lost events of any channel)
  std::vector<std::string> channels;  // present in the log
  bool tensions = false;              // segments hold tendon tensions (source tension)
};

struct ReadOptions {
  std::string state_channel = "ARM_STATE";
  std::string command_channel = "ARM_COMMAND";
  std::string torque_source = "state";  // state | command | tension (the tendon robot)
};

// Reads a log (bytes) of a run of an n-joint robot. Throws std::runtime_error
// with a clear message: a LogError of the format, a missing channel (naming
// the channels present), a wrong type fingerprint, a malformed message, a
// wrong num_joints, non-finite values.
RunLog read_run(const uint8_t* data, std::size_t size, const std::string& name, int n, const ReadOptions& opt = {});
RunLog read_run_file(const std::string& path, int n, const ReadOptions& opt = {});

struct FilterOptions {
  double cutoff_hz = 10;  // fc
  int decimate = 0;       // D; 0: fs / (2 fc)
  double coulomb_vel_scale = 0.01;  // v_s, rad/s (the model's)
  double stribeck_vel = 0;          // rad/s, 0: none
  double reversal_guard_s = -1;     // < 0: 1 / fc; 0: off
  // Source tension: joint torque of tensions u at q (the model's Z(q) u).
  std::function<Eigen::VectorXd(const Eigen::VectorXd& q, const Eigen::VectorXd& u)> input_torque;
};

struct Samples {
  Eigen::VectorXd t;
  Eigen::MatrixXd q, qd, qdd, tau;  // N x n
  // Filtered switching terms, N x 4n: per joint tanh(qd/v_s), max(t, 0),
  // max(-t, 0), exp(-(qd/v_str)^2) t (see above).
  Eigen::MatrixXd coulomb;
  Eigen::MatrixXd use;              // N x n, 1: the row is fitted, 0: near a reversal of that joint
  long rows_masked = 0;
  double duration_s = 0;            // usable time after trimming
  int segments_used = 0, segments_dropped = 0;
};

// Throws when no segment is long enough (too short a run).
Samples process_run(const RunLog& run, const FilterOptions& opt = {});

// Zero-phase 4th-order Butterworth low-pass of a column-major N x m signal.
Eigen::MatrixXd filtfilt_butter4(const Eigen::MatrixXd& x, double cutoff_hz, double fs_hz);

}  // namespace rcs_ident
