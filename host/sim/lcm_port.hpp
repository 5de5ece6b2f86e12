// The port to the firmware over LCM: the sensed state on ARM_STATE, the
// commands from ARM_COMMAND (joint torques) or TENDON_COMMAND (tensions). It
// opens an LCM of its own on the run's URL, so waiting on it hears commands
// only (the telemetry's LCM keeps CTRL_CONFIG and the plant's channels).
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "port.hpp"
#include "rcs/arm_state_t.hpp"

namespace rcs_sim {

class LcmPort : public Port {
 public:
  // n joints; tendons: the commands carry the 2 tendon tensions.
  LcmPort(const std::string& url, int n, bool tendons);
  const char* name() const override { return "LCM"; }
  int fd() const override { return lcm_.getFileno(); }
  void send_state(const StateSample& s) override;
  int receive(int timeout_ms, int64_t awaited_seq, const CommandSink& sink) override;

 private:
  static void on_arm_command(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  static void on_tendon_command(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  void take_arm_command(const lcm_recv_buf_t* rbuf);
  void take_tendon_command(const lcm_recv_buf_t* rbuf);
  void take(bool ok, const rcs::VecN& u, int64_t state_seq);  // to the sink, or rejected

  mutable lcm::LCM lcm_;
  const int n_;
  rcs::arm_state_t state_{};
  std::vector<uint8_t> buf_;
  const CommandSink* sink_ = nullptr;  // set while receive() dispatches
};

}  // namespace rcs_sim
