// The plant of a run and where it starts, from rcs-sim's options: the robot
// file's plant, the sensor counts checked against it, and q(0), qd(0) from
// --q0, --start-pose, --start-xy (arms) or rest (the tendon robot), checked
// against the robot file's limits. Shared by rcs-sim and rcs-batch.
#pragma once

#include <memory>
#include <string>

#include "options.hpp"
#include "plant.hpp"

namespace rcs_sim {

// kOk, or kUsage with a one-line message in *why (the robot file, an option).
int make_run_plant(const Options& o, std::unique_ptr<Plant>* plant, rcs::VecN* q0, rcs::VecN* qd0,
                   std::string* why);

}  // namespace rcs_sim
