#include "rcs/dynamics.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rcs/kinematics.hpp"

namespace rcs {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

// An inertia tensor in principal axes (the toolbox's robots give them so).
// The products with its zero entries are exact zeros, so skipping them in
// the CRBA changes no bit of a result; checked per call rather than stored,
// so a tensor changed after finalize() cannot make it stale.
inline bool is_diagonal(const Matrix3d& I) {
  return I(0, 1) == 0 && I(0, 2) == 0 && I(1, 0) == 0 && I(1, 2) == 0 && I(2, 0) == 0 && I(2, 1) == 0;
}

// Friction of one joint, link side (see dynamics.hpp).
inline double friction1(const Link& L, double qd) {
  return L.B_link * qd + (qd > 0 ? L.Tc_pos_link : qd < 0 ? L.Tc_neg_link : 0.0);
}

// The Newton-Euler recursion on transforms already in d.R/d.p.
// a0: acceleration of frame 0 (-gravity in frame-0 coordinates). wrench may be null.
// Standard DH (Luh, Walker and Paul; the toolbox's rne_dh), in link frame {j}:
//   w_j  = R^T (w_{j-1} + z qd_j)                  (revolute)
//   wd_j = R^T (wd_{j-1} + z qdd_j + w_{j-1} x z qd_j)
//   vd_j = wd_j x p* + w_j x (w_j x p*) + R^T vd_{j-1}   [+ R^T z qdd + 2 w_j x R^T z qd, prismatic]
// with p* = R^T p = (a, d sin alpha, d cos alpha), the origin of {j} seen from {j-1};
// backwards f_j = R_{j+1} f_{j+1} + F_j and the moment about o_{j-1}
//   n_j = R_{j+1} n_{j+1} + p*_j x (R_{j+1} f_{j+1}) + (p*_j + r_j) x F_j + N_j,
// and tau_j = n_j . R^T z (revolute) or f_j . R^T z (prismatic).
void rne_std(const SerialLink& m, SerialLinkData& d, const VecN& qd, const VecN* qdd, const Vector3d& a0,
             const Vector6d* wrench, VecN& tau) {
  const int n = m.n;
  Vector3d w = Vector3d::Zero(), wd = Vector3d::Zero(), vd = a0;
  for (int j = 0; j < n; ++j) {
    const Link& L = m.links[j];
    const Matrix3d& R = d.R[j];
    const double dj = L.prismatic ? d.p[j](2) : L.d;
    const Vector3d ps(L.a, dj * L.sa, dj * L.ca);
    const double qdj = qd(j), qddj = qdd ? (*qdd)(j) : 0.0;
    Vector3d wn, wdn, vdn;
    if (!L.prismatic) {
      Vector3d wz = w;
      wz(2) += qdj;
      Vector3d t = wd;
      t(0) += w(1) * qdj;  // w x (z qd) = (w_y qd, -w_x qd, 0)
      t(1) -= w(0) * qdj;
      t(2) += qddj;
      wn.noalias() = R.transpose() * wz;
      wdn.noalias() = R.transpose() * t;
      vdn.noalias() = R.transpose() * vd;
      vdn += wdn.cross(ps) + wn.cross(wn.cross(ps));
    } else {
      wn.noalias() = R.transpose() * w;
      wdn.noalias() = R.transpose() * wd;
      Vector3d t = vd;
      t(2) += qddj;
      vdn.noalias() = R.transpose() * t;
      const Vector3d zj = R.row(2).transpose();  // R^T z
      vdn += wdn.cross(ps) + 2.0 * wn.cross(zj * qdj) + wn.cross(wn.cross(ps));
    }
    w = wn;
    wd = wdn;
    vd = vdn;
    const Vector3d vcd = wd.cross(L.r) + w.cross(w.cross(L.r)) + vd;
    d.F[j] = L.m * vcd;
    d.N[j].noalias() = L.I * wd;
    d.N[j] += w.cross(L.I * w);
  }
  Vector3d f = Vector3d::Zero(), nn = Vector3d::Zero();
  if (wrench) {
    f = wrench->head<3>();
    nn = wrench->tail<3>();
  }
  for (int j = n - 1; j >= 0; --j) {
    const Link& L = m.links[j];
    const double dj = L.prismatic ? d.p[j](2) : L.d;
    const Vector3d ps(L.a, dj * L.sa, dj * L.ca);
    Vector3d fr, nr;
    if (j + 1 < n) {
      fr.noalias() = d.R[j + 1] * f;
      nr.noalias() = d.R[j + 1] * nn;
    } else {
      fr = f;
      nr = nn;
    }
    nn = nr + ps.cross(fr) + (ps + L.r).cross(d.F[j]) + d.N[j];
    f = fr + d.F[j];
    const Vector3d zj = d.R[j].row(2).transpose();
    tau(j) = L.prismatic ? f.dot(zj) : nn.dot(zj);
  }
}

// Modified DH (Craig), in link frame {j} at joint j:
//   w_j  = R^T w_{j-1} + z qd_j,  wd_j = R^T wd_{j-1} + (R^T w_{j-1}) x z qd_j + z qdd_j   (revolute)
//   vd_j = R^T (wd_{j-1} x p_j + w_{j-1} x (w_{j-1} x p_j) + vd_{j-1})  [+ 2 w_j x z qd + z qdd, prismatic]
// backwards f_j = R_{j+1} f_{j+1} + F_j,
//   n_j = N_j + R_{j+1} n_{j+1} + r_j x F_j + p_{j+1} x (R_{j+1} f_{j+1}),  tau_j = n_j . z or f_j . z.
void rne_mod(const SerialLink& m, SerialLinkData& d, const VecN& qd, const VecN* qdd, const Vector3d& a0,
             const Vector6d* wrench, VecN& tau) {
  const int n = m.n;
  Vector3d w = Vector3d::Zero(), wd = Vector3d::Zero(), vd = a0;
  for (int j = 0; j < n; ++j) {
    const Link& L = m.links[j];
    const Matrix3d& R = d.R[j];
    const Vector3d& p = d.p[j];
    const double qdj = qd(j), qddj = qdd ? (*qdd)(j) : 0.0;
    const Vector3d t = wd.cross(p) + w.cross(w.cross(p)) + vd;
    Vector3d vdn;
    vdn.noalias() = R.transpose() * t;
    Vector3d wr, wdn;
    wr.noalias() = R.transpose() * w;
    wdn.noalias() = R.transpose() * wd;
    if (!L.prismatic) {
      wdn(0) += wr(1) * qdj;  // (R^T w) x z qd
      wdn(1) -= wr(0) * qdj;
      wdn(2) += qddj;
      wr(2) += qdj;
    } else {
      vdn(0) += 2.0 * wr(1) * qdj;  // 2 w x z qd
      vdn(1) -= 2.0 * wr(0) * qdj;
      vdn(2) += qddj;
    }
    w = wr;
    wd = wdn;
    vd = vdn;
    const Vector3d vcd = wd.cross(L.r) + w.cross(w.cross(L.r)) + vd;
    d.F[j] = L.m * vcd;
    d.N[j].noalias() = L.I * wd;
    d.N[j] += w.cross(L.I * w);
  }
  Vector3d f = Vector3d::Zero(), nn = Vector3d::Zero();
  if (wrench) {
    f = wrench->head<3>();
    nn = wrench->tail<3>();
  }
  for (int j = n - 1; j >= 0; --j) {
    const Link& L = m.links[j];
    Vector3d fr, nr;
    if (j + 1 < n) {
      fr.noalias() = d.R[j + 1] * f;
      nr.noalias() = d.R[j + 1] * nn;
      nn = nr + d.p[j + 1].cross(fr);
    } else {
      fr = f;  // the tip wrench acts at the origin of frame n: nn is its moment
    }
    nn += d.N[j] + L.r.cross(d.F[j]);
    f = fr + d.F[j];
    tau(j) = L.prismatic ? f(2) : nn(2);
  }
}

// The recursion on the link transforms already in d.R/d.p.
void rne_pass(const SerialLink& m, SerialLinkData& d, const VecN& qd, const VecN* qdd, const Vector3d& gravity,
              const Vector6d* wrench, VecN& tau) {
  // Gravity as an upward acceleration of frame 0, in frame-0 coordinates.
  const Vector3d a0 = -(m.base.block<3, 3>(0, 0).transpose() * gravity);
  tau.resize(m.n);
  if (m.convention == Convention::Standard) rne_std(m, d, qd, qdd, a0, wrench, tau);
  else rne_mod(m, d, qd, qdd, a0, wrench, tau);
}

void rne_core(const SerialLink& m, SerialLinkData& d, const VecN& q, const VecN& qd, const VecN* qdd,
              const Vector3d& gravity, const Vector6d* wrench, VecN& tau) {
  check_size(m, qd, "qd");
  if (qdd) check_size(m, *qdd, "qdd");
  link_transforms(m, d, q, false);
  rne_pass(m, d, qd, qdd, gravity, wrench, tau);
}

void add_drives(const SerialLink& m, const VecN& qd, const VecN* qdd, const DynOptions& opt, VecN& tau) {
  for (int j = 0; j < m.n; ++j) {
    const Link& L = m.links[j];
    if (opt.motor_inertia && qdd) tau(j) += L.Jm_link * (*qdd)(j);
    if (opt.friction) tau(j) += friction1(L, qd(j));
  }
}

// ---- spatial (frame-0) quantities for CRBA and coriolis -------------------
// Motion vectors [omega; v_O] and force vectors [n_O; f], 6-vectors, angular first.
inline Vector6d crossm(const Vector6d& a, const Vector6d& b) {
  Vector6d r;
  const Vector3d wa = a.head<3>(), va = a.tail<3>(), wb = b.head<3>(), vb = b.tail<3>();
  r.head<3>() = wa.cross(wb);
  r.tail<3>() = wa.cross(vb) + va.cross(wb);
  return r;
}

// Composite inertia (rotational Ic about the origin, first moment h, mass mc) times a motion.
inline Vector6d inertia_times(const Matrix3d& Ic, const Vector3d& h, double mc, const Vector6d& s) {
  Vector6d r;
  const Vector3d w = s.head<3>(), v = s.tail<3>();
  r.head<3>() = Ic * w + h.cross(v);
  r.tail<3>() = mc * v - h.cross(w);
  return r;
}

// d.S, d.Ic/hc/mc and d.Fc = Ic_j S_j (frame 0) from d.R0/d.p0; M's upper triangle.
void crba_core(const SerialLink& m, SerialLinkData& d, const DynOptions& opt) {
  const int n = m.n, shift = m.convention == Convention::Standard ? 0 : 1;
  Matrix3d Ic = Matrix3d::Zero();
  Vector3d hc = Vector3d::Zero();
  double mc = 0;
  for (int j = n - 1; j >= 0; --j) {
    const Link& L = m.links[j];
    const Matrix3d& R = d.R0[j + 1];
    const Vector3d c = d.p0[j + 1] + R * L.r;  // COM in frame 0
    // Inertia about frame 0's origin: R I R^T + m (|c|^2 1 - c c^T).
    Matrix3d RI;
    if (is_diagonal(L.I)) RI = R * L.I.diagonal().asDiagonal();  // the same products without the zeros
    else RI.noalias() = R * L.I;
    Ic.noalias() += RI * R.transpose();
    Ic.noalias() -= L.m * c * c.transpose();
    Ic.diagonal().array() += L.m * c.squaredNorm();
    hc += L.m * c;
    mc += L.m;
    d.Ic[j] = Ic;
    d.hc[j] = hc;
    d.mc[j] = mc;
    const Vector3d z = d.R0[j + shift].col(2);
    Vector6d& S = d.S[j];
    if (L.prismatic) {
      S << 0, 0, 0, z;
    } else {
      S.head<3>() = z;
      S.tail<3>() = d.p0[j + shift].cross(z);
    }
    d.Fc[j] = inertia_times(Ic, hc, mc, S);
  }
  d.M.resize(n, n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i <= j; ++i) d.M(i, j) = d.M(j, i) = d.S[i].dot(d.Fc[j]);
    if (opt.motor_inertia) d.M(j, j) += m.links[j].Jm_link;
  }
}

// M = L D L^T: the unit lower L with 1/D_j on its diagonal. No square roots,
// and the solve multiplies by 1/D_j: the divisions and square roots of a
// Cholesky sit on the critical path of every accel call.
struct Ldlt {
  double L[kMaxJoints][kMaxJoints];  // row i: L_ik for k < i, 1/D_i at k = i
};

void ldlt_factor(const MatN& M, int n, Ldlt& f) {
  double D[kMaxJoints];
  for (int j = 0; j < n; ++j) {
    double dj = M(j, j);
    double ld[kMaxJoints];  // L_jk D_k
    for (int k = 0; k < j; ++k) {
      ld[k] = f.L[j][k] * D[k];
      dj -= ld[k] * f.L[j][k];
    }
    D[j] = dj;  // <= 0 (or NaN) if M is not positive definite: x becomes non-finite
    const double inv = 1.0 / dj;
    f.L[j][j] = inv;
    for (int i = j + 1; i < n; ++i) {
      double t = M(i, j);
      for (int k = 0; k < j; ++k) t -= f.L[i][k] * ld[k];
      f.L[i][j] = t * inv;
    }
  }
}

// Solves M x = b in place; the sums accumulate in registers.
void ldlt_solve(const Ldlt& f, int n, VecN& x) {
  double y[kMaxJoints];
  for (int i = 0; i < n; ++i) {  // L y = b
    double s = x(i);
    for (int k = 0; k < i; ++k) s -= f.L[i][k] * y[k];
    y[i] = s;
  }
  for (int i = n - 1; i >= 0; --i) {  // L^T x = D^-1 y
    double s = y[i] * f.L[i][i];
    for (int k = i + 1; k < n; ++k) s -= f.L[k][i] * y[k];
    y[i] = s;
  }
  for (int i = 0; i < n; ++i) x(i) = y[i];
}

}  // namespace

// ---- public ----------------------------------------------------------------
VecN rne(const SerialLink& m, SerialLinkData& d, const VecN& q, const VecN& qd, const VecN& qdd,
         const Vector3d& gravity, const Vector6d& wrench, const DynOptions& opt) {
  VecN tau;
  rne_core(m, d, q, qd, &qdd, gravity, wrench.isZero(0) ? nullptr : &wrench, tau);
  add_drives(m, qd, &qdd, opt, tau);
  return tau;
}

VecN rne(const SerialLink& m, SerialLinkData& d, const VecN& q, const VecN& qd, const VecN& qdd,
         const DynOptions& opt) {
  VecN tau;
  rne_core(m, d, q, qd, &qdd, m.gravity, nullptr, tau);
  add_drives(m, qd, &qdd, opt, tau);
  return tau;
}

VecN rne(const SerialLink& m, const VecN& q, const VecN& qd, const VecN& qdd, const DynOptions& opt) {
  SerialLinkData d;
  return rne(m, d, q, qd, qdd, opt);
}

VecN rne(const SerialLink& m, const VecN& q, const VecN& qd, const VecN& qdd, const Vector3d& gravity,
         const Vector6d& wrench, const DynOptions& opt) {
  SerialLinkData d;
  return rne(m, d, q, qd, qdd, gravity, wrench, opt);
}

MatN inertia(const SerialLink& m, SerialLinkData& d, const VecN& q, const DynOptions& opt) {
  link_transforms(m, d, q, true);
  crba_core(m, d, opt);
  return d.M;
}

MatN inertia(const SerialLink& m, const VecN& q, const DynOptions& opt) {
  SerialLinkData d;
  return inertia(m, d, q, opt);
}

// dM_ij/dq_k for i <= j, from M_ij = S_i . Ic_j S_j, where joint k turns S_i
// (k < i) and the bodies >= k (so Ic_m for m >= k) about S_k:
//   d S/dq_k = S_k x S,  d Ic/dq_k = S_k x* Ic - Ic S_k x   (Featherstone).
// Summed and simplified (X_ki = S_k x S_i):
//   k < i:        0 (the whole of S_i, S_j and Ic_j turns rigidly)
//   i <= k <= j:  -X_ki . (Ic_j S_j)
//   k > j:        -X_ki . (Ic_k S_j) - X_kj . (Ic_k S_i)
MatN coriolis(const SerialLink& m, SerialLinkData& d, const VecN& q, const VecN& qd) {
  const int n = m.n;
  check_size(m, qd, "qd");
  link_transforms(m, d, q, true);
  crba_core(m, d, DynOptions{false, false});
  for (int k = 0; k < n; ++k) d.dM[k].setZero(n, n);
  for (int k = 0; k < n; ++k) {
    std::array<Vector6d, kMaxJoints> X, IS;  // X_ki = S_k x S_i, IS_i = Ic_k S_i for i < k
    for (int i = 0; i < n; ++i) {
      X[i] = i < k ? crossm(d.S[k], d.S[i]) : Vector6d::Zero();
      if (i < k) IS[i] = inertia_times(d.Ic[k], d.hc[k], d.mc[k], d.S[i]);
    }
    for (int i = 0; i < k; ++i) {
      // i <= k <= j
      for (int j = k; j < n; ++j) {
        const double v = -X[i].dot(d.Fc[j]);
        d.dM[k](i, j) = d.dM[k](j, i) = v;
      }
      // k > j >= i
      for (int j = i; j < k; ++j) {
        const double v = -X[i].dot(IS[j]) - X[j].dot(IS[i]);
        d.dM[k](i, j) = d.dM[k](j, i) = v;
      }
    }
  }
  // C = 0.5 (Mdot + P - P^T), Mdot = sum_k qd_k dM/dq_k, P_ij = (dM/dq_j qd)_i.
  MatN Md = MatN::Zero(n, n), P(n, n);
  for (int k = 0; k < n; ++k) {
    Md += qd(k) * d.dM[k];
    P.col(k).noalias() = d.dM[k] * qd;
  }
  return 0.5 * (Md + P - P.transpose());
}

MatN coriolis(const SerialLink& m, const VecN& q, const VecN& qd) {
  SerialLinkData d;
  return coriolis(m, d, q, qd);
}

VecN gravload(const SerialLink& m, SerialLinkData& d, const VecN& q, const Vector3d& gravity) {
  VecN tau;
  const VecN zero = VecN::Zero(m.n);
  rne_core(m, d, q, zero, nullptr, gravity, nullptr, tau);
  return tau;
}

VecN gravload(const SerialLink& m, SerialLinkData& d, const VecN& q) { return gravload(m, d, q, m.gravity); }

VecN gravload(const SerialLink& m, const VecN& q) {
  SerialLinkData d;
  return gravload(m, d, q);
}

VecN friction(const SerialLink& m, const VecN& qd) {
  check_size(m, qd, "qd");
  VecN f(m.n);
  for (int j = 0; j < m.n; ++j) f(j) = friction1(m.links[j], qd(j));
  return f;
}

VecN accel(const SerialLink& m, SerialLinkData& d, const VecN& q, const VecN& qd, const VecN& tau,
           const DynOptions& opt) {
  const int n = m.n;
  check_size(m, qd, "qd");
  check_size(m, tau, "tau");
  link_transforms(m, d, q, true);
  crba_core(m, d, opt);
  Ldlt f;
  ldlt_factor(d.M, n, f);
  VecN b;
  rne_pass(m, d, qd, nullptr, m.gravity, nullptr, b);  // C qd + G, one pass with qdd = 0
  VecN x = tau - b;
  if (opt.friction)
    for (int j = 0; j < n; ++j) x(j) -= friction1(m.links[j], qd(j));
  ldlt_solve(f, n, x);
  return x;
}

VecN accel(const SerialLink& m, const VecN& q, const VecN& qd, const VecN& tau, const DynOptions& opt) {
  SerialLinkData d;
  return accel(m, d, q, qd, tau, opt);
}

// ---- fdyn --------------------------------------------------------------------
namespace {

using State = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2 * kMaxJoints, 1>;

}  // namespace

FdynResult fdyn(const SerialLink& m, double T, const VecN& q0, const VecN& qd0, const TorqueFn& torque,
                const FdynOptions& opt) {
  FdynResult r;
  const int n = m.n;
  if (q0.size() != n || qd0.size() != n) {
    r.reason = "q0 and qd0 need " + std::to_string(n) + " values";
    return r;
  }
  if (!(T >= 0) || !std::isfinite(T)) {
    r.reason = "T must be finite and >= 0";
    return r;
  }
  SerialLinkData d;
  // y = [q; qd], ydot = [qd; accel(q, qd, tau(t, q, qd))].
  auto f = [&](double t, const State& y) {
    const VecN q = y.head(n), qd = y.tail(n);
    const VecN tau = torque ? torque(t, q, qd) : VecN(VecN::Zero(n));
    ++r.accel_calls;
    State yd(2 * n);
    yd.head(n) = qd;
    yd.tail(n) = accel(m, d, q, qd, tau, opt.dyn);
    return yd;
  };
  State y(2 * n);
  y << q0, qd0;
  double t = 0;
  auto record = [&]() {
    r.t.push_back(t);
    r.q.push_back(y.head(n));
    r.qd.push_back(y.tail(n));
  };
  record();
  auto fail = [&](const std::string& why) {
    r.reason = why;
    r.success = false;
    return r;
  };
  if (T == 0) {
    r.success = true;
    return r;
  }
  if (opt.integrator == Integrator::RK4) {
    if (!(opt.step > 0)) return fail("RK4 needs a step > 0");
    const long steps = static_cast<long>(std::ceil(T / opt.step - 1e-9));
    if (steps > opt.max_steps) return fail("RK4 would need more than max_steps steps");
    const double h = T / steps;  // equal steps that end exactly at T
    for (long s = 0; s < steps; ++s) {
      const State k1 = f(t, y);
      const State k2 = f(t + 0.5 * h, y + 0.5 * h * k1);
      const State k3 = f(t + 0.5 * h, y + 0.5 * h * k2);
      const State k4 = f(t + h, y + h * k3);
      y += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      t = (s + 1 == steps) ? T : t + h;
      ++r.steps;
      if (!y.allFinite()) return fail("the state became non-finite at t = " + std::to_string(t));
      record();
    }
    r.success = true;
    return r;
  }

  // Dormand-Prince 5(4) with FSAL and the usual step-size control (Hairer,
  // Norsett and Wanner, II.4), as MATLAB's ode45.
  static const double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
  static const double a21 = 1.0 / 5, a31 = 3.0 / 40, a32 = 9.0 / 40, a41 = 44.0 / 45, a42 = -56.0 / 15,
                      a43 = 32.0 / 9, a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                      a54 = -212.0 / 729, a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                      a64 = 49.0 / 176, a65 = -5103.0 / 18656, a71 = 35.0 / 384, a73 = 500.0 / 1113,
                      a74 = 125.0 / 192, a75 = -2187.0 / 6784, a76 = 11.0 / 84;
  // Error weights: 5th-order minus 4th-order solution.
  static const double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                      e6 = 22.0 / 525, e7 = -1.0 / 40;
  const double hmax = opt.max_step > 0 ? opt.max_step : T;
  double h = std::min(opt.step > 0 ? opt.step : 1e-3, hmax);
  State k1 = f(t, y);
  while (t < T) {
    if (r.steps + r.rejected >= opt.max_steps) return fail("RK45 reached max_steps at t = " + std::to_string(t));
    if (t + h > T) h = T - t;
    const State k2 = f(t + c2 * h, y + h * (a21 * k1));
    const State k3 = f(t + c3 * h, y + h * (a31 * k1 + a32 * k2));
    const State k4 = f(t + c4 * h, y + h * (a41 * k1 + a42 * k2 + a43 * k3));
    const State k5 = f(t + c5 * h, y + h * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4));
    const State k6 = f(t + h, y + h * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5));
    const State yn = y + h * (a71 * k1 + a73 * k3 + a74 * k4 + a75 * k5 + a76 * k6);
    const State k7 = f(t + h, yn);
    const State err = h * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * k7);
    double en = 0;
    for (int i = 0; i < 2 * n; ++i) {
      const double sc = opt.atol + opt.rtol * std::max(std::abs(y(i)), std::abs(yn(i)));
      en += (err(i) / sc) * (err(i) / sc);
    }
    en = std::sqrt(en / (2 * n));
    if (!std::isfinite(en)) return fail("the state became non-finite at t = " + std::to_string(t));
    if (en <= 1.0) {
      t = (T - t <= h) ? T : t + h;
      y = yn;
      k1 = k7;  // first same as last
      ++r.steps;
      record();
    } else {
      ++r.rejected;
    }
    h *= std::min(5.0, std::max(0.2, 0.9 * std::pow(std::max(en, 1e-10), -0.2)));
    h = std::min(h, hmax);
    if (h < 1e-14 * std::max(1.0, t)) return fail("RK45 step size underflow at t = " + std::to_string(t));
  }
  r.success = true;
  return r;
}

}  // namespace rcs
