// rcs-ident: identification of friction and inertial parameters from LCM logs
// of a run. Subcommands: identify, excite, synth; see kHelp.
// Exit codes: 0 done, 1 bad input (log, robot file, excitation) or a failed
// fit, 2 bad command line.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "rcs/parse_number.hpp"
#include "rcs/robot_file.hpp"
#include "rcs/serial_link.hpp"
#include "rcs_ident/candump.hpp"
#include "rcs_ident/consistent.hpp"
#include "rcs_ident/excitation.hpp"
#include "rcs_ident/identify.hpp"
#include "rcs_ident/lcm_log.hpp"
#include "rcs_ident/output.hpp"
#include "rcs_ident/replay.hpp"
#include "rcs_ident/screen.hpp"
#include "rcs_ident/stribeck.hpp"
#include "rcs_ident/signals.hpp"
#include "rcs_ident/synth.hpp"

#include "commands.hpp"

using namespace rcs_ident;
using namespace rcs_ident_cli;
using Eigen::VectorXd;

namespace {

const char kHelp[] =
    "usage: rcs-ident identify --robot FILE --log LOG [options]\n"
    "       rcs-ident validate --log LOG --robot FILE --plants NAME=FILE,.. --duration S [options]\n"
    "       rcs-ident excite --robot FILE --harmonics H --base-frequency-hz F --out FILE.exc [options]\n"
    "       rcs-ident synth --robot FILE --excitation FILE.exc --out LOG [options]\n"
    "Identifies a robot's friction and inertial parameters from an LCM log (lcm-logger format) of a run\n"
    "of the 2-link arm (planar2r), a serial-link arm (serial_dh, the Puma 560) or the X-joint tendon robot.\n"
    "\n"
    "identify:\n"
    "  --robot FILE              robot file of the model (host/robots/*.robot; its geometry is trusted)\n"
    "  --log LOG                 the run to fit\n"
    "  --candump FILE --dbc DBC  instead of --log: a `candump -L` of the drives' bus (arms): Q of the state\n"
    "                            frames, TAU of the command frames at the DBC's resolution, 1 ms per state set\n"
    "  --validate LOG            a held-out run: predicted vs measured torque RMS per joint\n"
    "  --mode base|payload|tendon  base: every base parameter (regrouped, by QR of the regressor) and\n"
    "                            friction; payload (arm2): m_t, J_t and friction, links from the file;\n"
    "                            tendon: k and f_v (default: tendon for xjoint, else base)\n"
    "  --state-channel NAME      arm_state_t channel (default ARM_STATE)\n"
    "  --torque-source state|command|tension  the torque over [t_{k-1}, t_k]: tau_applied_nm of state k\n"
    "                            (default for arms), the arm_command_t answering state k-1 on --command-channel\n"
    "                            (default ARM_COMMAND), or for the tendon robot (its default) Z(q) times the\n"
    "                            tensions of the tendon_command_t answering state k-1 (TENDON_COMMAND)\n"
    "  --cutoff-hz F             zero-phase Butterworth cutoff of q and tau (default 10)\n"
    "  --decimate D              keep every D-th filtered sample (default fs / (2 F))\n"
    "  --reversal-guard S        leave out joint j's rows within S s of its velocity reversals (default 1/F)\n"
    "  --coulomb-vel-scale V     rad/s, tanh(qd / V) Coulomb smoothing (default: arm2 the file's, else 0.01)\n"
    "  --stribeck-vel V          rad/s, adds a Stribeck term fs exp(-(qd/V)^2) tanh(qd/Vs) per joint\n"
    "  --loss none|huber|cauchy  robust loss (default none), --loss-scale S in noise sigmas (default 3)\n"
    "  --physical                bounds: masses, inertias, friction >= 0 (Tc- <= 0) where a parameter is one\n"
    "  --consistent              (arms, mode base) fit the full link parameters, every link's pseudo-inertia\n"
    "                            positive definite (log-Cholesky), regularized toward the robot file; reports\n"
    "                            the base combinations as least squares does, and how many links each leaves\n"
    "                            not physical\n"
    "  --prior-weight G          weight of the robot-file prior of --consistent (default 0.1)\n"
    "  --friction stribeck --sweep FILE.exc   the log is a run of the sweep FILE (excite --sweep): per joint\n"
    "                            f_v, F_c, F_s and v_str of f_v v + (F_c + (F_s - F_c) exp(-(v/v_str)^2)) tanh(v/v_s)\n"
    "                            from the cruise plateaus, the robot file's rigid body subtracted (plot:\n"
    "                            identification/plot_stribeck.py PREFIX.json OUT.png)\n"
    "  --out-robot FILE          the identified robot file (same format as the input)\n"
    "  --report PREFIX           writes PREFIX.txt and PREFIX.json (default: the text on stdout)\n"
    "  --quiet                   no progress on stderr\n"
    "  Bad data: the states from a controller fault on (CTRL_STATUS) and those within 0.1 s of a torque at\n"
    "  99.5 % of tau_max_nm are cut (stated in the report); a run saturated more than half the time, too\n"
    "  short, or not determining the parameters asked (without --consistent) is refused with the reason.\n"
    "\n"
    "validate: replays a held-out run (lockstep, the same firmware, controller and trajectory) against\n"
    "rcs-sim built from each plant file, compares q and tau (ARM_TRUTH, by seq) with the log: RMS and max per\n"
    "joint, per plant (e.g. true, identified and nominal files):\n"
    "  --log LOG --robot FILE (the firmware's) --plants NAME=FILE[,NAME=FILE..] --duration S\n"
    "  --fw-args 'ARGS' (the held-out run's rcs-fw options) --sim-args 'ARGS' (its sensor options, another\n"
    "  --seed) --bin DIR (default: rcs-ident's own) --keep-logs DIR (default: a temporary one) --report PREFIX\n"
    "  (PREFIX.txt, PREFIX.json; plot: identification/plot_replay.py PREFIX.json OUT.png)\n"
    "\n"
    "excite: a periodic Fourier-series excitation (Swevers) minimizing the condition number of the base\n"
    "regressor within q_min_rad/q_max_rad (minus --margin of the range), qd_max_rad_s and --qdd-max;\n"
    "it starts at rest (qd(0) = qdd(0) = 0). Tendon robot: tensions within [--f-min, --f-max] N.\n"
    "  --harmonics H (default 5) --base-frequency-hz F (default 0.1) --qdd-max A rad/s^2 (default 1.25/s times\n"
    "  qd_max_rad_s per joint) --margin M (default 0.05) --f-min N (default 5) --f-max N (default 40) --iterations N\n"
    "  (default 3000) --seed S --out FILE.exc\n"
    "  --sweep: joint-by-joint constant-velocity sweeps instead (+v then -v per speed, the others held):\n"
    "  --levels N (default 8) speeds from --v-min V (default 0.02) to --v-max V rad/s (default 0.5 qd_max),\n"
    "  --cruise-max S (default 2), within the limits minus --margin\n"
    "\n"
    "synth: a synthetic run with known truth (the host model, RK4, 1 kHz zero-order hold) as an LCM log:\n"
    "  --duration S (default 20) --encoder-counts N (default 0: none) --tau-noise-rel R (of each joint's\n"
    "  torque RMS, default 0) --q-noise-rad S --seed S --out LOG\n"
    "\n"
    "Exit: 0 done, 1 bad input or failed fit, 2 bad command line.\n";

int identify_stribeck(const Args& a, const std::string& robot_path, const std::string& log_path) {
  const IdentModel m = IdentModel::load(robot_path);
  const SweepDesign d = read_sweep(a.need("--sweep"));
  ReadOptions ro;
  m.configure(&ro, nullptr);
  const std::vector<uint8_t> bytes = read_file_bytes(log_path);
  RunLog run = read_run(bytes.data(), bytes.size(), log_path, m.n(), ro);
  const ScreenResult screen = screen_run(&run, m, bytes.data(), bytes.size());
  const StribeckFit f = fit_stribeck(m, d, run);
  std::string txt = "rcs-ident: Stribeck friction of " + m.robot() + " from the sweep " + a.get("--sweep") + " (" +
                    log_path + "), " + std::to_string(f.plateaus_used) + " plateaus\n";
  for (const std::string& c : screen.cuts) txt += "cut: " + c + "\n";
  char b[400];
  std::string js = "{\n  \"robot\": \"" + m.robot() + "\", \"log\": \"" + log_path + "\", \"coulomb_vel_scale_rad_s\": " +
                   std::to_string(m.coulomb_vel_scale()) + ",\n  \"joints\": [\n";
  for (int j = 0; j < m.n(); ++j) {
    const StribeckJoint& J = f.joints[j];
    std::snprintf(b, sizeof b,
                  "joint %d: f_v %.6g +- %.2g N m s/rad, F_c %.6g +- %.2g N m, F_s %.6g +- %.2g N m, v_str %.6g +- %.2g "
                  "rad/s; RMS residual %.3g N m over %ld plateaus\n",
                  j + 1, J.fv, J.sd_fv, J.fc, J.sd_fc, J.fs, J.sd_fs, J.vstr, J.sd_vstr, J.rms_residual,
                  static_cast<long>(J.v.size()));
    txt += b;
    std::string v = "[", t = "[";
    for (int k = 0; k < J.v.size(); ++k) {
      std::snprintf(b, sizeof b, "%s%.9g", k ? ", " : "", J.v(k));
      v += b;
      std::snprintf(b, sizeof b, "%s%.9g", k ? ", " : "", J.tau(k));
      t += b;
    }
    std::snprintf(b, sizeof b,
                  "    {\"fv\": %.9g, \"fc\": %.9g, \"fs\": %.9g, \"vstr\": %.9g, \"sd_fv\": %.3g, \"sd_fc\": %.3g, "
                  "\"sd_fs\": %.3g, \"sd_vstr\": %.3g, \"rms_residual_nm\": %.3g, ",
                  J.fv, J.fc, J.fs, J.vstr, J.sd_fv, J.sd_fc, J.sd_fs, J.sd_vstr, J.rms_residual);
    js += std::string(b) + "\"v_rad_s\": " + v + "], \"tau_friction_nm\": " + t + "]}" + (j + 1 < m.n() ? ",\n" : "\n");
  }
  js += "  ]\n}\n";
  if (a.has("--report")) {
    write_text_file(a.get("--report") + ".txt", txt);
    write_text_file(a.get("--report") + ".json", js);
  }
  std::fputs(txt.c_str(), stdout);
  return 0;
}

int cmd_identify(int argc, char** argv) {
  const Args a = parse(argc, argv, 2,
                       {"--robot", "--log", "--validate", "--mode", "--state-channel", "--command-channel",
                        "--torque-source", "--cutoff-hz", "--decimate", "--reversal-guard", "--coulomb-vel-scale", "--stribeck-vel",
                        "--loss", "--loss-scale", "--out-robot", "--report", "--prior-weight", "--friction", "--sweep",
                        "--candump", "--dbc"},
                       {"--physical", "--quiet", "--consistent"});
  const auto t0 = std::chrono::steady_clock::now();
  const bool quiet = a.has("--quiet");
  auto progress = [&](const std::string& s) {
    if (!quiet) std::fprintf(stderr, "rcs-ident: %s (%.2f s)\n", s.c_str(), seconds_since(t0));
  };
  ModelOptions mo;
  if (a.has("--coulomb-vel-scale")) {
    mo.coulomb_vel_scale = rcs::parse_double("--coulomb-vel-scale", a.get("--coulomb-vel-scale"));
    if (!(mo.coulomb_vel_scale > 0)) throw UsageError("--coulomb-vel-scale must be > 0");
  }
  if (a.has("--stribeck-vel")) {
    mo.stribeck_vel = rcs::parse_double("--stribeck-vel", a.get("--stribeck-vel"));
    if (!(mo.stribeck_vel > 0)) throw UsageError("--stribeck-vel must be > 0");
  }
  const bool from_can = a.has("--candump");
  if (from_can && a.has("--log")) throw UsageError("--log and --candump exclude each other");
  if (from_can && !a.has("--dbc")) throw UsageError("--candump needs --dbc FILE (firmware/can/rcs.dbc)");
  const std::string robot_path = a.need("--robot"), log_path = from_can ? a.get("--candump") : a.need("--log");
  const std::string friction = a.get("--friction", "viscous-coulomb");
  if (friction != "viscous-coulomb" && friction != "stribeck")
    throw UsageError("--friction must be viscous-coulomb or stribeck");
  if (friction == "stribeck") return identify_stribeck(a, robot_path, log_path);
  const IdentModel m = IdentModel::load(robot_path, mo);
  ReadOptions ro;
  FilterOptions fo;
  m.configure(&ro, &fo);
  ro.state_channel = a.get("--state-channel", ro.state_channel);
  ro.torque_source = a.get("--torque-source", ro.torque_source);
  if (ro.torque_source != "state" && ro.torque_source != "command" && ro.torque_source != "tension")
    throw UsageError("--torque-source must be state, command or tension");
  if (ro.torque_source == "tension" && m.kind() != ModelKind::Tendon)
    throw UsageError("--torque-source tension is for the tendon robot");
  if (ro.torque_source == "command" && m.kind() == ModelKind::Tendon)
    throw UsageError("--torque-source command is for the arms (the tendon robot: tension)");
  if (ro.torque_source == "command") ro.command_channel = "ARM_COMMAND";
  if (ro.torque_source == "tension") ro.command_channel = "TENDON_COMMAND";
  ro.command_channel = a.get("--command-channel", ro.command_channel);
  if (a.has("--cutoff-hz")) fo.cutoff_hz = rcs::parse_double("--cutoff-hz", a.get("--cutoff-hz"));
  if (!(fo.cutoff_hz > 0)) throw UsageError("--cutoff-hz must be > 0");
  if (a.has("--reversal-guard")) {
    fo.reversal_guard_s = rcs::parse_double("--reversal-guard", a.get("--reversal-guard"));
    if (fo.reversal_guard_s < 0) throw UsageError("--reversal-guard must be >= 0");
  }
  if (a.has("--decimate")) fo.decimate = static_cast<int>(rcs::parse_long("--decimate", a.get("--decimate"), 1, 100000));
  SolveOptions so;
  so.loss = a.get("--loss", "none");
  if (so.loss != "none" && so.loss != "huber" && so.loss != "cauchy") throw UsageError("--loss must be none, huber or cauchy");
  if (a.has("--loss-scale")) so.loss_scale = rcs::parse_double("--loss-scale", a.get("--loss-scale"));
  if (!(so.loss_scale > 0)) throw UsageError("--loss-scale must be > 0");
  so.physical = a.has("--physical");
  so.progress = !quiet;
  const bool consistent = a.has("--consistent");
  double prior_weight = 0.1;
  if (a.has("--prior-weight")) prior_weight = rcs::parse_double("--prior-weight", a.get("--prior-weight"));
  if (!(prior_weight > 0)) throw UsageError("--prior-weight must be > 0");
  if (consistent && so.physical) throw UsageError("--consistent and --physical exclude each other (--consistent is the stronger)");
  so.allow_undetermined = consistent;
  if (consistent && so.loss != "none") throw UsageError("--consistent fits the squared loss (--loss none)");

  std::string mode = a.get("--mode", m.kind() == ModelKind::Tendon ? "tendon" : "base");
  Parametrization par;
  if (mode == "base" && m.kind() != ModelKind::Tendon) par = base_parametrization(m);
  else if (mode == "payload") par = payload_parametrization(m);
  else if (mode == "tendon") par = tendon_parametrization(m);
  else throw UsageError("--mode " + mode + " does not fit robot " + m.robot() + " (base|payload for arms, tendon for xjoint)");
  if (consistent && par.mode != "base") throw UsageError("--consistent is for --mode base of the arms");
  progress("model " + m.robot() + ", " + std::to_string(par.names.size()) + " parameters (" + mode + ")");

  RunLog run;
  ScreenResult screen;
  {
    if (from_can) {
      if (m.kind() == ModelKind::Tendon) throw UsageError("--candump reads arm frames (Q, TAU): not the tendon robot");
      run = read_candump(log_path, a.get("--dbc"), m.robot(), m.n());
      ro.torque_source = "command (CAN)";
    } else {
      const std::vector<uint8_t> bytes = read_file_bytes(log_path);
      run = read_run(bytes.data(), bytes.size(), log_path, m.n(), ro);
      screen = screen_run(&run, m, bytes.data(), bytes.size());
    }
  }
  progress("read " + std::to_string(run.states) + " states, " + std::to_string(run.gaps.size()) + " gaps");
  for (const std::string& c : screen.cuts) progress("cut: " + c);
  for (const Gap& g : run.gaps)
    if (!quiet)
      std::fprintf(stderr, "rcs-ident: %s: gap in %s: seq %lld -> %lld (t %.4f -> %.4f s), segments fitted apart\n",
                   log_path.c_str(), ro.state_channel.c_str(), static_cast<long long>(g.seq_before),
                   static_cast<long long>(g.seq_after), g.t_before, g.t_after);
  const Samples s = process_run(run, fo);
  const int D = fo.decimate > 0 ? fo.decimate : std::max(1, static_cast<int>(std::floor(1.0 / run.dt / (2 * fo.cutoff_hz))));
  const double read_s = seconds_since(t0);
  progress("filtered: " + std::to_string(s.t.size()) + " samples");
  const Estimate e_ls = identify(m, par, s, so);
  progress("fit done: " + e_ls.termination);
  std::vector<std::string> notes;
  for (const std::string& c : screen.cuts) notes.push_back("cut: " + c);
  ConsistentFit cf;
  if (consistent) {
    ConsistentOptions co;
    co.prior_weight = prior_weight;
    co.threads = so.threads;
    cf = identify_consistent(m, par, s, e_ls, co);
    progress("consistent fit done: " + cf.est.termination);
    notes.insert(notes.end(), cf.notes.begin(), cf.notes.end());
    if (!(e_ls.cond_scaled < 1e8))
      notes.push_back("the run does not determine every base parameter (scaled condition number " +
                      std::to_string(e_ls.cond_scaled) + "): the prior decides the directions it misses");
    const VectorXd ev_ls = pseudo_inertia_min_eig(m, theta_of_base(m, par, e_ls.x));
    const VectorXd ev_c = pseudo_inertia_min_eig(m, cf.theta);
    std::string ls_bad, c_bad;
    for (int j = 0; j < ev_ls.size(); ++j) {
      if (!(ev_ls(j) > 0)) ls_bad += " " + std::to_string(j + 1);
      if (!(ev_c(j) > 0)) c_bad += " " + std::to_string(j + 1);
    }
    notes.push_back("links not physical (pseudo-inertia not positive definite): least squares (the smallest change of "
                    "the file giving its base parameters) " + std::to_string(count_nonphysical(m, theta_of_base(m, par, e_ls.x))) +
                    (ls_bad.empty() ? "" : " (link" + ls_bad + ")") + ", consistent " +
                    std::to_string(count_nonphysical(m, cf.theta)) + (c_bad.empty() ? "" : " (link" + c_bad + ")") +
                    " of " + std::to_string(ev_ls.size()));
    notes.push_back("--consistent: prior weight " + std::to_string(prior_weight) +
                    "; base parameters are map * theta of the consistent fit, std of least squares scaled by the chi2 ratio");
  }
  const Estimate& e = consistent ? cf.est : e_ls;

  Validation v;
  RunLog vrun;
  Samples vs;
  const bool have_val = a.has("--validate");
  if (have_val) {
    const std::vector<uint8_t> bytes = read_file_bytes(a.get("--validate"));
    vrun = read_run(bytes.data(), bytes.size(), a.get("--validate"), m.n(), ro);
    for (const std::string& c : screen_run(&vrun, m, bytes.data(), bytes.size()).cuts)
      notes.push_back("validation log: " + c);
    vs = process_run(vrun, fo);
    v = validate(m, par, e.x, vs);
    progress("validated on " + a.get("--validate"));
  }
  ReportInput r;
  r.robot_file = robot_path;
  r.log = log_path;
  r.validation_log = a.get("--validate");
  r.model = &m;
  r.par = &par;
  r.est = &e;
  r.run = &run;
  r.samples = &s;
  r.validation = have_val ? &v : nullptr;
  r.cutoff_hz = fo.cutoff_hz;
  r.decimate = D;
  r.loss = so.loss;
  r.torque_source = ro.torque_source;
  r.read_s = read_s;
  r.notes = notes;
  if (!e.covariance_ok) r.notes.push_back("ceres::Covariance failed: standard deviations unavailable");
  if (a.has("--out-robot")) {
    const RobotFileUpdate u = robot_file_update(m, par, e.x, consistent ? &cf.theta : nullptr);
    r.notes.insert(r.notes.end(), u.notes.begin(), u.notes.end());
    const std::string text = rewrite_robot_file(read_text_file(robot_path), u,
                                                "Identified by rcs-ident (mode " + mode + ") from " + log_path +
                                                    "; see the report for the standard deviations.");
    // It must load as the input does (the simulator's and the firmware's parser).
    try {
      const rcs::RobotFile f = rcs::RobotFile::parse(text, a.get("--out-robot"));
      if (m.kind() == ModelKind::Arm2) rcs::load_arm2(f);
      else if (m.kind() == ModelKind::Serial) rcs::load_serial_link(f);
      else rcs::load_xjoint(f);
    } catch (const std::exception& ex) {
      throw std::runtime_error(std::string("the identified parameters do not make a valid robot file: ") + ex.what());
    }
    write_text_file(a.get("--out-robot"), text);
    progress("wrote " + a.get("--out-robot"));
  }
  r.total_s = seconds_since(t0);
  if (a.has("--report")) {
    write_text_file(a.get("--report") + ".txt", report_text(r));
    write_text_file(a.get("--report") + ".json", report_json(r));
    progress("wrote " + a.get("--report") + ".txt/.json");
  } else {
    std::fputs(report_text(r).c_str(), stdout);
  }
  return 0;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep || (sep == ' ' && (c == '\t' || c == '\n'))) {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

std::string self_dir() {
  char buf[4096];
  const ssize_t k = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (k <= 0) return ".";
  std::string p(buf, static_cast<std::size_t>(k));
  return p.substr(0, p.rfind('/'));
}

int cmd_validate(int argc, char** argv) {
  const Args a = parse(argc, argv, 2,
                       {"--log", "--robot", "--plants", "--duration", "--fw-args", "--sim-args", "--bin", "--keep-logs",
                        "--report"},
                       {"--quiet"});
  ReplayOptions o;
  o.bin_dir = a.get("--bin", self_dir());
  o.fw_robot = a.need("--robot");
  o.fw_args = split(a.get("--fw-args"), ' ');
  o.sim_args = split(a.get("--sim-args"), ' ');
  o.duration_s = rcs::parse_double("--duration", a.need("--duration"));
  if (!(o.duration_s > 0 && o.duration_s <= 3600)) throw UsageError("--duration must be in (0, 3600]");
  const std::string log = a.need("--log");
  std::vector<std::pair<std::string, std::string>> plants;
  for (const std::string& item : split(a.need("--plants"), ',')) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
      throw UsageError("--plants: '" + item + "' is not NAME=FILE");
    plants.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  const IdentModel m = IdentModel::load(o.fw_robot);
  if (m.kind() == ModelKind::Tendon) throw UsageError("validate compares arm states (ARM_TRUTH): not the tendon robot");
  std::string dir = a.get("--keep-logs");
  if (dir.empty()) {
    char tmpl[] = "/tmp/rcs-ident-validate-XXXXXX";
    if (!mkdtemp(tmpl)) throw std::runtime_error("cannot make a temporary directory");
    dir = tmpl;
  }
  std::vector<ReplayComparison> res;
  for (const auto& pl : plants) {
    IdentModel::load(pl.second);  // a clear error before any run
    o.plant_robot = pl.second;
    o.log_path = dir + "/replay_" + pl.first + ".lcmlog";
    if (!a.has("--quiet")) std::fprintf(stderr, "rcs-ident: replay against %s (%s)\n", pl.first.c_str(), pl.second.c_str());
    replay(o);
    res.push_back(compare_runs(log, o.log_path, m.n()));
  }
  std::string txt = "rcs-ident validate: " + log + " replayed in lockstep (rcs-fw --robot " + o.fw_robot + " " +
                    a.get("--fw-args") + "; rcs-sim " + a.get("--sim-args") + ")\n";
  char b[400];
  std::snprintf(b, sizeof b, "%-12s %5s %13s %13s %13s %13s\n", "plant", "joint", "q RMS (rad)", "q max (rad)",
                "tau RMS (Nm)", "tau max (Nm)");
  txt += b;
  std::string js = "{\n  \"log\": \"" + log + "\",\n  \"plants\": [\n";
  auto vec = [](const Eigen::VectorXd& v) {
    std::string s = "[";
    char c[40];
    for (int i = 0; i < v.size(); ++i) {
      std::snprintf(c, sizeof c, "%s%.9g", i ? ", " : "", v(i));
      s += c;
    }
    return s + "]";
  };
  for (std::size_t k = 0; k < plants.size(); ++k) {
    const ReplayComparison& c = res[k];
    for (int j = 0; j < m.n(); ++j) {
      std::snprintf(b, sizeof b, "%-12s %5d %13.4g %13.4g %13.4g %13.4g\n", plants[k].first.c_str(), j + 1, c.q_rms(j),
                    c.q_max(j), c.tau_rms(j), c.tau_max(j));
      txt += b;
    }
    // Series every 10th matched sample for the plot.
    std::string series;
    for (int j = 0; j < m.n(); ++j) {
      const long N = c.t.size(), K = (N + 9) / 10;
      Eigen::VectorXd tt(K), qr(K), qq(K), tr(K), tq(K);
      for (long i = 0; i < K; ++i) {
        tt(i) = c.t(10 * i);
        qr(i) = c.q_ref(10 * i, j);
        qq(i) = c.q(10 * i, j);
        tr(i) = c.tau_ref(10 * i, j);
        tq(i) = c.tau(10 * i, j);
      }
      if (j == 0) series += "\"t_s\": " + vec(tt);
      series += ", \"q_log_" + std::to_string(j + 1) + "\": " + vec(qr) + ", \"q_replay_" + std::to_string(j + 1) +
                "\": " + vec(qq) + ", \"tau_log_" + std::to_string(j + 1) + "\": " + vec(tr) + ", \"tau_replay_" +
                std::to_string(j + 1) + "\": " + vec(tq);
    }
    js += "    {\"name\": \"" + plants[k].first + "\", \"robot\": \"" + plants[k].second +
          "\", \"matched\": " + std::to_string(c.matched) + ", \"q_rms_rad\": " + vec(c.q_rms) +
          ", \"q_max_rad\": " + vec(c.q_max) + ", \"tau_rms_nm\": " + vec(c.tau_rms) + ", \"tau_max_nm\": " +
          vec(c.tau_max) + ",\n     " + series + "}" + (k + 1 < plants.size() ? ",\n" : "\n");
  }
  js += "  ]\n}\n";
  if (a.has("--report")) {
    write_text_file(a.get("--report") + ".txt", txt);
    write_text_file(a.get("--report") + ".json", js);
  }
  std::fputs(txt.c_str(), stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string sub = argc > 1 ? argv[1] : "";
    if (sub == "--help" || sub == "-h" || sub == "help") {
      std::fputs(kHelp, stdout);
      return 0;
    }
    for (int i = 2; i < argc; ++i)
      if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
        std::fputs(kHelp, stdout);
        return 0;
      }
    if (sub == "identify") return cmd_identify(argc, argv);
    if (sub == "excite") return cmd_excite(argc, argv);
    if (sub == "synth") return cmd_synth(argc, argv);
    if (sub == "validate") return cmd_validate(argc, argv);
    throw UsageError(sub.empty() ? "a subcommand is required (identify, validate, excite, synth)"
                                 : "unknown subcommand '" + sub + "' (identify, validate, excite, synth)");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rcs-ident: %s\n(rcs-ident --help for usage)\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcs-ident: error: %s\n", e.what());
    return 1;
  }
}
