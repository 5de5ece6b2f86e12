#include "rcs_ident/base_params.hpp"

#include <cmath>
#include <cstdio>
#include <random>

namespace rcs_ident {

BaseParams compute_base_params(const IdentModel& m, int samples, unsigned seed, double tol) {
  const int n = m.n(), P = m.num_params();
  if (samples <= 0) samples = std::max(200, 20 * P);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> unif(0, 1);
  Eigen::MatrixXd W(static_cast<long>(samples) * n, P);
  Eigen::VectorXd q(n), qd(n), qdd(n);
  for (int s = 0; s < samples; ++s) {
    for (int j = 0; j < n; ++j) {
      const double lo = std::max(m.q_min(j), -M_PI), hi = std::min(m.q_max(j), M_PI);
      q(j) = lo + (hi - lo) * unif(rng);
      qd(j) = normal(rng);
      qdd(j) = normal(rng);
    }
    m.regressor(q.data(), qd.data(), qdd.data(), W.middleRows(static_cast<long>(s) * n, n));
  }
  BaseParams b;
  // A column is also dependent when it is numerically zero against the
  // largest column (e.g. the Puma's XY1: rounding noise only).
  const double max_norm = W.colwise().norm().maxCoeff();
  Eigen::MatrixXd Q(W.rows(), 0);
  for (int c = 0; c < P; ++c) {
    Eigen::VectorXd v = W.col(c);
    const double norm = v.norm();
    for (int pass = 0; pass < 2 && Q.cols() > 0; ++pass) v -= Q * (Q.transpose() * v);
    if (norm > 1e-10 * max_norm && v.norm() > tol * norm) {
      Q.conservativeResize(Eigen::NoChange, Q.cols() + 1);
      Q.col(Q.cols() - 1) = v / v.norm();
      b.base.push_back(c);
    } else {
      b.dependent.push_back(c);
    }
  }
  const int nb = b.rank(), nd = static_cast<int>(b.dependent.size());
  Eigen::MatrixXd WB(W.rows(), nb), WD(W.rows(), nd);
  for (int i = 0; i < nb; ++i) WB.col(i) = W.col(b.base[i]);
  for (int i = 0; i < nd; ++i) WD.col(i) = W.col(b.dependent[i]);
  b.K = nd ? Eigen::MatrixXd(WB.colPivHouseholderQr().solve(WD)) : Eigen::MatrixXd(nb, 0);
  for (int i = 0; i < b.K.size(); ++i)
    if (std::abs(b.K.data()[i]) < 1e-9) b.K.data()[i] = 0;
  b.map = Eigen::MatrixXd::Zero(nb, P);
  for (int i = 0; i < nb; ++i) {
    b.map(i, b.base[i]) = 1;
    for (int k = 0; k < nd; ++k) b.map(i, b.dependent[k]) = b.K(i, k);
    std::string combo = m.names()[b.base[i]];
    bool regrouped = false;
    for (int k = 0; k < nd; ++k) {
      const double v = b.K(i, k);
      if (v == 0) continue;
      char buf[96];
      std::snprintf(buf, sizeof buf, " %c %.6g*%s", v < 0 ? '-' : '+', std::abs(v), m.names()[b.dependent[k]].c_str());
      combo += buf;
      regrouped = true;
    }
    b.names.push_back(m.names()[b.base[i]] + (regrouped ? "R" : ""));
    b.combination.push_back(combo);
  }
  return b;
}

}  // namespace rcs_ident
