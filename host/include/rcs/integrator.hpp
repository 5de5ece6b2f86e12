// Fixed-step Runge-Kutta rules (classic RK4, Tsitouras's fifth order) for a
// second-order system qdd = accel(t, q, qd), state (q, qd). Fixed-size Eigen
// vectors (or with a fixed maximum size, rcs::VecN), so the loop never
// allocates. rcs-sim integrates eq. (2) over one control period in `substeps`
// steps with the torque held (zero-order hold); the rule per robot is chosen
// in docs/integrator.md.
#pragma once

#include <Eigen/Core>
#include <string>

namespace rcs {

// One RK4 step of length h from time t. accel(double t, const Vec& q,
// const Vec& qd) -> Vec is evaluated at the four stage times (so a
// time-varying disturbance is sampled at t, t + h/2, t + h/2, t + h).
template <int N, int MaxN, class Accel>
inline void rk4_step(Eigen::Matrix<double, N, 1, 0, MaxN, 1>& q, Eigen::Matrix<double, N, 1, 0, MaxN, 1>& qd,
                     double t, double h, Accel&& accel) {
  static_assert(MaxN > 0, "fixed (maximum) size state only (no allocation)");
  using V = Eigen::Matrix<double, N, 1, 0, MaxN, 1>;
  // Stage states are materialised so accel never sees Eigen expression templates.
  const V v1 = qd;
  const V a1 = accel(t, q, v1);
  const V q2 = q + 0.5 * h * v1, v2 = qd + 0.5 * h * a1;
  const V a2 = accel(t + 0.5 * h, q2, v2);
  const V q3 = q + 0.5 * h * v2, v3 = qd + 0.5 * h * a2;
  const V a3 = accel(t + 0.5 * h, q3, v3);
  const V q4 = q + h * v3, v4 = qd + h * a3;
  const V a4 = accel(t + h, q4, v4);
  q += (h / 6.0) * (v1 + 2.0 * v2 + 2.0 * v3 + v4);
  qd += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
}


// Tsitouras's tableau (c_i, a_ij, the fifth-order weights b_i; c6 = 1).
struct Tsit5 {
  static constexpr double c2 = 0.161, c3 = 0.327, c4 = 0.9, c5 = 0.9800255409045097;
  static constexpr double a21 = 0.161;
  static constexpr double a31 = -0.008480655492356989, a32 = 0.335480655492357;
  static constexpr double a41 = 2.897153057105493, a42 = -6.359448489975075, a43 = 4.3622954328695815;
  static constexpr double a51 = 5.325864828439257, a52 = -11.748883564062828, a53 = 7.4955393428898365,
                          a54 = -0.09249506636175525;
  static constexpr double a61 = 5.86145544294642, a62 = -12.92096931784711, a63 = 8.159367898576159,
                          a64 = -0.071584973281401, a65 = -0.028269050394068383;
  static constexpr double b1 = 0.09646076681806523, b2 = 0.01, b3 = 0.4798896504144996, b4 = 1.379008574103742,
                          b5 = -3.290069515436081, b6 = 2.324710524099774;
};

// One step of the fifth-order solution of Tsitouras's 5(4) pair (Ch.
// Tsitouras, "Runge-Kutta pairs of order 5(4) satisfying only the first
// column simplifying assumption", Comput. Math. Appl. 62, 2011, Table 1):
// six accel calls, no error estimate (the pair's seventh, first-same-as-last
// stage only serves the estimate). The coefficients satisfy the 17 order
// conditions of order 5 (tests/unit/test_integrator.cpp).
template <int N, int MaxN, class Accel>
inline void tsit5_step(Eigen::Matrix<double, N, 1, 0, MaxN, 1>& q, Eigen::Matrix<double, N, 1, 0, MaxN, 1>& qd,
                       double t, double h, Accel&& accel) {
  using V = Eigen::Matrix<double, N, 1, 0, MaxN, 1>;
  using T = Tsit5;
  const V v1 = qd;
  const V a1 = accel(t, q, v1);
  const V v2 = qd + h * (T::a21 * a1);
  const V a2 = accel(t + T::c2 * h, V(q + h * (T::a21 * v1)), v2);
  const V v3 = qd + h * (T::a31 * a1 + T::a32 * a2);
  const V a3 = accel(t + T::c3 * h, V(q + h * (T::a31 * v1 + T::a32 * v2)), v3);
  const V v4 = qd + h * (T::a41 * a1 + T::a42 * a2 + T::a43 * a3);
  const V a4 = accel(t + T::c4 * h, V(q + h * (T::a41 * v1 + T::a42 * v2 + T::a43 * v3)), v4);
  const V v5 = qd + h * (T::a51 * a1 + T::a52 * a2 + T::a53 * a3 + T::a54 * a4);
  const V a5 = accel(t + T::c5 * h, V(q + h * (T::a51 * v1 + T::a52 * v2 + T::a53 * v3 + T::a54 * v4)), v5);
  const V v6 = qd + h * (T::a61 * a1 + T::a62 * a2 + T::a63 * a3 + T::a64 * a4 + T::a65 * a5);
  const V a6 = accel(t + h, V(q + h * (T::a61 * v1 + T::a62 * v2 + T::a63 * v3 + T::a64 * v4 + T::a65 * v5)), v6);
  q += h * (T::b1 * v1 + T::b2 * v2 + T::b3 * v3 + T::b4 * v4 + T::b5 * v5 + T::b6 * v6);
  qd += h * (T::b1 * a1 + T::b2 * a2 + T::b3 * a3 + T::b4 * a4 + T::b5 * a5 + T::b6 * a6);
}

// The plant's fixed-step rules, chosen per robot with numbers (docs/integrator.md).
enum class StepRule { RK4, Tsit5 };
constexpr int accel_calls_per_step(StepRule r) { return r == StepRule::RK4 ? 4 : 6; }

// "rk4" or "tsit5" (robot files, rcs-sim --integrator); false for anything else.
inline bool parse_step_rule(const std::string& s, StepRule* r) {
  if (s == "rk4") *r = StepRule::RK4;
  else if (s == "tsit5") *r = StepRule::Tsit5;
  else return false;
  return true;
}

// Integrates from t0 over dt in `substeps` equal steps of the rule.
template <int N, int MaxN, class Accel>
inline void integrate(StepRule rule, Eigen::Matrix<double, N, 1, 0, MaxN, 1>& q,
                      Eigen::Matrix<double, N, 1, 0, MaxN, 1>& qd, double t0, double dt, int substeps, Accel&& accel) {
  const double h = dt / substeps;
  for (int i = 0; i < substeps; ++i) {
    if (rule == StepRule::RK4) rk4_step(q, qd, t0 + i * h, h, accel);
    else tsit5_step(q, qd, t0 + i * h, h, accel);
  }
}

template <int N, int MaxN, class Accel>
inline void rk4_integrate(Eigen::Matrix<double, N, 1, 0, MaxN, 1>& q, Eigen::Matrix<double, N, 1, 0, MaxN, 1>& qd,
                          double t0, double dt, int substeps, Accel&& accel) {
  integrate(StepRule::RK4, q, qd, t0, dt, substeps, accel);
}

}  // namespace rcs
