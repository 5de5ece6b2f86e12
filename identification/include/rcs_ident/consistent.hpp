// Physically consistent identification (rcs-ident identify --consistent).
//
// A link's standard parameters are realizable by some mass density iff its
// pseudo-inertia is positive definite (Wensing, Kim, Slotine 2017, eq. 12):
//   J = [Sigma h; h^T m],  Sigma = 1/2 tr(I_O) 1 - I_O,  h = m c,
// with I_O the inertia about the link frame's origin (Khalil's order of
// model.hpp: [XX XY XZ YY YZ ZZ MX MY MZ M]). PD J implies m > 0 and the
// triangle inequalities of the inertia about the COM.
// Log-Cholesky parametrization (Rucker and Wensing 2022, eq. 8): J = U U^T,
//   U = e^alpha [e^d1 s12 s13 t1; 0 e^d2 s23 t2; 0 0 e^d3 t3; 0 0 0 1],
// xi = [alpha d1 d2 d3 s12 s23 s13 t1 t2 t3] in R^10 maps one-to-one onto the
// PD cone, so an unconstrained fit over xi gives a physical link at every
// iterate.
// The planar 2-link arm (ZZ, MX, M per link, COM on the link axis): a planar
// density exists iff [ZZ MX; MX M] is PD (M > 0, ZZ - MX^2 / M > 0, the
// inertia about the COM), parametrized the same way in 2-D:
//   U = e^alpha [e^d t; 0 1],  M = e^(2 alpha), MX = M t, ZZ = M (e^(2 d) + t^2).
//
// The fit (over the full standard parameters, not the base ones): with the
// whitened design W A of the least-squares fit (the same rows, noise sigmas
// and friction columns; Phi = 1), its QR gives the data term
// |W (A theta - b)|^2 = |R theta - z|^2 + const, so Ceres minimizes
//   |R theta(xi, f) - z|^2 + gamma^2 |D (xi - xi_0)|^2 + gamma^2 |(f - f_0) / f_s|^2
// over every link's xi and the other parameters f (motor inertias, friction;
// bounded by their physical signs), with xi_0 the robot file's links (the
// prior; a file link that is not itself physical is replaced by the nearest
// PD one, eigenvalues clipped, and noted), D scaling the lengths s, t by the
// link's radius of gyration, f_s = |f_0| (1 where f_0 = 0). gamma (the prior
// weight, default 0.1) is small against the data's thousands of unit-variance
// residuals: it decides the directions the data do not see (the parameters
// outside the base combinations) and barely moves the others.
// Reported as today: beta = map theta of the base combinations, with the
// least-squares fit's standard deviations (the covariance of the linearized
// data term) scaled by the ratio of the two fits' chi^2.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "rcs_ident/identify.hpp"

namespace rcs_ident {

// Links whose inertial parameters can be checked (arms; 0 for the tendon robot).
int num_links(const IdentModel& m);
// Pseudo-inertia of link j of the standard parameters theta (4x4; arm2: 2x2).
Eigen::MatrixXd pseudo_inertia(const IdentModel& m, const Eigen::VectorXd& theta, int j);
// Smallest eigenvalue of each link's pseudo-inertia (> 0: physical).
Eigen::VectorXd pseudo_inertia_min_eig(const IdentModel& m, const Eigen::VectorXd& theta);
int count_nonphysical(const IdentModel& m, const Eigen::VectorXd& theta);

// The standard parameters a base-parameter estimate stands for when written
// to the robot file: theta_file + pinv(map) (beta - map theta_file), the
// smallest change of the file's parameters that gives beta (as output.hpp
// writes serial arms).
Eigen::VectorXd theta_of_base(const IdentModel& m, const Parametrization& base, const Eigen::VectorXd& beta);

// Log-Cholesky coordinates of a link (10; arm2: 3) and back.
Eigen::VectorXd log_cholesky_of(const Eigen::MatrixXd& J);
Eigen::MatrixXd pseudo_inertia_of_log_cholesky(const Eigen::VectorXd& xi);

struct ConsistentOptions {
  double prior_weight = 0.1;  // gamma
  int threads = 2;
  bool progress = false;
};

struct ConsistentFit {
  Estimate est;                    // x = beta (the base combinations), stddev as above
  Eigen::VectorXd theta;           // the full standard parameters (every link physical)
  Eigen::VectorXd theta_prior;     // the prior (file links made physical where they are not)
  std::vector<std::string> notes;  // file links replaced in the prior
};

// `base` is base_parametrization(m), `ls` the least-squares estimate of it on s.
ConsistentFit identify_consistent(const IdentModel& m, const Parametrization& base, const Samples& s,
                                  const Estimate& ls, const ConsistentOptions& opt = {});

}  // namespace rcs_ident
