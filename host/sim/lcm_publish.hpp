// Encodes an LCM message into a reusable buffer and publishes it (the LCM
// port's ARM_STATE, the telemetry's channels).
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rcs_sim {

template <class Msg>
void publish_message(lcm::LCM& lcm, const std::string& channel, const Msg& m, std::vector<uint8_t>* buf) {
  const int n = m.getEncodedSize();
  if (buf->size() < static_cast<std::size_t>(n)) buf->resize(n);
  if (m.encode(buf->data(), 0, n) != n) throw std::runtime_error("LCM encode failed on " + channel);
  lcm.publish(channel, buf->data(), static_cast<unsigned>(n));
}

}  // namespace rcs_sim
