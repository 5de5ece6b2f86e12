#include "rcs/kinematics.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "rcs/vec_math.hpp"

namespace rcs {

using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;

void check_size(const SerialLink& m, const VecN& v, const char* what) {
  if (v.size() != m.n)
    throw std::invalid_argument(std::string(what) + " has " + std::to_string(v.size()) + " values, " + m.name + " has " +
                                std::to_string(m.n) + " joints");
}

void link_transforms(const SerialLink& m, SerialLinkData& d, const VecN& q, bool frame0) {
  check_size(m, q, "q");
  const bool standard = m.convention == Convention::Standard;
  double th[kMaxJoints], sth[kMaxJoints], cth[kMaxJoints];
  for (int j = 0; j < m.n; ++j) th[j] = q(j) + m.links[j].offset;
  sin_cos(th, m.n, sth, cth);  // all n at once (a prismatic joint's are not used)
  for (int j = 0; j < m.n; ++j) {
    const Link& L = m.links[j];
    double ct = L.ct, st = L.st, dd;
    if (L.prismatic) {
      dd = th[j];
    } else {
      ct = cth[j];
      st = sth[j];
      dd = L.d;
    }
    const double ca = L.ca, sa = L.sa;
    Matrix3d& R = d.R[j];
    if (standard) {  // Rz(theta) Tz(d) Tx(a) Rx(alpha)
      R << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0, sa, ca;
      d.p[j] = Vector3d(L.a * ct, L.a * st, dd);
    } else {  // Rx(alpha) Tx(a) Rz(theta) Tz(d)
      R << ct, -st, 0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca;
      d.p[j] = Vector3d(L.a, -sa * dd, ca * dd);
    }
  }
  if (!frame0) return;
  d.R0[0].setIdentity();
  d.p0[0].setZero();
  for (int j = 0; j < m.n; ++j) {
    d.p0[j + 1].noalias() = d.R0[j] * d.p[j];
    d.p0[j + 1] += d.p0[j];
    d.R0[j + 1].noalias() = d.R0[j] * d.R[j];
  }
}

Matrix4d fkine(const SerialLink& m, SerialLinkData& d, const VecN& q) {
  link_transforms(m, d, q, true);
  Matrix4d T = Matrix4d::Identity();
  T.block<3, 3>(0, 0) = d.R0[m.n];
  T.block<3, 1>(0, 3) = d.p0[m.n];
  return m.base * T * m.tool;
}

Matrix4d fkine(const SerialLink& m, const VecN& q) {
  SerialLinkData d;
  return fkine(m, d, q);
}

void fkine_all(const SerialLink& m, const VecN& q, std::array<Matrix4d, kMaxJoints + 1>& T) {
  SerialLinkData d;
  link_transforms(m, d, q, true);
  for (int j = 0; j <= m.n; ++j) {
    Matrix4d A = Matrix4d::Identity();
    A.block<3, 3>(0, 0) = d.R0[j];
    A.block<3, 1>(0, 3) = d.p0[j];
    T[j] = m.base * A;
  }
}

std::vector<Matrix4d> fkine_all(const SerialLink& m, const VecN& q) {
  std::array<Matrix4d, kMaxJoints + 1> T;
  fkine_all(m, q, T);
  return std::vector<Matrix4d>(T.begin(), T.begin() + m.n + 1);
}

// Column j: revolute [z x (p_e - o); z], prismatic [z; 0], with z, o joint j's
// axis and a point on it: standard DH z_{j-1}, o_{j-1}; modified DH z_j, o_j.
Mat6N jacob0(const SerialLink& m, SerialLinkData& d, const VecN& q) {
  link_transforms(m, d, q, true);
  const int n = m.n, shift = m.convention == Convention::Standard ? 0 : 1;
  const Vector3d pe = d.p0[n] + d.R0[n] * m.tool.block<3, 1>(0, 3);
  const Matrix3d Rb = m.base.block<3, 3>(0, 0);
  Mat6N J(6, n);
  for (int j = 0; j < n; ++j) {
    const Vector3d z = Rb * d.R0[j + shift].col(2);
    if (m.links[j].prismatic) {
      J.block<3, 1>(0, j) = z;
      J.block<3, 1>(3, j).setZero();
    } else {
      J.block<3, 1>(0, j) = z.cross(Rb * (pe - d.p0[j + shift]));
      J.block<3, 1>(3, j) = z;
    }
  }
  return J;
}

Mat6N jacob0(const SerialLink& m, const VecN& q) {
  SerialLinkData d;
  return jacob0(m, d, q);
}

Mat6N jacobe(const SerialLink& m, SerialLinkData& d, const VecN& q) {
  Mat6N J = jacob0(m, d, q);
  const Matrix3d Rt = (m.base.block<3, 3>(0, 0) * d.R0[m.n] * m.tool.block<3, 3>(0, 0)).transpose();
  for (int j = 0; j < m.n; ++j) {
    J.block<3, 1>(0, j) = Rt * J.block<3, 1>(0, j);
    J.block<3, 1>(3, j) = Rt * J.block<3, 1>(3, j);
  }
  return J;
}

Mat6N jacobe(const SerialLink& m, const VecN& q) {
  SerialLinkData d;
  return jacobe(m, d, q);
}

double manipulability(const SerialLink& m, const VecN& q, ManipAxes axes) {
  const Mat6N J = jacob0(m, q);
  if (axes == ManipAxes::All) {
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose();
    return std::sqrt(std::max(0.0, A.determinant()));
  }
  const int r = axes == ManipAxes::Trans ? 0 : 3;
  const Matrix3d A = J.middleRows<3>(r) * J.middleRows<3>(r).transpose();
  return std::sqrt(std::max(0.0, A.determinant()));
}

// ---- ikine -----------------------------------------------------------------
namespace {

std::string fmt(const char* f, double a, double b = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

// An upper bound on the distance from frame 0's origin to the tool point.
double reach_bound(const SerialLink& m) {
  double r = m.tool.block<3, 1>(0, 3).norm();
  for (int j = 0; j < m.n; ++j) {
    const Link& L = m.links[j];
    const double dmax = L.prismatic ? std::max(std::abs(L.qlim[0] + L.offset), std::abs(L.qlim[1] + L.offset))
                                    : std::abs(L.d);
    r += std::abs(L.a) + dmax;
  }
  return r;
}

}  // namespace

IkineResult ikine(const SerialLink& m, const Matrix4d& T, const IkineOptions& opt) {
  IkineResult res;
  const int n = m.n;
  const VecN lo = m.qlim_min(), hi = m.qlim_max();
  auto clamp = [&](VecN& q) {
    if (opt.joint_limits) q = q.cwiseMax(lo).cwiseMin(hi);
  };
  res.q = opt.q0.size() == n ? opt.q0 : VecN(VecN::Zero(n));
  clamp(res.q);
  if (opt.q0.size() != 0 && opt.q0.size() != n) {
    res.reason = "q0 has " + std::to_string(opt.q0.size()) + " values, the robot " + std::to_string(n) + " joints";
    return res;
  }
  const int dof = static_cast<int>((opt.mask.array() != 0).count());
  if (dof > n) {
    res.reason = "the mask asks for " + std::to_string(dof) + " Cartesian DOF but the robot has " +
                 std::to_string(n) + " joints: give a mask with at most " + std::to_string(n) + " ones";
    return res;
  }
  if (!T.allFinite()) {
    res.reason = "the target pose is not finite";
    return res;
  }
  if (opt.mask.head<3>().minCoeff() != 0) {  // a plain triangle-inequality test of the target's position
    const Vector3d p0 = m.base.block<3, 3>(0, 0).transpose() * (T.block<3, 1>(0, 3) - m.base.block<3, 1>(0, 3));
    const double r = reach_bound(m);
    if (p0.norm() > r * (1 + 1e-9)) {
      res.residual = angle_axis_error(fkine(m, res.q), T).cwiseProduct(opt.mask).norm();
      res.reason = fmt("out of reach: the target is %.6g m from the base, the arm reaches at most %.6g m", p0.norm(), r);
      return res;
    }
  }

  const Eigen::Matrix<double, 6, 6> W = opt.mask.asDiagonal();
  SerialLinkData d;
  std::mt19937 rng(opt.seed);
  double best = HUGE_VAL;
  VecN best_q = res.q;
  for (int attempt = 0; attempt <= opt.restarts; ++attempt) {
    VecN q = res.q;
    if (attempt > 0) {
      for (int j = 0; j < n; ++j) {
        const double a = std::max(lo(j), -M_PI), b = std::min(hi(j), M_PI);
        q(j) = std::uniform_real_distribution<double>(a, b)(rng);
      }
    }
    Vector6d e = W * angle_axis_error(fkine(m, d, q), T);
    double E = e.norm(), lambda = opt.lambda0;
    for (int it = 0; it < opt.max_iter && E >= opt.tol; ++it) {
      ++res.iterations;
      const Mat6N J = W * jacob0(m, d, q);
      MatN A = J.transpose() * J;
      A.diagonal().array() += lambda;
      VecN qn = q + A.llt().solve(J.transpose() * e);
      clamp(qn);
      const Vector6d en = W * angle_axis_error(fkine(m, d, qn), T);
      if (en.norm() < E) {
        q = qn;
        e = en;
        E = en.norm();
        lambda = std::max(lambda * 0.5, 1e-12);
      } else {
        lambda *= 2.0;
        if (lambda > 1e12) break;  // no descent direction left: a local minimum
      }
    }
    if (E < best) {
      best = E;
      best_q = q;
    }
    if (E < opt.tol) break;
  }
  res.q = best_q;
  res.residual = best;
  res.success = best < opt.tol;
  if (!res.success)
    res.reason = fmt("no solution: residual %.3g after %.0f iterations (out of reach, or a local minimum: try "
                     "another q0 or restarts)",
                     best, res.iterations);
  return res;
}

}  // namespace rcs
