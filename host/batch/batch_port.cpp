#include "batch_port.hpp"

#include <cstring>

#include "firmware.hpp"

namespace rcs_batch {

BatchPort::BatchPort(LogWriter& log, int n, bool tendons) : log_(log), n_(n), tendons_(tendons) {
  state_.num_joints = n;
}

void BatchPort::send_state(const rcs_sim::StateSample& s) {
  const unsigned size = rcs_sim::encode_state(s, &state_, &buf_);
  log_.write("ARM_STATE", buf_.data(), size);
  fw_lcm_feed_state(buf_.data(), size);
}

int BatchPort::receive(int /*timeout_ms*/, int64_t /*awaited_seq*/, const rcs_sim::CommandSink& sink) {
  const std::size_t k = pending_;
  for (std::size_t i = 0; i < k; ++i) {
    const std::vector<uint8_t>& c = commands_[i];
    if (tendons_) rcs_sim::take_tendon_command(c.data(), c.size(), sink, &c_);
    else rcs_sim::take_arm_command(c.data(), c.size(), n_, sink, &c_);
  }
  pending_ = 0;
  return k > 0 ? 1 : 0;
}

void BatchPort::on_firmware_message(const char* channel, const uint8_t* data, uint32_t size, void* self) {
  auto* p = static_cast<BatchPort*>(self);
  p->log_.write(channel, data, size);
  if (std::strcmp(channel, p->tendons_ ? "TENDON_COMMAND" : "ARM_COMMAND") != 0) return;
  if (p->commands_.size() <= p->pending_) p->commands_.emplace_back();
  p->commands_[p->pending_++].assign(data, data + size);   // capacity kept: no allocation per tick
}

}  // namespace rcs_batch
