#include "rcs_ident/identify.hpp"

#include <ceres/ceres.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

namespace rcs_ident {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Above it the regressor is numerically rank deficient for the parameters asked.
constexpr double kMaxCondScaled = 1e8;
}  // namespace

int physical_sign(const std::string& name) {
  auto starts = [&](const char* p) { return name.rfind(p, 0) == 0; };
  if (starts("fcn")) return -1;
  if (starts("M") && !starts("MX") && !starts("MY") && !starts("MZ")) return 1;
  if (starts("XX") || starts("YY") || starts("ZZ") || starts("Ia") || starts("fv") || starts("fcp") ||
      starts("fc") || name == "k" || name == "m_t" || name == "J_t")
    return 1;
  return 0;
}

namespace {

void fill_bounds(Parametrization& p, const std::vector<bool>& bounded) {
  const int np = static_cast<int>(p.names.size());
  p.lower = VectorXd::Constant(np, -kInf);
  p.upper = VectorXd::Constant(np, kInf);
  for (int i = 0; i < np; ++i) {
    if (!bounded[i]) continue;
    const int s = physical_sign(p.names[i]);
    if (s > 0) p.lower(i) = 0;
    if (s < 0) p.upper(i) = 0;
  }
}

// Residual block of one sample: r_j = (b_j - sum_k A_jk x_k) w_j.
struct SampleCost {
  const double* A;  // n x p, row-major
  const double* b;
  const double* w;
  int n, p;
  template <class T>
  bool operator()(T const* const* x, T* r) const {
    for (int j = 0; j < n; ++j) {
      T acc = T(b[j]);
      for (int k = 0; k < p; ++k) acc -= A[j * p + k] * x[0][k];
      r[j] = acc * w[j];
    }
    return true;
  }
};

class Progress : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    std::fprintf(stderr, "rcs-ident: iteration %d, cost %.6g, |step| %.3g\n", s.iteration, s.cost, s.step_norm);
    return ceres::SOLVER_CONTINUE;
  }
};

}  // namespace

Parametrization base_parametrization(const IdentModel& m) {
  Parametrization p;
  p.mode = "base";
  p.base = compute_base_params(m);
  const int P = m.num_params(), nb = p.base.rank();
  p.Phi = MatrixXd::Zero(P, nb);
  for (int i = 0; i < nb; ++i) p.Phi(p.base.base[i], i) = 1;
  p.theta0 = VectorXd::Zero(P);
  p.names = p.base.names;
  p.combination = p.base.combination;
  p.x_file = p.base.map * m.theta_file();
  // A base parameter is bounded when it is a physical parameter whose
  // regrouped additions share its sign (e.g. ZZ1R = ZZ1 + l1^2 M2 >= 0).
  std::vector<bool> bounded(nb);
  for (int i = 0; i < nb; ++i) {
    const int s = physical_sign(m.names()[p.base.base[i]]);
    bool ok = s != 0;
    for (int k = 0; k < p.base.K.cols() && ok; ++k) {
      const double v = p.base.K(i, k);
      if (v != 0) ok = physical_sign(m.names()[p.base.dependent[k]]) * (v > 0 ? 1 : -1) == s;
    }
    bounded[i] = ok;
  }
  fill_bounds(p, bounded);
  return p;
}

Parametrization payload_parametrization(const IdentModel& m) {
  if (m.kind() != ModelKind::Arm2) throw std::invalid_argument("--mode payload is for the 2-link arm (planar2r)");
  const rcs::Arm2Model& a = m.arm2;
  const int P = m.num_params(), nf = P - m.first_friction();
  Parametrization p;
  p.mode = "payload";
  p.names = {"m_t", "J_t"};
  p.combination = {"payload mass at l2 (kg)", "payload inertia (kg m^2)"};
  p.Phi = MatrixXd::Zero(P, 2 + nf);
  // d theta / d m_t: ZZ2 += l2^2, MX2 += l2, M2 += 1; d theta / d J_t: ZZ2 += 1.
  p.Phi(3, 0) = a.l[1] * a.l[1];
  p.Phi(4, 0) = a.l[1];
  p.Phi(5, 0) = 1;
  p.Phi(3, 1) = 1;
  for (int i = 0; i < nf; ++i) {
    p.Phi(m.first_friction() + i, 2 + i) = 1;
    p.names.push_back(m.names()[m.first_friction() + i]);
    p.combination.push_back(m.names()[m.first_friction() + i]);
  }
  // theta0: the links of the file, no payload, no friction.
  p.theta0 = m.theta_file();
  p.theta0.tail(nf).setZero();
  p.theta0(3) -= a.J_t + a.m_t * a.l[1] * a.l[1];
  p.theta0(4) -= a.m_t * a.l[1];
  p.theta0(5) -= a.m_t;
  p.x_file = VectorXd(2 + nf);
  p.x_file << a.m_t, a.J_t, m.theta_file().tail(nf);
  fill_bounds(p, std::vector<bool>(p.names.size(), true));
  return p;
}

Parametrization tendon_parametrization(const IdentModel& m) {
  if (m.kind() != ModelKind::Tendon) throw std::invalid_argument("--mode tendon is for the X-joint robot (xjoint)");
  Parametrization p;
  p.mode = "tendon";
  p.names = {"k", "fv"};
  p.combination = {"spring stiffness (N/m)", "pivot viscous friction f_v (N m s/rad)"};
  p.Phi = MatrixXd::Identity(2, 2);
  p.theta0 = VectorXd::Zero(2);
  p.x_file = m.theta_file();
  fill_bounds(p, {true, true});
  return p;
}

void design(const IdentModel& m, const Parametrization& par, const Samples& s, MatrixXd* A, VectorXd* b) {
  const int n = m.n(), P = m.num_params();
  const long N = s.t.size();
  A->resize(N * n, par.Phi.cols());
  b->resize(N * n);
  MatrixXd Y(n, P);
  for (long i = 0; i < N; ++i) {
    const VectorXd q = s.q.row(i).transpose(), qd = s.qd.row(i).transpose(), qdd = s.qdd.row(i).transpose();
    const Eigen::VectorXd sw = s.coulomb.row(i).transpose();
    m.regressor(q.data(), qd.data(), qdd.data(), Y, sw.data());
    const Eigen::VectorXd use = s.use.row(i).transpose();
    A->middleRows(i * n, n) = use.asDiagonal() * (Y * par.Phi);
    b->segment(i * n, n) = use.asDiagonal() * (s.tau.row(i).transpose() - Y * par.theta0 - m.known(q, qd, qdd));
  }
}

namespace {

double cond(const MatrixXd& A) {
  Eigen::JacobiSVD<MatrixXd> svd(A);
  const VectorXd& sv = svd.singularValues();
  return sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : kInf;
}

}  // namespace

Estimate identify(const IdentModel& m, const Parametrization& par, const Samples& s, const SolveOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = m.n(), p = static_cast<int>(par.Phi.cols());
  MatrixXd A;
  VectorXd b;
  design(m, par, s, &A, &b);
  const long N = s.t.size();
  const long used = static_cast<long>(s.use.sum());
  if (used < 3L * p)
    throw std::runtime_error("run too short: " + std::to_string(used) + " equations for " + std::to_string(p) +
                             " parameters (need at least " + std::to_string(3 * p) + ")");
  Estimate e;
  e.rows = used;
  // 1. Least-squares start (columns scaled: their magnitudes differ by
  // orders) and sigma_j; re-weighted three times, so that a joint with a
  // large residual does not inflate the sigma of the others.
  VectorXd scale = A.colwise().norm().transpose();
  for (int k = 0; k < p; ++k)
    if (!(scale(k) > 0)) scale(k) = 1;
  e.sigma = VectorXd::Ones(n);
  VectorXd x = VectorXd::Zero(p);
  for (int pass = 0; pass < 4; ++pass) {
    const VectorXd wr = e.sigma.cwiseInverse().replicate(N, 1);
    const MatrixXd As = wr.asDiagonal() * A * scale.cwiseInverse().asDiagonal();
    x = As.colPivHouseholderQr().solve(wr.cwiseProduct(b)).cwiseQuotient(scale);
    const VectorXd r = b - A * x;
    for (int j = 0; j < n; ++j) {
      double ss = 0;
      for (long i = 0; i < N; ++i) ss += r(i * n + j) * r(i * n + j);
      e.sigma(j) = std::sqrt(ss / std::max(1.0, s.use.col(j).sum() - static_cast<double>(p) / n));
    }
    const double floor = 1e-9 * std::max(1e-12, e.sigma.maxCoeff());  // noise-free runs: keep weights finite
    for (int j = 0; j < n; ++j) e.sigma(j) = std::max(e.sigma(j), std::max(floor, 1e-12));
  }
  VectorXd w = e.sigma.cwiseInverse();
  {
    const MatrixXd Aw = w.replicate(N, 1).asDiagonal() * A;
    e.cond = cond(Aw);
    e.cond_scaled = cond(Aw * Aw.colwise().norm().cwiseMax(1e-300).cwiseInverse().asDiagonal());
  }
  if (!(e.cond_scaled < kMaxCondScaled) && !opt.allow_undetermined) {
    char msg[300];
    std::snprintf(msg, sizeof msg,
                  "refused: the run does not determine the %d parameters asked (scaled condition number %.3g > %.0e): "
                  "a longer or richer run, --mode payload, or --consistent",
                  p, e.cond_scaled, kMaxCondScaled);
    throw std::runtime_error(msg);
  }
  // 2. Ceres, whitened residuals.
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one loss shared by every block
  ceres::Problem problem(po);
  std::vector<double> Arow(A.size());
  for (long r = 0; r < A.rows(); ++r)
    for (int k = 0; k < p; ++k) Arow[r * p + k] = A(r, k);
  // Parameters scaled to O(1) (x = u / scale), so the trust region sees a round problem.
  VectorXd u = x.cwiseProduct(scale);
  for (long r = 0; r < A.rows(); ++r)
    for (int k = 0; k < p; ++k) Arow[r * p + k] /= scale(k);
  ceres::LossFunction* loss = nullptr;
  if (opt.loss == "huber") loss = new ceres::HuberLoss(opt.loss_scale);
  else if (opt.loss == "cauchy") loss = new ceres::CauchyLoss(opt.loss_scale);
  else if (opt.loss != "none") throw std::invalid_argument("--loss must be none, huber or cauchy, not '" + opt.loss + "'");
  std::unique_ptr<ceres::LossFunction> loss_owner(loss);
  for (long i = 0; i < N; ++i) {
    auto* f = new ceres::DynamicAutoDiffCostFunction<SampleCost, 16>(
        new SampleCost{&Arow[static_cast<std::size_t>(i * n * p)], b.data() + i * n, w.data(), n, p});
    f->AddParameterBlock(p);
    f->SetNumResiduals(n);
    problem.AddResidualBlock(f, loss, u.data());
  }
  if (opt.physical) {
    for (int k = 0; k < p; ++k) {
      if (std::isfinite(par.lower(k))) {
        u(k) = std::max(u(k), par.lower(k) * scale(k));
        problem.SetParameterLowerBound(u.data(), k, par.lower(k) * scale(k));
      }
      if (std::isfinite(par.upper(k))) {
        u(k) = std::min(u(k), par.upper(k) * scale(k));
        problem.SetParameterUpperBound(u.data(), k, par.upper(k) * scale(k));
      }
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.num_threads = opt.threads;
  so.max_num_iterations = 100;
  so.function_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  so.logging_type = ceres::SILENT;
  Progress progress;
  if (opt.progress) so.callbacks.push_back(&progress);
  ceres::Solver::Summary sum;
  ceres::Solve(so, &problem, &sum);
  e.iterations = static_cast<int>(sum.iterations.size());
  e.termination = sum.BriefReport();
  if (!sum.IsSolutionUsable()) throw std::runtime_error("Ceres failed: " + sum.BriefReport());
  // 3. Covariance of u, then of x = u / scale.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;  // drop directions below min_reciprocal_condition_number instead of failing
  co.num_threads = opt.threads;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks{{u.data(), u.data()}};
  MatrixXd Cu = MatrixXd::Zero(p, p);
  e.covariance_ok = cov.Compute(blocks, &problem);
  if (e.covariance_ok) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(p, p);
    cov.GetCovarianceBlock(u.data(), u.data(), C.data());
    Cu = C;
  }
  e.x = u.cwiseQuotient(scale);
  const VectorXd r = (b - A * e.x).cwiseProduct(w.replicate(N, 1));
  e.chi2_reduced = r.squaredNorm() / std::max(1.0, static_cast<double>(e.rows - p));
  e.cov = scale.cwiseInverse().asDiagonal() * Cu * scale.cwiseInverse().asDiagonal() * e.chi2_reduced;
  e.stddev = e.cov.diagonal().cwiseMax(0).cwiseSqrt();
  if (!e.covariance_ok) e.stddev.setConstant(std::numeric_limits<double>::quiet_NaN());
  e.solve_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

Validation validate(const IdentModel& m, const Parametrization& par, const VectorXd& x, const Samples& s) {
  const int n = m.n();
  const long N = s.t.size();
  const VectorXd theta = theta_of(par, x);
  Validation v;
  v.t = s.t;
  v.tau_measured = s.tau;
  v.tau_predicted.resize(N, n);
  Eigen::MatrixXd Y(n, m.num_params());
  for (long i = 0; i < N; ++i) {
    const VectorXd q = s.q.row(i).transpose(), qd = s.qd.row(i).transpose(), qdd = s.qdd.row(i).transpose();
    const VectorXd sw = s.coulomb.row(i).transpose();
    m.regressor(q.data(), qd.data(), qdd.data(), Y, sw.data());
    v.tau_predicted.row(i) = (Y * theta + m.known(q, qd, qdd)).transpose();
  }
  v.rms_measured = (s.tau.colwise().squaredNorm() / N).cwiseSqrt().transpose();
  v.rms_error = ((s.tau - v.tau_predicted).colwise().squaredNorm() / N).cwiseSqrt().transpose();
  v.rel_error = v.rms_error.cwiseQuotient(v.rms_measured);
  return v;
}

}  // namespace rcs_ident
