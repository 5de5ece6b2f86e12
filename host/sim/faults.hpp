// Fault injection on the plant's outgoing state channel (rcs-sim --inject-*),
// over LCM and CAN alike. Only the sensed state the firmware receives is
// faulted: ARM_TRUTH stays complete and exact (the ground truth of the run).
//
// Every plant tick k the simulator hands the injector its fresh sensed
// sample; the injector returns the samples to transmit now, in order:
//   1. sensor faults  freeze (from --inject-freeze-at S the sensed q/qd keep
//                     the values of the first tick at or after S, seq and t
//                     go on: a frozen encoder); NaN burst (from
//                     --inject-nan-at S, --inject-nan-ticks N samples with
//                     q = NaN)
//   2. silence        --inject-silence-at S --inject-silence-ms D, and the CAN
//                     bus-off (--inject-bus-off-at/--inject-bus-off-ms): no
//                     state is transmitted while plant time is in [S, S + D)
//   3. drop           each sample with probability P (--inject-drop)
//   4. reorder        with probability P a sample is held and sent right
//                     after the next one (--inject-reorder): a swap
//   5. delay          samples leave N ticks after they were taken
//                     (--inject-delay-ticks)
//   6. duplicate      with probability P a sample is sent twice (--inject-duplicate)
// The final state of a run (plant tick n_steps) flushes the pipeline (every
// held or delayed sample, then the final one, never dropped), so a lockstep
// firmware always sees the end of the run.
//
// One std::mt19937_64 seeded by --inject-seed (default 1), separate from the
// sensor model's --seed: a run is reproducible and adding sensor noise does
// not change which states are dropped. A probability of 0 draws nothing.
#pragma once

#include <cmath>
#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "rcs/serial_link.hpp"  // rcs::VecN

namespace rcs_sim {

struct FaultOptions {
  double drop_p = 0, duplicate_p = 0, reorder_p = 0;
  long delay_ticks = 0;
  double freeze_at_s = NAN;
  double nan_at_s = NAN;
  long nan_ticks = 1;
  double payload_step_at_s = NAN, payload_step_kg = NAN;
  double silence_at_s = NAN, silence_ms = 0;
  double bus_off_at_s = NAN, bus_off_ms = 0;  // CAN only
  unsigned long long seed = 1;
  bool any() const {
    return drop_p > 0 || duplicate_p > 0 || reorder_p > 0 || delay_ticks > 0 || !std::isnan(freeze_at_s) ||
           !std::isnan(nan_at_s) || !std::isnan(payload_step_at_s) || !std::isnan(silence_at_s) ||
           !std::isnan(bus_off_at_s);
  }
};

// What the log must say was done (SIM_FAULTS, and the simulator's summary line).
struct FaultCounts {
  int64_t states_in = 0;        // samples handed to the injector
  int64_t states_sent = 0;      // transmissions (duplicates included)
  int64_t drops = 0, duplicates = 0, reorders = 0, delayed = 0;
  int64_t frozen = 0, nans = 0, silenced = 0;
  int64_t bus_off_events = 0, payload_steps = 0;
  int64_t flushed = 0;          // held or delayed samples sent by the final flush
  // plant tick of the first event of each timed fault (-1: none yet)
  int64_t freeze_tick = -1, nan_tick = -1, silence_tick = -1, payload_step_tick = -1;
  int64_t last_sent_before_silence = -1;   // seq of the last sample sent before the silence began
};

struct StateSample {
  int64_t seq = 0, t_us = 0;
  rcs::VecN q, qd, tau;
};

class FaultInjector {
 public:
  FaultInjector(const FaultOptions& o, int64_t period_us) : o_(o), period_us_(period_us), rng_(o.seed) {}

  const FaultOptions& options() const { return o_; }
  const FaultCounts& counts() const { return c_; }
  bool active() const { return o_.any(); }

  // True from the first tick at or after the payload step time on (once: the
  // caller steps the plant when it returns true the first time: see take_payload_step).
  bool take_payload_step(int64_t k) {
    if (std::isnan(o_.payload_step_at_s) || c_.payload_steps > 0) return false;
    if (static_cast<double>(k * period_us_) < o_.payload_step_at_s * 1e6 - 1e-3) return false;
    ++c_.payload_steps;
    c_.payload_step_tick = k;
    return true;
  }

  // True at the tick the silence (or bus-off) starts: the caller writes the
  // CAN error frame then.
  bool silence_started_now() const { return silence_started_now_; }

  // One plant tick: s is the fresh sensed sample of tick s.seq; appends what
  // to transmit now. final_tick: flush everything held (see the header).
  void tick(StateSample s, bool final_tick, std::vector<StateSample>* out) {
    out->clear();
    silence_started_now_ = false;
    ++c_.states_in;
    const double t = static_cast<double>(s.t_us) * 1e-6;
    // 1. sensor faults
    if (!std::isnan(o_.freeze_at_s) && t >= o_.freeze_at_s - 1e-9) {
      if (c_.freeze_tick < 0) {
        c_.freeze_tick = s.seq;
        frozen_q_ = s.q;
        frozen_qd_ = s.qd;
      }
      s.q = frozen_q_;
      s.qd = frozen_qd_;
      ++c_.frozen;
    }
    if (!std::isnan(o_.nan_at_s) && t >= o_.nan_at_s - 1e-9 && nan_left_ != 0) {
      if (c_.nan_tick < 0) {
        c_.nan_tick = s.seq;
        nan_left_ = o_.nan_ticks;
      }
      s.q.setConstant(NAN);
      ++c_.nans;
      --nan_left_;
    }
    // 2. silence / bus-off
    const double at = !std::isnan(o_.silence_at_s) ? o_.silence_at_s : o_.bus_off_at_s;
    const double ms = !std::isnan(o_.silence_at_s) ? o_.silence_ms : o_.bus_off_ms;
    // from the first tick at or after S (a realtime plant may skip ticks on an
    // overrun) for D ms
    if (!std::isnan(at) && t >= at - 1e-9 && std::isnan(silence_t0_)) silence_t0_ = t;
    const bool silent = !std::isnan(silence_t0_) && t < silence_t0_ + ms * 1e-3 - 1e-9;
    if (silent && c_.silence_tick < 0) {
      c_.silence_tick = s.seq;
      c_.last_sent_before_silence = last_sent_seq_;
      silence_started_now_ = true;
      if (std::isnan(o_.silence_at_s)) ++c_.bus_off_events;   // the CAN bus-off (the caller writes the error frame)
    }
    if (final_tick) {
      flush(s, out);
      return;
    }
    if (silent) {
      ++c_.silenced;
      release(s.seq, out);   // nothing leaves while the bus is silent: delayed ones wait
      return;
    }
    // 3. drop
    if (o_.drop_p > 0 && uniform() < o_.drop_p) {
      ++c_.drops;
      release(s.seq, out);
      return;
    }
    // 4. reorder: hold this one, send it after the next
    if (have_held_) {
      have_held_ = false;
      enqueue(s);
      enqueue(held_);
    } else if (o_.reorder_p > 0 && uniform() < o_.reorder_p) {
      ++c_.reorders;
      held_ = s;
      have_held_ = true;
    } else {
      enqueue(s);
    }
    // 5. delay
    release(s.seq, out);
  }

 private:
  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }

  void enqueue(const StateSample& s) {
    if (o_.delay_ticks > 0) ++c_.delayed;
    queue_.emplace_back(s.seq + o_.delay_ticks, s);
  }

  // Sends the queued samples due at tick k (6. duplicates).
  void release(int64_t k, std::vector<StateSample>* out) {
    while (!queue_.empty() && queue_.front().first <= k) {
      emit(queue_.front().second, out, true);
      queue_.pop_front();
    }
  }

  void emit(const StateSample& s, std::vector<StateSample>* out, bool may_duplicate) {
    out->push_back(s);
    ++c_.states_sent;
    last_sent_seq_ = s.seq;
    if (may_duplicate && o_.duplicate_p > 0 && uniform() < o_.duplicate_p) {
      out->push_back(s);
      ++c_.states_sent;
      ++c_.duplicates;
    }
  }

  void flush(const StateSample& s, std::vector<StateSample>* out) {
    for (auto& q : queue_) {
      emit(q.second, out, false);
      ++c_.flushed;
    }
    queue_.clear();
    if (have_held_) {
      emit(held_, out, false);
      ++c_.flushed;
      have_held_ = false;
    }
    emit(s, out, false);
  }

  FaultOptions o_;
  int64_t period_us_;
  std::mt19937_64 rng_;
  FaultCounts c_;
  rcs::VecN frozen_q_, frozen_qd_;
  long nan_left_ = -1;   // -1: the burst has not begun
  double silence_t0_ = NAN;   // plant time the silence began
  bool have_held_ = false, silence_started_now_ = false;
  StateSample held_;
  std::deque<std::pair<int64_t, StateSample>> queue_;
  int64_t last_sent_seq_ = -1;
};

}  // namespace rcs_sim
