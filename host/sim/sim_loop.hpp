// The simulator's run (sim_loop.cpp): waits for the controller, then steps
// the plant on the lockstep or realtime clock, exchanging states and commands
// with the firmware through the port of --transport and publishing truth,
// status and configuration on LCM, until --duration or a stop.
#pragma once

#include <lcm/lcm-cpp.hpp>
#include <signal.h>

#include "options.hpp"
#include "plant.hpp"

namespace rcs_sim {

extern volatile sig_atomic_t g_stop;   // set by SIGINT / SIGTERM: the run ends early

// The run's exit code (Exit).
int run_sim(const Options& o, Plant& plant, const rcs::VecN& q0, const rcs::VecN& qd0, lcm::LCM& lcm);

}  // namespace rcs_sim
