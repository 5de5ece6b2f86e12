#include "lcm_port.hpp"

#include <poll.h>

#include <Eigen/Core>
#include <chrono>
#include <cstring>
#include <iterator>
#include <stdexcept>

#include "lcm_publish.hpp"
#include "rcs/arm_command_t.hpp"
#include "rcs/tendon_command_t.hpp"

namespace rcs_sim {

// On a udpm:// URL (LCM's default) the commands come in through udpm_rx:
// liblcm 1.3.1 would give the subscribing instance a receive thread that wakes
// on every message of the group and hands each to handle() through a pipe.
// The LCM instance then only publishes. Other providers subscribe.
LcmPort::LcmPort(const std::string& url, int n, bool tendons, int spin_us)
    : lcm_(url), tendons_(tendons), n_(n), spin_us_(spin_us) {
  if (!lcm_.good()) throw std::runtime_error("cannot open LCM for the port (url '" + url + "')");
  state_.num_joints = n;
  if (udpm_rx_handles(url.c_str())) {
    char why[160];
    rx_ = udpm_rx_open(url.c_str(), why, sizeof why);
    if (!rx_) throw std::runtime_error(std::string("cannot open LCM for the port: ") + why);
    // the kernel drops the group's other messages (the simulator's own
    // included) before they wake this process
    const char* const heard[] = {tendons ? "TENDON_COMMAND" : "ARM_COMMAND"};
    if (udpm_rx_keep(rx_, heard, 1, why, sizeof why) != 0)
      throw std::runtime_error(std::string("cannot open LCM for the port: ") + why);
    return;
  }
  // LCM's C subscription: the C++ member-function one (lcm-cpp-impl.hpp,
  // LCM 1.3.1) is reported by UBSan as a member access through an invalid
  // vptr on every message; a plain trampoline with `this` is not.
  if (tendons) lcm_subscribe(lcm_.getUnderlyingLCM(), "TENDON_COMMAND", &LcmPort::on_tendon_command, this);
  else lcm_subscribe(lcm_.getUnderlyingLCM(), "ARM_COMMAND", &LcmPort::on_arm_command, this);
}

LcmPort::~LcmPort() {
  if (rx_) udpm_rx_close(rx_);
}

int LcmPort::fd() const { return rx_ ? udpm_rx_fd(rx_) : lcm_.getFileno(); }

void LcmPort::on_datagram(const char* channel, const uint8_t* data, uint32_t size, int64_t, void* self) {
  auto* p = static_cast<LcmPort*>(self);
  if (std::strcmp(channel, p->tendons_ ? "TENDON_COMMAND" : "ARM_COMMAND") != 0) return;
  ++p->taken_;
  if (p->tendons_) take_tendon_command(data, size, *p->sink_, &p->c_);
  else take_arm_command(data, size, p->n_, *p->sink_, &p->c_);
}

void LcmPort::send_state(const StateSample& s) {
  const unsigned n = encode_state(s, &state_, &buf_);
  lcm_.publish("ARM_STATE", buf_.data(), n);
}

// The first message within timeout_ms, then every one already queued. The
// messages carry the whole state seq: awaited_seq is not needed.
int LcmPort::receive(int timeout_ms, int64_t /*awaited_seq*/, const CommandSink& sink) {
  sink_ = &sink;
  if (rx_) {  // fragments pass the socket filter and wake the poll too: wait for a command
    taken_ = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    int r = spin_us_ > 0 ? udpm_rx_spin(rx_, spin_us_, &taken_, &LcmPort::on_datagram, this)
                         : udpm_rx_drain(rx_, &LcmPort::on_datagram, this);
    while (r >= 0 && taken_ == 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      pollfd p = {udpm_rx_fd(rx_), POLLIN, 0};
      if (left.count() <= 0 || poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      r = udpm_rx_drain(rx_, &LcmPort::on_datagram, this);
    }
    sink_ = nullptr;
    return r < 0 ? -1 : taken_ > 0 ? 1 : 0;
  }
  int r = lcm_.handleTimeout(timeout_ms);
  const int first = r;
  while (r > 0) r = lcm_.handleTimeout(0);
  sink_ = nullptr;
  return first < 0 || r < 0 ? -1 : first > 0 ? 1 : 0;
}

void LcmPort::on_arm_command(const lcm_recv_buf_t* rbuf, const char*, void* self) {
  auto* p = static_cast<LcmPort*>(self);
  take_arm_command(rbuf->data, rbuf->data_size, p->n_, *p->sink_, &p->c_);
}

void LcmPort::on_tendon_command(const lcm_recv_buf_t* rbuf, const char*, void* self) {
  auto* p = static_cast<LcmPort*>(self);
  take_tendon_command(rbuf->data, rbuf->data_size, *p->sink_, &p->c_);
}

unsigned encode_state(const StateSample& s, rcs::arm_state_t* m, std::vector<uint8_t>* buf) {
  m->seq = s.seq;
  m->t_us = s.t_us;
  for (int i = 0; i < m->num_joints; ++i) {
    m->q_rad[i] = s.q(i);
    m->qd_rad_s[i] = s.qd(i);
    m->tau_applied_nm[i] = s.tau(i);
  }
  return encode_message("ARM_STATE", *m, buf);
}

namespace {

// Decoded by hand so a malformed message is counted, not fatal.
template <class Msg>
bool decode_counted(const void* data, std::size_t size, Msg* m, PortCounters* c) {
  ++c->received;
  if (m->decode(data, 0, static_cast<int>(size)) >= 0) return true;
  ++c->malformed;
  ++c->rejected;
  return false;
}

void take(bool ok, const rcs::VecN& u, int64_t state_seq, const CommandSink& sink, PortCounters* c) {
  if (ok) sink(u, state_seq);
  else ++c->rejected;
}

}  // namespace

void take_arm_command(const void* data, std::size_t size, int n, const CommandSink& sink, PortCounters* counters) {
  rcs::arm_command_t c{};
  if (!decode_counted(data, size, &c, counters)) return;
  // all 7 torques finite: a NaN anywhere means a broken sender
  const bool ok = c.num_joints == n &&
                  (c.mode == rcs::arm_command_t::MODE_TORQUE || c.mode == rcs::arm_command_t::MODE_SAFE) &&
                  inputs_valid(Eigen::Map<const Eigen::VectorXd>(c.tau_nm, std::size(c.tau_nm)), false);
  take(ok, Eigen::Map<const Eigen::VectorXd>(c.tau_nm, n), c.state_seq, sink, counters);
}

// Tendons only pull: a negative commanded tension is refused (counted, never
// integrated), as is any non-finite one.
void take_tendon_command(const void* data, std::size_t size, const CommandSink& sink, PortCounters* counters) {
  rcs::tendon_command_t c{};
  if (!decode_counted(data, size, &c, counters)) return;
  const bool ok = c.num_tendons == 2 &&
                  (c.mode == rcs::tendon_command_t::MODE_TENSION || c.mode == rcs::tendon_command_t::MODE_SAFE) &&
                  Eigen::Map<const Eigen::VectorXd>(c.tension_n, std::size(c.tension_n)).allFinite() &&
                  inputs_valid(Eigen::Map<const Eigen::VectorXd>(c.tension_n, 2), true);
  take(ok, Eigen::Map<const Eigen::VectorXd>(c.tension_n, 2), c.state_seq, sink, counters);
}

}  // namespace rcs_sim
