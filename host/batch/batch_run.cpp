#include "batch_run.hpp"

#include <time.h>

#include <cstdio>
#include <string>

#include "batch_port.hpp"
#include "faults.hpp"
#include "plant_step.hpp"
#include "telemetry.hpp"

namespace rcs_batch {

namespace {

using rcs::VecN;
using namespace rcs_sim;

int64_t now_ns(clockid_t clock = CLOCK_MONOTONIC) {
  timespec ts;
  clock_gettime(clock, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

// A clock that reads only when profiling: the time since the last lap into *sum.
struct Laps {
  bool on;
  int64_t t = 0;
  void lap(int64_t* sum) {
    if (!on) return;
    const int64_t now = now_ns();
    *sum += now - t;
    t = now;
  }
};

// The simulator's half: what rcs-sim's Run holds (sim_loop.cpp).
struct Sim {
  Sim(const Options& opt, Plant& p, const VecN& q0, const VecN& qd0, LogWriter& log)
      : o(opt), plant(p), m(make_sim_model(opt, p)), d(make_sim_data(m, q0, qd0)), sensor(opt.sensor, m.n),
        inj(opt.faults, opt.period_us), out(log), tel(nullptr, out, opt, p, sensor, inj, q0, qd0),
        port(log, p.n(), p.tendon_driven()) {}
  const Options& o;
  Plant& plant;
  const SimModel m;
  SimData d;
  SensorModel sensor;
  FaultInjector inj;
  LogSink out;
  Telemetry tel;
  BatchPort port;
  RunCounts counts;
  VecN answer;
  bool have_answer = false;
};

const RunCounts& tally(Sim& s) {
  s.counts.steps = s.d.k;
  s.counts.port = s.port.counters();
  return s.counts;
}

// State k: the sensors' sample to the firmware, the exact one to ARM_TRUTH;
// the periodic telemetry (rcs-sim's send_state and periodic).
void send_state(Sim& s) {
  sense(s.sensor, &s.d);
  s.port.send_state(sensed_sample(s.m, s.d));
  s.tel.publish_truth(s.m, s.d);
  s.tel.periodic(t_us(s.m, s.d), tally(s));
}

// The answer to state k, if the firmware sent one; others are late.
void take_answer(Sim& s) {
  s.have_answer = false;
  const CommandSink sink = [&s](const VecN& u, int64_t seq) {
    if (seq == s.d.k && !s.have_answer) {
      s.answer = u;
      s.have_answer = true;
    } else {
      ++s.counts.late;
    }
  };
  s.port.receive(0, s.d.k, sink);
}

int finish(Sim& s, int code, const std::string& why) {
  s.tel.publish_status(t_us(s.m, s.d), tally(s), true);
  if (!why.empty()) std::fprintf(stderr, "rcs-sim: %s\n", why.c_str());
  print_summary(s.o, code == kOk, s.counts, t_us(s.m, s.d), s.d.q, s.inj);
  return code;
}

// The firmware's tick on the newest state; none came: as rcs-fw's lockstep
// loop on a timeout, the stale-state fault latched and answered once.
bool firmware_tick(fw_app* a) {
  fw_state st;
  if (a->port.poll_state(&a->port, &st, 0)) return fw_app_tick(a, &st, fw_app_now_ns()) != 0;
  fw_ctrl_fault(&a->s.data, FW_FAULT_STALE_STATE);
  fw_app_tick(a, nullptr, fw_app_now_ns());
  return true;
}

// CTRL_CONFIG and CTRL_STATUS, as rcs-fw publishes them before its first
// state (once here: it waits for nothing) and at the end of its run.
void firmware_config_status(fw_app* a) {
  fw_app_publish_config(a);
  fw_app_publish_status(a);
}

}  // namespace

BatchResult run_batch(fw_app* a, const Options& o, Plant& plant, const VecN& q0, const VecN& qd0, LogWriter& log,
                      TickCosts* costs, bool sections) {
  Sim s(o, plant, q0, qd0, log);
  fw_lcm_open_sink(&BatchPort::on_firmware_message, &s.port, a->s.model.n, &a->port);
  s.tel.publish_config(0);
  firmware_config_status(a);
  send_state(s);
  Laps laps{costs != nullptr && sections};
  TickCosts sum;
  if (laps.on) log.time_into(&sum.log_ns);
  const int64_t t0 = now_ns(), cpu0 = now_ns(CLOCK_PROCESS_CPUTIME_ID);
  laps.t = t0;
  bool fw_done = false;
  int code = kOk;
  std::string why;
  for (;;) {
    if (!fw_done) fw_done = firmware_tick(a);
    laps.lap(&sum.fw_ns);
    if (s.d.k >= s.m.n_steps) break;
    take_answer(s);
    laps.lap(&sum.command_ns);
    if (!s.have_answer) {
      code = kStopped;
      why = "controller stopped answering (no ARM_COMMAND for state " + std::to_string(s.d.k) + ")";
      break;
    }
    s.d.u_hold = s.answer;
    step_plant(s.m, s.plant, s.inj, &s.d);
    laps.lap(&sum.plant_ns);
    send_state(s);
    laps.lap(&sum.state_ns);
  }
  sum.total_ns = now_ns() - t0;
  sum.cpu_ns = now_ns(CLOCK_PROCESS_CPUTIME_ID) - cpu0;
  log.time_into(nullptr);
  sum.ticks = s.d.k;
  BatchResult r;
  r.sim_code = finish(s, code, why);
  firmware_config_status(a);
  fw_lcm_close();
  r.fw_fault = a->s.data.state == FW_RUN_FAULT;
  r.steps = s.d.k;
  if (costs) *costs = sum;
  return r;
}

}  // namespace rcs_batch
