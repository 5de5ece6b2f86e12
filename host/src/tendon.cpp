// The X-joint tendon robot of the tendon paper (see rcs/tendon.hpp for the
// geometry, the modelling choices and the equations).
#include "rcs/tendon.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "jet2.hpp"
#include "rcs/integrator.hpp"

namespace rcs {
namespace {

using jet2::constant;
using jet2::Jet;
using jet2::variable;


// ---- the kinematics, once, for double and Jet ----------------------------------
template <class T>
struct KinT {
  std::array<T, kMaxXJoints + 1> bx, by, bth;             // bars' midpoints and angles (0: base)
  std::array<T, kMaxXJoints> dlx, dly, dlth, drx, dry, drth;  // diagonals AD (left) and BC (right)
  std::array<T, kMaxXJoints> phi, psi, sl, sr;
  T ll, lr;
};

template <class T>
void kin(const XJointRobot& m, const std::array<T, kMaxXJoints>& a, const T& zero, KinT<T>& k) {
  using std::asin;
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const double b = m.b, hb = 0.5 * m.b, r = m.r;
  k.bx[0] = k.by[0] = k.bth[0] = zero;
  T theta_n = zero;
  for (int i = 0; i < m.n; ++i) {
    const T s = sin(0.5 * a[i]), c = cos(0.5 * a[i]);
    const T W = sqrt(m.L * m.L - (b * b) * (c * c));
    const T ca = cos(a[i]), sa = sin(a[i]);
    // Local frame of the base bar: top-bar midpoint and the ends C (left), D (right).
    const T px = -(W * s), py = W * c;
    const T Cx = px - hb * ca, Cy = py - hb * sa, Dx = px + hb * ca, Dy = py + hb * sa;
    // To the base frame of joint 1 through bar i-1's pose.
    const T cb = cos(k.bth[i]), sb = sin(k.bth[i]);
    auto X = [&](const T& x, const T& y) { return k.bx[i] + cb * x - sb * y; };
    auto Y = [&](const T& x, const T& y) { return k.by[i] + sb * x + cb * y; };
    k.bx[i + 1] = X(px, py);
    k.by[i + 1] = Y(px, py);
    k.bth[i + 1] = k.bth[i] + a[i];
    // Diagonal AD from A = (-b/2, 0), BC from B = (b/2, 0); COM at the midpoints.
    const T adx = Dx + hb, bcx = Cx - hb;
    k.phi[i] = atan2(Dy, adx);
    k.psi[i] = M_PI - atan2(Cy, bcx);
    k.dlx[i] = X(0.5 * (Dx - hb), 0.5 * Dy);
    k.dly[i] = Y(0.5 * (Dx - hb), 0.5 * Dy);
    k.dlth[i] = k.bth[i] + k.phi[i];
    k.drx[i] = X(0.5 * (Cx + hb), 0.5 * Cy);
    k.dry[i] = Y(0.5 * (Cx + hb), 0.5 * Cy);
    k.drth[i] = k.bth[i] + (M_PI - k.psi[i]);
    k.sl[i] = W - b * s;
    k.sr[i] = W + b * s;
    theta_n = theta_n + a[i];
  }
  // Routing of tendon.hpp: eyelet at the base, pulleys on the inner side of
  // top bars 1..n, tied to the last pulley; the wraps telescope to
  // sigma r (Theta_n - alpha_1 / 2).
  const T wrap = r * (theta_n - 0.5 * a[0]);
  auto first = [&](const T& s1) { return r > 0 ? sqrt(s1 * s1 - r * r) + r * asin(r / s1) : s1; };
  k.ll = first(k.sl[0]) + wrap;
  k.lr = first(k.sr[0]) - wrap;
  for (int i = 1; i < m.n; ++i) {
    k.ll = k.ll + k.sl[i];
    k.lr = k.lr + k.sr[i];
  }
}

void check_alpha(const XJointRobot& m, const XVec& alpha, const char* who) {
  if (alpha.size() != m.n)
    throw std::invalid_argument(std::string(who) + ": alpha has " + std::to_string(alpha.size()) +
                                " values, the robot " + std::to_string(m.n) + " joints");
  if (!alpha.allFinite()) throw std::invalid_argument(std::string(who) + ": alpha must be finite");
}

// A jet's value, gradient and Hessian at the run-time size n.
struct Taylor {
  double v = 0;
  XVec g;
  XMat H;
};

// Everything of eq. (1) and (10) at alpha, from one second-order pass.
struct Terms {
  XMat M;
  std::array<XMat, kMaxXJoints> dM;  // dM/dalpha_j
  Taylor Vs, Vg;                      // spring and gravity potentials
  Taylor ll, lr;                      // the tendon lengths
  XVec dphi, dpsi;                    // d phi_i / d alpha_i, d psi_i / d alpha_i
};

template <int N>
struct TermsN {
  using Mat = typename Jet<N>::Mat;
  Mat M = Mat::Zero();
  std::array<Mat, N> dM;
};

// Adds one body's m J^T J (translation: gradients of x, y) or I J^T J
// (rotation: gradient of theta) to M, and its share of dM/dalpha_j.
template <int N>
void add_body(TermsN<N>& t, double mass, double inertia, const Jet<N>& x, const Jet<N>& y, const Jet<N>& th) {
  t.M += mass * (x.g * x.g.transpose() + y.g * y.g.transpose()) + inertia * th.g * th.g.transpose();
  for (int j = 0; j < N; ++j) {
    // d/dalpha_j of the gradient is column j of the Hessian.
    const typename Jet<N>::Mat d = mass * (x.H.col(j) * x.g.transpose() + y.H.col(j) * y.g.transpose()) +
                                   inertia * th.H.col(j) * th.g.transpose();
    t.dM[j] += d + d.transpose();
  }
}

template <int N>
Taylor taylor(const Jet<N>& x) {
  return Taylor{x.v, x.g, x.H};
}

template <int N>
Terms terms_n(const XJointRobot& m, const XVec& alpha) {
  std::array<Jet<N>, kMaxXJoints> a;
  for (int i = 0; i < N; ++i) a[i] = variable<N>(alpha(i), i);
  KinT<Jet<N>> k;
  kin(m, a, constant<N>(0), k);
  TermsN<N> t;
  for (auto& d : t.dM) d.setZero();
  Jet<N> Vs = constant<N>(0), Vg = constant<N>(0);
  for (int i = 0; i < N; ++i) {
    add_body(t, m.m_top, m.I_top, k.bx[i + 1], k.by[i + 1], k.bth[i + 1]);
    add_body(t, m.m_diag, m.I_diag, k.dlx[i], k.dly[i], k.dlth[i]);
    add_body(t, m.m_diag, m.I_diag, k.drx[i], k.dry[i], k.drth[i]);
    const Jet<N> el = k.sl[i] - m.l0, er = k.sr[i] - m.l0;
    Vs = Vs + (0.5 * m.k) * (el * el + er * er);
    if (m.gravity != 0) Vg = Vg + m.gravity * (m.m_top * k.by[i + 1] + m.m_diag * (k.dly[i] + k.dry[i]));
  }
  Terms out;
  out.M = t.M;
  for (int j = 0; j < N; ++j) out.dM[j] = t.dM[j];
  out.Vs = taylor(Vs);
  out.Vg = taylor(Vg);
  out.ll = taylor(k.ll);
  out.lr = taylor(k.lr);
  out.dphi.resize(N);
  out.dpsi.resize(N);
  for (int i = 0; i < N; ++i) {
    out.dphi(i) = k.phi[i].g(i);
    out.dpsi(i) = k.psi[i].g(i);
  }
  return out;
}

Terms terms(const XJointRobot& m, const XVec& alpha) {
  switch (m.n) {
    case 2: return terms_n<2>(m, alpha);
    case 3: return terms_n<3>(m, alpha);
    case 4: return terms_n<4>(m, alpha);
    case 5: return terms_n<5>(m, alpha);
    case 6: return terms_n<6>(m, alpha);
  }
  throw std::invalid_argument("xjoint model: n must be 2..6");
}

XMat2 z_of(const Terms& t) {
  XMat2 Z(t.M.rows(), 2);
  Z.col(0) = -t.ll.g;
  Z.col(1) = -t.lr.g;
  return Z;
}

// c_i = sum_jk Gamma_ijk qd_j qd_k, Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2,
// which by the symmetry in j, k is (sum_k qd_k dM/dq_k) qd - [qd^T dM/dq_i qd / 2]_i.
XVec coriolis_of(const Terms& t, const XVec& qd) {
  const int n = static_cast<int>(qd.size());
  XMat Md = XMat::Zero(n, n);
  for (int k = 0; k < n; ++k) Md += qd(k) * t.dM[k];
  XVec c = Md * qd;
  for (int i = 0; i < n; ++i) c(i) -= 0.5 * qd.dot(t.dM[i] * qd);
  return c;
}

XVec friction_coeff_of(const XJointRobot& m, const Terms& t) {
  XVec d(m.n);
  for (int i = 0; i < m.n; ++i) {
    const double dphi = t.dphi(i), dpsi = t.dpsi(i);
    d(i) = m.fv * (2 * dphi * dphi + 2 * dpsi * dpsi);
  }
  return d;
}

void check_tension(const Tension& f, const char* who) {
  for (int j = 0; j < 2; ++j)
    if (!std::isfinite(f(j)) || f(j) < 0) {
      std::ostringstream s;
      s << who << ": tendon tension " << (j == 0 ? "f_L" : "f_R") << " = " << f(j)
        << " N refused: tendons only pull (tensions must be finite and >= 0)";
      throw std::invalid_argument(s.str());
    }
}

XMat stiffness_of(const Terms& t, const Tension& f) { return t.Vs.H + t.Vg.H + f(0) * t.ll.H + f(1) * t.lr.H; }
XVec residual_of(const Terms& t, const Tension& f) { return t.Vs.g + t.Vg.g - z_of(t) * f; }

// Orthonormal basis of the orthogonal complement of v (n x (n-1)).
XMat complement(const XVec& v) {
  const int n = static_cast<int>(v.size());
  const Eigen::HouseholderQR<XMat> qr{XMat(v)};
  const XMat Q = qr.householderQ() * XMat::Identity(n, n);
  return Q.rightCols(n - 1);
}

Roots sorted(const Eigen::Matrix<std::complex<double>, Eigen::Dynamic, 1>& ev) {
  Roots r(ev.data(), ev.data() + ev.size());
  std::sort(r.begin(), r.end(), [](const std::complex<double>& x, const std::complex<double>& y) {
    return x.real() != y.real() ? x.real() < y.real() : x.imag() < y.imag();
  });
  return r;
}

// Roots of det(A2 s^2 + A1 s + A0) through the companion matrix (A2 invertible).
Roots quadratic_eig(const Eigen::MatrixXd& A2, const Eigen::MatrixXd& A1, const Eigen::MatrixXd& A0) {
  const int p = static_cast<int>(A2.rows());
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(A2);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2 * p, 2 * p);
  C.topRightCorner(p, p).setIdentity();
  C.bottomLeftCorner(p, p) = -lu.solve(A0);
  C.bottomRightCorner(p, p) = -lu.solve(A1);
  return sorted(Eigen::EigenSolver<Eigen::MatrixXd>(C, false).eigenvalues());
}

// The model's checks, shared by finalize() and the loader (which names the
// robot-file key): fail(field, why) must not return.
struct Field {
  const char* name;  // XJointRobot member
  const char* key;   // robot-file key
};
enum FieldId { kFn, kFb, kFL, kFr, kFmt, kFmd, kFk, kFl0, kFfv, kFg, kFsb, kFsa };
const Field kFields[] = {{"n", "num_joints"},
                         {"b", "bar_length_m"},
                         {"L", "diagonal_length_m"},
                         {"r", "pulley_radius_m"},
                         {"m_top", "top_bar_mass_kg"},
                         {"m_diag", "diagonal_bar_mass_kg"},
                         {"k", "spring_stiffness_n_m"},
                         {"l0", "spring_rest_length_m"},
                         {"fv", "pivot_viscous_nm_s_rad"},
                         {"gravity", "gravity_m_s2"},
                         {"step_before", "step_tension_before_n"},
                         {"step_after", "step_tension_after_n"}};

template <class Fail>
void validate(const XJointRobot& m, Fail fail) {
  auto fin = [](double v) { return std::isfinite(v); };
  if (m.n < 2 || m.n > kMaxXJoints) fail(kFn, "must be 2..6");
  if (!fin(m.b) || !(m.b > 0)) fail(kFb, "must be > 0");
  if (!fin(m.L) || !(m.L > m.b)) fail(kFL, "must be finite and longer than the bars b (an X-joint needs L > b)");
  const double h = std::sqrt(m.L * m.L - m.b * m.b);
  if (!fin(m.r) || !(m.r >= 0 && m.r < 0.5 * h)) fail(kFr, "must be >= 0 and below h/2 = sqrt(L^2 - b^2)/2");
  if (!fin(m.m_top) || !(m.m_top > 0)) fail(kFmt, "must be > 0");
  if (!fin(m.m_diag) || !(m.m_diag > 0)) fail(kFmd, "must be > 0");
  if (!fin(m.k) || !(m.k > 0)) fail(kFk, "must be > 0");
  if (!fin(m.l0) || !(m.l0 >= 0)) fail(kFl0, "must be >= 0");
  if (!fin(m.fv) || !(m.fv >= 0)) fail(kFfv, "must be >= 0");
  if (!fin(m.gravity) || !(m.gravity >= 0)) fail(kFg, "must be >= 0 (it acts along -y of the base frame)");
  if (!m.step_before.allFinite() || (m.step_before.array() < 0).any()) fail(kFsb, "must be finite tensions >= 0");
  if (!m.step_after.allFinite() || (m.step_after.array() < 0).any()) fail(kFsa, "must be finite tensions >= 0");
}

}  // namespace

// ---- model ---------------------------------------------------------------------------
void finalize(XJointRobot& m) {
  validate(m, [](int id, const char* why) {
    throw std::invalid_argument(std::string("xjoint model: ") + kFields[id].name + " " + why);
  });
  m.h = std::sqrt(m.L * m.L - m.b * m.b);
  m.I_top = m.m_top * m.b * m.b / 12;  // slender rods about their midpoints
  m.I_diag = m.m_diag * m.L * m.L / 12;
}

XJointRobot load_xjoint(const RobotFile& f) {
  static const char* const kRequired[] = {
      "robot",           "model",          "num_joints",           "bar_length_m",         "diagonal_length_m",
      "pulley_radius_m", "top_bar_mass_kg", "diagonal_bar_mass_kg", "spring_stiffness_n_m", "spring_rest_length_m",
      "pivot_viscous_nm_s_rad", "gravity_m_s2"};
  static const char* const kOptional[] = {"step_tension_before_n", "step_tension_after_n", "step_steady_state_deg"};
  std::string known;
  for (const char* k : kRequired) known += std::string(known.empty() ? "" : ", ") + k;
  for (const char* k : kOptional) known += std::string(", ") + k;
  for (const std::string& k : f.keys()) {
    bool ok = false;
    for (const char* r : kRequired) ok = ok || k == r;
    for (const char* r : kOptional) ok = ok || k == r;
    ok = ok || is_simulator_key(k);
    if (!ok)
      throw std::runtime_error(f.where(k) + ": unknown key '" + k + "' for model xjoint (known: " + known +
                               ", sim_integrator, sim_substeps)");
  }
  for (const char* k : kRequired)
    if (!f.has(k)) throw std::runtime_error(f.path() + ": missing required key '" + k + "' for model xjoint");
  auto bad = [&](const char* key, const std::string& why) {
    throw std::runtime_error(f.where(key) + ": '" + key + "' " + why);
  };
  if (f.string("model") != "xjoint") bad("model", "must be xjoint for the X-joint tendon robot");
  XJointRobot m;
  m.name = f.string("robot");
  const double nj = f.number("num_joints");
  if (nj != std::floor(nj) || nj < 2 || nj > kMaxXJoints) bad("num_joints", "must be an integer 2..6");
  m.n = static_cast<int>(nj);
  m.b = f.number("bar_length_m");
  m.L = f.number("diagonal_length_m");
  m.r = f.number("pulley_radius_m");
  m.m_top = f.number("top_bar_mass_kg");
  m.m_diag = f.number("diagonal_bar_mass_kg");
  m.k = f.number("spring_stiffness_n_m");
  m.fv = f.number("pivot_viscous_nm_s_rad");
  m.gravity = f.number("gravity_m_s2");
  // A length, or the word `straight`: the lateral side length at alpha = 0.
  const char* l0key = "spring_rest_length_m";
  const std::string* word = [&]() -> const std::string* {
    try {
      return &f.string(l0key);
    } catch (const std::runtime_error&) {
      return nullptr;
    }
  }();
  if (word && *word != "straight") bad(l0key, "must be a length in m or the word straight (sqrt(L^2 - b^2))");
  auto two = [&](const char* key, Eigen::Vector2d& v) {
    if (!f.has(key)) return;
    const std::vector<double> x = f.vector(key, 2);
    v = Eigen::Vector2d(x[0], x[1]);
  };
  two("step_tension_before_n", m.step_before);
  two("step_tension_after_n", m.step_after);
  two("step_steady_state_deg", m.step_steady_deg);
  if (!word) m.l0 = f.number(l0key);  // a list is refused here, with file:line
  else if (m.L > m.b) m.l0 = std::sqrt(m.L * m.L - m.b * m.b);
  validate(m, [&](int id, const char* why) { bad(kFields[id].key, why); });
  finalize(m);
  return m;
}

XJointRobot load_xjoint_file(const std::string& path) { return load_xjoint(load_robot_file(path)); }

XJointRobot with_num_joints(XJointRobot m, int n) {
  m.n = n;
  finalize(m);
  return m;
}

// ---- kinematics and dynamics -----------------------------------------------------------
XJointKinematics kinematics(const XJointRobot& m, const XVec& alpha) {
  check_alpha(m, alpha, "kinematics");
  std::array<double, kMaxXJoints> a{};
  for (int i = 0; i < m.n; ++i) a[i] = alpha(i);
  KinT<double> k;
  kin(m, a, 0.0, k);
  XJointKinematics out;
  out.n = m.n;
  out.phi.resize(m.n);
  out.psi.resize(m.n);
  out.side_left.resize(m.n);
  out.side_right.resize(m.n);
  for (int i = 0; i <= m.n; ++i) out.bar[i] = XPose{Eigen::Vector2d(k.bx[i], k.by[i]), k.bth[i]};
  for (int i = 0; i < m.n; ++i) {
    out.diag_left[i] = XPose{Eigen::Vector2d(k.dlx[i], k.dly[i]), k.dlth[i]};
    out.diag_right[i] = XPose{Eigen::Vector2d(k.drx[i], k.dry[i]), k.drth[i]};
    out.phi(i) = k.phi[i];
    out.psi(i) = k.psi[i];
    out.side_left(i) = k.sl[i];
    out.side_right(i) = k.sr[i];
  }
  out.l = Eigen::Vector2d(k.ll, k.lr);
  return out;
}

XMat mass_matrix(const XJointRobot& m, const XVec& alpha) {
  check_alpha(m, alpha, "mass_matrix");
  return terms(m, alpha).M;
}

XVec coriolis_vector(const XJointRobot& m, const XVec& alpha, const XVec& alpha_dot) {
  check_alpha(m, alpha, "coriolis_vector");
  check_alpha(m, alpha_dot, "coriolis_vector");
  return coriolis_of(terms(m, alpha), alpha_dot);
}

XVec spring_term(const XJointRobot& m, const XVec& alpha) {
  check_alpha(m, alpha, "spring_term");
  const Terms t = terms(m, alpha);
  return t.Vs.g + t.Vg.g;
}

XMat2 tendon_matrix(const XJointRobot& m, const XVec& alpha) {
  check_alpha(m, alpha, "tendon_matrix");
  return z_of(terms(m, alpha));
}

XVec friction_coefficients(const XJointRobot& m, const XVec& alpha) {
  check_alpha(m, alpha, "friction_coefficients");
  return friction_coeff_of(m, terms(m, alpha));
}

XVec friction(const XJointRobot& m, const XVec& alpha, const XVec& alpha_dot) {
  check_alpha(m, alpha_dot, "friction");
  return friction_coefficients(m, alpha).cwiseProduct(alpha_dot);
}

XMat2 input_matrix(const XJointRobot& m, const XVec& alpha) {
  check_alpha(m, alpha, "input_matrix");
  const Terms t = terms(m, alpha);
  return t.M.llt().solve(z_of(t));
}

XVec forward_dynamics(const XJointRobot& m, const XVec& alpha, const XVec& alpha_dot, const Tension& f) {
  check_tension(f, "forward_dynamics");
  check_alpha(m, alpha, "forward_dynamics");
  check_alpha(m, alpha_dot, "forward_dynamics");
  const Terms t = terms(m, alpha);
  const XVec rhs = z_of(t) * f - friction_coeff_of(m, t).cwiseProduct(alpha_dot) - coriolis_of(t, alpha_dot) -
                   t.Vs.g - t.Vg.g;
  return t.M.llt().solve(rhs);
}

XJointEnergy energy(const XJointRobot& m, const XVec& alpha, const XVec& alpha_dot) {
  check_alpha(m, alpha, "energy");
  check_alpha(m, alpha_dot, "energy");
  const Terms t = terms(m, alpha);
  return XJointEnergy{0.5 * alpha_dot.dot(t.M * alpha_dot), t.Vs.v, t.Vg.v};
}

// ---- statics -----------------------------------------------------------------------------
XJointStatic static_equilibrium(const XJointRobot& m, const Tension& f, const XVec& guess) {
  check_tension(f, "static_equilibrium");
  XJointStatic s;
  s.alpha = guess.size() == 0 ? XVec(XVec::Zero(m.n)) : guess;
  check_alpha(m, s.alpha, "static_equilibrium");
  Terms t = terms(m, s.alpha);
  XVec res = residual_of(t, f);
  for (s.iterations = 0; s.iterations < 100 && res.lpNorm<Eigen::Infinity>() > 1e-13; ++s.iterations) {
    const XVec step = -stiffness_of(t, f).fullPivLu().solve(res);
    double lambda = 1;
    for (int h = 0; h < 30; ++h, lambda *= 0.5) {  // halve until the residual drops
      const XVec a = s.alpha + lambda * step;
      if (!a.allFinite()) continue;
      Terms ta = terms(m, a);
      const XVec ra = residual_of(ta, f);
      if (ra.allFinite() && ra.norm() < res.norm()) {
        s.alpha = a;
        t = std::move(ta);
        res = ra;
        break;
      }
    }
    if (lambda < 1e-9) break;
  }
  s.residual = res.lpNorm<Eigen::Infinity>();
  s.converged = s.residual <= 1e-10;
  const XMat K = stiffness_of(t, f);
  s.stable = Eigen::SelfAdjointEigenSolver<XMat>(0.5 * (K + K.transpose()), Eigen::EigenvaluesOnly)
                 .eigenvalues()
                 .minCoeff() > 0;
  return s;
}

// ---- simulation ----------------------------------------------------------------------------
std::vector<XJointSample> simulate(const XJointRobot& m, const XVec& alpha0, const XVec& alpha_dot0,
                                   const Tension& f, double t_end, double dt, int every) {
  check_tension(f, "simulate");
  check_alpha(m, alpha0, "simulate");
  check_alpha(m, alpha_dot0, "simulate");
  if (!(dt > 0) || !(t_end >= 0) || every < 1) throw std::invalid_argument("simulate: need dt > 0, t_end >= 0, every >= 1");
  const long steps = std::lround(t_end / dt);
  std::vector<XJointSample> out;
  out.reserve(static_cast<std::size_t>(steps / every + 2));
  XVec q = alpha0, qd = alpha_dot0;
  out.push_back(XJointSample{0, q, qd});
  auto accel = [&](double, const XVec& a, const XVec& ad) { return forward_dynamics(m, a, ad, f); };
  for (long i = 1; i <= steps; ++i) {
    rk4_step(q, qd, (i - 1) * dt, dt, accel);
    if (i % every == 0 || i == steps) out.push_back(XJointSample{i * dt, q, qd});
  }
  return out;
}

XJointStep step_experiment(const XJointRobot& m, const Tension& f0, const Tension& f1, double t_end, double dt,
                           int every) {
  XJointStep s;
  const XJointStatic st0 = static_equilibrium(m, f0);
  if (!st0.converged) throw std::runtime_error("step_experiment: no static equilibrium for the initial tensions");
  s.alpha_start = st0.alpha;
  const XJointStatic st1 = static_equilibrium(m, f1, st0.alpha);
  if (!st1.converged) throw std::runtime_error("step_experiment: no static equilibrium for the final tensions");
  s.alpha_steady = st1.alpha;
  // The 50 ms window is scanned at every step, whatever `every` keeps.
  const double t_win = std::min(0.05, t_end);
  const std::vector<XJointSample> early = simulate(m, s.alpha_start, XVec::Zero(m.n), f1, t_win, dt, 1);
  s.alpha1_min = early.front().alpha(0);
  for (const XJointSample& x : early)
    if (x.alpha(0) < s.alpha1_min) {
      s.alpha1_min = x.alpha(0);
      s.t_alpha1_min = x.t;
    }
  s.series = simulate(m, s.alpha_start, XVec::Zero(m.n), f1, t_end, dt, every);
  s.alpha_end = s.series.back().alpha;
  return s;
}

PulleyFit fit_pulley_radius(const XJointRobot& m0, const Tension& f, const XVec& target, double r_max) {
  XJointRobot m = m0;
  check_alpha(m, target, "fit_pulley_radius");
  auto err = [&](double r, XVec* alpha) {
    m.r = r;
    finalize(m);
    const XJointStatic s = static_equilibrium(m, f);
    if (!s.converged) throw std::runtime_error("fit_pulley_radius: no static equilibrium at r = " + std::to_string(r));
    if (alpha) *alpha = s.alpha;
    return (s.alpha - target).squaredNorm();
  };
  // Golden-section search; the error is unimodal in r over the range of use.
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double lo = 0, hi = r_max, x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double e1 = err(x1, nullptr), e2 = err(x2, nullptr);
  while (hi - lo > 1e-9) {
    if (e1 < e2) {
      hi = x2, x2 = x1, e2 = e1, x1 = hi - g * (hi - lo), e1 = err(x1, nullptr);
    } else {
      lo = x1, x1 = x2, e1 = e2, x2 = lo + g * (hi - lo), e2 = err(x2, nullptr);
    }
  }
  PulleyFit fit;
  fit.r = 0.5 * (lo + hi);
  fit.rms = std::sqrt(err(fit.r, &fit.alpha) / m.n);
  return fit;
}

// ---- linearization and zeros --------------------------------------------------------------------
XJointLinearization linearize(const XJointRobot& m, const XVec& alpha0, const Tension& f0) {
  check_alpha(m, alpha0, "linearize");
  check_tension(f0, "linearize");
  const Terms t = terms(m, alpha0);
  XJointLinearization lin;
  lin.alpha0 = alpha0;
  lin.f0 = f0;
  lin.M = t.M;
  // At alpha_dot = 0 the Coriolis term is of second order and f_r's
  // alpha-derivative is multiplied by alpha_dot: D = df_r/dalpha_dot only.
  lin.D = friction_coeff_of(m, t).asDiagonal();
  lin.K = stiffness_of(t, f0);  // d(g - Z f0)/dalpha
  lin.Z = z_of(t);
  return lin;
}

Roots poles(const XJointLinearization& lin) { return quadratic_eig(lin.M, lin.D, lin.K); }

Roots transfer_zeros(const XJointLinearization& lin, const XVec& J, const XVec& z) {
  const int n = static_cast<int>(lin.M.rows());
  if (J.size() != n || z.size() != n) throw std::invalid_argument("transfer_zeros: J and z must have n values");
  const double cab = J.dot(lin.M.llt().solve(z));
  if (std::abs(cab) <= 1e-12 * J.norm() * z.norm() / lin.M.norm())
    throw std::runtime_error("transfer_zeros: J M^-1 z = 0 (relative degree above 2)");
  const XMat N = complement(J), Y = complement(z).transpose();
  return quadratic_eig(Y * lin.M * N, Y * lin.D * N, Y * lin.K * N);
}

ZerosAnalysis analyze_zeros(const XJointRobot& m, const Tension& f0) {
  const XJointStatic st = static_equilibrium(m, f0);
  if (!st.converged) throw std::runtime_error("analyze_zeros: no static equilibrium for these tensions");
  const XJointLinearization lin = linearize(m, st.alpha, f0);
  ZerosAnalysis za;
  za.n = m.n;
  za.f0 = f0;
  za.alpha0 = st.alpha;
  za.poles = poles(lin);
  for (int k = 0; k <= m.n; ++k) {
    OutputZeros o;
    o.output = k < m.n ? "alpha_" + std::to_string(k + 1) : "gamma";
    o.J = k < m.n ? XVec(XVec::Unit(m.n, k)) : XVec(XVec::Ones(m.n));
    o.minimum_phase = true;
    for (int j = 0; j < 2; ++j) {
      o.zeros[j] = transfer_zeros(lin, o.J, lin.Z.col(j));
      for (const auto& s : o.zeros[j]) o.minimum_phase = o.minimum_phase && s.real() < 0;
    }
    za.outputs.push_back(o);
  }
  return za;
}

}  // namespace rcs
