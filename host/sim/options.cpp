// rcs-sim's option table: --help, the parsers and the checks between options.
#include "options.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "rcs/integrator.hpp"
#include "rcs/parse_number.hpp"

namespace rcs_sim {

extern const char kHelp[];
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
    "  --friction-scale S[,S..]  serial arms: the drive friction (viscous and Coulomb) times S, one\n"
    "                            value for every joint or one per joint (Monte Carlo; default 1)\n"
    "  --pulley-radius R         tendon robot: the pulley radius, m (default: the robot file's)\n"
    "  --disturbance AMP,OMEGA   d_i(t) = AMP sin(OMEGA t) rad/s^2 on each joint (default 0,0)\n"
    "  --q0 A,B,..               initial joint angles, rad\n"
    "  --start-pose NAME         serial arms: a named pose of the robot file (qz, qr, ..)\n"
    "  --start-xy X,Y            arm2: initial tip position, m (default: the paper's 0,0.3)\n"
    "  --elbow pos|neg           inverse-kinematics branch for --start-xy (default pos: q2 > 0)\n"
    "  --qd0 A,B,..              initial joint velocities, rad/s (default 0)\n"
    "  --duration S              plant seconds to simulate (default 4)\n"
    "  --clock lockstep|realtime (default lockstep)\n"
    "  --integrator rk4|tsit5    the plant's fixed-step rule: classic RK4 (4 accel calls a step) or\n"
    "                            Tsitouras's fifth order (6); default: the robot file's\n"
    "                            sim_integrator, else rk4 (docs/integrator.md)\n"
    "  --substeps N              steps per period, >= 1 (default: the robot file's sim_substeps,\n"
    "                            else 10)\n"
    "  --period-us US            control period, microseconds (default 1000)\n"
    "  --wait-ready S            wait this long for the controller on CTRL_CONFIG (default 10)\n"
    "  --lcm-url URL             LCM URL (default: $LCM_DEFAULT_URL or LCM's default)\n"
    "  --spin-us US              over LCM: poll for a command busily for US before sleeping\n"
    "                            (a core each; lockstep runs faster; default 0)\n"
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


namespace {

using rcs::parse_double;
using rcs::parse_long;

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
  } else if (opt == "--friction-scale") {
    o->plant.friction_scale = parse_list(opt, val);
    for (double x : o->plant.friction_scale)
      if (!(x >= 0 && x <= 100)) throw UsageError("--friction-scale values must be in [0, 100]");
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
}  // namespace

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
                                             "--substeps", "--integrator", "--period-us", "--wait-ready", "--lcm-url", "--spin-us",
                                             "--payload-com", "--friction", "--coulomb-smoothing", "--start-pose",
                                             "--pulley-radius", "--transport", "--iface", "--can", "--dbc",
                                             // sensor model and friction overrides
                                             "--encoder-counts", "--q-noise-rad", "--qd-noise-rad-s",
                                             "--tau-noise-nm", "--seed", "--viscous", "--coulomb", "--friction-scale",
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
    } else if (opt == "--integrator") {
      rcs::StepRule rule;
      if (!rcs::parse_step_rule(val, &rule)) throw UsageError("--integrator must be rk4 or tsit5, not '" + val + "'");
      o->integrator = val;
    } else if (opt == "--period-us") {
      o->period_us = parse_long(opt, val, 100, 1000000);
    } else if (opt == "--wait-ready") {
      o->wait_ready = parse_double(opt, val);
      if (o->wait_ready < 0 || o->wait_ready > 3600) throw UsageError("--wait-ready must be in [0, 3600] s");
    } else if (opt == "--spin-us") {
      o->spin_us = static_cast<int>(parse_long(opt, val, 0, 1000000));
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

}  // namespace rcs_sim
