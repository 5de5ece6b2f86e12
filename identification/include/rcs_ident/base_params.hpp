// Identifiable base parameters of a regressor (Gautier's numerical method):
// stack Y at random states into W, then walk its columns in order and keep a
// column iff it is not in the span of the columns kept before it (Gram-Schmidt
// with re-orthogonalization, relative tolerance on the column norm). With
// W_D = W_B K (least squares, exact up to rounding):
//   Y theta = Y_B beta,   beta = theta_B + K theta_D,
// so each base parameter is its own standard parameter plus a combination of
// the dependent ones (e.g. arm2: ZZ1R = ZZ1 + l1^2 M2). Columns that are zero
// everywhere (arm2's M1) are dependent with an empty combination.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "rcs_ident/model.hpp"

namespace rcs_ident {

struct BaseParams {
  std::vector<int> base, dependent;     // column indices of theta
  Eigen::MatrixXd K;                    // nb x nd
  Eigen::MatrixXd map;                  // nb x P: beta = map theta
  std::vector<std::string> names;       // "ZZ1R" when regrouped, else the standard name
  std::vector<std::string> combination; // "ZZ1 + 0.041209*M2"
  int rank() const { return static_cast<int>(base.size()); }
};

// W from `samples` random states (q uniform in the limits, clipped to +-pi;
// qd, qdd standard normal, seeded).
BaseParams compute_base_params(const IdentModel& m, int samples = 0, unsigned seed = 1, double tol = 1e-9);

}  // namespace rcs_ident
