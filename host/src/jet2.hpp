// Second-order forward-mode differentiation: a value with its exact gradient
// and Hessian in N variables, for the tendon robot's model (tendon.cpp).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace rcs {
namespace jet2 {

// A value with its exact gradient and Hessian in the N joint angles. Every
// function of alpha the model needs (bar poses, side and tendon lengths,
// potentials) is evaluated once in this type; M is built from the gradients,
// the Christoffel symbols of M, Z's derivative and the stiffness K from the
// Hessians. N is fixed at compile time (2..6, dispatched on the robot's n):
// small fixed-size products unroll, which makes a forward-dynamics call
// several times cheaper than with run-time sizes.
template <int N>
struct Jet {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  double v = 0;
  Vec g;
  Mat H;
};

template <int N>
Jet<N> constant(double v) {
  return Jet<N>{v, Jet<N>::Vec::Zero(), Jet<N>::Mat::Zero()};
}
template <int N>
Jet<N> variable(double v, int i) {
  Jet<N> x = constant<N>(v);
  x.g(i) = 1;
  return x;
}
// f(a) from f(a.v), f'(a.v), f''(a.v): chain rule to second order.
template <int N>
Jet<N> chain(const Jet<N>& a, double f0, double f1, double f2) {
  return Jet<N>{f0, f1 * a.g, f1 * a.H + f2 * a.g * a.g.transpose()};
}
template <int N>
Jet<N> operator+(const Jet<N>& a, const Jet<N>& b) { return Jet<N>{a.v + b.v, a.g + b.g, a.H + b.H}; }
template <int N>
Jet<N> operator-(const Jet<N>& a, const Jet<N>& b) { return Jet<N>{a.v - b.v, a.g - b.g, a.H - b.H}; }
template <int N>
Jet<N> operator-(const Jet<N>& a) { return Jet<N>{-a.v, -a.g, -a.H}; }
template <int N>
Jet<N> operator*(const Jet<N>& a, const Jet<N>& b) {
  return Jet<N>{a.v * b.v, a.v * b.g + b.v * a.g,
                a.v * b.H + b.v * a.H + a.g * b.g.transpose() + b.g * a.g.transpose()};
}
template <int N>
Jet<N> operator+(const Jet<N>& a, double c) { return Jet<N>{a.v + c, a.g, a.H}; }
template <int N>
Jet<N> operator+(double c, const Jet<N>& a) { return a + c; }
template <int N>
Jet<N> operator-(const Jet<N>& a, double c) { return Jet<N>{a.v - c, a.g, a.H}; }
template <int N>
Jet<N> operator-(double c, const Jet<N>& a) { return Jet<N>{c - a.v, -a.g, -a.H}; }
template <int N>
Jet<N> operator*(double c, const Jet<N>& a) { return Jet<N>{c * a.v, c * a.g, c * a.H}; }
template <int N>
Jet<N> inverse(const Jet<N>& b) { return chain(b, 1 / b.v, -1 / (b.v * b.v), 2 / (b.v * b.v * b.v)); }
template <int N>
Jet<N> operator/(const Jet<N>& a, const Jet<N>& b) { return a * inverse(b); }
template <int N>
Jet<N> operator/(double c, const Jet<N>& b) { return c * inverse(b); }
template <int N>
Jet<N> sin(const Jet<N>& a) { return chain(a, std::sin(a.v), std::cos(a.v), -std::sin(a.v)); }
template <int N>
Jet<N> cos(const Jet<N>& a) { return chain(a, std::cos(a.v), -std::sin(a.v), -std::cos(a.v)); }
template <int N>
Jet<N> sqrt(const Jet<N>& a) {
  const double s = std::sqrt(a.v);
  return chain(a, s, 0.5 / s, -0.25 / (s * a.v));
}
template <int N>
Jet<N> asin(const Jet<N>& a) {
  const double q = 1 - a.v * a.v;
  return chain(a, std::asin(a.v), 1 / std::sqrt(q), a.v / (q * std::sqrt(q)));
}
// atan2(y, x) = theta0 + atan(p / q) with theta0 = atan2(y.v, x.v),
// p = x.v y - y.v x, q = x.v x + y.v y (the vector turned back by theta0): p/q
// is 0 at the point, where atan' = 1 and atan'' = 0.
template <int N>
Jet<N> atan2(const Jet<N>& y, const Jet<N>& x) {
  return std::atan2(y.v, x.v) + (x.v * y - y.v * x) / (x.v * x + y.v * y);
}

}  // namespace jet2
}  // namespace rcs
