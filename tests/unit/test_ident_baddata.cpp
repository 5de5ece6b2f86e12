// Bad data (rcs_ident/screen.hpp), on synthetic 2-link runs with known truth
// (payload and friction) whose logs are then spoiled as a real run would be:
//  - a controller fault at 8 s, after which the drives give no torque while
//    the logged q goes on (the log is wrong for the model from then on): the
//    cut is stated, the fit on what is left is within 3 % of truth, and the
//    same log fitted without the cut is not (the cut matters);
//  - torque saturation (the drive reports its clamp tau_max while the motor
//    gave more): cut with its guard and fitted within 3 %; saturated most of
//    the time: refused;
//  - runs too short for the parameters asked: refused with a one-line reason,
//    also through the CLI (exit 1, one line on stderr).
#include <gtest/gtest.h>

#include <cmath>

#include "cli_proc.hpp"
#include "rcs/arm_state_t.hpp"
#include "rcs/controller_status_t.hpp"
#include "rcs_ident/lcm_log.hpp"
#include "rcs_ident/screen.hpp"
#include "test_ident_util.hpp"

using namespace rcs_ident;
using namespace ident_test;
using Eigen::VectorXd;

namespace {

const std::map<std::string, std::string> kTruth = {{"payload_mass_kg", "0.147"},
                                                   {"payload_inertia_kgm2", "0.0005"},
                                                   {"viscous_nm_s_rad", "[0.02, 0.01]"},
                                                   {"coulomb_nm", "[0.05, 0.03]"}};

std::vector<uint8_t> arm2_run(double duration_s) {
  const IdentModel truth = IdentModel::load(truth_file("arm2.robot", kTruth, "bad_truth.robot"));
  SynthOptions so;
  so.duration_s = duration_s;
  so.encoder_counts = 1L << 14;
  so.tau_noise_rel = 0.01;
  so.seed = 7;
  return synthesize(truth, read_excitation(excitations() + "arm2.exc"), so).log;
}

// The log with each ARM_STATE's torque changed by f(t, tau), and a
// CTRL_STATUS at 10 Hz (fault from fault_t on, if >= 0).
template <class F>
std::vector<uint8_t> spoil(const std::vector<uint8_t>& log, F f, double fault_t) {
  const LogContents c = parse_lcm_log(log.data(), log.size());
  LcmLogWriter w;
  for (const LogEvent& e : c.events) {
    if (e.channel != "ARM_STATE") {
      w.add(e.channel, e.timestamp_us, log.data() + e.data_offset, e.data_size);
      continue;
    }
    rcs::arm_state_t s{};
    s.decode(log.data() + e.data_offset, 0, static_cast<int>(e.data_size));
    f(s.t_us * 1e-6, s.tau_applied_nm);
    w.add_message("ARM_STATE", e.timestamp_us, s);
    if (s.seq % 100 == 0) {
      rcs::controller_status_t st{};
      st.seq = s.seq / 100;
      st.t_us = s.t_us;
      const bool fault = fault_t >= 0 && s.t_us * 1e-6 >= fault_t;
      st.state = fault ? rcs::controller_status_t::STATE_FAULT : rcs::controller_status_t::STATE_RUNNING;
      st.state_name = fault ? "fault" : "running";
      st.fault_reason = fault ? "tracking_error" : "";
      w.add_message("CTRL_STATUS", e.timestamp_us, st);
    }
  }
  return w.bytes();
}

struct Screened {
  ScreenResult screen;
  Estimate est;
};

Screened fit_screened(const IdentModel& m, const Parametrization& p, const std::vector<uint8_t>& log, bool cut) {
  ReadOptions ro;
  FilterOptions fo;
  m.configure(&ro, &fo);
  RunLog run = read_run(log.data(), log.size(), "spoiled", m.n(), ro);
  Screened s;
  if (cut) s.screen = screen_run(&run, m, log.data(), log.size());
  SolveOptions so;
  so.threads = 1;
  s.est = identify(m, p, process_run(run, fo), so);
  return s;
}

double worst_rel_error(const VectorXd& x, const VectorXd& truth) {
  return (x - truth).cwiseQuotient(truth.cwiseAbs()).cwiseAbs().maxCoeff();
}

}  // namespace

TEST(BadData, ControllerFaultIsCut) {
  const IdentModel truth = IdentModel::load(truth_file("arm2.robot", kTruth, "bad_truth2.robot"));
  const IdentModel m = IdentModel::load(robots() + "arm2.robot");
  const Parametrization p = payload_parametrization(m);
  const VectorXd x_true = payload_parametrization(truth).x_file;
  const std::vector<uint8_t> log = spoil(arm2_run(14), [](double t, double* tau) {
    if (t >= 8.0) tau[0] = tau[1] = 0;  // the fault reaction: no torque
  }, 8.0);
  const Screened s = fit_screened(m, p, log, true);
  ASSERT_EQ(s.screen.cuts.size(), 1u);
  EXPECT_NE(s.screen.cuts[0].find("controller fault 'tracking_error' at t = 8.000 s"), std::string::npos) << s.screen.cuts[0];
  EXPECT_NEAR(s.screen.fault_t_s, 8.0, 1e-9);
  EXPECT_LT(worst_rel_error(s.est.x, x_true), 0.03);
  EXPECT_GT(worst_rel_error(fit_screened(m, p, log, false).est.x, x_true), 0.1);  // uncut: garbage
}

TEST(BadData, SaturationIsCutOrRefused) {
  const IdentModel truth = IdentModel::load(truth_file("arm2.robot", kTruth, "bad_truth3.robot"));
  const VectorXd x_true = payload_parametrization(truth).x_file;
  const std::vector<uint8_t> clean = arm2_run(14);
  // The drive limit: at 90 % of the run's peak torque of joint 1.
  double peak = 0;
  spoil(clean, [&](double, double* tau) { peak = std::max(peak, std::abs(tau[0])); }, -1);
  const double lim = 0.9 * peak;
  char v[64];
  std::snprintf(v, sizeof v, "[%.6g, 50]", lim);
  const IdentModel m = IdentModel::load(truth_file("arm2.robot", {{"tau_max_nm", v}}, "bad_limited.robot"));
  const Parametrization p = payload_parametrization(m);
  const std::vector<uint8_t> log = spoil(clean, [&](double, double* tau) { tau[0] = std::clamp(tau[0], -lim, lim); }, -1);
  const Screened s = fit_screened(m, p, log, true);
  ASSERT_EQ(s.screen.cuts.size(), 1u);
  EXPECT_NE(s.screen.cuts[0].find("torque saturation"), std::string::npos);
  EXPECT_GT(s.screen.saturated_states, 0);
  EXPECT_LT(worst_rel_error(s.est.x, x_true), 0.03);
  EXPECT_GT(worst_rel_error(fit_screened(m, p, log, false).est.x, x_true), 0.03);
  // Limit at 5 % of the peak: saturated most of the time.
  std::snprintf(v, sizeof v, "[%.6g, %.6g]", 0.05 * peak, 0.05 * peak);
  const IdentModel m2 = IdentModel::load(truth_file("arm2.robot", {{"tau_max_nm", v}}, "bad_limited2.robot"));
  ReadOptions ro;
  RunLog run = read_run(clean.data(), clean.size(), "saturated", 2, ro);
  try {
    screen_run(&run, m2, clean.data(), clean.size());
    FAIL() << "not refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("refused: the torque is at its limit"), std::string::npos) << e.what();
  }
}

TEST(BadData, TooShortIsRefused) {
  const IdentModel m = IdentModel::load(robots() + "arm2.robot");
  // 0.4 s: no gap-free segment longer than the filter's ends and 3 samples.
  const std::vector<uint8_t> tiny = arm2_run(0.4);
  try {
    fit_screened(m, base_parametrization(m), tiny, true);
    FAIL() << "not refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("run too short"), std::string::npos) << e.what();
  }
  // The CLI: exit 1, one line.
  const std::string path = temp_path("tiny.lcmlog");
  FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_TRUE(f);
  std::fwrite(tiny.data(), 1, tiny.size(), f);
  std::fclose(f);
  const rcs_test::Proc r = rcs_test::sh(std::string(RCS_BIN_DIR) + "/rcs-ident identify --quiet --robot " + robots() +
                                        "arm2.robot --log " + path + " 2>&1 >/dev/null");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  EXPECT_NE(r.out.find("run too short"), std::string::npos) << r.out;
  std::remove(path.c_str());
}

TEST(BadData, UndeterminedParametersAreRefusedUnlessConsistent) {
  // The Puma over 2 s: 222 equations for 58 base parameters, but the
  // regressor is rank deficient (scaled condition number infinite).
  const IdentModel m = IdentModel::load(robots() + "puma560.robot");
  SynthOptions so;
  so.duration_s = 2;
  so.encoder_counts = 1L << 20;
  so.tau_noise_rel = 0.01;
  const std::vector<uint8_t> log = synthesize(m, read_excitation(excitations() + "puma560.exc"), so).log;
  const Parametrization p = base_parametrization(m);
  try {
    fit(m, p, log);
    FAIL() << "not refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("refused: the run does not determine the 58 parameters asked"),
              std::string::npos)
        << e.what();
  }
  SolveOptions o;
  o.allow_undetermined = true;
  EXPECT_NO_THROW(fit(m, p, log, o));
}
