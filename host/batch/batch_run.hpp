// rcs-batch's run: the firmware's tick (fw_app_tick, as rcs-fw's lockstep
// loop runs it) and the simulator's plant tick (plant_step.hpp, as rcs-sim's
// lockstep loop runs it) alternating in one process, the messages of both
// into one log (batch_port.hpp).
#pragma once

#include <cstdint>

#include "firmware.hpp"
#include "log_writer.hpp"
#include "options.hpp"
#include "plant.hpp"

namespace rcs_batch {

// Where a tick's wall time went (--profile), summed over the run.
struct TickCosts {
  int64_t ticks = 0;
  int64_t fw_ns = 0;       // fw_app_tick: the control law, its command, setpoint and status encoded and logged
  int64_t plant_ns = 0;    // step_plant: the RK4 sub-steps
  int64_t state_ns = 0;    // sense, ARM_STATE encoded, logged and decoded by the firmware, ARM_TRUTH, SIM_STATUS
  int64_t command_ns = 0;  // the firmware's command decoded and checked by the simulator
  int64_t log_ns = 0;      // of fw_ns and state_ns: the messages written into the log's buffer and file
  int64_t total_ns = 0;    // the whole run's loop
  int64_t cpu_ns = 0;      // of it, on the CPU (the rest: descheduled on a shared machine)
};

struct BatchResult {
  int sim_code = 0;        // rcs-sim's exit code (rcs_sim::Exit)
  bool fw_fault = false;   // the controller ended in a fault
  int64_t steps = 0;       // plant ticks
};

// costs: the loop's wall and CPU time, and with sections the per-tick breakdown too
// (its clock reads cost about 0.3 us a tick, so a ratio to real time is measured without).
BatchResult run_batch(fw_app* a, const rcs_sim::Options& o, rcs_sim::Plant& plant, const rcs::VecN& q0,
                      const rcs::VecN& qd0, LogWriter& log, TickCosts* costs, bool sections = true);

}  // namespace rcs_batch
