#include "rcs_ident/consistent.hpp"

#include <ceres/ceres.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rcs_ident {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// Standard parameters per link and log-Cholesky coordinates per link.
int params_per_link(const IdentModel& m) { return m.kind() == ModelKind::Serial ? 10 : 3; }

// theta of one link from its log-Cholesky coordinates (the header's U).
template <class T>
void link_theta(int L, const T* xi, T* th) {
  using std::exp;
  const T e2a = exp(2.0 * xi[0]);
  if (L == 3) {
    th[2] = e2a;                                            // M
    th[1] = e2a * xi[2];                                    // MX
    th[0] = e2a * (exp(2.0 * xi[1]) + xi[2] * xi[2]);       // ZZ
    return;
  }
  const T zero(0), one(1);
  const T u[4][4] = {{exp(xi[1]), xi[4], xi[6], xi[7]},
                     {zero, exp(xi[2]), xi[5], xi[8]},
                     {zero, zero, exp(xi[3]), xi[9]},
                     {zero, zero, zero, one}};
  T J[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j) {
      T acc = zero;
      for (int k = std::max(i, j); k < 4; ++k) acc += u[i][k] * u[j][k];
      J[i][j] = J[j][i] = e2a * acc;
    }
  const T tr = J[0][0] + J[1][1] + J[2][2];
  // I_O = tr(Sigma) 1 - Sigma; h = m c; m.
  th[0] = tr - J[0][0];
  th[1] = -J[0][1];
  th[2] = -J[0][2];
  th[3] = tr - J[1][1];
  th[4] = -J[1][2];
  th[5] = tr - J[2][2];
  th[6] = J[0][3];
  th[7] = J[1][3];
  th[8] = J[2][3];
  th[9] = J[3][3];
}

struct DataCost {
  const MatrixXd* R;  // P x P, upper triangular
  const VectorXd* z;
  int P, nl, L;
  std::vector<int> free_index;
  VectorXd free_scale;
  template <class T>
  bool operator()(T const* const* p, T* r) const {
    std::vector<T> th(P, T(0));
    for (int l = 0; l < nl; ++l) link_theta(L, p[0] + L * l, th.data() + L * l);
    for (std::size_t f = 0; f < free_index.size(); ++f) th[free_index[f]] = p[1][f] * free_scale(f);
    for (int i = 0; i < P; ++i) {
      T acc = T(-(*z)(i));
      for (int k = i; k < P; ++k) acc += (*R)(i, k) * th[k];
      r[i] = acc;
    }
    return true;
  }
};

// gamma D (v - v0), linear.
struct PriorCost {
  VectorXd v0, D;
  template <class T>
  bool operator()(T const* const* p, T* r) const {
    for (int i = 0; i < v0.size(); ++i) r[i] = (p[0][i] - v0(i)) * D(i);
    return true;
  }
};

Eigen::MatrixXd nearest_pd(const MatrixXd& J, bool* changed) {
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(J);
  VectorXd ev = es.eigenvalues();
  const double floor = 1e-4 * std::max(ev.maxCoeff(), 1e-12);
  *changed = ev.minCoeff() < floor;
  for (int i = 0; i < ev.size(); ++i) ev(i) = std::max(ev(i), floor);
  return es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

int num_links(const IdentModel& m) {
  if (m.kind() == ModelKind::Serial) return m.n();
  if (m.kind() == ModelKind::Arm2) return 2;
  return 0;
}

MatrixXd pseudo_inertia(const IdentModel& m, const VectorXd& theta, int j) {
  if (m.kind() == ModelKind::Arm2) {
    const double ZZ = theta(3 * j), MX = theta(3 * j + 1), M = theta(3 * j + 2);
    return (Eigen::Matrix2d() << ZZ, MX, MX, M).finished();
  }
  if (m.kind() != ModelKind::Serial) throw std::invalid_argument("pseudo-inertia: not an arm");
  const VectorXd ph = theta.segment(10 * j, 10);
  Eigen::Matrix3d IO;
  IO << ph(0), ph(1), ph(2), ph(1), ph(3), ph(4), ph(2), ph(4), ph(5);
  MatrixXd J(4, 4);
  J.topLeftCorner<3, 3>() = 0.5 * IO.trace() * Eigen::Matrix3d::Identity() - IO;
  J.topRightCorner<3, 1>() = ph.segment<3>(6);
  J.bottomLeftCorner<1, 3>() = ph.segment<3>(6).transpose();
  J(3, 3) = ph(9);
  return J;
}

VectorXd pseudo_inertia_min_eig(const IdentModel& m, const VectorXd& theta) {
  VectorXd e(num_links(m));
  for (int j = 0; j < e.size(); ++j) e(j) = Eigen::SelfAdjointEigenSolver<MatrixXd>(pseudo_inertia(m, theta, j)).eigenvalues()(0);
  return e;
}

int count_nonphysical(const IdentModel& m, const VectorXd& theta) {
  const VectorXd e = pseudo_inertia_min_eig(m, theta);
  int c = 0;
  for (int j = 0; j < e.size(); ++j) c += !(e(j) > 0);
  return c;
}

VectorXd theta_of_base(const IdentModel& m, const Parametrization& base, const VectorXd& beta) {
  const MatrixXd& map = base.base.map;
  const VectorXd th0 = m.theta_file();
  return th0 + map.completeOrthogonalDecomposition().solve(beta - map * th0);
}

VectorXd log_cholesky_of(const MatrixXd& J) {
  const int d = static_cast<int>(J.rows());
  // J = U U^T with U upper triangular: U = E L E, L the Cholesky factor of E J E
  // (E the exchange matrix).
  const MatrixXd E = MatrixXd::Identity(d, d).rowwise().reverse();
  Eigen::LLT<MatrixXd> llt(E * J * E);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("log-Cholesky: pseudo-inertia not positive definite");
  const MatrixXd U = E * MatrixXd(llt.matrixL()) * E;
  const double a = std::log(U(d - 1, d - 1));
  const MatrixXd u = U / std::exp(a);
  VectorXd xi(d == 4 ? 10 : 3);
  if (d == 2) {
    xi << a, std::log(u(0, 0)), u(0, 1);
  } else {
    xi << a, std::log(u(0, 0)), std::log(u(1, 1)), std::log(u(2, 2)), u(0, 1), u(1, 2), u(0, 2), u(0, 3), u(1, 3), u(2, 3);
  }
  return xi;
}

MatrixXd pseudo_inertia_of_log_cholesky(const VectorXd& xi) {
  const int L = static_cast<int>(xi.size());
  if (L != 3 && L != 10) throw std::invalid_argument("log-Cholesky coordinates: 3 or 10 values");
  VectorXd th(L);
  link_theta(L, xi.data(), th.data());
  if (L == 3) return (Eigen::Matrix2d() << th(0), th(1), th(1), th(2)).finished();
  Eigen::Matrix3d IO;
  IO << th(0), th(1), th(2), th(1), th(3), th(4), th(2), th(4), th(5);
  MatrixXd J(4, 4);
  J.topLeftCorner<3, 3>() = 0.5 * IO.trace() * Eigen::Matrix3d::Identity() - IO;
  J.topRightCorner<3, 1>() = th.segment<3>(6);
  J.bottomLeftCorner<1, 3>() = th.segment<3>(6).transpose();
  J(3, 3) = th(9);
  return J;
}

ConsistentFit identify_consistent(const IdentModel& m, const Parametrization& base, const Samples& s,
                                  const Estimate& ls, const ConsistentOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const int nl = num_links(m);
  if (nl == 0) throw std::invalid_argument("--consistent is for the arms (planar2r, serial_dh)");
  if (base.mode != "base") throw std::invalid_argument("--consistent fits the full parameters: use --mode base");
  const int P = m.num_params(), L = params_per_link(m), nfree = P - nl * L;
  ConsistentFit out;
  // The prior: the file's links, the nearest physical ones where they are not.
  out.theta_prior = m.theta_file();
  VectorXd xi0(nl * L), D(nl * L);
  for (int l = 0; l < nl; ++l) {
    bool changed = false;
    const MatrixXd J = nearest_pd(pseudo_inertia(m, out.theta_prior, l), &changed);
    xi0.segment(L * l, L) = log_cholesky_of(J);
    VectorXd th(L);
    link_theta(L, xi0.data() + L * l, th.data());
    if (changed) {
      char b[200];
      std::snprintf(b, sizeof b,
                    "link %d of the robot file is not physical (pseudo-inertia min eigenvalue %.3g): its prior is "
                    "the nearest one that is (eigenvalues clipped)",
                    l + 1, Eigen::SelfAdjointEigenSolver<MatrixXd>(pseudo_inertia(m, out.theta_prior, l)).eigenvalues()(0));
      out.notes.push_back(b);
    }
    out.theta_prior.segment(L * l, L) = th;
    // Radius of gyration (about the frame origin) scales the lengths s, t.
    const double rg = std::sqrt(std::max(1e-12, (L == 3 ? J(0, 0) : J.topLeftCorner(3, 3).trace()) / J(L == 3 ? 1 : 3, L == 3 ? 1 : 3)));
    D.segment(L * l, L).setConstant(1.0);
    if (L == 3) D(L * l + 2) = 1.0 / rg;
    else D.segment(L * l + 4, 6).setConstant(1.0 / rg);
  }
  // 1. The whitened data term, |R theta - z|^2 + const.
  Parametrization full;
  full.Phi = MatrixXd::Identity(P, P);
  full.theta0 = VectorXd::Zero(P);
  MatrixXd A;
  VectorXd b;
  design(m, full, s, &A, &b);
  const long N = s.t.size();
  const VectorXd w = ls.sigma.cwiseInverse().replicate(N, 1);
  const MatrixXd WA = w.asDiagonal() * A;
  const VectorXd Wb = w.cwiseProduct(b);
  Eigen::HouseholderQR<MatrixXd> qr(WA);
  const MatrixXd R = qr.matrixQR().topRows(P).triangularView<Eigen::Upper>();
  const VectorXd z = (qr.householderQ().transpose() * Wb).head(P);
  // 2. Unknowns: every link's xi, then the other parameters scaled to O(1).
  DataCost* dc = new DataCost{&R, &z, P, nl, L, {}, VectorXd(nfree)};
  const VectorXd th_ls = theta_of_base(m, base, ls.x);
  VectorXd v(std::max(nfree, 1)), f0(nfree), fD(nfree);
  for (int f = 0; f < nfree; ++f) {
    const int k = nl * L + f;
    dc->free_index.push_back(k);
    const double cn = WA.col(k).norm();
    dc->free_scale(f) = cn > 0 ? 1.0 / cn : std::max(std::abs(out.theta_prior(k)), 1.0);
    f0(f) = out.theta_prior(k) / dc->free_scale(f);
    fD(f) = opt.prior_weight * dc->free_scale(f) / (std::abs(out.theta_prior(k)) > 0 ? std::abs(out.theta_prior(k)) : 1.0);
    double start = th_ls(k);
    const int sg = physical_sign(m.names()[k]);
    if (sg > 0) start = std::max(start, 0.0);
    if (sg < 0) start = std::min(start, 0.0);
    v(f) = start / dc->free_scale(f);
  }
  VectorXd xi = xi0;
  ceres::Problem problem;
  auto* data = new ceres::DynamicAutoDiffCostFunction<DataCost, 10>(dc);
  data->AddParameterBlock(nl * L);
  if (nfree > 0) data->AddParameterBlock(nfree);
  data->SetNumResiduals(P);
  std::vector<double*> blocks{xi.data()};
  if (nfree > 0) blocks.push_back(v.data());
  problem.AddResidualBlock(data, nullptr, blocks);
  auto* pxi = new ceres::DynamicAutoDiffCostFunction<PriorCost, 10>(new PriorCost{xi0, opt.prior_weight * D});
  pxi->AddParameterBlock(nl * L);
  pxi->SetNumResiduals(nl * L);
  problem.AddResidualBlock(pxi, nullptr, xi.data());
  if (nfree > 0) {
    auto* pf = new ceres::DynamicAutoDiffCostFunction<PriorCost, 10>(new PriorCost{f0, fD});
    pf->AddParameterBlock(nfree);
    pf->SetNumResiduals(nfree);
    problem.AddResidualBlock(pf, nullptr, v.data());
    for (int f = 0; f < nfree; ++f) {
      const int sg = physical_sign(m.names()[nl * L + f]);
      if (sg > 0) problem.SetParameterLowerBound(v.data(), f, 0.0);
      if (sg < 0) problem.SetParameterUpperBound(v.data(), f, 0.0);
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.num_threads = opt.threads;
  so.max_num_iterations = 500;
  so.function_tolerance = 1e-15;
  so.parameter_tolerance = 1e-15;
  so.gradient_tolerance = 1e-16;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &problem, &sum);
  if (!sum.IsSolutionUsable()) throw std::runtime_error("Ceres failed (consistent fit): " + sum.BriefReport());
  // 3. theta, the base combinations and their standard deviations.
  out.theta = VectorXd::Zero(P);
  for (int l = 0; l < nl; ++l) link_theta(L, xi.data() + L * l, out.theta.data() + L * l);
  for (int f = 0; f < nfree; ++f) out.theta(nl * L + f) = v(f) * dc->free_scale(f);
  Estimate& e = out.est;
  e = ls;
  e.x = base.base.map * out.theta;
  const VectorXd r = WA * out.theta - Wb;
  const int nb = static_cast<int>(base.Phi.cols());
  e.chi2_reduced = r.squaredNorm() / std::max(1.0, static_cast<double>(e.rows - nb));
  const double k = ls.chi2_reduced > 0 ? e.chi2_reduced / ls.chi2_reduced : 1.0;
  e.cov = ls.cov * k;
  e.stddev = ls.stddev * std::sqrt(k);
  e.iterations = static_cast<int>(sum.iterations.size());
  e.termination = sum.BriefReport();
  e.solve_s = ls.solve_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace rcs_ident
