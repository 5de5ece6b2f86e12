// The identification regressors against independent references: the serial
// regressor (built from the RNE structure in identification/src/model.cpp)
// against rcs::rne, the arm2 regressor against host/src/arm2.cpp, the tendon
// regressor against rcs::forward_dynamics; the base parameters against the
// closed-form regrouping of the planar 2R arm.
#include <gtest/gtest.h>

#include <random>

#include "rcs/arm2.hpp"
#include "rcs/dynamics.hpp"
#include "rcs_ident/base_params.hpp"
#include "rcs_ident/model.hpp"

using namespace rcs_ident;
using Eigen::VectorXd;

namespace {
const std::string kRobots = std::string(RCS_SOURCE_DIR) + "/host/robots/";

VectorXd rand_vec(std::mt19937_64& rng, int n, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = u(rng);
  return v;
}
}  // namespace

TEST(IdentModel, SerialRegressorMatchesRne) {
  const IdentModel m = IdentModel::load(kRobots + "puma560.robot");
  ASSERT_EQ(m.n(), 6);
  ASSERT_EQ(m.num_params(), 6 * 10 + 6 + 6 * 3);
  std::mt19937_64 rng(7);
  rcs::DynOptions rigid;
  rigid.friction = false;  // rne's friction is the unsmoothed sign: compared separately below
  const int fr = m.first_friction();
  for (int trial = 0; trial < 50; ++trial) {
    const VectorXd q = rand_vec(rng, 6, -3, 3), qd = rand_vec(rng, 6, -2, 2), qdd = rand_vec(rng, 6, -5, 5);
    const Eigen::MatrixXd Y = m.regressor(q, qd, qdd);
    const VectorXd tau_rb = Y.leftCols(fr) * m.theta_file().head(fr);
    const VectorXd ref = rcs::rne(m.serial, rcs::VecN(q), rcs::VecN(qd), rcs::VecN(qdd), rigid);
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(tau_rb(j), ref(j), 1e-9 * (1 + std::abs(ref(j)))) << "joint " << j;
    // Friction: away from qd = 0 the tanh is 1 to double precision, the toolbox's sign.
    const VectorXd qd_far = qd + qd.cwiseSign() * 1.0;
    const VectorXd f = m.regressor(q, qd_far, qdd).rightCols(m.num_params() - fr) * m.theta_file().tail(m.num_params() - fr);
    const VectorXd fref = rcs::friction(m.serial, rcs::VecN(qd_far));
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(f(j), fref(j), 1e-12);
  }
}

TEST(IdentModel, SerialRegressorModifiedDhAndPrismatic) {
  // A hand-built 3-link arm, modified DH, joint 2 prismatic, non-trivial inertias.
  for (int conv = 0; conv < 2; ++conv) {
    rcs::SerialLink s;
    s.n = 3;
    s.convention = conv ? rcs::Convention::Modified : rcs::Convention::Standard;
    const double a[3] = {0.1, 0.3, 0.05}, d[3] = {0.2, 0.0, 0.1}, al[3] = {0.4, -1.2, 0.7};
    for (int j = 0; j < 3; ++j) {
      rcs::Link& L = s.links[j];
      L.a = a[j];
      L.d = d[j];
      L.alpha = al[j];
      L.prismatic = j == 1;
      L.theta = j == 1 ? 0.3 : 0;
      L.m = 1.0 + j;
      L.r = Eigen::Vector3d(0.05 * (j + 1), -0.02, 0.03);
      L.I << 0.03, 0.001, 0.002, 0.001, 0.04, -0.003, 0.002, -0.003, 0.05;
      L.Jm = 1e-4;
      L.G = 10;
    }
    s.gravity = Eigen::Vector3d(0.3, -0.2, -9.81);
    rcs::finalize(s);
    VectorXd theta = VectorXd::Zero(33);
    for (int j = 0; j < 3; ++j) theta.segment<10>(10 * j) = serial_standard_params(s.links[j]);
    for (int j = 0; j < 3; ++j) theta(30 + j) = s.links[j].Jm_link;
    std::mt19937_64 rng(11 + conv);
    rcs::DynOptions rigid;
    rigid.friction = false;
    for (int trial = 0; trial < 20; ++trial) {
      const VectorXd q = rand_vec(rng, 3, -2, 2), qd = rand_vec(rng, 3, -2, 2), qdd = rand_vec(rng, 3, -5, 5);
      Eigen::MatrixXd Y(3, 33);
      serial_rigid_regressor(s, q.data(), qd.data(), qdd.data(), Y);
      const VectorXd tau = Y * theta;
      const VectorXd ref = rcs::rne(s, rcs::VecN(q), rcs::VecN(qd), rcs::VecN(qdd), rigid);
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(tau(j), ref(j), 1e-9 * (1 + std::abs(ref(j)))) << conv << " " << j;
    }
  }
}

TEST(IdentModel, Arm2RegressorMatchesHostModel) {
  IdentModel m = IdentModel::load(kRobots + "arm2.robot");
  // Truth with payload and friction, so every column matters.
  m.arm2.m_t = 0.147;
  m.arm2.J_t = 0.0005;
  m.arm2.viscous[0] = 0.02;
  m.arm2.viscous[1] = 0.01;
  m.arm2.coulomb[0] = 0.05;
  m.arm2.coulomb[1] = 0.03;
  const rcs::Arm2Model& a = m.arm2;
  VectorXd theta(10);
  theta << a.J[0] + a.m[0] * a.lg[0] * a.lg[0], a.m[0] * a.lg[0], a.m[0],
      a.J[1] + a.m[1] * a.lg[1] * a.lg[1] + a.J_t + a.m_t * a.l[1] * a.l[1], a.m[1] * a.lg[1] + a.m_t * a.l[1],
      a.m[1] + a.m_t, a.viscous[0], a.coulomb[0], a.viscous[1], a.coulomb[1];
  ASSERT_EQ(m.names()[6], "fv1");
  ASSERT_EQ(m.names()[7], "fc1");
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector2d q = rand_vec(rng, 2, -3, 3), qd = rand_vec(rng, 2, -3, 3), qdd = rand_vec(rng, 2, -9, 9);
    const VectorXd tau = m.regressor(q, qd, qdd) * theta;
    const Eigen::Vector2d ref = rcs::inertia(a, q) * qdd + rcs::bias(a, q, qd) + rcs::friction(a, qd);
    EXPECT_NEAR(tau(0), ref(0), 1e-12);
    EXPECT_NEAR(tau(1), ref(1), 1e-12);
  }
}

TEST(IdentModel, Arm2BaseParametersAreTheClosedFormRegrouping) {
  const IdentModel m = IdentModel::load(kRobots + "arm2.robot");
  const BaseParams b = compute_base_params(m);
  // ZZ1R = ZZ1 + l1^2 M2, MX1R = MX1 + l1 M2, ZZ2, MX2 and the 4 friction parameters; M1 and M2 drop out.
  ASSERT_EQ(b.rank(), 8);
  const std::vector<int> base{0, 1, 3, 4, 6, 7, 8, 9};
  EXPECT_EQ(b.base, base);
  const double l1 = m.arm2.l[0];
  EXPECT_NEAR(b.map(0, 5), l1 * l1, 1e-10);
  EXPECT_NEAR(b.map(1, 5), l1, 1e-10);
  EXPECT_NEAR(b.map(0, 2), 0, 1e-12);
  EXPECT_EQ(b.names[0], "ZZ1R");
  EXPECT_EQ(b.names[2], "ZZ2");
}

TEST(IdentModel, PumaBaseParametersReproduceTheTorque) {
  const IdentModel m = IdentModel::load(kRobots + "puma560.robot");
  const BaseParams b = compute_base_params(m);
  // The standard DH Puma 560 with motor inertias: 36 rigid-body + Ia base parameters
  // (Khalil and Dombre's count for the Puma: 36 with Ia), plus 18 friction.
  EXPECT_GE(b.rank(), 18 + 30);
  EXPECT_LE(b.rank(), 18 + 42);
  std::mt19937_64 rng(5);
  const VectorXd beta = b.map * m.theta_file();
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = rand_vec(rng, 6, -3, 3), qd = rand_vec(rng, 6, -2, 2), qdd = rand_vec(rng, 6, -5, 5);
    const Eigen::MatrixXd Y = m.regressor(q, qd, qdd);
    Eigen::MatrixXd YB(6, b.rank());
    for (int i = 0; i < b.rank(); ++i) YB.col(i) = Y.col(b.base[i]);
    const VectorXd d = YB * beta - Y * m.theta_file();
    EXPECT_LT(d.cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(IdentModel, TendonRegressorMatchesForwardDynamics) {
  const IdentModel m = IdentModel::load(kRobots + "xjoint2.robot");
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd a = rand_vec(rng, 2, -0.4, 0.4), ad = rand_vec(rng, 2, -2, 2);
    const rcs::Tension f(5 + 30 * std::uniform_real_distribution<double>(0, 1)(rng), 12.0);
    const VectorXd add = rcs::forward_dynamics(m.xjoint, rcs::XVec(a), rcs::XVec(ad), f);
    const VectorXd tau = m.torque(m.theta_file(), a, ad, add);
    const VectorXd ref = rcs::tendon_matrix(m.xjoint, rcs::XVec(a)) * f;
    EXPECT_NEAR(tau(0), ref(0), 1e-10);
    EXPECT_NEAR(tau(1), ref(1), 1e-10);
  }
}
