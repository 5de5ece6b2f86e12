#include "rcs_ident/model.hpp"

#include <cmath>
#include <stdexcept>

#include "rcs/dynamics.hpp"
#include "rcs/kinematics.hpp"

namespace rcs_ident {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

Matrix3d skew(const Vector3d& v) {
  Matrix3d S;
  S << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
  return S;
}

// L(w) with I_O w = L(w) [XX XY XZ YY YZ ZZ]^T.
Eigen::Matrix<double, 3, 6> inertia_map(const Vector3d& w) {
  Eigen::Matrix<double, 3, 6> L;
  L << w(0), w(1), w(2), 0, 0, 0,  //
      0, w(0), 0, w(1), w(2), 0,   //
      0, 0, w(0), 0, w(1), w(2);
  return L;
}

std::string idx(const char* base, int j) { return std::string(base) + std::to_string(j + 1); }

}  // namespace

Eigen::Matrix<double, 10, 1> serial_standard_params(const rcs::Link& l) {
  const Matrix3d IO = l.I + l.m * (l.r.squaredNorm() * Matrix3d::Identity() - l.r * l.r.transpose());
  Eigen::Matrix<double, 10, 1> p;
  p << IO(0, 0), IO(0, 1), IO(0, 2), IO(1, 1), IO(1, 2), IO(2, 2), l.m * l.r(0), l.m * l.r(1), l.m * l.r(2), l.m;
  return p;
}

IdentModel IdentModel::load(const std::string& path, const ModelOptions& opt) {
  const rcs::RobotFile file = rcs::load_robot_file(path);
  const std::string model = file.has("model") ? file.string("model") : "";
  IdentModel m;
  m.path_ = path;
  m.vstr_ = opt.stribeck_vel;
  if (opt.coulomb_vel_scale < 0 || opt.stribeck_vel < 0) throw std::invalid_argument("velocity scales must be > 0");
  auto add_friction = [&](bool asymmetric, const double* fv, const double* fcp, const double* fcn) {
    m.first_friction_ = static_cast<int>(m.names_.size());
    std::vector<double> th;
    for (int j = 0; j < m.n_; ++j) {
      m.names_.push_back(idx("fv", j));
      th.push_back(fv[j]);
      if (asymmetric) {
        m.names_.push_back(idx("fcp", j));
        th.push_back(fcp[j]);
        m.names_.push_back(idx("fcn", j));
        th.push_back(fcn[j]);
      } else {
        m.names_.push_back(idx("fc", j));
        th.push_back(fcp[j]);
      }
      if (m.vstr_ > 0) {
        m.names_.push_back(idx("fs", j));
        th.push_back(0.0);  // no robot file models Stribeck friction
      }
    }
    return th;
  };
  if (model == "planar2r") {
    m.kind_ = ModelKind::Arm2;
    m.arm2 = rcs::load_arm2(file);
    m.robot_ = m.arm2.robot;
    m.n_ = 2;
    m.vs_ = opt.coulomb_vel_scale > 0 ? opt.coulomb_vel_scale : m.arm2.coulomb_vel_scale;
    const rcs::Arm2Model& a = m.arm2;
    m.names_ = {"ZZ1", "MX1", "M1", "ZZ2", "MX2", "M2"};
    std::vector<double> th = {a.J[0] + a.m[0] * a.lg[0] * a.lg[0],
                              a.m[0] * a.lg[0],
                              a.m[0],
                              a.J[1] + a.m[1] * a.lg[1] * a.lg[1] + a.J_t + a.m_t * a.l[1] * a.l[1],
                              a.m[1] * a.lg[1] + a.m_t * a.l[1],
                              a.m[1] + a.m_t};
    const std::vector<double> f = add_friction(false, a.viscous, a.coulomb, nullptr);
    th.insert(th.end(), f.begin(), f.end());
    m.theta_file_ = Eigen::Map<VectorXd>(th.data(), static_cast<long>(th.size()));
    m.q_min = Eigen::Vector2d(a.q_min[0], a.q_min[1]);
    m.q_max = Eigen::Vector2d(a.q_max[0], a.q_max[1]);
    m.qd_max = Eigen::Vector2d(a.qd_max[0], a.qd_max[1]);
  } else if (model == "serial_dh") {
    m.kind_ = ModelKind::Serial;
    m.serial = rcs::load_serial_link(file);
    m.robot_ = m.serial.name;
    m.n_ = m.serial.n;
    m.vs_ = opt.coulomb_vel_scale > 0 ? opt.coulomb_vel_scale : 0.01;
    static const char* const kP[10] = {"XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M"};
    std::vector<double> th;
    for (int j = 0; j < m.n_; ++j) {
      const Eigen::Matrix<double, 10, 1> p = serial_standard_params(m.serial.links[j]);
      for (int k = 0; k < 10; ++k) {
        m.names_.push_back(idx(kP[k], j));
        th.push_back(p(k));
      }
    }
    for (int j = 0; j < m.n_; ++j) {
      m.names_.push_back(idx("Ia", j));
      th.push_back(m.serial.links[j].Jm_link);
    }
    double fv[rcs::kMaxJoints], fcp[rcs::kMaxJoints], fcn[rcs::kMaxJoints];
    for (int j = 0; j < m.n_; ++j) {
      fv[j] = m.serial.links[j].B_link;
      fcp[j] = m.serial.links[j].Tc_pos_link;
      fcn[j] = m.serial.links[j].Tc_neg_link;
    }
    const std::vector<double> f = add_friction(true, fv, fcp, fcn);
    th.insert(th.end(), f.begin(), f.end());
    m.theta_file_ = Eigen::Map<VectorXd>(th.data(), static_cast<long>(th.size()));
    m.q_min = m.serial.qlim_min();
    m.q_max = m.serial.qlim_max();
    m.qd_max = m.serial.qd_max.size() ? VectorXd(m.serial.qd_max) : VectorXd::Constant(m.n_, 1e300);
  } else if (model == "xjoint") {
    m.kind_ = ModelKind::Tendon;
    m.xjoint = rcs::load_xjoint(file);
    m.robot_ = m.xjoint.name;
    m.n_ = m.xjoint.n;
    m.names_ = {"k", "fv"};
    m.first_friction_ = 1;
    m.theta_file_ = Eigen::Vector2d(m.xjoint.k, m.xjoint.fv);
    m.q_min = VectorXd::Constant(m.n_, -M_PI / 2);
    m.q_max = VectorXd::Constant(m.n_, M_PI / 2);
    m.qd_max = VectorXd::Constant(m.n_, 1e300);
  } else {
    throw std::runtime_error(path + ": model '" + model + "' cannot be identified (planar2r, serial_dh or xjoint)");
  }
  return m;
}

void IdentModel::regressor(const double* q, const double* qd, const double* qdd, Eigen::Ref<MatrixXd> Y,
                           const double* sw) const {
  Y.setZero();
  const int n = n_;
  if (kind_ == ModelKind::Arm2) {
    const rcs::Arm2Model& a = arm2;
    const double l1 = a.l[0], g = a.gravity;
    const double c1 = std::cos(q[0]), c2 = std::cos(q[1]), s2 = std::sin(q[1]), c12 = std::cos(q[0] + q[1]);
    Y(0, 0) = qdd[0];                                   // ZZ1
    Y(0, 1) = g * c1;                                   // MX1
    Y(0, 3) = Y(1, 3) = qdd[0] + qdd[1];                // ZZ2
    Y(0, 4) = l1 * (2 * c2 * qdd[0] + c2 * qdd[1] - s2 * (2 * qd[0] * qd[1] + qd[1] * qd[1])) + g * c12;  // MX2
    Y(1, 4) = l1 * (c2 * qdd[0] + s2 * qd[0] * qd[0]) + g * c12;
    Y(0, 5) = l1 * l1 * qdd[0] + g * l1 * c1;           // M2 (M1 has no effect)
  } else if (kind_ == ModelKind::Serial) {
    serial_rigid_regressor(serial, q, qd, qdd, Y.leftCols(11 * n));
  } else {
    Eigen::Map<const rcs::XVec> a(q, n), ad(qd, n);
    rcs::XJointRobot unit = xjoint;
    unit.k = 1;
    unit.fv = 1;
    unit.gravity = 0;
    Y.col(0) = rcs::spring_term(unit, rcs::XVec(a));
    Y.col(1) = rcs::friction(unit, rcs::XVec(a), rcs::XVec(ad));
    return;
  }
  // Friction columns.
  int c = first_friction_;
  for (int j = 0; j < n; ++j) {
    const double t = std::tanh(qd[j] / vs_);
    Y(j, c++) = qd[j];
    if (kind_ == ModelKind::Serial) {
      Y(j, c++) = sw ? sw[4 * j + 1] : std::max(t, 0.0);
      Y(j, c++) = sw ? sw[4 * j + 2] : std::max(-t, 0.0);
    } else {
      Y(j, c++) = sw ? sw[4 * j] : t;
    }
    if (vstr_ > 0) Y(j, c++) = sw ? sw[4 * j + 3] : std::exp(-(qd[j] / vstr_) * (qd[j] / vstr_)) * t;
  }
}

void serial_rigid_regressor(const rcs::SerialLink& m, const double* q, const double* qd, const double* qdd,
                            Eigen::Ref<MatrixXd> Y) {
  Y.setZero();
  const int n = m.n;
  rcs::SerialLinkData d;
  rcs::link_transforms(m, d, Eigen::Map<const rcs::VecN>(q, n), true);
  const bool std_dh = m.convention == rcs::Convention::Standard;
  // Frame-0 coordinates; the base acceleration -g (gravity rotated into frame 0).
  const Vector3d g0 = m.base.block<3, 3>(0, 0).transpose() * m.gravity;
  Vector3d w = Vector3d::Zero(), wd = Vector3d::Zero(), a = -g0;  // link j-1: w, wd, accel of its frame origin
  std::array<Vector3d, rcs::kMaxJoints> z, P, O;                  // joint axis, a point on it, link origin
  std::array<Eigen::Matrix<double, 6, 10>, rcs::kMaxJoints> A;    // link wrench [f; n_O] (frame 0) = A phi
  for (int j = 0; j < n; ++j) {
    const int ax = std_dh ? j : j + 1;  // frame whose z is joint j's axis
    z[j] = d.R0[ax].col(2);
    P[j] = d.p0[ax];
    O[j] = d.p0[j + 1];
    const Vector3d r = d.p0[j + 1] - d.p0[j];
    Vector3d wn = w, wdn = wd, an;
    if (m.links[j].prismatic) {
      an = a + wd.cross(r) + w.cross(w.cross(r)) + 2.0 * w.cross(z[j] * qd[j]) + z[j] * qdd[j];
    } else {
      wn = w + z[j] * qd[j];
      wdn = wd + z[j] * qdd[j] + w.cross(z[j] * qd[j]);
      // Standard DH: the new origin is fixed in link j; modified: on joint j's
      // axis, fixed in link j-1 (see the recursion's derivation in the header).
      an = std_dh ? Vector3d(a + wdn.cross(r) + wn.cross(wn.cross(r))) : Vector3d(a + wd.cross(r) + w.cross(w.cross(r)));
    }
    w = wn;
    wd = wdn;
    a = an;
    // Newton-Euler in link frame {j+1} (the parameters' frame), then to frame 0.
    const Matrix3d& R = d.R0[j + 1];
    const Vector3d wl = R.transpose() * w, wdl = R.transpose() * wd, al = R.transpose() * a;
    Eigen::Matrix<double, 6, 10> Al = Eigen::Matrix<double, 6, 10>::Zero();
    Al.block<3, 6>(3, 0) = inertia_map(wdl) + skew(wl) * inertia_map(wl);
    Al.block<3, 3>(0, 6) = skew(wdl) + skew(wl) * skew(wl);
    Al.block<3, 3>(3, 6) = -skew(al);
    Al.block<3, 1>(0, 9) = al;
    A[j].topRows<3>() = R * Al.topRows<3>();
    A[j].bottomRows<3>() = R * Al.bottomRows<3>();
  }
  for (int k = 0; k < n; ++k) {
    for (int j = k; j < n; ++j) {
      Eigen::Matrix<double, 1, 10> row;
      if (m.links[k].prismatic) {
        row = z[k].transpose() * A[j].topRows<3>();
      } else {
        // moment about P_k: n_O + (O_j - P_k) x f
        row = z[k].transpose() * (A[j].bottomRows<3>() + skew(O[j] - P[k]) * A[j].topRows<3>());
      }
      Y.block<1, 10>(k, 10 * j) = row;
    }
    Y(k, 10 * n + k) = qdd[k];  // Ia_k = G^2 Jm
  }
}

MatrixXd IdentModel::regressor(const VectorXd& q, const VectorXd& qd, const VectorXd& qdd) const {
  MatrixXd Y(n_, num_params());
  regressor(q.data(), qd.data(), qdd.data(), Y);
  return Y;
}

VectorXd IdentModel::known(const VectorXd& q, const VectorXd& qd, const VectorXd& qdd) const {
  if (kind_ != ModelKind::Tendon) return VectorXd::Zero(n_);
  const rcs::XVec a = q, ad = qd, add = qdd;
  rcs::XJointRobot grav_only = xjoint;
  grav_only.k = 0;
  VectorXd t = rcs::mass_matrix(xjoint, a) * add + rcs::coriolis_vector(xjoint, a, ad);
  if (xjoint.gravity > 0) t += rcs::spring_term(grav_only, a);
  return t;
}

VectorXd IdentModel::input_torque(const VectorXd& q, const VectorXd& u) const {
  if (kind_ != ModelKind::Tendon) return u;
  return rcs::tendon_matrix(xjoint, rcs::XVec(q)) * rcs::Tension(u(0), u(1));
}

void IdentModel::configure(ReadOptions* ro, FilterOptions* fo) const {
  if (ro && kind_ == ModelKind::Tendon) {
    ro->torque_source = "tension";
    ro->command_channel = "TENDON_COMMAND";
  }
  if (fo) {
    fo->coulomb_vel_scale = vs_;
    fo->stribeck_vel = vstr_;
    fo->input_torque = [this](const VectorXd& q, const VectorXd& u) { return input_torque(q, u); };
  }
}

VectorXd IdentModel::torque(const VectorXd& theta, const VectorXd& q, const VectorXd& qd, const VectorXd& qdd) const {
  return regressor(q, qd, qdd) * theta + known(q, qd, qdd);
}

}  // namespace rcs_ident
