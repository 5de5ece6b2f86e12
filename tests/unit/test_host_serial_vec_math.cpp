// rcs/vec_math.hpp against the peer it replaces, glibc's scalar libm: within
// a few ulp over angles and arguments the plants meet and beyond, the edge
// values exact, and a value's result independent of where it sits in the
// array (an odd last value takes the same vector code as a pair).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "rcs/vec_math.hpp"

namespace {

// |a - b| in units of the last place of b (at least the smallest normal's).
double ulps(double a, double b) {
  const double unit = std::max(std::abs(b), std::numeric_limits<double>::min()) * std::numeric_limits<double>::epsilon();
  return std::abs(a - b) / unit;
}

std::vector<double> arguments(double lo, double hi, int count) {
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<double> x(static_cast<std::size_t>(count));
  for (double& v : x) v = u(g);
  return x;
}

TEST(VecMath, SinCosWithinFourUlpOfLibm) {
  for (double range : {3.5, 50.0, 1e4}) {
    const std::vector<double> x = arguments(-range, range, 7000);
    std::vector<double> s(x.size()), c(x.size());
    for (std::size_t i = 0; i < x.size(); i += 7) rcs::sin_cos(&x[i], 7, &s[i], &c[i]);
    double worst = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      // absolute in ulps of 1 near the zeros, where the relative error of any rounding blows up
      worst = std::max(worst, std::abs(s[i] - std::sin(x[i])) / std::max(std::abs(std::sin(x[i])), 0.5) / 2.2e-16);
      worst = std::max(worst, std::abs(c[i] - std::cos(x[i])) / std::max(std::abs(std::cos(x[i])), 0.5) / 2.2e-16);
    }
    EXPECT_LE(worst, 4.0) << "range " << range;
  }
}

TEST(VecMath, TanhWithinFourUlpOfLibm) {
  for (double range : {1e-6, 1e-2, 1.0, 25.0}) {
    const std::vector<double> x = arguments(-range, range, 7000);
    std::vector<double> t(x.size());
    for (std::size_t i = 0; i < x.size(); i += 7) rcs::tanh_n(&x[i], 7, &t[i]);
    double worst = 0;
    for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, ulps(t[i], std::tanh(x[i])));
    EXPECT_LE(worst, 4.0) << "range " << range;
  }
}

TEST(VecMath, EdgeValues) {
  const double x[6] = {0.0, -0.0, 1e-300, -1e-300, 30.0, -30.0};
  double s[6], c[6], t[6];
  rcs::sin_cos(x, 6, s, c);
  rcs::tanh_n(x, 6, t);
  EXPECT_EQ(s[0], 0.0);
  EXPECT_EQ(c[0], 1.0);
  EXPECT_EQ(c[1], 1.0);
  EXPECT_EQ(s[2], 1e-300);
  EXPECT_EQ(s[3], -1e-300);
  EXPECT_EQ(t[0], 0.0);
  EXPECT_EQ(t[2], 1e-300);
  EXPECT_EQ(t[4], 1.0);
  EXPECT_EQ(t[5], -1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const double bad[3] = {nan, inf, -inf};
  double bs[3], bc[3], bt[3];
  rcs::sin_cos(bad, 3, bs, bc);
  rcs::tanh_n(bad, 3, bt);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(std::isnan(bs[i]) && std::isnan(bc[i])) << i;
  }
  EXPECT_TRUE(std::isnan(bt[0]));
  EXPECT_EQ(bt[1], 1.0);
  EXPECT_EQ(bt[2], -1.0);
}

// The same value gives the same bits alone, first or last of an odd count.
TEST(VecMath, ResultIndependentOfPosition) {
  const std::vector<double> x = arguments(-4, 4, 7);
  double s7[7], c7[7], t7[7];
  rcs::sin_cos(x.data(), 7, s7, c7);
  rcs::tanh_n(x.data(), 7, t7);
  for (int i = 0; i < 7; ++i) {
    double s1, c1, t1;
    rcs::sin_cos(&x[static_cast<std::size_t>(i)], 1, &s1, &c1);
    rcs::tanh_n(&x[static_cast<std::size_t>(i)], 1, &t1);
    EXPECT_EQ(s1, s7[i]) << i;
    EXPECT_EQ(c1, c7[i]) << i;
    EXPECT_EQ(t1, t7[i]) << i;
  }
}

}  // namespace
