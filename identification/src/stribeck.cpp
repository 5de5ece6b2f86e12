#include "rcs_ident/stribeck.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "rcs/robot_file.hpp"

namespace rcs_ident {

using Eigen::VectorXd;

double SweepDesign::duration_s() const { return start_s(static_cast<int>(joint.size())); }

double SweepDesign::start_s(int k) const {
  double t = 0;
  for (int i = 0; i < k; ++i) t += 2 * ramp_s + cruise[i] + dwell_s;
  return t;
}

SweepDesign design_sweep(const IdentModel& m, const SweepOptions& o) {
  if (m.kind() == ModelKind::Tendon) throw std::invalid_argument("--sweep is for the arms");
  if (!(o.v_min > 0) || o.levels < 2) throw std::invalid_argument("--sweep needs v_min > 0 and at least 2 levels");
  SweepDesign d;
  d.robot = m.robot();
  d.n = m.n();
  d.ramp_s = o.ramp_s;
  d.dwell_s = o.dwell_s;
  d.q0.resize(m.n());
  for (int j = 0; j < m.n(); ++j) {
    const double lo = std::max(m.q_min(j), -M_PI), hi = std::min(m.q_max(j), M_PI);
    d.q0(j) = lo + o.margin * (hi - lo);
  }
  for (int j = 0; j < m.n(); ++j) {
    const double lo = std::max(m.q_min(j), -M_PI), hi = std::min(m.q_max(j), M_PI);
    const double range = std::min((1 - 2 * o.margin) * (hi - lo), o.travel_max_rad);
    const double vmax = o.v_max > 0 ? o.v_max : 0.5 * m.qd_max(j);
    for (int l = 0; l < o.levels; ++l) {
      const double v = o.v_min * std::pow(vmax / o.v_min, static_cast<double>(l) / (o.levels - 1));
      const double cruise = std::min(o.cruise_max_s, range / v - o.ramp_s);
      if (cruise < o.cruise_min_s) continue;  // too fast for the range
      for (double s : {1.0, -1.0}) {
        d.joint.push_back(j);
        d.vel.push_back(s * v);
        d.cruise.push_back(cruise);
      }
    }
  }
  if (d.joint.size() > 64) throw std::invalid_argument("--sweep: more than 64 sweeps (the firmware's limit): fewer levels");
  return d;
}

std::string format_sweep(const SweepDesign& d, const std::string& comment) {
  std::ostringstream o;
  o.precision(12);
  std::istringstream cs(comment);
  for (std::string line; std::getline(cs, line);) o << "# " << line << "\n";
  auto list = [&](auto get, std::size_t N) {
    o << "[";
    for (std::size_t i = 0; i < N; ++i) o << (i ? ", " : "") << get(i);
    o << "]\n";
  };
  o << "kind = sweep\nrobot = " << d.robot << "\nnum_joints = " << d.n << "\nnum_sweeps = " << d.joint.size()
    << "\nramp_s = " << d.ramp_s << "\ndwell_s = " << d.dwell_s << "\nq0 = ";
  list([&](std::size_t i) { return d.q0(static_cast<long>(i)); }, static_cast<std::size_t>(d.n));
  o << "sweep_joint = ";
  list([&](std::size_t i) { return d.joint[i] + 1; }, d.joint.size());
  o << "sweep_vel_rad_s = ";
  list([&](std::size_t i) { return d.vel[i]; }, d.vel.size());
  o << "sweep_cruise_s = ";
  list([&](std::size_t i) { return d.cruise[i]; }, d.cruise.size());
  return o.str();
}

SweepDesign read_sweep(const std::string& path) {
  const rcs::RobotFile f = rcs::load_robot_file(path);
  if (!f.has("kind") || f.string("kind") != "sweep") throw std::runtime_error(path + ": not a sweep (kind = sweep)");
  SweepDesign d;
  d.robot = f.string("robot");
  d.n = static_cast<int>(f.number("num_joints"));
  const int K = static_cast<int>(f.number("num_sweeps"));
  d.ramp_s = f.number("ramp_s");
  d.dwell_s = f.number("dwell_s");
  if (d.n < 1 || d.n > 7 || K < 1 || K > 64) throw std::runtime_error(path + ": num_joints or num_sweeps out of range");
  const std::size_t Ks = static_cast<std::size_t>(K);
  const std::vector<double> q0 = f.vector("q0", static_cast<std::size_t>(d.n)), jj = f.vector("sweep_joint", Ks),
                            v = f.vector("sweep_vel_rad_s", Ks), c = f.vector("sweep_cruise_s", Ks);
  d.q0 = Eigen::Map<const VectorXd>(q0.data(), d.n);
  for (int k = 0; k < K; ++k) {
    d.joint.push_back(static_cast<int>(jj[k]) - 1);
    d.vel.push_back(v[k]);
    d.cruise.push_back(c[k]);
  }
  return d;
}

namespace {

struct PlateauCost {
  double v, tau, vs, w;
  template <class T>
  bool operator()(const T* p, T* r) const {
    // p = [fv, fc, fs, log vstr]
    using std::exp;
    using std::tanh;
    const T x = T(v) / exp(p[3]);
    const T f = p[0] * v + (p[1] + (p[2] - p[1]) * exp(-x * x)) * tanh(T(v / vs));
    r[0] = (T(tau) - f) * w;
    return true;
  }
};

}  // namespace

StribeckFit fit_stribeck(const IdentModel& m, const SweepDesign& d, const RunLog& run, double skip_share) {
  if (d.n != m.n() || d.robot != m.robot())
    throw std::runtime_error("the sweep is for " + d.robot + ", the robot file is " + m.robot());
  if (run.tensions) throw std::runtime_error("sweeps are for the arms");
  const int n = m.n();
  VectorXd theta = m.theta_file();
  theta.tail(m.num_params() - m.first_friction()).setZero();  // the rigid body only
  StribeckFit out;
  out.joints.resize(n);
  std::vector<std::vector<double>> V(n), TAU(n);
  Eigen::MatrixXd Y(n, m.num_params());
  for (std::size_t k = 0; k < d.joint.size(); ++k) {
    const int j = d.joint[k];
    const double t0 = d.start_s(static_cast<int>(k)) + d.ramp_s;
    const double ta = t0 + skip_share * d.cruise[k], tb = t0 + 0.9 * d.cruise[k];
    // The samples of the window (any segment wholly inside it).
    for (const Segment& s : run.segments) {
      long a = -1, b = -1;
      for (long i = 0; i < s.t.size(); ++i) {
        if (s.t(i) >= ta && a < 0) a = i;
        if (s.t(i) <= tb) b = i;
      }
      if (a < 0 || b - a < 20) continue;
      const double v = (s.q(b, j) - s.q(a, j)) / (s.t(b) - s.t(a));
      double tf = 0;
      for (long i = a + 1; i <= b; ++i) {  // tau of state i acted over [t_{i-1}, t_i]
        VectorXd qd = VectorXd::Zero(n), qdd = VectorXd::Zero(n);
        qd(j) = v;
        const VectorXd q = s.q.row(i).transpose();
        m.regressor(q.data(), qd.data(), qdd.data(), Y);
        tf += s.tau(i, j) - (Y * theta)(j);
      }
      V[j].push_back(v);
      TAU[j].push_back(tf / (b - a));
      ++out.plateaus_used;
      break;
    }
  }
  const double vs = m.coulomb_vel_scale();
  for (int j = 0; j < n; ++j) {
    StribeckJoint& J = out.joints[j];
    const int K = static_cast<int>(V[j].size());
    if (K < 6) throw std::runtime_error("joint " + std::to_string(j + 1) + ": " + std::to_string(K) +
                                        " sweep plateaus in the log (need 6 for 4 parameters): is this the sweep's run?");
    J.v = Eigen::Map<VectorXd>(V[j].data(), K);
    J.tau = Eigen::Map<VectorXd>(TAU[j].data(), K);
    // Start: f_v and F_c from the faster half (linear), F_s from the slowest, v_str their middle.
    Eigen::MatrixXd A(K, 2);
    for (int k = 0; k < K; ++k) A.row(k) << J.v(k), std::tanh(J.v(k) / vs);
    const double vmed = [&] {
      std::vector<double> a;
      for (int k = 0; k < K; ++k) a.push_back(std::abs(J.v(k)));
      std::sort(a.begin(), a.end());
      return a[a.size() / 2];
    }();
    std::vector<int> fast;
    for (int k = 0; k < K; ++k)
      if (std::abs(J.v(k)) >= vmed) fast.push_back(k);
    Eigen::MatrixXd Af(fast.size(), 2);
    VectorXd bf(fast.size());
    for (std::size_t i = 0; i < fast.size(); ++i) {
      Af.row(static_cast<long>(i)) = A.row(fast[i]);
      bf(static_cast<long>(i)) = J.tau(fast[i]);
    }
    const Eigen::Vector2d lin = Af.colPivHouseholderQr().solve(bf);
    int slow = 0;
    for (int k = 0; k < K; ++k)
      if (std::abs(J.v(k)) < std::abs(J.v(slow))) slow = k;
    double p[4] = {lin(0), lin(1), std::abs(J.tau(slow) - lin(0) * J.v(slow)), std::log(std::sqrt(
                                                                                    std::abs(J.v(slow)) * vmed))};
    ceres::Problem problem;
    for (int k = 0; k < K; ++k)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlateauCost, 1, 4>(
                                   new PlateauCost{J.v(k), J.tau(k), vs, 1.0}),
                               nullptr, p);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 200;
    so.function_tolerance = 1e-16;
    so.parameter_tolerance = 1e-14;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary sum;
    ceres::Solve(so, &problem, &sum);
    if (!sum.IsSolutionUsable()) throw std::runtime_error("Ceres failed (Stribeck fit): " + sum.BriefReport());
    J.fv = p[0];
    J.fc = p[1];
    J.fs = p[2];
    J.vstr = std::exp(p[3]);
    double ss = 0;
    for (int k = 0; k < K; ++k) {
      double r;
      PlateauCost{J.v(k), J.tau(k), vs, 1.0}(p, &r);
      ss += r * r;
    }
    J.rms_residual = std::sqrt(ss / K);
    const double chi2 = ss / std::max(1, K - 4);
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks{{p, p}};
    if (cov.Compute(blocks, &problem)) {
      double C[16];
      cov.GetCovarianceBlock(p, p, C);
      J.sd_fv = std::sqrt(std::max(0.0, C[0] * chi2));
      J.sd_fc = std::sqrt(std::max(0.0, C[5] * chi2));
      J.sd_fs = std::sqrt(std::max(0.0, C[10] * chi2));
      J.sd_vstr = J.vstr * std::sqrt(std::max(0.0, C[15] * chi2));
    } else {
      J.sd_fv = J.sd_fc = J.sd_fs = J.sd_vstr = NAN;
    }
  }
  return out;
}

}  // namespace rcs_ident
