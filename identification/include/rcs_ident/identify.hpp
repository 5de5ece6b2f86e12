// The fit: tau - Y theta0 - tau_known = (Y Phi) x, with x the identified
// parameters (base parameters, or the payload and friction with the links
// known), by Ceres:
//  1. ordinary least squares (Eigen QR) gives a start and each joint's residual
//     standard deviation sigma_j (the joint's noise: torque noise plus what
//     the filtered differentiation leaves on Y);
//  2. Ceres minimizes sum_k rho(|r_k|^2), r_kj = (tau_kj - (Y_k Phi x)_j) / sigma_j
//     (one AutoDiff residual block per sample; rho none, Huber or Cauchy with
//     the scale in units of sigma), optionally with the bounds of physical
//     consistency (masses, inertias, viscous and Coulomb coefficients >= 0,
//     the toolbox's Tc- <= 0) where a parameter is one of those;
//  3. ceres::Covariance (DENSE_SVD: safe if the problem is rank deficient)
//     gives cov(x) = (J^T J)^-1 of the whitened problem, scaled by the
//     reduced chi^2 of the final residuals (1 when sigma_j is right).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "rcs_ident/base_params.hpp"
#include "rcs_ident/model.hpp"
#include "rcs_ident/signals.hpp"

namespace rcs_ident {

struct Parametrization {
  std::string mode;                      // "base", "payload" (arm2), "tendon"
  std::vector<std::string> names, combination;
  Eigen::MatrixXd Phi;                   // P x p: theta = theta0 + Phi x
  Eigen::VectorXd theta0;                // P
  Eigen::VectorXd x_file;                // p: x of the robot file (the truth of a simulated run)
  Eigen::VectorXd lower, upper;          // p, for --physical (+-inf: free)
  BaseParams base;                       // mode base
};

Parametrization base_parametrization(const IdentModel& m);
// arm2: x = [m_t, J_t, friction...] with the link parameters of the file.
Parametrization payload_parametrization(const IdentModel& m);
// The tendon robot: x = [k, f_v].
Parametrization tendon_parametrization(const IdentModel& m);

struct SolveOptions {
  std::string loss = "none";  // none | huber | cauchy
  double loss_scale = 3.0;    // in units of sigma_j
  bool physical = false;
  bool progress = false;      // Ceres iterations on stderr
  bool allow_undetermined = false;  // fit even if the run does not determine every parameter (--consistent)
  int threads = 2;
};

struct Estimate {
  Eigen::VectorXd x, stddev;
  Eigen::MatrixXd cov;
  Eigen::VectorXd sigma;           // per joint, N m
  double cond = 0;                 // of the whitened regressor Y Phi
  double cond_scaled = 0;          // same, columns scaled to unit norm
  double chi2_reduced = 0;
  long rows = 0;                   // residuals
  int iterations = 0;
  double solve_s = 0;
  bool covariance_ok = false;
  std::string termination;
};

// The stacked rows of a fit: A = [Y_k Phi] (row n*k + j), b = tau - Y theta0 -
// known, rows left out (Samples::use) zero.
void design(const IdentModel& m, const Parametrization& par, const Samples& s, Eigen::MatrixXd* A, Eigen::VectorXd* b);

// Physical sign of a standard parameter name (0: free): masses, diagonal
// inertias, motor inertia, viscous and Coulomb >= 0; the toolbox's Tc- <= 0.
int physical_sign(const std::string& name);

Estimate identify(const IdentModel& m, const Parametrization& par, const Samples& s, const SolveOptions& opt = {});

struct Validation {
  Eigen::VectorXd rms_measured, rms_error, rel_error;  // per joint
  Eigen::MatrixXd tau_measured, tau_predicted;         // N x n
  Eigen::VectorXd t;
};
Validation validate(const IdentModel& m, const Parametrization& par, const Eigen::VectorXd& x, const Samples& s);

// theta of an estimate.
inline Eigen::VectorXd theta_of(const Parametrization& p, const Eigen::VectorXd& x) { return p.theta0 + p.Phi * x; }

}  // namespace rcs_ident
