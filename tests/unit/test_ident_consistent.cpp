// Physically consistent identification (rcs_ident/consistent.hpp) on synthetic
// runs with known truth.
//  - The pseudo-inertia of a body of point masses, built from the masses
//    (J = sum m_i [p_i; 1][p_i; 1]^T), equals the one of its standard
//    parameters (computed from the masses independently: I_O = sum m (|p|^2 1
//    - p p^T)); log-Cholesky coordinates map back to the same matrix.
//  - Cases where least squares leaves links that no body has (the smallest
//    change of the robot file giving its base parameters, as rcs-ident writes
//    it): a short run, heavy torque noise, 2^14 counts per link turn on the
//    Puma, and a short noisy 2-link run. Every link is physical with
//    --consistent, the held-out torque RMS is no worse than least squares'
//    (2 %, worst joint), the base parameters no further from the truth; the table of
//    docs/identification.md is printed.
// The Puma's prior is puma560.robot with its two links that are not physical
// made so (link 1: m = 1 kg, Ixx = Izz = 0.2; link 3: Izz = 0.03; the
// published link 3 breaks the triangle inequality Ixx + Izz >= Iyy); the
// truth carries a 0.5 kg tool on link 6 (m6 = 0.59, COM z = 0.06 m).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rcs_ident/consistent.hpp"
#include "test_ident_util.hpp"

using namespace rcs_ident;
using namespace ident_test;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

const char kPumaInertia[] =
    "[0.2, 0.35, 0.2, 0, 0, 0,   0.13, 0.524, 0.539, 0, 0, 0,   0.066, 0.086, 0.03, 0, 0, 0,   0.0018, 0.0013, "
    "0.0018, 0, 0, 0,   0.0003, 0.0004, 0.0003, 0, 0, 0,   0.00015, 0.00015, 0.00004, 0, 0, 0]";

std::map<std::string, std::string> puma_prior() {
  return {{"mass_kg", "[1, 17.4, 4.8, 0.82, 0.34, 0.09]"}, {"inertia_kgm2", kPumaInertia}};
}

std::map<std::string, std::string> puma_truth() {
  auto t = puma_prior();
  t["mass_kg"] = "[1, 17.4, 4.8, 0.82, 0.34, 0.59]";
  t["com_m"] = "[0, 0, 0,   -0.3638, 0.006, 0.2275,   -0.0203, -0.0141, 0.07,   0, 0.019, 0,   0, 0, 0,   0, 0, 0.06]";
  return t;
}

struct Case {
  std::string name, prior_file, exc;
  std::map<std::string, std::string> prior, truth;
  double duration_s;
  long counts;
  double noise;
};

struct Outcome {
  int ls_bad = 0, c_bad = 0;
  double min_eig_c = 0;
  VectorXd rms_ls, rms_c;        // held-out torque RMS error / measured, per joint
  double err_ls = 0, err_c = 0;  // max |beta - beta_true| / |beta_true| over the well-determined base parameters
  double z_ls = 0, z_c = 0;      // RMS of (beta - beta_true) / std over all base parameters
};

Outcome run(const Case& c) {
  const std::string prior = truth_file(c.prior_file, c.prior, c.name + "_prior.robot");
  const std::string truth = truth_file(c.prior_file, c.truth, c.name + "_truth.robot");
  const IdentModel mp = IdentModel::load(prior), mt = IdentModel::load(truth);
  const Excitation exc = read_excitation(excitations() + c.exc);
  SynthOptions so;
  so.duration_s = c.duration_s;
  so.encoder_counts = c.counts;
  so.tau_noise_rel = c.noise;
  so.seed = 4;
  const SynthResult r = synthesize(mt, exc, so);
  Excitation ev = exc;  // held out: 0.8 x the amplitude, another seed, 6 s, 2^20 counts, 1 % noise
  ev.a *= 0.8;
  ev.b *= 0.8;
  so.duration_s = 6;
  so.encoder_counts = 1L << 20;
  so.tau_noise_rel = 0.01;
  so.seed = 5;
  const Samples sv = samples_of(mp, synthesize(mt, ev, so).log);
  const Parametrization p = base_parametrization(mp);
  const Fit f = fit(mp, p, r.log);
  ConsistentOptions co;
  co.threads = 1;
  const ConsistentFit cf = identify_consistent(mp, p, f.samples, f.est, co);
  Outcome o;
  o.ls_bad = count_nonphysical(mp, theta_of_base(mp, p, f.est.x));
  o.c_bad = count_nonphysical(mp, cf.theta);
  o.min_eig_c = pseudo_inertia_min_eig(mp, cf.theta).minCoeff();
  o.rms_ls = validate(mp, p, f.est.x, sv).rel_error;
  o.rms_c = validate(mp, p, cf.est.x, sv).rel_error;
  const VectorXd bt = p.base.map * mt.theta_file();
  double zl = 0, zc = 0;
  for (int i = 0; i < bt.size(); ++i) {
    zl += std::pow((f.est.x(i) - bt(i)) / f.est.stddev(i), 2);
    zc += std::pow((cf.est.x(i) - bt(i)) / f.est.stddev(i), 2);
    if (!(f.est.stddev(i) < 0.05 * std::abs(bt(i)))) continue;
    o.err_ls = std::max(o.err_ls, std::abs(f.est.x(i) - bt(i)) / std::abs(bt(i)));
    o.err_c = std::max(o.err_c, std::abs(cf.est.x(i) - bt(i)) / std::abs(bt(i)));
  }
  o.z_ls = std::sqrt(zl / bt.size());
  o.z_c = std::sqrt(zc / bt.size());
  return o;
}

}  // namespace

TEST(Consistent, PseudoInertiaOfPointMasses) {
  const IdentModel m = IdentModel::load(robots() + "puma560.robot");
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 0.2);
  std::uniform_real_distribution<double> u(0.1, 2);
  VectorXd theta = m.theta_file();
  MatrixXd J = MatrixXd::Zero(4, 4);
  Eigen::Matrix3d IO = Eigen::Matrix3d::Zero();
  Eigen::Vector3d h = Eigen::Vector3d::Zero();
  double mass = 0;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Vector3d p(g(rng), g(rng), g(rng));
    const double mi = u(rng);
    Eigen::Vector4d ph;
    ph << p, 1;
    J += mi * ph * ph.transpose();
    IO += mi * (p.squaredNorm() * Eigen::Matrix3d::Identity() - p * p.transpose());
    h += mi * p;
    mass += mi;
  }
  theta.segment<10>(20) << IO(0, 0), IO(0, 1), IO(0, 2), IO(1, 1), IO(1, 2), IO(2, 2), h(0), h(1), h(2), mass;
  EXPECT_LT((pseudo_inertia(m, theta, 2) - J).norm(), 1e-12 * J.norm());
  const VectorXd xi = log_cholesky_of(J);
  EXPECT_LT((pseudo_inertia_of_log_cholesky(xi) - J).norm(), 1e-12 * J.norm());
  // The published Puma 560: link 1 (m = 0, Iyy alone) and link 3 (Ixx + Izz <
  // Iyy) are not physical; the others are.
  const VectorXd ev = pseudo_inertia_min_eig(m, m.theta_file());
  EXPECT_LE(ev(0), 0);
  EXPECT_LT(ev(2), 0);
  for (int j : {1, 3, 4, 5}) EXPECT_GT(ev(j), 0) << "link " << j + 1;
  EXPECT_THROW(log_cholesky_of(pseudo_inertia(m, m.theta_file(), 2)), std::invalid_argument);
}

TEST(Consistent, CasesWhereLeastSquaresIsNotPhysical) {
  const std::map<std::string, std::string> arm2_truth = {{"payload_mass_kg", "0.147"},
                                                         {"payload_inertia_kgm2", "0.0005"},
                                                         {"viscous_nm_s_rad", "[0.02, 0.01]"},
                                                         {"coulomb_nm", "[0.05, 0.03]"}};
  const std::vector<Case> cases = {
      {"puma_short", "puma560.robot", "puma560.exc", puma_prior(), puma_truth(), 4, 1L << 20, 0.01},
      {"puma_noise", "puma560.robot", "puma560.exc", puma_prior(), puma_truth(), 6, 1L << 20, 0.2},
      {"puma_2e14", "puma560.robot", "puma560.exc", puma_prior(), puma_truth(), 20, 1L << 14, 0.01},
      {"arm2_short_noise", "arm2.robot", "arm2.exc", {}, arm2_truth, 2, 1L << 14, 0.2},
  };
  std::printf("| case | links not physical: LS / consistent | held-out torque RMS error, worst joint: LS / "
              "consistent | worst error of a base parameter with sigma < 5 %%: LS / consistent | RMS of "
              "error / sigma: LS / consistent |\n|---|---|---|---|---|\n");
  int cases_with_bad_ls = 0;
  for (const Case& c : cases) {
    const Outcome o = run(c);
    std::printf("| %s | %d / %d | %.3f %% / %.3f %% | %.2f %% / %.2f %% | %.2f / %.2f |\n", c.name.c_str(), o.ls_bad,
                o.c_bad, 100 * o.rms_ls.maxCoeff(), 100 * o.rms_c.maxCoeff(), 100 * o.err_ls, 100 * o.err_c, o.z_ls,
                o.z_c);
    cases_with_bad_ls += o.ls_bad > 0;
    EXPECT_EQ(o.c_bad, 0) << c.name;
    EXPECT_GT(o.min_eig_c, 0) << c.name;
    EXPECT_LT(o.rms_c.maxCoeff(), 1.02 * o.rms_ls.maxCoeff() + 1e-4) << c.name;
    EXPECT_LT(o.z_c, 1.05 * o.z_ls + 0.05) << c.name;
  }
  EXPECT_GE(cases_with_bad_ls, 3);
}
