#include "rcs_ident/excitation.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "rcs/robot_file.hpp"
#include "rcs_ident/base_params.hpp"

namespace rcs_ident {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void Excitation::eval(double t, VectorXd* q, VectorXd* qd, VectorXd* qdd) const {
  const double w = wf();
  if (q) *q = q0;
  if (qd) *qd = VectorXd::Zero(n);
  if (qdd) *qdd = VectorXd::Zero(n);
  for (int l = 1; l <= H; ++l) {
    const double s = std::sin(l * w * t), c = std::cos(l * w * t), lw = l * w;
    for (int j = 0; j < n; ++j) {
      const double A = a(j, l - 1), B = b(j, l - 1);
      if (q) (*q)(j) += A / lw * s - B / lw * c;
      if (qd) (*qd)(j) += A * c + B * s;
      if (qdd) (*qdd)(j) += lw * (-A * s + B * c);
    }
  }
}

Excitation parse_excitation(const std::string& text, const std::string& name) {
  const rcs::RobotFile f = rcs::RobotFile::parse(text, name);
  static const char* const kKeys[] = {"kind", "robot", "num_joints", "harmonics", "base_frequency_hz",
                                      "q0", "fourier_a", "fourier_b"};
  for (const std::string& k : f.keys()) {
    bool known = false;
    for (const char* kk : kKeys) known = known || k == kk;
    if (!known) throw std::runtime_error(f.where(k) + ": unknown key '" + k + "' in an excitation file");
  }
  Excitation e;
  e.kind = f.string("kind");
  if (e.kind != "joint" && e.kind != "tension")
    throw std::runtime_error(f.where("kind") + ": kind must be joint or tension, not '" + e.kind + "'");
  e.robot = f.string("robot");
  const double n = f.number("num_joints"), H = f.number("harmonics");
  if (!(n >= 1 && n <= 7 && n == std::floor(n))) throw std::runtime_error(f.where("num_joints") + ": must be 1..7");
  if (!(H >= 1 && H <= 50 && H == std::floor(H))) throw std::runtime_error(f.where("harmonics") + ": must be 1..50");
  e.n = static_cast<int>(n);
  e.H = static_cast<int>(H);
  e.f0_hz = f.number("base_frequency_hz");
  if (!(e.f0_hz > 0 && std::isfinite(e.f0_hz)))
    throw std::runtime_error(f.where("base_frequency_hz") + ": must be > 0");
  const std::vector<double> q0 = f.vector("q0", e.n), A = f.vector("fourier_a", e.n * e.H),
                            B = f.vector("fourier_b", e.n * e.H);
  e.q0 = Eigen::Map<const VectorXd>(q0.data(), e.n);
  e.a.resize(e.n, e.H);
  e.b.resize(e.n, e.H);
  for (int j = 0; j < e.n; ++j)
    for (int l = 0; l < e.H; ++l) {
      e.a(j, l) = A[j * e.H + l];
      e.b(j, l) = B[j * e.H + l];
    }
  if (!e.q0.allFinite() || !e.a.allFinite() || !e.b.allFinite())
    throw std::runtime_error(name + ": non-finite coefficients");
  return e;
}

Excitation read_excitation(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open excitation file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_excitation(ss.str(), path);
}

namespace {
// The shortest decimal that reads back to the same double.
std::string shortest(double v) {
  char buf[40];
  for (int prec = 6; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}
}  // namespace

std::string format_excitation(const Excitation& e, const std::string& comment) {
  std::string s;
  auto list = [&](const std::vector<double>& v) {
    std::string o = "[";
    for (std::size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + shortest(v[i]);
    return o + "]";
  };
  s += "# Fourier-series excitation (Swevers et al. 1997), written by rcs-ident excite.\n";
  s += "# q_j(t) = q0_j + sum_{l=1..H} ( a_jl/(l wf) sin(l wf t) - b_jl/(l wf) cos(l wf t) ),  wf = 2 pi "
       "base_frequency_hz\n";
  if (e.kind == "tension") s += "# kind = tension: the same series gives tendon tensions f_j(t) in N (q0 -> f0).\n";
  std::istringstream cs(comment);
  for (std::string line; std::getline(cs, line);) s += "# " + line + "\n";
  s += "kind = " + e.kind + "\n";
  s += "robot = " + e.robot + "\n";
  s += "num_joints = " + std::to_string(e.n) + "\n";
  s += "harmonics = " + std::to_string(e.H) + "\n";
  s += "base_frequency_hz = " + shortest(e.f0_hz) + "\n";
  std::vector<double> q0(e.q0.data(), e.q0.data() + e.n), A, B;
  for (int j = 0; j < e.n; ++j)
    for (int l = 0; l < e.H; ++l) {
      A.push_back(e.a(j, l));
      B.push_back(e.b(j, l));
    }
  s += std::string("q0 = ") + list(q0) + (e.kind == "tension" ? "   # N\n" : "   # rad\n");
  s += "fourier_a = " + list(A) + "\n";
  s += "fourier_b = " + list(B) + "\n";
  return s;
}

void write_excitation(const Excitation& e, const std::string& path, const std::string& comment) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << format_excitation(e, comment);
  if (!out) throw std::runtime_error(path + ": write failed");
}

VectorXd default_qdd_max(const IdentModel& m) { return 1.25 * m.qd_max; }

namespace {

// Free coefficients per series: a_j2..a_jH, b_j2..b_jH; a_j1, b_j1 follow from qd(0) = qdd(0) = 0.
Excitation shape(const VectorXd& z, int n, int H, double f0, const std::string& kind, const std::string& robot) {
  Excitation e;
  e.kind = kind;
  e.robot = robot;
  e.n = n;
  e.H = H;
  e.f0_hz = f0;
  e.q0 = VectorXd::Zero(n);
  e.a = MatrixXd::Zero(n, H);
  e.b = MatrixXd::Zero(n, H);
  const int per = 2 * (H - 1);
  for (int j = 0; j < n; ++j) {
    double sa = 0, sb = 0;
    for (int l = 2; l <= H; ++l) {
      e.a(j, l - 1) = z(j * per + (l - 2));
      e.b(j, l - 1) = z(j * per + (H - 1) + (l - 2));
      sa += e.a(j, l - 1);
      sb += l * e.b(j, l - 1);
    }
    e.a(j, 0) = -sa;
    e.b(j, 0) = -sb;
  }
  return e;
}

// Centres and scales each series into the limits; false if degenerate.
bool make_feasible(Excitation* e, const VectorXd& lo, const VectorXd& hi, const VectorXd& vmax, const VectorXd& amax,
                   int samples) {
  const int n = e->n;
  e->q0.setZero();  // extremes of the series itself; q0 is set below
  VectorXd qmin = VectorXd::Constant(n, 1e300), qmax = VectorXd::Constant(n, -1e300), vm = VectorXd::Zero(n),
           am = VectorXd::Zero(n);
  VectorXd q, qd, qdd;
  for (int k = 0; k < samples; ++k) {
    e->eval(k * e->period_s() / samples, &q, &qd, &qdd);
    qmin = qmin.cwiseMin(q);
    qmax = qmax.cwiseMax(q);
    vm = vm.cwiseMax(qd.cwiseAbs());
    am = am.cwiseMax(qdd.cwiseAbs());
  }
  for (int j = 0; j < n; ++j) {
    const double range = qmax(j) - qmin(j);
    if (!(range > 1e-12)) return false;
    double s = (hi(j) - lo(j)) / range;
    if (vm(j) > 0) s = std::min(s, vmax(j) / vm(j));
    if (am(j) > 0) s = std::min(s, amax(j) / am(j));
    e->a.row(j) *= s;
    e->b.row(j) *= s;
    e->q0(j) = 0.5 * (lo(j) + hi(j)) - s * 0.5 * (qmin(j) + qmax(j));
  }
  return true;
}

double cond_scaled(const MatrixXd& W) {
  const VectorXd nrm = W.colwise().norm();
  for (int i = 0; i < nrm.size(); ++i)
    if (!(nrm(i) > 0)) return 1e300;
  Eigen::JacobiSVD<MatrixXd> svd(W * nrm.cwiseInverse().asDiagonal());
  const VectorXd& sv = svd.singularValues();
  return sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : 1e300;
}

}  // namespace

// The tendon robot's response (RK4, 1 ms) to the tension series from rest at
// the static equilibrium of f(0); fills q, qd, qdd at every step.
void tendon_response(const IdentModel& m, const Excitation& e, double duration, double dt, MatrixXd* Q, MatrixXd* QD,
                     MatrixXd* QDD);

ExciteResult excite(const IdentModel& m, const ExciteOptions& opt) {
  if (opt.harmonics < 2) throw std::invalid_argument("--harmonics must be >= 2 (one is used by qd(0) = qdd(0) = 0)");
  if (!(opt.f0_hz > 0)) throw std::invalid_argument("--base-frequency-hz must be > 0");
  const bool tension = m.kind() == ModelKind::Tendon;
  const int n = tension ? 2 : m.n(), H = opt.harmonics;
  ExciteResult res;
  res.qdd_max = opt.qdd_max > 0 ? VectorXd::Constant(m.n(), opt.qdd_max) : default_qdd_max(m);
  VectorXd lo(n), hi(n), vmax(n), amax(n);
  if (tension) {
    if (!(opt.f_min >= 0 && opt.f_max > opt.f_min)) throw std::invalid_argument("need 0 <= f_min < f_max");
    lo.setConstant(opt.f_min);
    hi.setConstant(opt.f_max);
    vmax.setConstant(1e300);
    amax.setConstant(1e300);
  } else {
    for (int j = 0; j < n; ++j) {
      const double l = std::max(m.q_min(j), -M_PI), h = std::min(m.q_max(j), M_PI), r = h - l;
      lo(j) = l + opt.margin * r;
      hi(j) = h - opt.margin * r;
      vmax(j) = opt.qd_share * m.qd_max(j);
    }
    amax = res.qdd_max;
  }
  BaseParams base;
  if (!tension) base = compute_base_params(m);
  const int per = 2 * (H - 1), dim = n * per;
  std::mt19937_64 rng(opt.seed);
  std::normal_distribution<double> normal;
  auto cost = [&](const VectorXd& z, Excitation* out) {
    Excitation e = shape(z, n, H, opt.f0_hz, tension ? "tension" : "joint", m.robot());
    if (!make_feasible(&e, lo, hi, vmax, amax, opt.samples)) return 1e300;
    MatrixXd W;
    if (tension) {
      MatrixXd Q, QD, QDD;
      tendon_response(m, e, e.period_s(), 1e-3, &Q, &QD, &QDD);
      const int every = std::max<int>(1, static_cast<int>(Q.rows() / opt.samples));
      const long rows = Q.rows() / every;
      W.resize(rows * m.n(), 2);
      double tau2 = 0;
      for (long k = 0; k < rows; ++k) {
        const long i = k * every;
        const VectorXd q = Q.row(i).transpose(), qd = QD.row(i).transpose(), qdd = QDD.row(i).transpose();
        m.regressor(q.data(), qd.data(), qdd.data(), W.middleRows(k * m.n(), m.n()));
        tau2 += m.torque(m.theta_file(), q, qd, qdd).squaredNorm();
      }
      if (out) *out = e;
      // Over a period the spring column (~ alpha) and the friction column
      // (~ alpha_dot) are orthogonal, so the condition number is ~1 for any
      // excitation; what matters is each parameter's share of the torque
      // (its relative std under torque noise proportional to the torque RMS).
      const double c0 = (W.col(0) * m.theta_file()(0)).norm(), c1 = (W.col(1) * m.theta_file()(1)).norm();
      return std::sqrt(tau2) / std::max(1e-300, std::min(c0, c1));
    } else {
      W.resize(static_cast<long>(opt.samples) * n, base.rank());
      MatrixXd Y(n, m.num_params());
      VectorXd q, qd, qdd;
      for (int k = 0; k < opt.samples; ++k) {
        e.eval(k * e.period_s() / opt.samples, &q, &qd, &qdd);
        m.regressor(q.data(), qd.data(), qdd.data(), Y);
        for (int i = 0; i < base.rank(); ++i) W.block(static_cast<long>(k) * n, i, n, 1) = Y.col(base.base[i]);
      }
    }
    if (out) *out = e;
    return cond_scaled(W);
  };
  VectorXd z(dim);
  for (int i = 0; i < dim; ++i) z(i) = normal(rng);
  double best = cost(z, nullptr), step = 0.5;
  // Random restarts for the start point: the best of a few.
  for (int r = 0; r < 10; ++r) {
    VectorXd c(dim);
    for (int i = 0; i < dim; ++i) c(i) = normal(rng);
    const double v = cost(c, nullptr);
    if (v < best) best = v, z = c;
  }
  int evals = 11;
  const int iters = tension ? std::min(opt.iterations, 150) : opt.iterations;
  for (int it = 0; it < iters; ++it, ++evals) {
    VectorXd c = z;
    for (int i = 0; i < dim; ++i) c(i) += step * normal(rng);
    const double v = cost(c, nullptr);
    if (v < best) {
      best = v;
      z = c;
      step *= 1.5;
    } else {
      step *= std::pow(1.5, -0.25);  // 1/5 success rule
    }
    step = std::max(step, 1e-4);
    if (opt.progress && (it % 200 == 0 || it + 1 == iters))
      std::fprintf(stderr, "rcs-ident excite: %d/%d, condition number %.4g\n", it + 1, iters, best);
  }
  res.cond = cost(z, &res.exc);
  // Final scaling on a grid 100x finer, so the limits hold between the optimizer's samples too.
  make_feasible(&res.exc, lo, hi, vmax, amax, 100 * opt.samples);
  res.evaluations = evals;
  return res;
}

}  // namespace rcs_ident
