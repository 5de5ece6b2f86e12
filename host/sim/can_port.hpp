// The simulator's side of the CAN bus: it plays the drives and encoders. Frames
// are coded from firmware/can/rcs.dbc by rcs/dbc.hpp (the simulator reads the
// protocol, it does not share the firmware's codec). State frames carry
// COUNTER = seq mod 2^(the signal's bits): 16 classic, 65536 CAN FD; a
// command names the state it answers by STATE_ECHO and is complete when
// every command frame of one COUNTER value has arrived. The port to the
// firmware over CAN (port.hpp).
#pragma once

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "port.hpp"
#include "rcs/dbc.hpp"
#include "rcs/serial_link.hpp"

namespace rcs_sim {

class CanPort : public Port {
 public:
  // robot: the robot file's name (arm2, puma560*, xjoint*); n joints; tendons:
  // commands carry tensions; fd: the CAN FD frame set, else classic.
  CanPort(const std::string& iface, const std::string& dbc_path, const std::string& robot, int n, bool tendons,
          bool fd)
      : dbc_(rcs::load_dbc(dbc_path)), n_(n), tendons_(tendons), fd_(fd) {
    std::string prefix = robot.rfind("puma560", 0) == 0 ? "PUMA560" : robot.rfind("xjoint", 0) == 0 ? "XJOINT" : "ARM2";
    if (fd) {
      state_.push_back(need(prefix + "_STATE_FD_" + std::to_string(n) + "J"));
      cmd_.push_back(need(prefix + "_CMD_FD"));
    } else {
      for (int j = 1; j <= n; ++j) state_.push_back(need(prefix + "_STATE_" + std::to_string(j)));
      const int frames = tendons ? 1 : (n + 2) / 3;
      for (int k = 0; k < frames; ++k) cmd_.push_back(need(prefix + "_CMD_" + std::to_string(k)));
    }
    const rcs::DbcSignal* echo = cmd_[0]->signal("STATE_ECHO");
    echo_modulus_ = int64_t{1} << (echo ? echo->length : 4);
    fd_sock_ = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd_sock_ < 0) throw std::runtime_error("CAN: socket(PF_CAN): " + std::string(std::strerror(errno)));
    const int on = 1;
    if (fd && setsockopt(fd_sock_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0)
      throw std::runtime_error("CAN: CAN_RAW_FD_FRAMES: " + std::string(std::strerror(errno)));
    std::vector<can_filter> flt;
    for (const auto* m : cmd_) flt.push_back({m->id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
    if (setsockopt(fd_sock_, SOL_CAN_RAW, CAN_RAW_FILTER, flt.data(), static_cast<socklen_t>(flt.size() * sizeof flt[0])))
      throw std::runtime_error("CAN: filter: " + std::string(std::strerror(errno)));
    ifreq ifr{};
    std::snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", iface.c_str());
    if (ioctl(fd_sock_, SIOCGIFINDEX, &ifr) != 0)
      throw std::runtime_error("CAN: interface " + iface + ": " + std::strerror(errno));
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd_sock_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
      throw std::runtime_error("CAN: bind " + iface + ": " + std::strerror(errno));
    fcntl(fd_sock_, F_SETFL, O_NONBLOCK);
  }
  ~CanPort() override {
    if (fd_sock_ >= 0) close(fd_sock_);
  }
  const char* name() const override { return "CAN"; }
  int fd() const override { return fd_sock_; }

  void send_state(const StateSample& s) override {
    const int64_t seq = s.seq;
    const rcs::VecN &q = s.q, &qd = s.qd;
    for (std::size_t i = 0; i < state_.size(); ++i) {
      const rcs::DbcSignal* counter = state_[i]->signal("COUNTER");
      const int64_t modulus = int64_t{1} << (counter ? counter->length : 4);
      std::map<std::string, double> v{{"COUNTER", static_cast<double>(seq % modulus)}};
      if (fd_) {
        for (int j = 0; j < n_; ++j) {
          v["Q_" + std::to_string(j + 1)] = q(j);
          v["QD_" + std::to_string(j + 1)] = qd(j);
        }
      } else {
        v["Q"] = q(static_cast<int>(i));
        v["QD"] = qd(static_cast<int>(i));
      }
      // Fault injection (a NaN burst), or a value beyond the signal's range
      // (a runaway arm): a drive reports a failed sensor with the signal's
      // invalid raw value (the most negative one, fw_can.h), never a crash.
      std::vector<std::string> invalid;
      for (auto& kv : v) {
        const rcs::DbcSignal* sig = state_[i]->signal(kv.first);
        const bool in_range = sig && kv.second >= sig->min - 0.5 * sig->factor && kv.second <= sig->max + 0.5 * sig->factor;
        if (!std::isfinite(kv.second) || (sig && !in_range)) {
          invalid.push_back(kv.first);
          kv.second = 0.0;
        }
      }
      std::vector<uint8_t> data = rcs::dbc_encode(*state_[i], v);
      for (const std::string& name : invalid) set_invalid(*state_[i], name, &data);
      write_frame(*state_[i], data);
    }
  }

  // Fault injection (--inject-bus-off-at): the error frame a controller
  // reports entering bus-off with (linux/can/error.h). Receivers see it only
  // with an error mask (CAN_RAW_ERR_FILTER, candump -e); the firmware's
  // socket has none and sees the state loss.
  void send_bus_off() override {
    can_frame cf{};
    cf.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
    cf.can_dlc = CAN_ERR_DLC;
    if (write(fd_sock_, &cf, CAN_MTU) != static_cast<ssize_t>(CAN_MTU)) ++c_.write_errors;
    else ++c_.error_frames;
  }

  // A non-finite q or qd goes out as the signal's invalid raw value: the
  // firmware refuses the state and sends no answer.
  bool answerable(const StateSample& s) const override { return s.q.allFinite() && s.qd.allFinite(); }

  int receive(int timeout_ms, int64_t awaited_seq, const CommandSink& sink) override {
    pollfd p = {fd_sock_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return 0;
    drain([&](const rcs::VecN& u, int echo) {
      ++c_.received;
      if (!inputs_valid(u, tendons_)) {
        ++c_.rejected;
        return;
      }
      sink(u, seq_from_low_bits(awaited_seq, echo, echo_modulus_));
    });
    return 1;
  }

 private:
  // Reads the socket empty; on each complete command calls done(inputs, echo).
  // Counts the frames it cannot use as malformed.
  void drain(const std::function<void(const rcs::VecN&, int echo)>& done) {
    for (int i = 0; i < 4096; ++i) {
      canfd_frame cf{};
      const ssize_t r = read(fd_sock_, &cf, sizeof cf);
      if (r < 0) return;
      const rcs::DbcMessage* m = dbc_.by_id(cf.can_id & CAN_SFF_MASK);
      int which = -1;
      for (std::size_t k = 0; k < cmd_.size(); ++k)
        if (cmd_[k] == m) which = static_cast<int>(k);
      if (which < 0 || cf.len != m->length || (r == CANFD_MTU) != fd_) {
        ++c_.malformed;
        continue;
      }
      const auto v = rcs::dbc_decode(*m, cf.data, cf.len);
      const int counter = static_cast<int>(v.at("COUNTER"));
      if (!collecting_ || counter != counter_) {
        collecting_ = true;
        counter_ = counter;
        mask_ = 0;
        inputs_ = rcs::VecN::Zero(tendons_ ? 2 : n_);
      }
      mask_ |= 1u << which;
      echo_ = static_cast<int>(v.at("STATE_ECHO"));
      for (const auto& kv : v) {
        const std::string& name = kv.first;
        const std::string base = tendons_ ? "TENSION_" : "TAU_";
        if (name.rfind(base, 0) == 0) inputs_(std::stoi(name.substr(base.size())) - 1) = kv.second;
      }
      if (mask_ == (1u << cmd_.size()) - 1) {
        collecting_ = false;
        done(inputs_, echo_);
      }
    }
  }

  static void set_invalid(const rcs::DbcMessage& m, const std::string& name, std::vector<uint8_t>* data) {
    const rcs::DbcSignal* sig = m.signal(name);
    if (!sig) return;
    const uint64_t bits = 1ULL << (sig->length - 1);   // two's complement minimum
    for (int b = 0; b < sig->length; ++b) {
      uint8_t& byte = (*data)[(sig->start + b) / 8];
      const uint8_t mask = static_cast<uint8_t>(1u << ((sig->start + b) % 8));
      byte = static_cast<uint8_t>((bits >> b & 1) ? (byte | mask) : (byte & ~mask));
    }
  }
  const rcs::DbcMessage* need(const std::string& name) const {
    const rcs::DbcMessage* m = dbc_.by_name(name);
    if (!m) throw std::runtime_error("CAN: the DBC has no message " + name);
    return m;
  }
  void write_frame(const rcs::DbcMessage& m, const std::vector<uint8_t>& data) {
    canfd_frame cf{};
    cf.can_id = m.id;
    cf.len = static_cast<uint8_t>(data.size());
    if (fd_) cf.flags = CANFD_BRS;
    std::memcpy(cf.data, data.data(), data.size());
    const std::size_t mtu = fd_ ? CANFD_MTU : CAN_MTU;
    if (write(fd_sock_, &cf, mtu) != static_cast<ssize_t>(mtu)) ++c_.write_errors;
  }

  rcs::Dbc dbc_;
  int n_;
  bool tendons_, fd_;
  std::vector<const rcs::DbcMessage*> state_, cmd_;
  int fd_sock_ = -1;
  bool collecting_ = false;
  int counter_ = 0, echo_ = 0;
  int64_t echo_modulus_ = 16;
  uint32_t mask_ = 0;
  rcs::VecN inputs_;
};

}  // namespace rcs_sim
