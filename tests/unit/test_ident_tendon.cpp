// The tendon robot's pivot friction f_v and spring
// stiffness k within 2% of the robot file's, with 2^14-count quantization of
// the joint angles and torque noise of 1% of its RMS, along the tension
// excitation identification/excitations/xjoint2.exc (tensions within
// [5, 40] N), from a log written like the simulator's (tau_applied = Z(q) f),
// with both torque sources: `tension` (the default: Z(q) at mid-period times
// the logged tensions, noisy) and `state` (the simulator's tau_applied_nm,
// noisy, whose Z(q) lags half a period: about 1% on f_v, still within 2%).
#include <gtest/gtest.h>

#include <cmath>

#include "test_ident_util.hpp"

using namespace rcs_ident;
using namespace ident_test;

TEST(Tendon, StiffnessAndFrictionWithinTwoPercent) {
  // Truth off the robot file's values so a fit that returns the file fails.
  const std::string truth_path =
      truth_file("xjoint2.robot", {{"spring_stiffness_n_m", "750"}, {"pivot_viscous_nm_s_rad", "0.015"}},
                 "xjoint_truth.robot");
  const IdentModel truth = IdentModel::load(truth_path);
  const IdentModel nominal = IdentModel::load(robots() + "xjoint2.robot");
  const Excitation exc = read_excitation(excitations() + "xjoint2.exc");
  ASSERT_EQ(exc.kind, "tension");
  for (uint64_t seed : {1, 2, 3}) {
    SynthOptions so;
    so.duration_s = 20;
    so.encoder_counts = 16384;
    so.tau_noise_rel = 0.01;
    so.seed = seed;
    const SynthResult r = synthesize(truth, exc, so);
    const Parametrization p = tendon_parametrization(nominal);
    for (const char* source : {"tension", "state"}) {
      ReadOptions ro;
      FilterOptions fo;
      nominal.configure(&ro, &fo);
      ro.torque_source = source;
      const RunLog run = read_run(r.log.data(), r.log.size(), "synthetic", 2, ro);
      const Estimate e = identify(nominal, p, process_run(run, fo));
      EXPECT_NEAR(e.x(0), 750, 0.02 * 750) << "k, seed " << seed << ", " << source;
      EXPECT_NEAR(e.x(1), 0.015, 0.02 * 0.015) << "f_v, seed " << seed << ", " << source;
      std::printf("seed %d, source %-7s: k = %.2f N/m (std %.2g), f_v = %.5f N m s/rad (std %.2g)\n",
                  static_cast<int>(seed), source, e.x(0), e.stddev(0), e.x(1), e.stddev(1));
    }
  }
}
