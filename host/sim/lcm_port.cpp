#include "lcm_port.hpp"

#include <Eigen/Core>
#include <iterator>
#include <stdexcept>

#include "lcm_publish.hpp"
#include "rcs/arm_command_t.hpp"
#include "rcs/tendon_command_t.hpp"

namespace rcs_sim {

LcmPort::LcmPort(const std::string& url, int n, bool tendons) : lcm_(url), n_(n) {
  if (!lcm_.good()) throw std::runtime_error("cannot open LCM for the port (url '" + url + "')");
  state_.num_joints = n;
  // LCM's C subscription: the C++ member-function one (lcm-cpp-impl.hpp,
  // LCM 1.3.1) is reported by UBSan as a member access through an invalid
  // vptr on every message; a plain trampoline with `this` is not.
  if (tendons) lcm_subscribe(lcm_.getUnderlyingLCM(), "TENDON_COMMAND", &LcmPort::on_tendon_command, this);
  else lcm_subscribe(lcm_.getUnderlyingLCM(), "ARM_COMMAND", &LcmPort::on_arm_command, this);
}

void LcmPort::send_state(const StateSample& s) {
  const unsigned n = encode_state(s, &state_, &buf_);
  lcm_.publish("ARM_STATE", buf_.data(), n);
}

// The first message within timeout_ms, then every one already queued. The
// messages carry the whole state seq: awaited_seq is not needed.
int LcmPort::receive(int timeout_ms, int64_t /*awaited_seq*/, const CommandSink& sink) {
  sink_ = &sink;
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
