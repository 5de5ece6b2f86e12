// The simulator's loops: lockstep (the plant waits for the answer to state k)
// and realtime (absolute CLOCK_MONOTONIC deadlines), around one plant tick
// (plant_step.hpp), the exchange with the firmware through a port
// (port.hpp: LCM or CAN, picked once in open_port) with fault injection on
// the state channel (faults.hpp), and the telemetry (telemetry.hpp).
#include "sim_loop.hpp"

#include <poll.h>
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "can_port.hpp"
#include "faults.hpp"
#include "lcm_port.hpp"
#include "plant_step.hpp"
#include "port.hpp"
#include "telemetry.hpp"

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

// The one place that knows the transports.
std::unique_ptr<Port> open_port(const Options& o, const Plant& plant) {
  if (o.transport == "can")
    return std::make_unique<CanPort>(o.iface, o.dbc, plant.robot(), plant.n(), plant.tendon_driven(),
                                     o.can_variant == "fd");
  return std::make_unique<LcmPort>(o.lcm_url, plant.n(), plant.tendon_driven(), o.spin_us);
}

// The LCM instance that hears CTRL_CONFIG. Its own, closed once the firmware
// is up: LCM 1.3.1 starts a receive thread on an instance's first subscribe,
// which then wakes for every message on the group for the rest of the run,
// though nothing is subscribed (the publishing instance never starts one).
std::unique_ptr<lcm::LCM> open_listener(const Options& o) {
  auto l = std::make_unique<lcm::LCM>(o.lcm_url);
  if (!l->good()) throw std::runtime_error("cannot open LCM to hear CTRL_CONFIG");
  return l;
}

// Which state's answer the loop waits for, and the answers it holds.
struct Exchange {
  bool expecting = true;       // lockstep waits for an answer this tick (injection: not if nothing new went out)
  int64_t expect_seq = 0;      // the state whose answer counts
  StateSample expected;        // injection: that state, to send again on a lockstep retry
  int64_t max_sent_seq = -1;   // injection: the newest state sent so far
  VecN answer, newest;         // lockstep: the answer to expect_seq; realtime: the newest command
  bool have_answer = false, have_newest = false;
};

struct Run {
  Run(const Options& opt, Plant& p, const VecN& q0, const VecN& qd0, lcm::LCM& lcm)
      : o(opt), plant(p), m(make_sim_model(opt, p)), d(make_sim_data(m, q0, qd0)), sensor(opt.sensor, m.n),
        inj(opt.faults, opt.period_us), lcm_out(lcm), listen(open_listener(opt)),
        tel(listen.get(), lcm_out, opt, p, sensor, inj, q0, qd0), port(open_port(opt, p)) {}
  const Options& o;
  Plant& plant;
  const SimModel m;
  SimData d;
  SensorModel sensor;
  FaultInjector inj;
  LcmSink lcm_out;
  std::unique_ptr<lcm::LCM> listen;  // CTRL_CONFIG, until the firmware is up
  Telemetry tel;
  std::unique_ptr<Port> port;
  Exchange x;
  RunCounts counts;
  std::vector<StateSample> out;  // injection: what one tick sends
};

// ---- commands in

// A valid command from the port: in lockstep the answer to the awaited state
// or late, in realtime the newest.
void take_command(Run& r, const VecN& u, int64_t state_seq) {
  if (r.o.realtime) {
    r.x.newest = u;
    r.x.have_newest = true;
  } else if (state_seq == r.x.expect_seq && !r.x.have_answer) {
    r.x.answer = u;
    r.x.have_answer = true;
  } else {
    ++r.counts.late;  // answers another (older or repeated) state
  }
}

void receive(Run& r, int timeout_ms) {
  const CommandSink sink = [&r](const VecN& u, int64_t seq) { take_command(r, u, seq); };
  if (r.port->receive(timeout_ms, r.x.expect_seq, sink) < 0 && !g_stop)
    throw std::runtime_error(std::string(r.port->name()) + " receive failed");
}

// Before the run: CTRL_CONFIG on the telemetry's LCM, and whatever the port hears.
bool wait_ready(Run& r) {
  const int64_t deadline = now_ns() + static_cast<int64_t>(r.o.wait_ready * 1e9);
  while (!r.tel.controller_ready() && !g_stop) {
    const int64_t left_ms = (deadline - now_ns()) / 1000000;
    if (left_ms <= 0) break;
    pollfd p[2] = {{r.tel.fd(), POLLIN, 0}, {r.port->fd(), POLLIN, 0}};
    if (poll(p, 2, static_cast<int>(left_ms)) <= 0) continue;
    if (p[0].revents & POLLIN && r.tel.handle() != 0 && !g_stop) throw std::runtime_error("LCM receive failed");
    if (p[1].revents & POLLIN) receive(r, 0);
  }
  r.tel.stop_listening();
  r.listen.reset();
  return r.tel.controller_ready();
}

// ---- states out

// A state that goes out becomes the awaited one if it is newer than all sent
// before and the firmware can answer it.
void note_sent(Run& r, const StateSample& s) {
  if (s.seq <= r.x.max_sent_seq) return;
  r.x.max_sent_seq = s.seq;
  if (!r.port->answerable(s)) return;
  r.x.expected = s;
  r.x.expect_seq = s.seq;
  r.x.expecting = true;
}

// The sensed state of tick k through the injector; lockstep then waits for
// the answer to the newest state sent, if one went out that the firmware can take.
void send_injected(Run& r) {
  r.inj.tick(sensed_sample(r.m, r.d), r.d.k == r.m.n_steps, &r.out);
  if (r.inj.silence_started_now() && !std::isnan(r.o.faults.bus_off_at_s)) r.port->send_bus_off();
  r.x.expecting = false;
  for (const StateSample& s : r.out) {
    r.port->send_state(s);
    note_sent(r, s);
  }
  if (!r.x.expecting) ++r.counts.no_state_ticks;
}

void send_plain(Run& r) {
  r.x.expect_seq = r.d.k;
  r.port->send_state(sensed_sample(r.m, r.d));
}

// State k: the sensors' sample to the firmware, the exact one to ARM_TRUTH.
void send_state(Run& r) {
  sense(r.sensor, &r.d);
  if (r.inj.active()) send_injected(r);
  else send_plain(r);
  r.tel.publish_truth(r.m, r.d);
}

// A lockstep retry: the awaited state again, the same sample (no new noise, no truth).
void resend_awaited(Run& r) {
  if (!r.inj.active()) send_plain(r);
  else if (r.x.expecting) r.port->send_state(r.x.expected);
}

// ---- the run

// The run's counts as of now, the port's included.
const RunCounts& tally(Run& r) {
  r.counts.steps = r.d.k;
  r.counts.port = r.port->counters();
  return r.counts;
}

void periodic(Run& r) { r.tel.periodic(t_us(r.m, r.d), tally(r)); }

int finish(Run& r, int code, const std::string& why) {
  r.tel.publish_status(t_us(r.m, r.d), tally(r), true);
  if (!why.empty()) std::fprintf(stderr, "rcs-sim: %s\n", why.c_str());
  print_summary(r.o, code == kOk, r.counts, t_us(r.m, r.d), r.d.q, r.inj);
  return code;
}

int end_of_run(Run& r) { return g_stop ? finish(r, kError, "interrupted") : finish(r, kOk, ""); }

// Takes commands until the awaited answer came or ms of wall time passed.
void receive_answer(Run& r, int64_t ms) {
  const int64_t deadline = now_ns() + ms * 1000000;
  while (!r.x.have_answer && !g_stop) {
    const int64_t left_ms = (deadline - now_ns() + 999999) / 1000000;
    if (left_ms <= 0) break;
    receive(r, static_cast<int>(left_ms));
  }
}

// Lockstep: the answer to the awaited state (none awaited after an injection
// that sent nothing new), sending the state again every 200 ms of wall time
// (the firmware may have missed it). False after 25 retries.
bool await_answer(Run& r) {
  r.x.have_answer = false;
  for (int retries = 0; r.x.expecting && !r.x.have_answer && !g_stop; ++retries) {
    receive_answer(r, 200);
    if (r.x.have_answer || g_stop) break;
    ++r.counts.late;
    if (retries == 25) return false;
    resend_awaited(r);
  }
  return true;
}

// Lockstep: the answer, if one came, is held over the next period.
void hold_answer(Run& r) {
  if (r.x.have_answer) r.d.u_hold = r.x.answer;
}

int run_lockstep(Run& r) {
  while (r.d.k < r.m.n_steps && !g_stop) {
    if (!await_answer(r))
      return finish(r, kStopped, "controller stopped answering (no ARM_COMMAND for state " +
                                     std::to_string(r.d.k) + " after 25 retries)");
    if (g_stop) break;
    hold_answer(r);
    step_plant(r.m, r.plant, r.inj, &r.d);
    send_state(r);
    periodic(r);
  }
  return end_of_run(r);
}

// Realtime: the newest command that came this period, else the previous one
// is held (late).
void hold_newest(Run& r) {
  if (r.x.have_newest) {
    r.d.u_hold = r.x.newest;
    r.x.have_newest = false;
  } else if (r.d.k > 0) {
    ++r.counts.late;
  }
}

// Realtime: a deadline missed by a whole period is skipped (the plant keeps
// moving; state k is not sent) and counted.
bool overran(Run& r, int64_t deadline_ns, int64_t period_ns) {
  if (now_ns() < deadline_ns + period_ns) return false;
  ++r.counts.overruns;
  return true;
}

int run_realtime(Run& r) {
  // The default 50 us timer slack of a normal thread would delay every tick.
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  const int64_t t0 = now_ns(), period_ns = r.o.period_us * 1000LL;
  while (r.d.k < r.m.n_steps && !g_stop) {
    receive(r, 0);
    hold_newest(r);
    step_plant(r.m, r.plant, r.inj, &r.d);
    const int64_t deadline = t0 + r.d.k * period_ns;
    if (!overran(r, deadline, period_ns)) {
      sleep_until_ns(deadline);
      send_state(r);
    }
    periodic(r);
  }
  return end_of_run(r);
}

}  // namespace

int run_sim(const Options& o, Plant& plant, const VecN& q0, const VecN& qd0, lcm::LCM& lcm) {
  Run r(o, plant, q0, qd0, lcm);
  r.tel.publish_config(0);
  if (!wait_ready(r)) {
    if (g_stop) return finish(r, kError, "interrupted");
    char why[96];
    std::snprintf(why, sizeof why, "no controller on CTRL_CONFIG within %g s", o.wait_ready);
    return finish(r, kNoController, why);
  }
  send_state(r);
  periodic(r);
  return o.realtime ? run_realtime(r) : run_lockstep(r);
}

}  // namespace rcs_sim
