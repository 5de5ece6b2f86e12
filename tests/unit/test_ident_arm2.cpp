// The 2-link arm on synthetic logs with known
// truth (the truth robot file below; the plant is the host model, see
// rcs_ident/synth.hpp), in two modes:
//  (a) every base parameter and friction coefficient from scratch, the truth
//      being the closed-form regrouping of the truth file's parameters;
//  (b) the payload (m_t, J_t) and friction with the link parameters known.
// Noise-free within 0.5% of truth; with 2^14-count encoder quantization and
// torque noise of 1% of its RMS within 3%, and each inside 3 reported standard
// deviations in at least 18 of 20 seeded runs.
#include <gtest/gtest.h>

#include <cmath>

#include "rcs/arm2.hpp"
#include "test_ident_util.hpp"

using namespace rcs_ident;
using namespace ident_test;
using Eigen::VectorXd;

namespace {

// The paper's scenario payload and friction on both joints.
const std::map<std::string, std::string> kTruth = {{"payload_mass_kg", "0.147"},
                                                   {"payload_inertia_kgm2", "0.0005"},
                                                   {"viscous_nm_s_rad", "[0.02, 0.01]"},
                                                   {"coulomb_nm", "[0.05, 0.03]"}};

struct Arm2 : ::testing::Test {
  static void SetUpTestSuite() {
    truth_path = truth_file("arm2.robot", kTruth, "arm2_truth.robot");
    exc = read_excitation(excitations() + "arm2.exc");
  }
  static std::string truth_path;
  static Excitation exc;
  IdentModel truth = IdentModel::load(truth_path);
  IdentModel nominal = IdentModel::load(robots() + "arm2.robot");  // what the user has: no payload, no friction
};
std::string Arm2::truth_path;
Excitation Arm2::exc;

// Truth in mode (a): the regrouped base parameters from the truth file's values,
// written out by hand (ZZ1R = J1 + m1 lg1^2 + (m2 + m_t) l1^2, ...).
VectorXd base_truth(const rcs::Arm2Model& a) {
  const double M2 = a.m[1] + a.m_t;
  VectorXd b(8);
  b << a.J[0] + a.m[0] * a.lg[0] * a.lg[0] + M2 * a.l[0] * a.l[0],  // ZZ1R
      a.m[0] * a.lg[0] + M2 * a.l[0],                              // MX1R
      a.J[1] + a.m[1] * a.lg[1] * a.lg[1] + a.J_t + a.m_t * a.l[1] * a.l[1],  // ZZ2
      a.m[1] * a.lg[1] + a.m_t * a.l[1],                                      // MX2
      a.viscous[0], a.coulomb[0], a.viscous[1], a.coulomb[1];
  return b;
}

VectorXd payload_truth(const rcs::Arm2Model& a) {
  VectorXd b(6);
  b << a.m_t, a.J_t, a.viscous[0], a.coulomb[0], a.viscous[1], a.coulomb[1];
  return b;
}

}  // namespace

TEST_F(Arm2, TruthIsWhatTheTestSays) {
  // Guards against a silently ignored key in the truth file.
  EXPECT_DOUBLE_EQ(truth.arm2.m_t, 0.147);
  EXPECT_DOUBLE_EQ(truth.arm2.coulomb[1], 0.03);
  const Parametrization p = base_parametrization(nominal);
  ASSERT_EQ(p.names.size(), 8u);
  EXPECT_EQ(p.names[0], "ZZ1R");
  EXPECT_EQ(p.names[1], "MX1R");
  EXPECT_EQ(p.names[2], "ZZ2");
  EXPECT_EQ(p.names[3], "MX2");
  EXPECT_EQ(p.names[4], "fv1");
  EXPECT_EQ(p.names[5], "fc1");
}

TEST_F(Arm2, NoiseFreeBothModesWithinHalfAPercent) {
  SynthOptions so;
  so.duration_s = 20;
  const SynthResult r = synthesize(truth, exc, so);
  EXPECT_LT(r.max_tracking_error, 0.01);
  const VectorXd bt = base_truth(truth.arm2), pt = payload_truth(truth.arm2);
  const Parametrization pa = base_parametrization(nominal), pb = payload_parametrization(nominal);
  const Fit fa = fit(nominal, pa, r.log), fb = fit(nominal, pb, r.log);
  for (int i = 0; i < bt.size(); ++i)
    EXPECT_NEAR(fa.est.x(i), bt(i), 0.005 * std::abs(bt(i))) << "(a) " << pa.names[i];
  for (int i = 0; i < pt.size(); ++i)
    EXPECT_NEAR(fb.est.x(i), pt(i), 0.005 * std::abs(pt(i))) << "(b) " << pb.names[i];
  EXPECT_TRUE(fa.est.covariance_ok);
  EXPECT_TRUE(fb.est.covariance_ok);
}

TEST_F(Arm2, NoisyTwentySeedsWithinThreePercentAndThreeSigma) {
  const VectorXd bt = base_truth(truth.arm2), pt = payload_truth(truth.arm2);
  const Parametrization pa = base_parametrization(nominal), pb = payload_parametrization(nominal);
  std::vector<int> inside_a(bt.size(), 0), inside_b(pt.size(), 0);
  double worst_a = 0, worst_b = 0;
  const int runs = 20;
  for (int seed = 1; seed <= runs; ++seed) {
    SynthOptions so;
    so.duration_s = 20;
    so.encoder_counts = 16384;
    so.tau_noise_rel = 0.01;
    so.seed = static_cast<uint64_t>(seed);
    const SynthResult r = synthesize(truth, exc, so);
    const Fit fa = fit(nominal, pa, r.log), fb = fit(nominal, pb, r.log);
    for (int i = 0; i < bt.size(); ++i) {
      const double err = std::abs(fa.est.x(i) - bt(i));
      worst_a = std::max(worst_a, err / std::abs(bt(i)));
      EXPECT_LT(err, 0.03 * std::abs(bt(i))) << "(a) " << pa.names[i] << " seed " << seed;
      inside_a[i] += err <= 3 * fa.est.stddev(i);
    }
    for (int i = 0; i < pt.size(); ++i) {
      const double err = std::abs(fb.est.x(i) - pt(i));
      worst_b = std::max(worst_b, err / std::abs(pt(i)));
      EXPECT_LT(err, 0.03 * std::abs(pt(i))) << "(b) " << pb.names[i] << " seed " << seed;
      inside_b[i] += err <= 3 * fb.est.stddev(i);
    }
  }
  for (int i = 0; i < bt.size(); ++i) {
    EXPECT_GE(inside_a[i], 18) << "(a) " << pa.names[i] << " inside 3 sigma in " << inside_a[i] << "/20";
    std::printf("(a) %-5s inside 3 sigma %2d/20\n", pa.names[i].c_str(), inside_a[i]);
  }
  for (int i = 0; i < pt.size(); ++i) {
    EXPECT_GE(inside_b[i], 18) << "(b) " << pb.names[i] << " inside 3 sigma in " << inside_b[i] << "/20";
    std::printf("(b) %-5s inside 3 sigma %2d/20\n", pb.names[i].c_str(), inside_b[i]);
  }
  std::printf("worst relative error over 20 seeds: (a) %.3f%%, (b) %.3f%%\n", 100 * worst_a, 100 * worst_b);
}

TEST_F(Arm2, GapsAreReportedAndTheSegmentsStillFit) {
  SynthOptions so;
  so.duration_s = 20;
  so.drop_seq = {{5000, 5200}, {12000, 12003}};
  const SynthResult r = synthesize(truth, exc, so);
  const Parametrization pb = payload_parametrization(nominal);
  const Fit f = fit(nominal, pb, r.log);
  ASSERT_EQ(f.run.gaps.size(), 2u);
  EXPECT_EQ(f.run.gaps[0].seq_before, 4999);
  EXPECT_EQ(f.run.gaps[0].seq_after, 5201);
  EXPECT_EQ(f.run.gaps[1].seq_before, 11999);
  EXPECT_EQ(f.run.segments.size(), 3u);
  EXPECT_EQ(f.samples.segments_used, 3);
  const VectorXd pt = payload_truth(truth.arm2);
  for (int i = 0; i < pt.size(); ++i) EXPECT_NEAR(f.est.x(i), pt(i), 0.005 * std::abs(pt(i))) << pb.names[i];
}

TEST_F(Arm2, IdentifiedRobotFileLoadsAndReproducesTheTruth) {
  SynthOptions so;
  so.duration_s = 20;
  so.encoder_counts = 16384;
  so.tau_noise_rel = 0.01;
  so.seed = 99;
  const SynthResult r = synthesize(truth, exc, so);
  for (const std::string mode : {"base", "payload"}) {
    const Parametrization p = mode == "base" ? base_parametrization(nominal) : payload_parametrization(nominal);
    const Fit f = fit(nominal, p, r.log);
    const RobotFileUpdate u = robot_file_update(nominal, p, f.est.x);
    const std::string text = rewrite_robot_file(read_text_file(robots() + "arm2.robot"), u, "test");
    const rcs::Arm2Model a = rcs::load_arm2(rcs::RobotFile::parse(text, "identified.robot"));
    // The written file's dynamics against the truth's, at states of the range.
    double worst = 0, scale = 0;
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector2d q(-3 + 0.12 * k, 2 - 0.08 * k), qd(std::sin(k), std::cos(k)), qdd(3 * std::cos(k), -2.0);
      const Eigen::Vector2d t1 = rcs::inertia(a, q) * qdd + rcs::bias(a, q, qd) + rcs::friction(a, qd);
      const Eigen::Vector2d t0 = rcs::inertia(truth.arm2, q) * qdd + rcs::bias(truth.arm2, q, qd) +
                                 rcs::friction(truth.arm2, qd);
      worst = std::max(worst, (t1 - t0).cwiseAbs().maxCoeff());
      scale = std::max(scale, t0.cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 0.01 * scale) << mode;
    if (mode == "payload") {
      EXPECT_NEAR(a.m_t, 0.147, 0.03 * 0.147);
      EXPECT_NEAR(a.J_t, 0.0005, 0.03 * 0.0005);
    }
  }
}

TEST_F(Arm2, ValidationOnAHeldOutLog) {
  SynthOptions so;
  so.duration_s = 20;
  so.encoder_counts = 16384;
  so.tau_noise_rel = 0.01;
  so.seed = 7;
  const SynthResult fit_log = synthesize(truth, exc, so);
  // Held out: another excitation (the same series at 0.8 x amplitude) and seed.
  Excitation e2 = exc;
  e2.a *= 0.8;
  e2.b *= 0.8;
  so.seed = 8;
  const SynthResult val_log = synthesize(truth, e2, so);
  const Parametrization p = base_parametrization(nominal);
  const Fit f = fit(nominal, p, fit_log.log);
  const Validation v = validate(nominal, p, f.est.x, samples_of(nominal, val_log.log));
  for (int j = 0; j < 2; ++j) {
    EXPECT_LT(v.rel_error(j), 0.03) << "joint " << j;
    EXPECT_GT(v.rms_measured(j), 0.01);
  }
  // The nominal model (no payload, no friction) must do visibly worse: the check can fail.
  const Validation v0 = validate(nominal, p, p.x_file, samples_of(nominal, val_log.log));
  EXPECT_GT(v0.rel_error.maxCoeff(), 5 * v.rel_error.maxCoeff());
}

TEST_F(Arm2, PhysicalBoundsHoldAndRobustLossAgrees) {
  // A run without friction and without payload: the unconstrained estimates of
  // the zero parameters scatter around 0 with either sign; with --physical
  // none is negative. A Huber loss gives the same payload on clean data.
  SynthOptions so;
  so.duration_s = 20;
  so.encoder_counts = 16384;
  so.tau_noise_rel = 0.01;
  so.seed = 3;
  const SynthResult r = synthesize(nominal, exc, so);
  const Parametrization pb = payload_parametrization(nominal);
  SolveOptions phys;
  phys.physical = true;
  const Fit f = fit(nominal, pb, r.log, phys);
  for (int i = 0; i < f.est.x.size(); ++i) {
    EXPECT_GE(f.est.x(i), 0.0) << pb.names[i];
    EXPECT_LT(f.est.x(i), 0.01) << pb.names[i];
  }
  SolveOptions huber;
  huber.loss = "huber";
  const Fit fh = fit(nominal, pb, r.log, huber), f0 = fit(nominal, pb, r.log);
  EXPECT_LT(f0.est.x.minCoeff(), 0.0) << "this run should have a negative unconstrained estimate: pick another seed";
  for (int i = 0; i < f0.est.x.size(); ++i) EXPECT_NEAR(fh.est.x(i), f0.est.x(i), 3 * f0.est.stddev(i)) << pb.names[i];
}
