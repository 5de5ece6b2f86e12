// rcs-sim's options: the values of one run, the --help text and the parser
// (options.cpp) that fills them from the command line.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "faults.hpp"
#include "plant.hpp"
#include "rcs/parse_number.hpp"

namespace rcs_sim {

enum Exit { kOk = 0, kError = 1, kUsage = 2, kNoController = 3, kStopped = 4 };

using rcs::UsageError;  // a one-line error of the command line

struct Options {
  std::string robot, lcm_url, start_pose;
  std::string transport = "lcm", iface = "vcan0", can_variant = "fd", dbc;
  rcs_sim::PlantOptions plant;
  rcs_sim::SensorOptions sensor;
  rcs_sim::FaultOptions faults;   // --inject-*
  bool have_q0 = false, have_xy = false, have_elbow = false, elbow_pos = true, have_qd0 = false;
  std::vector<double> q0, qd0, xy{0.0, 0.3};
  double duration = 4.0, wait_ready = 10.0;
  int spin_us = 0;  // LCM port: busy polling before each wait
  bool realtime = false, quiet = false;
  int substeps = 0;            // 0: the robot file's sim_substeps (run_substeps)
  std::string integrator;      // rk4 | tsit5; empty: the robot file's sim_integrator
  long period_us = 1000;
};

extern const char kHelp[];

// Fills *o from argv; false after --help (print kHelp), UsageError on bad input.
bool parse_args(int argc, char** argv, Options* o);

}  // namespace rcs_sim
