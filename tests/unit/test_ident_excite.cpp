// The Fourier-series excitation (rcs_ident/excitation.hpp): the file format
// round trip, the start at rest, the limits on a grid 50x finer than the
// optimizer's, and that the optimizer lowers the condition number.
#include <gtest/gtest.h>

#include <cmath>

#include "rcs_ident/base_params.hpp"
#include "test_ident_util.hpp"

using namespace rcs_ident;
using namespace ident_test;
using Eigen::VectorXd;

namespace {

struct Extremes {
  VectorXd qmin, qmax, vmax, amax;
};
Extremes scan(const Excitation& e, int points) {
  Extremes x{VectorXd::Constant(e.n, 1e300), VectorXd::Constant(e.n, -1e300), VectorXd::Zero(e.n),
             VectorXd::Zero(e.n)};
  VectorXd q, qd, qdd;
  for (int k = 0; k <= points; ++k) {
    e.eval(k * e.period_s() / points, &q, &qd, &qdd);
    x.qmin = x.qmin.cwiseMin(q);
    x.qmax = x.qmax.cwiseMax(q);
    x.vmax = x.vmax.cwiseMax(qd.cwiseAbs());
    x.amax = x.amax.cwiseMax(qdd.cwiseAbs());
  }
  return x;
}

}  // namespace

TEST(Excite, Arm2RespectsLimitsStartsAtRestAndRoundTrips) {
  const IdentModel m = IdentModel::load(robots() + "arm2.robot");
  ExciteOptions o;
  o.harmonics = 4;
  o.f0_hz = 0.25;
  o.iterations = 300;
  const ExciteResult r = excite(m, o);
  const Excitation& e = r.exc;
  VectorXd q, qd, qdd;
  e.eval(0, &q, &qd, &qdd);
  EXPECT_LT(qd.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(qdd.cwiseAbs().maxCoeff(), 1e-12);
  const Extremes x = scan(e, 10000);
  for (int j = 0; j < 2; ++j) {
    const double range = m.q_max(j) - m.q_min(j);
    EXPECT_GE(x.qmin(j), m.q_min(j) + 0.05 * range - 1e-9) << j;
    EXPECT_LE(x.qmax(j), m.q_max(j) - 0.05 * range + 1e-9) << j;
    EXPECT_LE(x.vmax(j), 1.01 * 0.9 * m.qd_max(j)) << j;
    EXPECT_LE(x.amax(j), 1.01 * 1.25 * m.qd_max(j)) << j;  // the stated default: 1.25/s x qd_max
    // It uses the room it has: some limit is (nearly) reached.
    EXPECT_GT(std::max({(x.qmax(j) - x.qmin(j)) / (0.9 * range), x.vmax(j) / (0.9 * m.qd_max(j)),
                        x.amax(j) / (1.25 * m.qd_max(j))}),
              0.98);
  }
  // The optimizer improves on its random start (seeded): compare with iterations = 0.
  ExciteOptions o0 = o;
  o0.iterations = 0;
  EXPECT_LT(r.cond, excite(m, o0).cond);
  // File round trip: every coefficient to the last bit.
  const Excitation back = parse_excitation(format_excitation(e, "test"), "round-trip");
  EXPECT_EQ(back.kind, "joint");
  EXPECT_EQ(back.robot, "arm2");
  EXPECT_EQ(back.H, 4);
  EXPECT_EQ(back.f0_hz, e.f0_hz);
  EXPECT_EQ(back.q0, e.q0);
  EXPECT_EQ(back.a, e.a);
  EXPECT_EQ(back.b, e.b);
}

TEST(Excite, TheSeriesIsTheDocumentedOne) {
  // q_j(t) = q0 + sum a/(l wf) sin(l wf t) - b/(l wf) cos(l wf t), checked by hand for one term.
  const Excitation e = parse_excitation(
      "kind = joint\nrobot = arm2\nnum_joints = 1\nharmonics = 2\nbase_frequency_hz = 0.5\n"
      "q0 = [0.3]\nfourier_a = [0, 0.2]\nfourier_b = [0.1, 0]\n",
      "hand");
  const double wf = M_PI, t = 0.37;
  VectorXd q, qd, qdd;
  e.eval(t, &q, &qd, &qdd);
  EXPECT_NEAR(q(0), 0.3 + 0.2 / (2 * wf) * std::sin(2 * wf * t) - 0.1 / wf * std::cos(wf * t), 1e-15);
  EXPECT_NEAR(qd(0), 0.2 * std::cos(2 * wf * t) + 0.1 * std::sin(wf * t), 1e-15);
  EXPECT_NEAR(qdd(0), -0.2 * 2 * wf * std::sin(2 * wf * t) + 0.1 * wf * std::cos(wf * t), 1e-14);
  EXPECT_THROW(parse_excitation("kind = joint\nrobot = a\nnum_joints = 1\nharmonics = 2\nbase_frequency_hz = 1\n"
                                "q0 = [0]\nfourier_a = [0]\nfourier_b = [0, 0]\n",
                                "short"),
               std::runtime_error);
  EXPECT_THROW(parse_excitation("kind = wiggle\n", "kind"), std::runtime_error);
}

TEST(Excite, TendonTensionsStayInTheirBox) {
  const IdentModel m = IdentModel::load(robots() + "xjoint2.robot");
  const Excitation e = read_excitation(excitations() + "xjoint2.exc");
  ASSERT_EQ(e.kind, "tension");
  ASSERT_EQ(e.n, 2);
  const Extremes x = scan(e, 20000);
  for (int j = 0; j < 2; ++j) {
    EXPECT_GE(x.qmin(j), 5 - 0.05);   // the stated [f_min, f_max] = [5, 40] N
    EXPECT_LE(x.qmax(j), 40 + 0.05);
  }
  VectorXd f, fd, fdd;
  e.eval(0, &f, &fd, &fdd);
  EXPECT_LT(fd.cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(fdd.cwiseAbs().maxCoeff(), 1e-9);
}
