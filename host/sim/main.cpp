// rcs-sim: plant simulator over LCM of the robot in a robot file: the 2-link
// arm of the SMC paper's Section 4 (eq. 2, qdd = H^-1 (tau - tau_f - h) + d(t))
// or a serial-link arm such as the toolbox's Puma 560 (host/sim/plant.hpp).
// It integrates qdd with RK4 over each control period, the torque of the last
// accepted ARM_COMMAND held (zero-order hold), and publishes the state every
// period.
//
// Clocks:
//  lockstep  the arrival of state k is the controller's clock; the plant waits
//            for the command answering state k, integrates, publishes k+1. As
//            fast as both sides run; the command acts with no delay.
//  realtime  ticks on absolute CLOCK_MONOTONIC deadlines t0 + k*period. A tick
//            publishes state k, drains the commands received so far (the
//            newest valid one is held), integrates over [k, k+1], sleeps to
//            the next deadline. A command thus acts over the period after its
//            arrival (one period of transport/compute delay, as on hardware).
//
// Exit codes: 0 done, 1 runtime error or signal, 2 bad command line or robot
// file, 3 no controller on CTRL_CONFIG, 4 controller stopped answering.
#include <lcm/lcm-cpp.hpp>
#include <signal.h>
#include <sys/prctl.h>
#include <time.h>

#include <Eigen/Core>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <poll.h>

#include "can_port.hpp"
#include "faults.hpp"
#include "plant.hpp"
#include "rcs/arm_command_t.hpp"
#include "rcs/arm_state_t.hpp"
#include "rcs/integrator.hpp"
#include "rcs/param_set_t.hpp"
#include "rcs/robot_file.hpp"
#include "rcs/sim_status_t.hpp"
#include "rcs/tendon_command_t.hpp"

namespace {

using rcs::VecN;
using rcs_sim::Plant;

enum Exit { kOk = 0, kError = 1, kUsage = 2, kNoController = 3, kStopped = 4 };

const char kHelp[] =
    "usage: rcs-sim --robot FILE [options]\n"
    "Plant simulator over LCM of the robot of a robot file: the 2-link arm of the SMC paper\n"
    "(Nguyen, Ha and Nguyen, Section 4) or a serial-link arm (the toolbox's Puma 560).\n"
    "\n"
    "  --robot FILE              robot file, e.g. host/robots/arm2.robot (required)\n"
    "  --payload-mass KG         true payload mass: arm2 m_t at the tip (default: robot file's);\n"
    "                            serial arms: a point mass on the last link (default 0)\n"
    "  --payload-inertia KGM2    arm2: true payload inertia J_t (default: robot file's)\n"
    "  --payload-com X,Y,Z       serial arms: the payload's position in the last link frame (default 0,0,0)\n"
    "  --friction toolbox|viscous|none   serial arms: drive friction of the plant (default toolbox:\n"
    "                            G^2 B qd + |G| Tc, Coulomb smoothed by tanh(qd / --coulomb-smoothing))\n"
    "  --coulomb-smoothing V     rad/s (default 0.01)\n"
    "  --pulley-radius R         tendon robot: the pulley radius, m (default: the robot file's)\n"
    "  --disturbance AMP,OMEGA   d_i(t) = AMP sin(OMEGA t) rad/s^2 on each joint (default 0,0)\n"
    "  --q0 A,B,..               initial joint angles, rad\n"
    "  --start-pose NAME         serial arms: a named pose of the robot file (qz, qr, ..)\n"
    "  --start-xy X,Y            arm2: initial tip position, m (default: the paper's 0,0.3)\n"
    "  --elbow pos|neg           inverse-kinematics branch for --start-xy (default pos: q2 > 0)\n"
    "  --qd0 A,B,..              initial joint velocities, rad/s (default 0)\n"
    "  --duration S              plant seconds to simulate (default 4)\n"
    "  --clock lockstep|realtime (default lockstep)\n"
    "  --substeps N              RK4 steps per period, >= 1 (default 10; docs/integrator.md)\n"
    "  --period-us US            control period, microseconds (default 1000)\n"
    "  --wait-ready S            wait this long for the controller on CTRL_CONFIG (default 10)\n"
    "  --lcm-url URL             LCM URL (default: $LCM_DEFAULT_URL or LCM's default)\n"
    "  --transport lcm|can       sensed state and commands over LCM (default) or SocketCAN, where\n"
    "                            the simulator plays the drives and encoders; truth, status and\n"
    "                            config stay on LCM\n"
    "  --iface NAME --can fd|classic --dbc FILE   the CAN interface (vcan0), frame set (fd) and\n"
    "                            the protocol (firmware/can/rcs.dbc; required with --transport can)\n"
    "Simulated sensors and friction (identification logs; ARM_TRUTH stays exact):\n"
    "  --encoder-counts N        sensed q rounded to steps of 2 pi / N rad, N >= 2: the counts\n"
    "                            per joint revolution, link side (default: no quantization)\n"
    "  --q-noise-rad S           Gaussian noise on the sensed q, std S rad (before quantization)\n"
    "  --qd-noise-rad-s S        Gaussian noise on the sensed qd, std S rad/s\n"
    "  --tau-noise-nm S[,S..]    Gaussian noise on ARM_STATE.tau_applied_nm (the torque measurement),\n"
    "                            std per joint or one for all, N m\n"
    "  --seed N                  seed of the noise generator (mt19937_64; default 1: reproducible)\n"
    "  --viscous A,B             arm2: joint viscous friction, N m s/rad (default: robot file's)\n"
    "  --coulomb A,B             arm2: Coulomb friction, N m, smoothed by tanh(qd / the file's\n"
    "                            coulomb_vel_scale_rad_s) (default: robot file's)\n"
    "  --stribeck FS1,FS2 --stribeck-vel V1,V2   arm2: Stribeck friction, static F_s (N m) and velocity\n"
    "                            v_str (rad/s): (F_c + (F_s - F_c) exp(-(qd/v_str)^2)) tanh(qd/v_s) + f_v qd\n"
    "  --spring-stiffness K      tendon robot: spring stiffness, N/m (default: robot file's)\n"
    "  --pivot-viscous FV        tendon robot: pivot viscous friction, N m s/rad (default: robot file's)\n"
    "Fault injection on the state channel to the firmware (LCM or CAN; ARM_TRUTH stays complete\n"
    "and exact; host/sim/faults.hpp). Counted and published on SIM_FAULTS (a param set, kind\n"
    "injection) and in PLANT_CONFIG (inject_*):\n"
    "  --inject-drop P           drop each state with probability P in [0, 1)\n"
    "  --inject-duplicate P      send a state twice with probability P\n"
    "  --inject-reorder P        with probability P hold a state and send it after the next one\n"
    "  --inject-delay-ticks N    deliver states N ticks late (realtime: state k leaves at tick\n"
    "                            k + N; lockstep: the plant publishes at tick k the state of tick\n"
    "                            k - N and applies its answer over [k, k + 1]: a loop delay of N\n"
    "                            periods; no state the first N ticks, the held torque is zero)\n"
    "  --inject-freeze-at S      from plant time S the sensed q/qd keep their values at S, seq and\n"
    "                            t go on (a frozen encoder)\n"
    "  --inject-nan-at S         from S, --inject-nan-ticks N (default 1) states with q = NaN\n"
    "                            (over CAN: the signal's invalid raw value, a failed sensor)\n"
    "  --inject-payload-step-at S --inject-payload-step-kg M   the true payload becomes M kg at S\n"
    "                            (arm2: m_t; serial arms: the point mass on the last link; the\n"
    "                            tendon robot: a mass on its top bar)\n"
    "  --inject-silence-at S --inject-silence-ms D   no state is sent for D ms of plant time\n"
    "  --inject-bus-off-at S --inject-bus-off-ms D   CAN only: bus-off, an error frame with\n"
    "                            CAN_ERR_BUSOFF at S, then no state for D ms\n"
    "  --inject-seed N           seed of the injection's generator (default 1)\n"
    "  In lockstep a state that is not delivered (dropped, silenced, held, not yet due) is not\n"
    "  waited for: the plant holds the last command over that period. The final state of a run\n"
    "  is always delivered (held and delayed ones first). Lockstep gives the firmware no clock\n"
    "  of its own for its freshness check: test silence with --clock realtime (a bus-off\n"
    "  needs no clock: rcs-fw faults bus_off on the error frame).\n"
    "  --quiet                   no summary line at exit\n"
    "  --help                    this text\n"
    "\n"
    "Publishes ARM_STATE and ARM_TRUTH every period, SIM_STATUS at 10 Hz of plant time\n"
    "(and a final one with done = 1), PLANT_CONFIG at start and every plant second.\n"
    "Subscribes ARM_COMMAND; commands with the wrong num_joints, a non-finite tau or an unknown\n"
    "mode are rejected and counted, the previous command is held.\n"
    "Exit: 0 done, 1 error/signal, 2 bad arguments, 3 no controller, 4 controller stopped.\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Options {
  std::string robot, lcm_url, start_pose;
  std::string transport = "lcm", iface = "vcan0", can_variant = "fd", dbc;
  rcs_sim::PlantOptions plant;
  rcs_sim::SensorOptions sensor;
  rcs_sim::FaultOptions faults;   // --inject-*
  bool have_q0 = false, have_xy = false, have_elbow = false, elbow_pos = true, have_qd0 = false;
  std::vector<double> q0, qd0, xy{0.0, 0.3};
  double duration = 4.0, wait_ready = 10.0;
  bool realtime = false, quiet = false;
  int substeps = 10;
  long period_us = 1000;
};

double parse_double(const std::string& opt, const std::string& s) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw UsageError(opt + ": '" + s + "' is not a finite number");
  return v;
}

long parse_long(const std::string& opt, const std::string& s, long lo, long hi) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || errno == ERANGE || v < lo || v > hi)
    throw UsageError(opt + ": '" + s + "' must be an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return v;
}

// "a,b,c": count numbers (0: any count from 1 to 7).
std::vector<double> parse_list(const std::string& opt, const std::string& s, std::size_t count = 0) {
  std::vector<double> v;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = s.find(',', start);
    v.push_back(parse_double(opt, s.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if ((count && v.size() != count) || v.size() > static_cast<std::size_t>(rcs::kMaxJoints))
    throw UsageError(opt + ": '" + s + "' must be " + (count ? std::to_string(count) : std::string("1 to 7")) +
                     " numbers separated by commas");
  return v;
}

double parse_nonneg(const std::string& opt, const std::string& s) {
  const double v = parse_double(opt, s);
  if (v < 0) throw UsageError(opt + " must be >= 0");
  return v;
}

// The sensor model and friction/stiffness overrides; false if opt is none of them.
bool parse_sensor_option(const std::string& opt, const std::string& val, Options* o) {
  if (opt == "--encoder-counts") {
    o->sensor.encoder_counts = parse_long(opt, val, 2, 1L << 40);
  } else if (opt == "--q-noise-rad") {
    o->sensor.q_noise_rad = parse_nonneg(opt, val);
  } else if (opt == "--qd-noise-rad-s") {
    o->sensor.qd_noise_rad_s = parse_nonneg(opt, val);
  } else if (opt == "--tau-noise-nm") {
    o->sensor.tau_noise_nm = parse_list(opt, val);
    for (double v : o->sensor.tau_noise_nm)
      if (v < 0) throw UsageError("--tau-noise-nm values must be >= 0");
  } else if (opt == "--seed") {
    o->sensor.seed = static_cast<unsigned long long>(parse_long(opt, val, 0, 0x7fffffffffffffffL));
  } else if (opt == "--stribeck" || opt == "--stribeck-vel") {
    (opt == "--stribeck" ? o->plant.stribeck_static : o->plant.stribeck_vel) = parse_list(opt, val);
  } else if (opt == "--viscous" || opt == "--coulomb") {
    std::vector<double> v = parse_list(opt, val);
    for (double x : v)
      if (x < 0) throw UsageError(opt + " values must be >= 0");
    (opt == "--viscous" ? o->plant.viscous : o->plant.coulomb) = v;
  } else if (opt == "--spring-stiffness") {
    o->plant.spring_stiffness = parse_double(opt, val);
    if (!(o->plant.spring_stiffness > 0)) throw UsageError("--spring-stiffness must be > 0");
  } else if (opt == "--pivot-viscous") {
    o->plant.pivot_viscous = parse_nonneg(opt, val);
  } else {
    return false;
  }
  return true;
}

// Fault injection (--inject-*); false if opt is none of them.
bool parse_inject_option(const std::string& opt, const std::string& val, Options* o) {
  rcs_sim::FaultOptions& f = o->faults;
  auto prob = [&](double* p) {
    *p = parse_double(opt, val);
    if (!(*p >= 0 && *p < 1)) throw UsageError(opt + " must be a probability in [0, 1)");
  };
  auto time_s = [&](double* t) {
    *t = parse_double(opt, val);
    if (*t < 0) throw UsageError(opt + " must be a plant time >= 0 s");
  };
  if (opt == "--inject-drop") prob(&f.drop_p);
  else if (opt == "--inject-duplicate") prob(&f.duplicate_p);
  else if (opt == "--inject-reorder") prob(&f.reorder_p);
  else if (opt == "--inject-delay-ticks") f.delay_ticks = parse_long(opt, val, 0, 1000);
  else if (opt == "--inject-freeze-at") time_s(&f.freeze_at_s);
  else if (opt == "--inject-nan-at") time_s(&f.nan_at_s);
  else if (opt == "--inject-nan-ticks") f.nan_ticks = parse_long(opt, val, 1, 1000000);
  else if (opt == "--inject-payload-step-at") time_s(&f.payload_step_at_s);
  else if (opt == "--inject-payload-step-kg") {
    f.payload_step_kg = parse_double(opt, val);
    if (f.payload_step_kg < 0) throw UsageError("--inject-payload-step-kg must be >= 0");
  } else if (opt == "--inject-silence-at") time_s(&f.silence_at_s);
  else if (opt == "--inject-silence-ms") {
    f.silence_ms = parse_double(opt, val);
    if (!(f.silence_ms > 0)) throw UsageError("--inject-silence-ms must be > 0");
  } else if (opt == "--inject-bus-off-at") time_s(&f.bus_off_at_s);
  else if (opt == "--inject-bus-off-ms") {
    f.bus_off_ms = parse_double(opt, val);
    if (!(f.bus_off_ms > 0)) throw UsageError("--inject-bus-off-ms must be > 0");
  } else if (opt == "--inject-seed") {
    f.seed = static_cast<unsigned long long>(parse_long(opt, val, 0, 0x7fffffffffffffffL));
  } else {
    return false;
  }
  return true;
}

// The --inject-* options against each other, the transport and the run.
void check_inject_options(const std::vector<std::string>& given, const Options& o) {
  auto has = [&](const char* k) {
    for (const auto& g : given)
      if (g == k) return true;
    return false;
  };
  auto pair = [&](const char* a, const char* b) {
    if (has(a) != has(b)) throw UsageError(std::string(a) + " and " + b + " go together");
  };
  pair("--inject-payload-step-at", "--inject-payload-step-kg");
  pair("--inject-silence-at", "--inject-silence-ms");
  pair("--inject-bus-off-at", "--inject-bus-off-ms");
  if (has("--inject-nan-ticks") && !has("--inject-nan-at")) throw UsageError("--inject-nan-ticks needs --inject-nan-at S");
  if (has("--inject-bus-off-at") && o.transport != "can")
    throw UsageError("--inject-bus-off-at is CAN only (--transport can); over LCM use --inject-silence-at");
  if (has("--inject-bus-off-at") && has("--inject-silence-at"))
    throw UsageError("--inject-bus-off-at and --inject-silence-at are exclusive");
  const rcs_sim::FaultOptions& f = o.faults;
  const std::pair<const char*, double> at[] = {{"--inject-freeze-at", f.freeze_at_s},
                                               {"--inject-nan-at", f.nan_at_s},
                                               {"--inject-payload-step-at", f.payload_step_at_s},
                                               {"--inject-silence-at", f.silence_at_s},
                                               {"--inject-bus-off-at", f.bus_off_at_s}};
  char buf[160];
  for (const auto& a : at)
    if (!std::isnan(a.second) && a.second >= o.duration) {
      std::snprintf(buf, sizeof buf, "%s %g s is not before the run's end (--duration %g s)", a.first, a.second,
                    o.duration);
      throw UsageError(buf);
    }
  if (f.delay_ticks > 0 && f.delay_ticks * o.period_us * 1e-6 >= o.duration)
    throw UsageError("--inject-delay-ticks " + std::to_string(f.delay_ticks) + " is longer than the run");
}

// Returns false on --help.
bool parse_args(int argc, char** argv, Options* o) {
  std::vector<std::string> given_inject;
  for (int i = 1; i < argc; ++i) {
    std::string opt = argv[i], val;
    bool inline_val = false;
    if (opt.rfind("--", 0) == 0 && opt.find('=') != std::string::npos) {  // --opt=value
      val = opt.substr(opt.find('=') + 1);
      opt = opt.substr(0, opt.find('='));
      inline_val = true;
    }
    if (opt == "--help" || opt == "-h") return false;
    if (opt == "--quiet") {
      if (inline_val) throw UsageError("--quiet takes no value");
      o->quiet = true;
      continue;
    }
    static const char* const kWithValue[] = {"--robot", "--payload-mass", "--payload-inertia", "--disturbance",
                                             "--q0", "--start-xy", "--elbow", "--qd0", "--duration", "--clock",
                                             "--substeps", "--period-us", "--wait-ready", "--lcm-url",
                                             "--payload-com", "--friction", "--coulomb-smoothing", "--start-pose",
                                             "--pulley-radius", "--transport", "--iface", "--can", "--dbc",
                                             // sensor model and friction overrides
                                             "--encoder-counts", "--q-noise-rad", "--qd-noise-rad-s",
                                             "--tau-noise-nm", "--seed", "--viscous", "--coulomb",
                                             "--spring-stiffness", "--pivot-viscous",
                                             "--stribeck", "--stribeck-vel",
                                             // fault injection (faults.hpp)
                                             "--inject-drop", "--inject-duplicate", "--inject-reorder",
                                             "--inject-delay-ticks", "--inject-freeze-at", "--inject-nan-at",
                                             "--inject-nan-ticks", "--inject-payload-step-at",
                                             "--inject-payload-step-kg", "--inject-silence-at", "--inject-silence-ms",
                                             "--inject-bus-off-at", "--inject-bus-off-ms", "--inject-seed"};
    bool known = false;
    for (const char* k : kWithValue) known = known || opt == k;
    if (!known) throw UsageError("unknown argument '" + opt + "'");
    if (!inline_val) {
      if (i + 1 >= argc) throw UsageError(opt + " needs a value");
      val = argv[++i];
    }
    if (opt == "--robot") {
      o->robot = val;
    } else if (opt == "--payload-mass") {
      o->plant.payload_mass = parse_double(opt, val);
      if (o->plant.payload_mass < 0) throw UsageError("--payload-mass must be >= 0");
    } else if (opt == "--payload-inertia") {
      o->plant.payload_inertia = parse_double(opt, val);
      if (o->plant.payload_inertia < 0) throw UsageError("--payload-inertia must be >= 0");
    } else if (opt == "--payload-com") {
      const std::vector<double> c = parse_list(opt, val, 3);
      o->plant.payload_com = Eigen::Vector3d(c[0], c[1], c[2]);
    } else if (opt == "--friction") {
      if (val != "toolbox" && val != "viscous" && val != "none")
        throw UsageError("--friction must be toolbox, viscous or none, not '" + val + "'");
      o->plant.friction = val;
    } else if (opt == "--coulomb-smoothing") {
      o->plant.coulomb_smoothing = parse_double(opt, val);
      if (!(o->plant.coulomb_smoothing > 0)) throw UsageError("--coulomb-smoothing must be > 0");
    } else if (opt == "--pulley-radius") {
      o->plant.pulley_radius = parse_double(opt, val);
      if (o->plant.pulley_radius < 0) throw UsageError("--pulley-radius must be >= 0");
    } else if (opt == "--disturbance") {
      const std::vector<double> d = parse_list(opt, val, 2);
      o->plant.dist_amp = d[0];
      o->plant.dist_omega = d[1];
    } else if (opt == "--q0") {
      o->q0 = parse_list(opt, val);
      o->have_q0 = true;
    } else if (opt == "--start-pose") {
      o->start_pose = val;
    } else if (opt == "--start-xy") {
      o->xy = parse_list(opt, val, 2);
      o->have_xy = true;
    } else if (opt == "--elbow") {
      if (val != "pos" && val != "neg") throw UsageError("--elbow must be pos or neg, not '" + val + "'");
      o->elbow_pos = val == "pos";
      o->have_elbow = true;
    } else if (opt == "--qd0") {
      o->qd0 = parse_list(opt, val);
      o->have_qd0 = true;
    } else if (opt == "--duration") {
      o->duration = parse_double(opt, val);
      if (o->duration <= 0 || o->duration > 1e6) throw UsageError("--duration must be in (0, 1e6] s");
    } else if (opt == "--clock") {
      if (val != "lockstep" && val != "realtime")
        throw UsageError("--clock must be lockstep or realtime, not '" + val + "'");
      o->realtime = val == "realtime";
    } else if (opt == "--substeps") {
      o->substeps = static_cast<int>(parse_long(opt, val, 1, 100000));
    } else if (opt == "--period-us") {
      o->period_us = parse_long(opt, val, 100, 1000000);
    } else if (opt == "--wait-ready") {
      o->wait_ready = parse_double(opt, val);
      if (o->wait_ready < 0 || o->wait_ready > 3600) throw UsageError("--wait-ready must be in [0, 3600] s");
    } else if (opt == "--lcm-url") {
      o->lcm_url = val;
    } else if (opt == "--transport") {
      if (val != "lcm" && val != "can") throw UsageError("--transport must be lcm or can, not '" + val + "'");
      o->transport = val;
    } else if (opt == "--iface") {
      o->iface = val;
    } else if (opt == "--can") {
      if (val != "fd" && val != "classic") throw UsageError("--can must be fd or classic, not '" + val + "'");
      o->can_variant = val;
    } else if (opt == "--dbc") {
      o->dbc = val;
    } else if (parse_inject_option(opt, val, o)) {
      given_inject.push_back(opt);
    } else if (!parse_sensor_option(opt, val, o)) {
      throw UsageError("unhandled argument '" + opt + "'");
    }
  }
  if (o->robot.empty()) throw UsageError("--robot FILE is required");
  if (o->transport == "can" && o->dbc.empty()) throw UsageError("--transport can needs --dbc FILE");
  if (o->have_q0 + o->have_xy + !o->start_pose.empty() > 1)
    throw UsageError("--q0, --start-pose and --start-xy are exclusive");
  if (o->have_elbow && !o->have_xy) throw UsageError("--elbow needs --start-xy");
  check_inject_options(given_inject, *o);
  return true;
}

// LCM 1.3's coretypes decode doubles through int64_t pointers; compiled with
// strict aliasing, the inlined C++ decode yields 0.0 (see host/rules.mk). A
// silent zero torque would look like a plant bug, so refuse to run instead.
bool lcm_doubles_roundtrip() {
  rcs::arm_command_t c{}, d{};
  c.num_joints = 2;
  c.tau_nm[1] = -1.25;
  uint8_t buf[256];
  const int n = c.getEncodedSize();
  if (n > static_cast<int>(sizeof buf) || c.encode(buf, 0, n) != n || d.decode(buf, 0, n) != n) return false;
  volatile double v = d.tau_nm[1];  // read back through memory, as the callback does
  return v == -1.25;
}

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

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

int main(int argc, char** argv) {
  Options o;
  try {
    if (!parse_args(argc, argv, &o)) {
      std::fputs(kHelp, stdout);
      return kOk;
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rcs-sim: %s (see --help)\n", e.what());
    return kUsage;
  }

  std::unique_ptr<Plant> plant;
  try {
    plant = rcs_sim::make_plant(o.robot, o.plant);
    rcs_sim::SensorModel check(o.sensor, plant->n());  // the per-joint counts against the robot
  } catch (const rcs_sim::OptionError& e) {
    std::fprintf(stderr, "rcs-sim: %s (see --help)\n", e.what());
    return kUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcs-sim: robot file: %s\n", e.what());
    return kUsage;
  }
  const int n = plant->n();
  VecN q0(n), qd0 = VecN::Zero(n);
  if (o.have_q0) {
    if (static_cast<int>(o.q0.size()) != n) {
      std::fprintf(stderr, "rcs-sim: --q0 has %zu values; %s has %d joints\n", o.q0.size(), plant->robot().c_str(), n);
      return kUsage;
    }
    for (int i = 0; i < n; ++i) q0(i) = o.q0[i];
  } else if (!o.start_pose.empty()) {
    if (!plant->pose(o.start_pose, &q0)) {
      std::fprintf(stderr, "rcs-sim: --start-pose %s: %s has no such pose\n", o.start_pose.c_str(), plant->robot().c_str());
      return kUsage;
    }
  } else if (plant->tendon_driven() && !o.have_xy) {
    q0 = VecN::Zero(n);  // the tendon robot's rest configuration
  } else if (!plant->from_xy(o.xy[0], o.xy[1], o.elbow_pos, &q0)) {
    if (o.have_xy || n == 2)
      std::fprintf(stderr, "rcs-sim: --start-xy %g,%g is out of the arm's reach\n", o.xy[0], o.xy[1]);
    else
      std::fprintf(stderr, "rcs-sim: give the start: --q0 or --start-pose NAME\n");
    return kUsage;
  }
  if (o.have_qd0) {
    if (static_cast<int>(o.qd0.size()) != n) {
      std::fprintf(stderr, "rcs-sim: --qd0 has %zu values; %s has %d joints\n", o.qd0.size(), plant->robot().c_str(), n);
      return kUsage;
    }
    for (int i = 0; i < n; ++i) qd0(i) = o.qd0[i];
  }
  const VecN qmin = plant->q_min(), qmax = plant->q_max(), qdmax = plant->qd_max();
  for (int i = 0; i < n; ++i) {
    if (q0(i) < qmin(i) || q0(i) > qmax(i)) {
      std::fprintf(stderr, "rcs-sim: initial q%d = %g rad is outside [%g, %g] of the robot file\n", i + 1, q0(i),
                   qmin(i), qmax(i));
      return kUsage;
    }
    if (std::abs(qd0(i)) > qdmax(i)) {
      std::fprintf(stderr, "rcs-sim: --qd0: |qd%d| = %g rad/s exceeds qd_max %g\n", i + 1, qd0(i), qdmax(i));
      return kUsage;
    }
  }

  if (!lcm_doubles_roundtrip()) {
    std::fprintf(stderr, "rcs-sim: LCM double encode/decode is broken in this build (needs -fno-strict-aliasing)\n");
    return kError;
  }
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) {
    std::fprintf(stderr, "rcs-sim: cannot open LCM (url '%s')\n", o.lcm_url.empty() ? "default" : o.lcm_url.c_str());
    return kUsage;
  }
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;  // no SA_RESTART: waits return early
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  try {
    Sim sim(o, *plant, q0, qd0, lcm);
    return sim.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcs-sim: %s\n", e.what());
    return kError;
  }
}
