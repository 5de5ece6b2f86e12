// rcs-sim: plant simulator over LCM of the robot in a robot file: the 2-link
// arm of the SMC paper's Section 4 (eq. 2, qdd = H^-1 (tau - tau_f - h) + d(t))
// or a serial-link arm such as the toolbox's Puma 560 (host/sim/plant.hpp).
// It integrates qdd with RK4 over each control period, the torque of the last
// accepted ARM_COMMAND held (zero-order hold), and publishes the state every
// period.
//
// Clocks:
//  lockstep  the arrival of state k is the controller's clock; the plant waits
//            for the command answering state k, integrates, publishes k+1. As
//            fast as both sides run; the command acts with no delay.
//  realtime  ticks on absolute CLOCK_MONOTONIC deadlines t0 + k*period. A tick
//            publishes state k, drains the commands received so far (the
//            newest valid one is held), integrates over [k, k+1], sleeps to
//            the next deadline. A command thus acts over the period after its
//            arrival (one period of transport/compute delay, as on hardware).
//
// Exit codes: 0 done, 1 runtime error or signal, 2 bad command line or robot
// file, 3 no controller on CTRL_CONFIG, 4 controller stopped answering.
// The parts: options.{hpp,cpp} (the option table), sim_loop.{hpp,cpp} (the
// clocks), plant_step.{hpp,cpp} (one tick of the plant), port.hpp (the seam
// to the firmware) with lcm_port.{hpp,cpp} and can_port.hpp, faults.hpp
// (injection), telemetry.{hpp,cpp} (ARM_TRUTH, SIM_STATUS, PLANT_CONFIG,
// SIM_FAULTS, the exit summary).
#include <lcm/lcm-cpp.hpp>
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "options.hpp"
#include "plant.hpp"
#include "rcs/arm_command_t.hpp"
#include "sim_loop.hpp"

namespace {

using namespace rcs_sim;
using rcs::VecN;

// LCM 1.3's coretypes decode doubles through int64_t pointers; compiled with
// strict aliasing, the inlined C++ decode yields 0.0 (see host/rules.mk). A
// silent zero torque would look like a plant bug, so refuse to run instead.
bool lcm_doubles_roundtrip() {
  rcs::arm_command_t c{}, d{};
  c.num_joints = 2;
  c.tau_nm[1] = -1.25;
  uint8_t buf[256];
  const int n = c.getEncodedSize();
  if (n > static_cast<int>(sizeof buf) || c.encode(buf, 0, n) != n || d.decode(buf, 0, n) != n) return false;
  volatile double v = d.tau_nm[1];  // read back through memory, as the callback does
  return v == -1.25;
}

void on_signal(int) { g_stop = 1; }

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    if (!parse_args(argc, argv, &o)) {
      std::fputs(kHelp, stdout);
      return kOk;
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rcs-sim: %s (see --help)\n", e.what());
    return kUsage;
  }

  std::unique_ptr<Plant> plant;
  try {
    plant = rcs_sim::make_plant(o.robot, o.plant);
    rcs_sim::SensorModel check(o.sensor, plant->n());  // the per-joint counts against the robot
  } catch (const rcs_sim::OptionError& e) {
    std::fprintf(stderr, "rcs-sim: %s (see --help)\n", e.what());
    return kUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcs-sim: robot file: %s\n", e.what());
    return kUsage;
  }
  const int n = plant->n();
  VecN q0(n), qd0 = VecN::Zero(n);
  if (o.have_q0) {
    if (static_cast<int>(o.q0.size()) != n) {
      std::fprintf(stderr, "rcs-sim: --q0 has %zu values; %s has %d joints\n", o.q0.size(), plant->robot().c_str(), n);
      return kUsage;
    }
    for (int i = 0; i < n; ++i) q0(i) = o.q0[i];
  } else if (!o.start_pose.empty()) {
    if (!plant->pose(o.start_pose, &q0)) {
      std::fprintf(stderr, "rcs-sim: --start-pose %s: %s has no such pose\n", o.start_pose.c_str(), plant->robot().c_str());
      return kUsage;
    }
  } else if (plant->tendon_driven() && !o.have_xy) {
    q0 = VecN::Zero(n);  // the tendon robot's rest configuration
  } else if (!plant->from_xy(o.xy[0], o.xy[1], o.elbow_pos, &q0)) {
    if (o.have_xy || n == 2)
      std::fprintf(stderr, "rcs-sim: --start-xy %g,%g is out of the arm's reach\n", o.xy[0], o.xy[1]);
    else
      std::fprintf(stderr, "rcs-sim: give the start: --q0 or --start-pose NAME\n");
    return kUsage;
  }
  if (o.have_qd0) {
    if (static_cast<int>(o.qd0.size()) != n) {
      std::fprintf(stderr, "rcs-sim: --qd0 has %zu values; %s has %d joints\n", o.qd0.size(), plant->robot().c_str(), n);
      return kUsage;
    }
    for (int i = 0; i < n; ++i) qd0(i) = o.qd0[i];
  }
  const VecN qmin = plant->q_min(), qmax = plant->q_max(), qdmax = plant->qd_max();
  for (int i = 0; i < n; ++i) {
    if (q0(i) < qmin(i) || q0(i) > qmax(i)) {
      std::fprintf(stderr, "rcs-sim: initial q%d = %g rad is outside [%g, %g] of the robot file\n", i + 1, q0(i),
                   qmin(i), qmax(i));
      return kUsage;
    }
    if (std::abs(qd0(i)) > qdmax(i)) {
      std::fprintf(stderr, "rcs-sim: --qd0: |qd%d| = %g rad/s exceeds qd_max %g\n", i + 1, qd0(i), qdmax(i));
      return kUsage;
    }
  }

  if (!lcm_doubles_roundtrip()) {
    std::fprintf(stderr, "rcs-sim: LCM double encode/decode is broken in this build (needs -fno-strict-aliasing)\n");
    return kError;
  }
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) {
    std::fprintf(stderr, "rcs-sim: cannot open LCM (url '%s')\n", o.lcm_url.empty() ? "default" : o.lcm_url.c_str());
    return kUsage;
  }
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;  // no SA_RESTART: waits return early
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  try {
    return rcs_sim::run_sim(o, *plant, q0, qd0, lcm);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcs-sim: %s\n", e.what());
    return kError;
  }
}
