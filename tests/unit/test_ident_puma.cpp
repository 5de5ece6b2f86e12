// The Puma 560: a 60 s synthetic log at
// 1 kHz of the robot file's model (toolbox friction, Coulomb smoothed as the
// simulator does) along identification/excitations/puma560.exc, with torque
// noise of 1% of each joint's RMS and encoder quantization of 2^20 counts per
// link turn (the Puma's encoders are on the motors: 2^14 counts there times
// gear ratios of 54..108). Base parameters with a relative standard deviation
// under 5% must be within 5% of the truth (the regrouped robot-file values),
// the torque RMS error on a held-out log under 3% of the measured RMS; the
// time is printed (a benchmark figure, not asserted).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "rcs/robot_file.hpp"
#include "rcs/serial_link.hpp"
#include "test_ident_util.hpp"

using namespace rcs_ident;
using namespace ident_test;
using Eigen::VectorXd;

TEST(Puma, BaseParametersAndHeldOutValidation) {
  const IdentModel m = IdentModel::load(robots() + "puma560.robot");
  const Excitation exc = read_excitation(excitations() + "puma560.exc");
  SynthOptions so;
  so.duration_s = 60;
  so.encoder_counts = 1L << 20;
  so.tau_noise_rel = 0.01;
  so.seed = 4;
  const SynthResult r = synthesize(m, exc, so);
  Excitation e2 = exc;  // held out: 0.8 x the amplitude, another seed
  e2.a *= 0.8;
  e2.b *= 0.8;
  so.duration_s = 20;
  so.seed = 5;
  const SynthResult rv = synthesize(m, e2, so);

  const auto t0 = std::chrono::steady_clock::now();
  const Parametrization p = base_parametrization(m);
  const Fit f = fit(m, p, r.log);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("Puma 560, 60 s at 1 kHz: %zu bytes of log, base parameters + fit + covariance in %.2f s (1 thread)\n",
              r.log.size(), secs);
  ASSERT_TRUE(f.est.covariance_ok);
  // Truth: the robot file's standard parameters mapped to the base (independently
  // checked against rne in test_ident_model).
  const VectorXd truth = p.base.map * m.theta_file();
  int well = 0;
  for (int i = 0; i < f.est.x.size(); ++i) {
    const double rel_std = f.est.stddev(i) / std::abs(f.est.x(i));
    if (!(rel_std < 0.05)) continue;
    ++well;
    EXPECT_NEAR(f.est.x(i), truth(i), 0.05 * std::abs(truth(i)))
        << p.names[i] << " = " << p.combination[i] << ", rel std " << rel_std;
  }
  std::printf("%d of %zu base parameters with relative std < 5%%\n", well, p.names.size());
  EXPECT_GE(well, 30);  // every friction coefficient (18) and the main inertial terms
  // The identified robot file loads (the simulator's and the firmware's format)
  // and its parameters give the identified base parameters back.
  {
    const RobotFileUpdate u = robot_file_update(m, p, f.est.x);
    const std::string text = rewrite_robot_file(read_text_file(robots() + "puma560.robot"), u, "test");
    const rcs::SerialLink s = rcs::load_serial_link(rcs::RobotFile::parse(text, "identified.robot"));
    VectorXd th(m.num_params());
    for (int j = 0; j < 6; ++j) th.segment<10>(10 * j) = serial_standard_params(s.links[j]);
    for (int j = 0; j < 6; ++j) {
      th(60 + j) = s.links[j].Jm_link;
      th(66 + 3 * j) = s.links[j].B_link;
      th(67 + 3 * j) = s.links[j].Tc_pos_link;
      th(68 + 3 * j) = s.links[j].Tc_neg_link;
    }
    const VectorXd beta = p.base.map * th;
    for (int i = 0; i < beta.size(); ++i)
      EXPECT_NEAR(beta(i), f.est.x(i), 1e-6 * (1 + std::abs(f.est.x(i)))) << p.names[i];
  }
  const Validation v = validate(m, p, f.est.x, samples_of(m, rv.log));
  for (int j = 0; j < 6; ++j) {
    std::printf("validation joint %d: measured RMS %.4g N m, error %.3f%%\n", j + 1, v.rms_measured(j),
                100 * v.rel_error(j));
    EXPECT_LT(v.rel_error(j), 0.03) << "joint " << j + 1;
  }
}
