// The simulator's port to the firmware (the transport seam): sensed states
// out, commands in. One implementation per transport: LcmPort (ARM_STATE,
// ARM_COMMAND / TENDON_COMMAND; lcm_port.hpp) and CanPort (the drives' and
// encoders' frames of the DBC; can_port.hpp). The loops see only this.
//
// What is bad is the port's to judge and count (a command that does not
// decode, or that the plant must not integrate); what is late is the loop's
// (it knows which state's answer it awaits and on which clock).
#pragma once

#include <cstdint>
#include <functional>

#include "faults.hpp"  // StateSample
#include "rcs/serial_link.hpp"

namespace rcs_sim {

struct PortCounters {
  int64_t received = 0;      // commands that arrived (LCM: every message; CAN: every complete frame set)
  int64_t rejected = 0;      // of those, never integrated: undecodable (LCM), wrong size or mode, not
                             // finite, a negative tension
  int64_t malformed = 0;     // LCM: undecodable messages; CAN: frames of a wrong ID, length or FD flag
  int64_t write_errors = 0;  // CAN: frames the socket refused
  int64_t error_frames = 0;  // CAN: bus-off error frames sent (fault injection)
};

// A command that may be integrated: the inputs (n joint torques, or the 2
// tendon tensions) and the seq of the state it answers.
using CommandSink = std::function<void(const rcs::VecN& u, int64_t state_seq)>;

// Inputs the plant may integrate: all finite, and a tendon only pulls.
inline bool inputs_valid(const rcs::VecN& u, bool tendons) {
  return u.allFinite() && (!tendons || (u.array() >= 0).all());
}

// The seq that low bits name (a transport that carries seq mod modulus):
// the newest seq at or before awaited_seq with those bits.
inline int64_t seq_from_low_bits(int64_t awaited_seq, int64_t low_bits, int64_t modulus) {
  return awaited_seq - ((awaited_seq - low_bits) % modulus + modulus) % modulus;
}

class Port {
 public:
  virtual ~Port() = default;
  virtual const char* name() const = 0;  // "LCM", "CAN"
  // A descriptor that is readable when commands may be waiting (to wait on
  // the port and the telemetry's LCM together).
  virtual int fd() const = 0;
  // One sensed state to the firmware.
  virtual void send_state(const StateSample& s) = 0;
  // Whether the firmware can answer s once sent (over CAN a non-finite value
  // goes out as the signal's invalid raw value and is refused: no answer).
  virtual bool answerable(const StateSample& /*s*/) const { return true; }
  // Waits at most timeout_ms (0: never blocks) for commands, then takes all
  // that are pending: the valid ones to sink, the others counted. A transport
  // that carries only the low bits of the answered seq (CAN's STATE_ECHO)
  // names the newest state at or before awaited_seq with those bits. Returns
  // 1 if anything arrived, 0 on timeout, -1 if the transport failed.
  virtual int receive(int timeout_ms, int64_t awaited_seq, const CommandSink& sink) = 0;
  // Fault injection (--inject-bus-off-at): the bus-off error frame; CAN only.
  virtual void send_bus_off() {}
  const PortCounters& counters() const { return c_; }

 protected:
  PortCounters c_;
};

}  // namespace rcs_sim
