#include "telemetry.hpp"

#include <cmath>
#include <cstdio>


namespace rcs_sim {

Telemetry::Telemetry(lcm::LCM* listen, MessageSink& out, const Options& o, const Plant& plant,
                     const SensorModel& sensor, const FaultInjector& inj, const rcs::VecN& q0, const rcs::VecN& qd0)
    : lcm_(listen), out_(out), plant_(plant), inj_(inj) {
  truth_.num_joints = plant.n();
  status_.clock_mode = o.realtime ? "realtime" : "lockstep";
  build_config(o, sensor, q0, qd0);
  if (lcm_) ctrl_config_ = lcm_subscribe(lcm_->getUnderlyingLCM(), "CTRL_CONFIG", &Telemetry::on_ctrl_config, this);
  else ready_ = true;
}

void Telemetry::stop_listening() {
  if (ctrl_config_) lcm_unsubscribe(lcm_->getUnderlyingLCM(), ctrl_config_);
  ctrl_config_ = nullptr;
  lcm_ = nullptr;  // the caller may close it now
}

void Telemetry::publish_truth(const SimModel& m, const SimData& d) {
  truth_.seq = d.k;
  truth_.t_us = t_us(m, d);
  for (int i = 0; i < m.n; ++i) {
    truth_.q_rad[i] = d.q(i);
    truth_.qd_rad_s[i] = d.qd(i);
    truth_.tau_applied_nm[i] = d.tau_applied(i);
  }
  publish_message(out_, "ARM_TRUTH", truth_, &buf_);
}

void Telemetry::publish_config(int64_t t_us) {
  config_.t_us = t_us;
  publish_message(out_, "PLANT_CONFIG", config_, &buf_);
}

void Telemetry::publish_status(int64_t t_us, const RunCounts& c, bool done) {
  status_.seq = status_seq_++;
  status_.t_us = t_us;
  status_.steps = c.steps;
  status_.commands_received = c.port.received;
  status_.commands_rejected = c.port.rejected;
  status_.commands_late = c.late;
  status_.done = done ? 1 : 0;
  publish_message(out_, "SIM_STATUS", status_, &buf_);
  publish_faults(t_us, c, done);
}

void Telemetry::periodic(int64_t t_us, const RunCounts& c) {
  if (t_us >= next_status_us_) {
    publish_status(t_us, c, false);
    while (next_status_us_ <= t_us) next_status_us_ += 100000;
  }
  if (t_us >= next_config_us_) {
    publish_config(t_us);
    while (next_config_us_ <= t_us) next_config_us_ += 1000000;
  }
}

// SIM_FAULTS: a param set of kind "injection", only when something is injected.
void Telemetry::publish_faults(int64_t t_us, const RunCounts& rc, bool done) {
  if (!inj_.active()) return;
  const FaultCounts& c = inj_.counts();
  faults_.source = "simulator";
  faults_.robot = plant_.robot();
  faults_.kind = "injection";
  faults_.t_us = t_us;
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
  add("ticks_without_state", rc.no_state_ticks);
  add("can_error_frames", rc.port.error_frames);
  add("can_write_errors", rc.port.write_errors);
  add("payload_kg", plant_.payload_kg());
  add("done", done ? 1 : 0);
  faults_.num_params = static_cast<int32_t>(faults_.names.size());
  publish_message(out_, "SIM_FAULTS", faults_, &buf_);
}

// PLANT_CONFIG: the plant's and the sensors' parameters, the run's options.
void Telemetry::build_config(const Options& o, const SensorModel& sensor, const rcs::VecN& q0,
                             const rcs::VecN& qd0) {
  config_.source = "simulator";
  config_.robot = plant_.robot();
  config_.kind = "plant";
  auto add = [&](const std::string& name, double v) {
    config_.names.push_back(name);
    config_.values.push_back(v);
  };
  Params params;
  plant_.describe(&params);
  sensor.describe(&params);
  for (const auto& kv : params) add(kv.first, kv.second);
  const rcs::StepRule rule = run_integrator(o, plant_);
  add("integrator_tsit5", rule == rcs::StepRule::Tsit5 ? 1 : 0);
  add("substeps", run_substeps(o, plant_));
  add("accel_calls_per_tick", rcs::accel_calls_per_step(rule) * run_substeps(o, plant_));
  add("period_us", static_cast<double>(o.period_us));
  add("duration_s", o.duration);
  add("clock_realtime", o.realtime ? 1 : 0);
  const int n = plant_.n();
  for (int i = 0; i < n; ++i) add("q0_rad_" + std::to_string(i + 1), q0(i));
  for (int i = 0; i < n; ++i) add("qd0_rad_s_" + std::to_string(i + 1), qd0(i));
  if (inj_.active()) {  // the injection's options (-1: off)
    const FaultOptions& f = o.faults;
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

void print_summary(const Options& o, bool done, const RunCounts& c, int64_t t_us, const rcs::VecN& q,
                   const FaultInjector& inj) {
  if (o.quiet) return;
  std::fprintf(stderr,
               "rcs-sim: %s %s: steps=%lld t=%.3f s commands received=%lld rejected=%lld (malformed %lld) "
               "late=%lld overruns=%lld final q1=%.6f q2=%.6f rad\n",
               done ? "done" : "stopped", o.realtime ? "realtime" : "lockstep", static_cast<long long>(c.steps),
               t_us * 1e-6, static_cast<long long>(c.port.received), static_cast<long long>(c.port.rejected),
               static_cast<long long>(c.port.malformed), static_cast<long long>(c.late),
               static_cast<long long>(c.overruns), q(0), q(1));
  if (!inj.active()) return;
  const FaultCounts& f = inj.counts();
  std::fprintf(stderr,
               "rcs-sim: injected: states %lld in / %lld sent, drops %lld, duplicates %lld, reorders %lld, "
               "delayed %lld, frozen %lld, NaN %lld, silenced %lld, bus-off %lld, payload steps %lld; "
               "%lld ticks without a state\n",
               static_cast<long long>(f.states_in), static_cast<long long>(f.states_sent),
               static_cast<long long>(f.drops), static_cast<long long>(f.duplicates),
               static_cast<long long>(f.reorders), static_cast<long long>(f.delayed),
               static_cast<long long>(f.frozen), static_cast<long long>(f.nans), static_cast<long long>(f.silenced),
               static_cast<long long>(f.bus_off_events), static_cast<long long>(f.payload_steps),
               static_cast<long long>(c.no_state_ticks));
}

}  // namespace rcs_sim
