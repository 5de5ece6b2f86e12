// The port to the firmware over LCM: the sensed state on ARM_STATE, the
// commands from ARM_COMMAND (joint torques) or TENDON_COMMAND (tensions). It
// opens an LCM of its own on the run's URL, so waiting on it hears commands
// only (the telemetry's LCM keeps CTRL_CONFIG and the plant's channels).
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "port.hpp"
#include "udpm_rx.h"
#include "rcs/arm_state_t.hpp"

namespace rcs_sim {

// ARM_STATE of a sample into *m (num_joints set) and its bytes into *buf;
// returns the size. The LCM port's message, also rcs-batch's.
unsigned encode_state(const StateSample& s, rcs::arm_state_t* m, std::vector<uint8_t>* buf);

// An ARM_COMMAND (n joint torques) or TENDON_COMMAND (2 tensions) as
// received: counted, checked, and a valid one to sink. Malformed or invalid
// ones are counted rejected and never reach the sink.
void take_arm_command(const void* data, std::size_t size, int n, const CommandSink& sink, PortCounters* counters);
void take_tendon_command(const void* data, std::size_t size, const CommandSink& sink, PortCounters* counters);

class LcmPort : public Port {
 public:
  // n joints; tendons: the commands carry the 2 tendon tensions; spin_us:
  // udpm, busy polling before each wait (udpm_rx_spin).
  LcmPort(const std::string& url, int n, bool tendons, int spin_us = 0);
  const char* name() const override { return "LCM"; }
  ~LcmPort() override;
  int fd() const override;
  void send_state(const StateSample& s) override;
  int receive(int timeout_ms, int64_t awaited_seq, const CommandSink& sink) override;

 private:
  static void on_arm_command(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  static void on_tendon_command(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  static void on_datagram(const char* channel, const uint8_t* data, uint32_t size, int64_t recv_utime, void* self);

  mutable lcm::LCM lcm_;         // publishes; subscribes only off udpm
  udpm_rx* rx_ = nullptr;        // udpm: the commands, read here (lcm_port.cpp)
  const bool tendons_;
  int taken_ = 0;                // commands dispatched by the current receive()
  const int n_;
  const int spin_us_;
  rcs::arm_state_t state_{};
  std::vector<uint8_t> buf_;
  const CommandSink* sink_ = nullptr;  // set while receive() dispatches
};

}  // namespace rcs_sim
