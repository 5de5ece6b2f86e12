#include "rcs/arm2.hpp"

#include <cmath>
#include <stdexcept>

namespace rcs {
namespace {

// The robot-file keys of a planar2r model; all are required.
const char* const kKeys[] = {
    "robot", "model", "num_joints", "gravity_m_s2", "link_length_m", "com_distance_m", "mass_kg",
    "inertia_com_kgm2", "payload_mass_kg", "payload_inertia_kgm2", "payload_mass_max_kg",
    "payload_inertia_max_kgm2", "viscous_nm_s_rad", "coulomb_nm", "coulomb_vel_scale_rad_s",
    "tau_max_nm", "qd_max_rad_s", "q_min_rad", "q_max_rad"};

void vec2(const RobotFile& f, const char* key, double out[2]) {
  const std::vector<double> v = f.vector(key, 2);
  out[0] = v[0];
  out[1] = v[1];
}

void require(bool ok, const RobotFile& f, const char* key, const char* what) {
  if (!ok) throw std::runtime_error(f.where(key) + ": '" + key + "' " + what);
}

// Lumped geometry coefficients shared by H, h, g and V.
struct Coef {
  double b;    // m2 l1 lg2 + m_t l1 l2: coupling, the paper's T = -b sin q2
  double h22;  // m2 lg2^2 + J2 + J_t + m_t l2^2
  double h11c; // constant part of h11 beyond h22
  double g1;   // (m1 lg1 + (m2 + m_t) l1) g: gravity moment on cos q1
  double g2;   // (m2 lg2 + m_t l2) g: gravity moment on cos(q1 + q2)
};

Coef coef(const Arm2Model& a) {
  Coef c;
  c.b = a.m[1] * a.l[0] * a.lg[1] + a.m_t * a.l[0] * a.l[1];
  c.h22 = a.m[1] * a.lg[1] * a.lg[1] + a.J[1] + a.J_t + a.m_t * a.l[1] * a.l[1];
  c.h11c = a.J[0] + a.m[0] * a.lg[0] * a.lg[0] + (a.m[1] + a.m_t) * a.l[0] * a.l[0];
  c.g1 = (a.m[0] * a.lg[0] + (a.m[1] + a.m_t) * a.l[0]) * a.gravity;
  c.g2 = (a.m[1] * a.lg[1] + a.m_t * a.l[1]) * a.gravity;
  return c;
}

}  // namespace

Arm2Model load_arm2(const RobotFile& f) {
  std::string known;
  for (const char* k : kKeys) known += std::string(known.empty() ? "" : ", ") + k;
  for (const std::string& k : f.keys()) {
    bool ok = false;
    for (const char* kk : kKeys) ok = ok || k == kk;
    ok = ok || is_simulator_key(k);
    if (!ok)
      throw std::runtime_error(f.where(k) + ": unknown key '" + k + "' for model planar2r (known: " + known +
                               ", sim_integrator, sim_substeps)");
  }
  for (const char* k : kKeys)
    if (!f.has(k)) throw std::runtime_error(f.path() + ": missing required key '" + k + "' for model planar2r");

  require(f.string("model") == "planar2r", f, "model", "must be planar2r for the 2-link arm");
  require(f.number("num_joints") == 2, f, "num_joints", "must be 2 for model planar2r");

  Arm2Model a;
  a.robot = f.string("robot");
  a.gravity = f.number("gravity_m_s2");
  vec2(f, "link_length_m", a.l);
  vec2(f, "com_distance_m", a.lg);
  vec2(f, "mass_kg", a.m);
  vec2(f, "inertia_com_kgm2", a.J);
  a.m_t = f.number("payload_mass_kg");
  a.J_t = f.number("payload_inertia_kgm2");
  a.m_t_max = f.number("payload_mass_max_kg");
  a.J_t_max = f.number("payload_inertia_max_kgm2");
  vec2(f, "viscous_nm_s_rad", a.viscous);
  vec2(f, "coulomb_nm", a.coulomb);
  a.coulomb_vel_scale = f.number("coulomb_vel_scale_rad_s");
  vec2(f, "tau_max_nm", a.tau_max);
  vec2(f, "qd_max_rad_s", a.qd_max);
  vec2(f, "q_min_rad", a.q_min);
  vec2(f, "q_max_rad", a.q_max);

  require(a.gravity >= 0, f, "gravity_m_s2", "must be >= 0");
  for (int i = 0; i < 2; ++i) {
    require(a.l[i] > 0, f, "link_length_m", "must be > 0");
    require(a.lg[i] >= 0, f, "com_distance_m", "must be >= 0");
    require(a.m[i] > 0, f, "mass_kg", "must be > 0");
    require(a.J[i] >= 0, f, "inertia_com_kgm2", "must be >= 0");
    require(a.viscous[i] >= 0, f, "viscous_nm_s_rad", "must be >= 0");
    require(a.coulomb[i] >= 0, f, "coulomb_nm", "must be >= 0");
    require(a.tau_max[i] > 0, f, "tau_max_nm", "must be > 0");
    require(a.qd_max[i] > 0, f, "qd_max_rad_s", "must be > 0");
    require(a.q_min[i] < a.q_max[i], f, "q_max_rad", "must be above q_min_rad");
  }
  require(a.m_t >= 0, f, "payload_mass_kg", "must be >= 0");
  require(a.J_t >= 0, f, "payload_inertia_kgm2", "must be >= 0");
  require(a.m_t_max >= a.m_t, f, "payload_mass_max_kg", "must be >= payload_mass_kg");
  require(a.J_t_max >= a.J_t, f, "payload_inertia_max_kgm2", "must be >= payload_inertia_kgm2");
  require(a.coulomb_vel_scale > 0, f, "coulomb_vel_scale_rad_s", "must be > 0");
  return a;
}

// H(q) = d^2 T / d qd^2 with T = sum 0.5 m |v_com|^2 + 0.5 J w^2 over link 1,
// link 2 and the tip payload (w1 = qd1, w2 = w_t = qd1 + qd2). Section 4's
// h11, h22 and, corrected, h12 (m_t l1 l2 cos q2 included, see arm2.hpp).
Eigen::Matrix2d inertia(const Arm2Model& a, const Eigen::Vector2d& q) {
  const Coef c = coef(a);
  const double c2 = std::cos(q(1));
  Eigen::Matrix2d H;
  H(0, 0) = c.h11c + c.h22 + 2.0 * c.b * c2;
  H(0, 1) = H(1, 0) = c.h22 + c.b * c2;
  H(1, 1) = c.h22;
  return H;
}

// The paper's g1, g2 = dV/dq with V = g (sum of m y_com).
Eigen::Vector2d gravity(const Arm2Model& a, const Eigen::Vector2d& q) {
  const Coef c = coef(a);
  const double c12 = std::cos(q(0) + q(1));
  return Eigen::Vector2d(c.g1 * std::cos(q(0)) + c.g2 * c12, c.g2 * c12);
}

// Christoffel terms of H: with T = -b sin q2 (the paper's T),
// C qd = [T (qd2^2 + 2 qd1 qd2), -T qd1^2].
Eigen::Vector2d bias(const Arm2Model& a, const Eigen::Vector2d& q, const Eigen::Vector2d& qd) {
  const double T = -coef(a).b * std::sin(q(1));
  const Eigen::Vector2d cor(T * (qd(1) * qd(1) + 2.0 * qd(0) * qd(1)), -T * qd(0) * qd(0));
  return cor + gravity(a, q);
}

// No tanh for a joint without Coulomb friction (the robot file's arm2 has
// none; the plant calls this at every stage): its term is an exact zero.
Eigen::Vector2d friction(const Arm2Model& a, const Eigen::Vector2d& qd) {
  Eigen::Vector2d f;
  for (int i = 0; i < 2; ++i) {
    f(i) = a.viscous[i] * qd(i);
    if (a.coulomb[i] != 0) f(i) += a.coulomb[i] * std::tanh(qd(i) / a.coulomb_vel_scale);
  }
  return f;
}

Eigen::Vector2d fdyn_accel(const Arm2Model& a, const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                           const Eigen::Vector2d& tau, const Eigen::Vector2d& d) {
  // 2x2 closed-form inverse, as the paper's 1/D_H adjugate form.
  return inertia(a, q).inverse() * (tau - friction(a, qd) - bias(a, q, qd)) + d;
}

double kinetic_energy(const Arm2Model& a, const Eigen::Vector2d& q, const Eigen::Vector2d& qd) {
  return 0.5 * qd.dot(inertia(a, q) * qd);
}

double potential_energy(const Arm2Model& a, const Eigen::Vector2d& q) {
  const Coef c = coef(a);
  return c.g1 * std::sin(q(0)) + c.g2 * std::sin(q(0) + q(1));
}

Eigen::Vector2d fkine_tip(const Arm2Model& a, const Eigen::Vector2d& q) {
  const double q12 = q(0) + q(1);
  return Eigen::Vector2d(a.l[0] * std::cos(q(0)) + a.l[1] * std::cos(q12),
                         a.l[0] * std::sin(q(0)) + a.l[1] * std::sin(q12));
}

bool ikine_tip(const Arm2Model& a, double x, double y, bool elbow_positive, Eigen::Vector2d* q) {
  if (!std::isfinite(x) || !std::isfinite(y) || q == nullptr) return false;
  const double l1 = a.l[0], l2 = a.l[1];
  // Law of cosines on the triangle base-elbow-tip.
  double c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
  const double slack = 1e-12;  // accept the boundary of the workspace despite rounding
  if (c2 > 1.0 + slack || c2 < -1.0 - slack) return false;
  c2 = std::fmax(-1.0, std::fmin(1.0, c2));
  const double s2 = (elbow_positive ? 1.0 : -1.0) * std::sqrt(1.0 - c2 * c2);
  const double q2 = std::atan2(s2, c2);
  const double q1 = std::atan2(y, x) - std::atan2(l2 * s2, l1 + l2 * c2);
  (*q)(0) = std::remainder(q1, 2.0 * M_PI);  // into [-pi, pi]
  (*q)(1) = q2;
  return true;
}

}  // namespace rcs
