// The two ports of one process: the simulator's Port (port.hpp) and the
// firmware's LCM port in sink mode (lcm_port.h), joined without a socket.
// A state goes out encoded as ARM_STATE, is logged, and the firmware decodes
// and filters those bytes as a received message; a command comes back
// encoded as ARM_COMMAND (TENDON_COMMAND), is logged, and the simulator
// decodes and checks it as LcmPort does. Everything else either side
// publishes goes to the log.
#pragma once

#include <cstdint>
#include <vector>

#include "lcm_port.hpp"
#include "lcm_publish.hpp"
#include "log_writer.hpp"
#include "port.hpp"
#include "rcs/arm_state_t.hpp"

namespace rcs_batch {

// The simulator's telemetry into the log.
class LogSink : public rcs_sim::MessageSink {
 public:
  explicit LogSink(LogWriter& log) : log_(log) {}
  void publish(const std::string& channel, const uint8_t* data, unsigned size) override {
    log_.write(channel.c_str(), data, size);
  }

 private:
  LogWriter& log_;
};

class BatchPort : public rcs_sim::Port {
 public:
  BatchPort(LogWriter& log, int n, bool tendons);
  const char* name() const override { return "batch"; }
  int fd() const override { return -1; }
  void send_state(const rcs_sim::StateSample& s) override;
  // The commands the firmware sent since the last call (never waits).
  int receive(int timeout_ms, int64_t awaited_seq, const rcs_sim::CommandSink& sink) override;

  // The firmware's messages (fw_lcm_sink): logged, commands kept for receive().
  static void on_firmware_message(const char* channel, const uint8_t* data, uint32_t size, void* self);

 private:
  LogWriter& log_;
  const int n_;
  const bool tendons_;
  rcs::arm_state_t state_{};
  std::vector<uint8_t> buf_;
  std::vector<std::vector<uint8_t>> commands_;  // pending, in order
  std::size_t pending_ = 0;
};

}  // namespace rcs_batch
