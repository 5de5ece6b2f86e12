// rcs-sim's telemetry, always on LCM whatever the port to the firmware:
// ARM_TRUTH (the exact state), SIM_STATUS (counts), PLANT_CONFIG (the plant,
// the sensors, the run's options), SIM_FAULTS (injection counts), CTRL_CONFIG
// heard (the firmware is up), and the summary on stderr at exit. The messages
// go to a MessageSink: LCM, or rcs-batch's log (which has no CTRL_CONFIG to
// hear: its firmware is set up before the plant).
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "faults.hpp"
#include "lcm_publish.hpp"
#include "options.hpp"
#include "plant.hpp"
#include "plant_step.hpp"
#include "port.hpp"
#include "rcs/arm_state_t.hpp"
#include "rcs/param_set_t.hpp"
#include "rcs/sim_status_t.hpp"

namespace rcs_sim {

// The run's counts so far.
struct RunCounts {
  int64_t steps = 0;
  int64_t late = 0;            // lockstep: waits for an answer that timed out, answers to another state;
                               // realtime: periods without a new command
  int64_t overruns = 0;        // realtime: deadlines missed by a whole period
  int64_t no_state_ticks = 0;  // injection: ticks that sent no state awaiting an answer
  PortCounters port;
};

class Telemetry {
 public:
  // Builds PLANT_CONFIG; listens on CTRL_CONFIG of listen (nullptr: the
  // controller is ready).
  Telemetry(lcm::LCM* listen, MessageSink& out, const Options& o, const Plant& plant, const SensorModel& sensor,
            const FaultInjector& inj, const rcs::VecN& q0, const rcs::VecN& qd0);

  // CTRL_CONFIG: any message means the firmware is up.
  bool controller_ready() const { return ready_; }
  int fd() { return lcm_ ? lcm_->getFileno() : -1; }
  int handle() { return lcm_ ? lcm_->handle() : -1; }  // one LCM message; < 0 on failure
  void stop_listening();                  // once the firmware is up; forgets listen

  void publish_truth(const SimModel& m, const SimData& d);  // ARM_TRUTH
  void publish_config(int64_t t_us);                       // PLANT_CONFIG
  void publish_status(int64_t t_us, const RunCounts& c, bool done);  // SIM_STATUS (+ SIM_FAULTS)
  // SIM_STATUS every 100 ms and PLANT_CONFIG every 1 s of plant time; by
  // threshold so a skipped (overrun) tick does not drop them.
  void periodic(int64_t t_us, const RunCounts& c);

 private:
  static void on_ctrl_config(const lcm_recv_buf_t*, const char*, void* self) {
    static_cast<Telemetry*>(self)->ready_ = true;
  }
  void build_config(const Options& o, const SensorModel& sensor, const rcs::VecN& q0, const rcs::VecN& qd0);
  void publish_faults(int64_t t_us, const RunCounts& c, bool done);

  lcm::LCM* lcm_;
  MessageSink& out_;
  const Plant& plant_;
  const FaultInjector& inj_;
  lcm_subscription_t* ctrl_config_ = nullptr;  // the C API, as in lcm_port.cpp
  bool ready_ = false;
  int64_t status_seq_ = 0, next_status_us_ = 0, next_config_us_ = 1000000;
  rcs::arm_state_t truth_{};
  rcs::sim_status_t status_{};
  rcs::param_set_t config_{}, faults_{};
  std::vector<uint8_t> buf_;
};

// The summary lines on stderr at exit (unless --quiet): how the run ended
// and its counts, and what was injected.
void print_summary(const Options& o, bool done, const RunCounts& c, int64_t t_us, const rcs::VecN& q,
                   const FaultInjector& inj);

}  // namespace rcs_sim
