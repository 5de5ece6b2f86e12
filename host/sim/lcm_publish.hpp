// Encodes an LCM message into a reusable buffer and publishes it: on LCM (the
// LCM port's ARM_STATE), or to a MessageSink (the telemetry's channels: LCM
// in rcs-sim, the log file of rcs-batch).
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rcs_sim {

// Where encoded messages go.
class MessageSink {
 public:
  virtual ~MessageSink() = default;
  virtual void publish(const std::string& channel, const uint8_t* data, unsigned size) = 0;
};

class LcmSink : public MessageSink {
 public:
  explicit LcmSink(lcm::LCM& lcm) : lcm_(lcm) {}
  void publish(const std::string& channel, const uint8_t* data, unsigned size) override {
    lcm_.publish(channel, data, size);
  }

 private:
  lcm::LCM& lcm_;
};

// The encoded size of m, its bytes in *buf.
template <class Msg>
unsigned encode_message(const std::string& channel, const Msg& m, std::vector<uint8_t>* buf) {
  const int n = m.getEncodedSize();
  if (buf->size() < static_cast<std::size_t>(n)) buf->resize(n);
  if (m.encode(buf->data(), 0, n) != n) throw std::runtime_error("LCM encode failed on " + channel);
  return static_cast<unsigned>(n);
}

template <class Msg>
void publish_message(lcm::LCM& lcm, const std::string& channel, const Msg& m, std::vector<uint8_t>* buf) {
  const unsigned n = encode_message(channel, m, buf);
  lcm.publish(channel, buf->data(), n);
}

template <class Msg>
void publish_message(MessageSink& out, const std::string& channel, const Msg& m, std::vector<uint8_t>* buf) {
  const unsigned n = encode_message(channel, m, buf);
  out.publish(channel, buf->data(), n);
}

}  // namespace rcs_sim
