// The plant's fixed-step rules against what does not come from this code:
// the Butcher order conditions of order 5 (Hairer, Norsett and Wanner I,
// Table II.2.2) for Tsitouras's tableau, and the closed-form solution of a
// damped, forced oscillator, on which RK4's global error must fall as h^4
// and Tsit5's as h^5.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rcs/integrator.hpp"

namespace {

using rcs::StepRule;
using V1 = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1>;

TEST(Tsit5, TableauMeetsTheSeventeenOrderConditionsOfOrderFive) {
  using T = rcs::Tsit5;
  const double c[6] = {0, T::c2, T::c3, T::c4, T::c5, 1};
  const double A[6][6] = {{0},
                          {T::a21},
                          {T::a31, T::a32},
                          {T::a41, T::a42, T::a43},
                          {T::a51, T::a52, T::a53, T::a54},
                          {T::a61, T::a62, T::a63, T::a64, T::a65}};
  const double b[6] = {T::b1, T::b2, T::b3, T::b4, T::b5, T::b6};
  for (int i = 0; i < 6; ++i) {  // row sums: c_i = sum_j a_ij
    double s = 0;
    for (int j = 0; j < 6; ++j) s += A[i][j];
    EXPECT_NEAR(s, c[i], 1e-15) << "row " << i;
  }
  auto Av = [&](const double* x, double* y) {
    for (int i = 0; i < 6; ++i) {
      y[i] = 0;
      for (int j = 0; j < 6; ++j) y[i] += A[i][j] * x[j];
    }
  };
  auto bdot = [&](const double* x) {
    double s = 0;
    for (int i = 0; i < 6; ++i) s += b[i] * x[i];
    return s;
  };
  double one[6], c2[6], c3[6], c4[6], Ac[6], Ac2[6], Ac3[6], AAc[6], AAc2[6], AAAc[6], cAc[6], c2Ac[6], AcAc[6],
      cAc2[6], cAAc[6], AcAc_[6], sq[6];
  for (int i = 0; i < 6; ++i) {
    one[i] = 1;
    c2[i] = c[i] * c[i];
    c3[i] = c2[i] * c[i];
    c4[i] = c3[i] * c[i];
  }
  Av(c, Ac);
  Av(c2, Ac2);
  Av(c3, Ac3);
  Av(Ac, AAc);
  Av(Ac2, AAc2);
  Av(AAc, AAAc);
  for (int i = 0; i < 6; ++i) {
    cAc[i] = c[i] * Ac[i];
    c2Ac[i] = c2[i] * Ac[i];
    cAc2[i] = c[i] * Ac2[i];
    cAAc[i] = c[i] * AAc[i];
    sq[i] = Ac[i] * Ac[i];
  }
  Av(cAc, AcAc);
  (void)AcAc_;
  const struct {
    const char* name;
    double value, exact;
  } conds[] = {{"b.1", bdot(one), 1.0},          {"b.c", bdot(c), 1.0 / 2},         {"b.c2", bdot(c2), 1.0 / 3},
               {"b.Ac", bdot(Ac), 1.0 / 6},      {"b.c3", bdot(c3), 1.0 / 4},       {"b.cAc", bdot(cAc), 1.0 / 8},
               {"b.Ac2", bdot(Ac2), 1.0 / 12},   {"b.AAc", bdot(AAc), 1.0 / 24},    {"b.c4", bdot(c4), 1.0 / 5},
               {"b.c2Ac", bdot(c2Ac), 1.0 / 10}, {"b.(Ac)^2", bdot(sq), 1.0 / 20},  {"b.cAc2", bdot(cAc2), 1.0 / 15},
               {"b.Ac3", bdot(Ac3), 1.0 / 20},   {"b.cAAc", bdot(cAAc), 1.0 / 30},  {"b.AcAc", bdot(AcAc), 1.0 / 40},
               {"b.AAc2", bdot(AAc2), 1.0 / 60}, {"b.AAAc", bdot(AAAc), 1.0 / 120}};
  for (const auto& k : conds) EXPECT_NEAR(k.value, k.exact, 2e-15) << k.name;
}

// q'' = -w^2 q - 2 z w q' + F cos(W t), q(0) = 1, q'(0) = 0: the velocity
// enters accel, as the plants' friction and Coriolis terms do.
constexpr double w = 7.0, z = 0.2, F = 3.0, W = 5.0;

double exact_q(double t) {
  // Particular solution P cos(W t) + Q sin(W t), then the homogeneous part
  // fitted to q(0) = 1, q'(0) = 0.
  const double a = w * w - W * W, bb = 2 * z * w * W, den = a * a + bb * bb;
  const double P = F * a / den, Q = F * bb / den;
  const double wd = w * std::sqrt(1 - z * z), s = z * w;
  const double C1 = 1 - P, C2 = (s * C1 - Q * W) / wd;
  return std::exp(-s * t) * (C1 * std::cos(wd * t) + C2 * std::sin(wd * t)) + P * std::cos(W * t) + Q * std::sin(W * t);
}

double global_error(StepRule rule, int substeps) {
  V1 q(1), qd(1);
  q << 1;
  qd << 0;
  auto accel = [](double t, const V1& x, const V1& v) -> V1 {
    V1 a(1);
    a(0) = -w * w * x(0) - 2 * z * w * v(0) + F * std::cos(W * t);
    return a;
  };
  const double dt = 0.05;  // one "period"; 40 of them, 2 s
  double e = 0;
  for (int k = 0; k < 40; ++k) {
    rcs::integrate(rule, q, qd, k * dt, dt, substeps, accel);
    e = std::max(e, std::abs(q(0) - exact_q((k + 1) * dt)));
  }
  return e;
}

TEST(FixedStep, Rk4GlobalErrorFallsAsTheFourthPower) {
  const double e1 = global_error(StepRule::RK4, 4), e2 = global_error(StepRule::RK4, 8);
  EXPECT_LT(e2, 1e-6);
  EXPECT_NEAR(std::log2(e1 / e2), 4.0, 0.3) << e1 << " " << e2;
}

TEST(FixedStep, Tsit5GlobalErrorFallsAsTheFifthPower) {
  const double e1 = global_error(StepRule::Tsit5, 4), e2 = global_error(StepRule::Tsit5, 8);
  EXPECT_LT(e2, 1e-8);
  EXPECT_NEAR(std::log2(e1 / e2), 5.0, 0.3) << e1 << " " << e2;
}

TEST(FixedStep, Tsit5BeatsRk4AtTheSameStep) {
  EXPECT_LT(global_error(StepRule::Tsit5, 4), 0.2 * global_error(StepRule::RK4, 4));
  EXPECT_EQ(rcs::accel_calls_per_step(StepRule::RK4), 4);
  EXPECT_EQ(rcs::accel_calls_per_step(StepRule::Tsit5), 6);
}

}  // namespace
