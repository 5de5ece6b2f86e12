// The simulator's loops: lockstep (the plant waits for the answer to state k)
// and realtime (absolute CLOCK_MONOTONIC deadlines), the plant step (RK4 over
// one period, the held command), fault injection on the state channel, and
// the telemetry (ARM_STATE / ARM_TRUTH, SIM_STATUS, PLANT_CONFIG, SIM_FAULTS).
#include "sim_loop.hpp"

#include <poll.h>
#include <sys/prctl.h>
#include <time.h>

#include <Eigen/Core>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "can_port.hpp"
#include "faults.hpp"
#include "rcs/arm_command_t.hpp"
#include "rcs/arm_state_t.hpp"
#include "rcs/integrator.hpp"
#include "rcs/param_set_t.hpp"
#include "rcs/sim_status_t.hpp"
#include "rcs/tendon_command_t.hpp"

namespace rcs_sim {

volatile sig_atomic_t g_stop = 0;

namespace {

using rcs::VecN;

int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

void sleep_until_ns(int64_t t) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(t / 1000000000LL);
  ts.tv_nsec = static_cast<long>(t % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {
  }
}

const std::string kChState = "ARM_STATE", kChTruth = "ARM_TRUTH", kChCommand = "ARM_COMMAND",
                  kChStatus = "SIM_STATUS", kChConfig = "PLANT_CONFIG", kChCtrlConfig = "CTRL_CONFIG",
                  kChFaults = "SIM_FAULTS";  // fault injection counts (param_set_t, kind "injection")


class Sim {
 public:
  Sim(const Options& o, Plant& plant, const VecN& q0, const VecN& qd0, lcm::LCM& lcm)
      : o_(o), plant_(plant), n_(plant.n()), lcm_(lcm), q_(q0), qd_(qd0), q0_(q0), qd0_(qd0), sensor_(o.sensor, n_),
        inj_(o.faults, o.period_us) {
    n_steps_ = static_cast<int64_t>(std::ceil(o.duration * 1e6 / o.period_us - 1e-9));
    dt_ = o.period_us * 1e-6;
    m_ = plant.num_inputs();
    tau_hold_ = answer_ = newest_ = VecN::Zero(m_);
    tau_applied_ = VecN::Zero(n_);
    state_.num_joints = n_;
    status_.clock_mode = o.realtime ? "realtime" : "lockstep";
    build_config();
    if (o.transport == "can") {
      can_ = std::make_unique<rcs_sim::CanPort>(o.iface, o.dbc, plant.robot(), n_, plant.tendon_driven(),
                                                o.can_variant == "fd");
    } else if (plant.tendon_driven()) {
      lcm_.subscribe("TENDON_COMMAND", &Sim::on_tendon_command, this);
    } else {
      lcm_.subscribe(kChCommand, &Sim::on_command, this);
    }
    lcm_.subscribe(kChCtrlConfig, &Sim::on_ctrl_config, this);
  }

  int run() {
    publish_config();
    if (!wait_ready()) {
      if (g_stop) return finish(kError, "interrupted");
      char why[96];
      std::snprintf(why, sizeof why, "no controller on CTRL_CONFIG within %g s", o_.wait_ready);
      return finish(kNoController, why);
    }
    publish_state(true);
    periodic();
    return o_.realtime ? run_realtime() : run_lockstep();
  }

 private:
  // Any message on CTRL_CONFIG means the firmware is up.
  void on_ctrl_config(const lcm::ReceiveBuffer*, const std::string&) { ready_ = true; }

  // Decoded by hand so a malformed message is counted, not fatal.
  void on_command(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    ++received_;
    rcs::arm_command_t c{};
    if (c.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) {
      ++malformed_;
      ++rejected_;
      return;
    }
    bool ok = c.num_joints == n_ && (c.mode == rcs::arm_command_t::MODE_TORQUE || c.mode == rcs::arm_command_t::MODE_SAFE);
    for (double t : c.tau_nm) ok = ok && std::isfinite(t);  // all 7: a NaN anywhere means a broken sender
    if (!ok) {
      ++rejected_;
      return;
    }
    accept(Eigen::Map<const Eigen::VectorXd>(c.tau_nm, n_), c.state_seq);
  }

  // Tendons only pull: a negative commanded tension is refused (counted,
  // never integrated), as is any non-finite one.
  void on_tendon_command(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    ++received_;
    rcs::tendon_command_t c{};
    if (c.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) {
      ++malformed_;
      ++rejected_;
      return;
    }
    bool ok = c.num_tendons == 2 &&
              (c.mode == rcs::tendon_command_t::MODE_TENSION || c.mode == rcs::tendon_command_t::MODE_SAFE);
    for (double f : c.tension_n) ok = ok && std::isfinite(f);
    ok = ok && c.tension_n[0] >= 0.0 && c.tension_n[1] >= 0.0;
    if (!ok) {
      ++rejected_;
      return;
    }
    accept(Eigen::Map<const Eigen::VectorXd>(c.tension_n, 2), c.state_seq);
  }

  void accept(const VecN& tau, int64_t state_seq) {
    if (o_.realtime) {
      newest_ = tau;
      have_newest_ = true;
    } else if (state_seq == expect_seq_ && !have_answer_) {
      answer_ = tau;
      have_answer_ = true;
    } else {
      ++late_;  // answers another (older or repeated) state
    }
  }

  // Waits up to timeout_ms for LCM and (with --transport can) the CAN socket
  // and handles what arrived. Returns < 0 on an LCM failure.
  int pump(int timeout_ms) {
    if (!can_) return lcm_.handleTimeout(timeout_ms);
    pollfd p[2] = {{lcm_.getFileno(), POLLIN, 0}, {can_->fd(), POLLIN, 0}};
    if (poll(p, 2, timeout_ms) <= 0) return 0;
    if (p[0].revents & POLLIN && lcm_.handle() != 0) return -1;
    if (p[1].revents & POLLIN)
      can_->drain(
          [&](const VecN& u, int echo, bool safe) {
            ++received_;
            bool ok = u.allFinite() && (!plant_.tendon_driven() || (u.array() >= 0).all());
            if (!ok) {
              ++rejected_;
              return;
            }
            (void)safe;
            // the state it answers: the newest seq <= the one sent (k) with seq mod 16 = echo
            int64_t seq = expect_seq_ - ((expect_seq_ - echo) % 16 + 16) % 16;
            accept(u, seq);
          },
          &malformed_);
    return 1;
  }

  bool wait_ready() {
    const int64_t deadline = now_ns() + static_cast<int64_t>(o_.wait_ready * 1e9);
    while (!ready_ && !g_stop) {
      const int64_t left_ms = (deadline - now_ns()) / 1000000;
      if (left_ms <= 0) break;
      if (pump(static_cast<int>(left_ms)) < 0 && !g_stop) throw std::runtime_error("LCM receive failed");
    }
    return ready_;
  }

  int run_lockstep() {
    while (k_ < n_steps_ && !g_stop) {
      int retries = 0;
      have_answer_ = false;
      while (expecting_ && !have_answer_ && !g_stop) {  // (injection: no state sent, no answer awaited)
        const int64_t deadline = now_ns() + 200000000LL;  // 200 ms of wall time
        while (!have_answer_ && !g_stop) {
          const int64_t left_ms = (deadline - now_ns() + 999999) / 1000000;
          if (left_ms <= 0) break;
          if (pump(static_cast<int>(left_ms)) < 0 && !g_stop)
            throw std::runtime_error("LCM receive failed");
        }
        if (have_answer_ || g_stop) break;
        ++late_;
        if (retries == 25)
          return finish(kStopped, "controller stopped answering (no ARM_COMMAND for state " + std::to_string(k_) +
                                      " after 25 retries)");
        ++retries;
        publish_state(false);  // the firmware may have missed it
      }
      if (g_stop) break;
      if (have_answer_) tau_hold_ = answer_;
      step();
      publish_state(true);
      periodic();
    }
    return g_stop ? finish(kError, "interrupted") : finish(kOk, "");
  }

  int run_realtime() {
    // The default 50 us timer slack of a normal thread would delay every tick.
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    const int64_t t0 = now_ns(), period_ns = o_.period_us * 1000LL;
    while (k_ < n_steps_ && !g_stop) {
      int handled;
      while ((handled = pump(0)) > 0) {
      }
      if (handled < 0 && !g_stop) throw std::runtime_error("LCM receive failed");
      if (have_newest_) {
        tau_hold_ = newest_;
        have_newest_ = false;
      } else if (k_ > 0) {
        ++late_;  // no new command this period: the previous one is held
      }
      step();
      const int64_t deadline = t0 + k_ * period_ns;
      if (now_ns() >= deadline + period_ns) {  // missed by a whole period: skip to the next deadline
        ++overruns_;                           // (the plant keeps moving; state k is not published)
        periodic();
        continue;
      }
      sleep_until_ns(deadline);
      publish_state(true);
      periodic();
    }
    return g_stop ? finish(kError, "interrupted") : finish(kOk, "");
  }

  // One period with the held torque; d(t) at every RK4 stage time.
  void step() {
    if (inj_.take_payload_step(k_)) plant_.set_payload(o_.faults.payload_step_kg);  // --inject-payload-step-*
    const VecN tau = tau_hold_;
    auto accel = [&](double t, const VecN& q, const VecN& qd) -> VecN { return plant_.accel(t, q, qd, tau); };
    const VecN q_start = q_;
    rcs::rk4_integrate(q_, qd_, k_ * dt_, dt_, o_.substeps, accel);
    tau_applied_ = plant_.joint_torque(q_start, tau);
    ++k_;
    ++steps_;
  }

  int64_t t_us() const { return k_ * o_.period_us; }

  template <class Msg>
  void publish(const std::string& channel, const Msg& m) {
    const int n = m.getEncodedSize();
    if (buf_.size() < static_cast<std::size_t>(n)) buf_.resize(n);
    if (m.encode(buf_.data(), 0, n) != n) throw std::runtime_error("LCM encode failed on " + channel);
    lcm_.publish(channel, buf_.data(), static_cast<unsigned>(n));
  }

  // ARM_STATE is the sensed state (sensor model), ARM_TRUTH the exact one.
  // Republished states (lockstep retries, truth = false) skip ARM_TRUTH and
  // repeat the same sensed sample, so a retry draws no new noise.
  void publish_state(bool truth) {
    if (truth) sensor_.sense(q_, qd_, tau_applied_, &q_sensed_, &qd_sensed_, &tau_sensed_);
    if (!inj_.active()) {
      expect_seq_ = k_;
      send_sensed(k_, t_us(), q_sensed_, qd_sensed_, tau_sensed_);
    } else if (truth) {
      inject_and_send();
    } else if (expecting_) {  // a lockstep retry: the state waited for, again
      send_sensed(expected_.seq, expected_.t_us, expected_.q, expected_.qd, expected_.tau);
    }
    if (!truth) return;
    state_.seq = k_;
    state_.t_us = t_us();
    for (int i = 0; i < n_; ++i) {
      state_.q_rad[i] = q_(i);
      state_.qd_rad_s[i] = qd_(i);
      state_.tau_applied_nm[i] = tau_applied_(i);
    }
    publish(kChTruth, state_);
  }

  // One sensed state to the firmware: ARM_STATE, or the drives' encoder frames over CAN.
  void send_sensed(int64_t seq, int64_t t, const VecN& q, const VecN& qd, const VecN& tau) {
    state_.seq = seq;
    state_.t_us = t;
    for (int i = 0; i < n_; ++i) {
      state_.q_rad[i] = q(i);
      state_.qd_rad_s[i] = qd(i);
      state_.tau_applied_nm[i] = tau(i);
    }
    if (can_) can_->send_state(seq, q, qd);
    else publish(kChState, state_);
  }

  // ---- fault injection (faults.hpp): the sensed state of tick k through the
  // injector; lockstep then waits for the answer to the newest state sent, if
  // one newer than all before went out and the firmware can take it (over CAN
  // a NaN is an invalid raw value, refused: no answer comes).
  void inject_and_send() {
    rcs_sim::StateSample smp;
    smp.seq = k_;
    smp.t_us = t_us();
    smp.q = q_sensed_;
    smp.qd = qd_sensed_;
    smp.tau = tau_sensed_;
    inj_.tick(smp, k_ == n_steps_, &out_);
    if (inj_.silence_started_now() && can_ && !std::isnan(o_.faults.bus_off_at_s)) can_->send_bus_off();
    expecting_ = false;
    for (const auto& x : out_) {
      send_sensed(x.seq, x.t_us, x.q, x.qd, x.tau);
      const bool usable = !can_ || (x.q.allFinite() && x.qd.allFinite());
      if (x.seq > max_sent_seq_) {
        max_sent_seq_ = x.seq;
        if (usable) {
          expected_ = x;
          expect_seq_ = x.seq;
          expecting_ = true;
        }
      }
    }
    if (!expecting_) ++no_state_ticks_;
  }

  void publish_faults(bool done) {
    if (!inj_.active()) return;
    const rcs_sim::FaultCounts& c = inj_.counts();
    faults_.source = "simulator";
    faults_.robot = plant_.robot();
    faults_.kind = "injection";
    faults_.t_us = t_us();
    faults_.names.clear();
    faults_.values.clear();
    auto add = [&](const char* name, double v) {
      faults_.names.push_back(name);
      faults_.values.push_back(v);
    };
    add("states_in", c.states_in);
    add("states_sent", c.states_sent);
    add("injected_drops", c.drops);
    add("injected_duplicates", c.duplicates);
    add("injected_reorders", c.reorders);
    add("injected_delayed", c.delayed);
    add("injected_frozen", c.frozen);
    add("injected_nans", c.nans);
    add("injected_silenced", c.silenced);
    add("injected_bus_off", c.bus_off_events);
    add("injected_payload_steps", c.payload_steps);
    add("flushed_at_end", c.flushed);
    add("freeze_tick", c.freeze_tick);
    add("nan_tick", c.nan_tick);
    add("silence_tick", c.silence_tick);
    add("last_sent_before_silence", c.last_sent_before_silence);
    add("payload_step_tick", c.payload_step_tick);
    add("ticks_without_state", no_state_ticks_);
    add("can_error_frames", can_ ? can_->error_frames : 0);
    add("can_write_errors", can_ ? can_->write_errors : 0);
    add("payload_kg", plant_.payload_kg());
    add("done", done ? 1 : 0);
    faults_.num_params = static_cast<int32_t>(faults_.names.size());
    publish(kChFaults, faults_);
  }

  void publish_status(bool done) {
    status_.seq = status_seq_++;
    status_.t_us = t_us();
    status_.steps = steps_;
    status_.commands_received = received_;
    status_.commands_rejected = rejected_;
    status_.commands_late = late_;
    status_.done = done ? 1 : 0;
    publish(kChStatus, status_);
    publish_faults(done);
  }

  void build_config() {
    config_.source = "simulator";
    config_.robot = plant_.robot();
    config_.kind = "plant";
    auto add = [&](const std::string& name, double v) {
      config_.names.push_back(name);
      config_.values.push_back(v);
    };
    rcs_sim::Params plant;
    plant_.describe(&plant);
    sensor_.describe(&plant);
    for (const auto& kv : plant) add(kv.first, kv.second);
    add("substeps", o_.substeps);
    add("period_us", static_cast<double>(o_.period_us));
    add("duration_s", o_.duration);
    add("clock_realtime", o_.realtime ? 1 : 0);
    for (int i = 0; i < n_; ++i) add("q0_rad_" + std::to_string(i + 1), q0_(i));
    for (int i = 0; i < n_; ++i) add("qd0_rad_s_" + std::to_string(i + 1), qd0_(i));
    if (inj_.active()) {  // the injection's options (-1: off)
      const rcs_sim::FaultOptions& f = o_.faults;
      auto off = [](double v) { return std::isnan(v) ? -1.0 : v; };
      add("inject_drop_p", f.drop_p);
      add("inject_duplicate_p", f.duplicate_p);
      add("inject_reorder_p", f.reorder_p);
      add("inject_delay_ticks", static_cast<double>(f.delay_ticks));
      add("inject_freeze_at_s", off(f.freeze_at_s));
      add("inject_nan_at_s", off(f.nan_at_s));
      add("inject_nan_ticks", std::isnan(f.nan_at_s) ? 0.0 : static_cast<double>(f.nan_ticks));
      add("inject_payload_step_at_s", off(f.payload_step_at_s));
      add("inject_payload_step_kg", off(f.payload_step_kg));
      add("inject_silence_at_s", off(f.silence_at_s));
      add("inject_silence_ms", std::isnan(f.silence_at_s) ? 0.0 : f.silence_ms);
      add("inject_bus_off_at_s", off(f.bus_off_at_s));
      add("inject_bus_off_ms", std::isnan(f.bus_off_at_s) ? 0.0 : f.bus_off_ms);
      add("inject_seed", static_cast<double>(f.seed));
    }
    config_.num_params = static_cast<int32_t>(config_.names.size());
  }

  void publish_config() {
    config_.t_us = t_us();
    publish(kChConfig, config_);
  }

  // SIM_STATUS every 100 ms and PLANT_CONFIG every 1 s of plant time; by
  // threshold so a skipped (overrun) tick does not drop them.
  void periodic() {
    if (t_us() >= next_status_us_) {
      publish_status(false);
      while (next_status_us_ <= t_us()) next_status_us_ += 100000;
    }
    if (t_us() >= next_config_us_) {
      publish_config();
      while (next_config_us_ <= t_us()) next_config_us_ += 1000000;
    }
  }

  int finish(int code, const std::string& why) {
    publish_status(true);
    if (!why.empty()) std::fprintf(stderr, "rcs-sim: %s\n", why.c_str());
    if (!o_.quiet)
      std::fprintf(stderr,
                   "rcs-sim: %s %s: steps=%lld t=%.3f s commands received=%lld rejected=%lld (malformed %lld) "
                   "late=%lld overruns=%lld final q1=%.6f q2=%.6f rad\n",
                   code == kOk ? "done" : "stopped", status_.clock_mode.c_str(), static_cast<long long>(steps_),
                   t_us() * 1e-6, static_cast<long long>(received_), static_cast<long long>(rejected_),
                   static_cast<long long>(malformed_), static_cast<long long>(late_),
                   static_cast<long long>(overruns_), q_(0), q_(1));
    if (!o_.quiet && inj_.active()) {
      const rcs_sim::FaultCounts& c = inj_.counts();
      std::fprintf(stderr,
                   "rcs-sim: injected: states %lld in / %lld sent, drops %lld, duplicates %lld, reorders %lld, "
                   "delayed %lld, frozen %lld, NaN %lld, silenced %lld, bus-off %lld, payload steps %lld; "
                   "%lld ticks without a state\n",
                   static_cast<long long>(c.states_in), static_cast<long long>(c.states_sent),
                   static_cast<long long>(c.drops), static_cast<long long>(c.duplicates),
                   static_cast<long long>(c.reorders), static_cast<long long>(c.delayed),
                   static_cast<long long>(c.frozen), static_cast<long long>(c.nans),
                   static_cast<long long>(c.silenced), static_cast<long long>(c.bus_off_events),
                   static_cast<long long>(c.payload_steps), static_cast<long long>(no_state_ticks_));
    }
    return code;
  }

  const Options& o_;
  Plant& plant_;
  const int n_;
  int m_ = 0;  // inputs
  lcm::LCM& lcm_;
  VecN q_, qd_, q0_, qd0_;
  VecN tau_hold_, tau_applied_, answer_, newest_;
  rcs_sim::SensorModel sensor_;
  VecN q_sensed_, qd_sensed_, tau_sensed_;
  bool ready_ = false, have_answer_ = false, have_newest_ = false;
  int64_t k_ = 0, n_steps_ = 0;
  double dt_ = 1e-3;
  int64_t received_ = 0, rejected_ = 0, malformed_ = 0, late_ = 0, overruns_ = 0, steps_ = 0, status_seq_ = 0;
  int64_t next_status_us_ = 0, next_config_us_ = 1000000;
  rcs::arm_state_t state_{};
  rcs::sim_status_t status_{};
  rcs::param_set_t config_{};
  std::unique_ptr<rcs_sim::CanPort> can_;
  std::vector<uint8_t> buf_;
  // fault injection (faults.hpp)
  rcs_sim::FaultInjector inj_;
  std::vector<rcs_sim::StateSample> out_;
  rcs_sim::StateSample expected_;   // lockstep: the state whose answer is awaited
  bool expecting_ = true;
  int64_t expect_seq_ = 0, max_sent_seq_ = -1, no_state_ticks_ = 0;
  rcs::param_set_t faults_{};
};

}  // namespace

int run_sim(const Options& o, Plant& plant, const VecN& q0, const VecN& qd0, lcm::LCM& lcm) {
  Sim sim(o, plant, q0, qd0, lcm);
  return sim.run();
}

}  // namespace rcs_sim
