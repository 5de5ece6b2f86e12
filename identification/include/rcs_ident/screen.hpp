// Bad data: what is cut from a run before the fit, or why it is refused
// (every cut is stated in the report; a refusal is one line, exit 1).
//  - A controller fault: the first controller_status_t on CTRL_STATUS whose
//    state is STATE_FAULT; the states from its plant time t_us on are cut
//    (after a fault the firmware plays its fault reaction, not the excitation,
//    and the arm may run into its limits). The end of the kept segment then
//    loses 1/fc to the filter like any segment end.
//  - Torque saturation: states where some |tau_j| >= (1 - sat_margin)
//    tau_max_j of the robot file (the drive at its limit: what it reports is
//    the clamp, not what a real motor gave) are cut with `guard_s` either
//    side, splitting the segment (the pieces are processed apart, as gaps
//    are). More than `max_saturated_share` of the states saturated: refused.
//  - Too short for the parameters asked: process_run refuses when no piece
//    is long enough, identify() when there are fewer than 3 equations per
//    parameter or the regressor does not determine them (numerical rank
//    below the parameter count: scaled condition number > 1e8), which
//    --consistent allows (its prior decides the directions the run misses).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rcs_ident/model.hpp"
#include "rcs_ident/signals.hpp"

namespace rcs_ident {

struct ScreenOptions {
  std::string status_channel = "CTRL_STATUS";
  double sat_margin = 0.005;
  double guard_s = 0.1;               // s cut either side of a saturated stretch
  double max_saturated_share = 0.5;
};

struct ScreenResult {
  std::vector<std::string> cuts;      // one line each, for the report
  double fault_t_s = -1;              // plant time of the first fault (-1: none)
  std::string fault_reason;
  long saturated_states = 0, cut_states = 0;
};

// Cuts `run` in place. `data` is the log the run was read from (for the
// status channel; absent channel: no fault check). Throws std::runtime_error
// with the refusal.
ScreenResult screen_run(RunLog* run, const IdentModel& m, const uint8_t* data, std::size_t size,
                        const ScreenOptions& opt = {});

}  // namespace rcs_ident
