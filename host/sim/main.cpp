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
#include <string>

#include "options.hpp"
#include "plant.hpp"
#include "rcs/arm_command_t.hpp"
#include "sim_loop.hpp"
#include "start.hpp"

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
  VecN q0, qd0;
  std::string why;
  const int setup = rcs_sim::make_run_plant(o, &plant, &q0, &qd0, &why);
  if (setup != kOk) {
    std::fprintf(stderr, "rcs-sim: %s\n", why.c_str());
    return setup;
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
