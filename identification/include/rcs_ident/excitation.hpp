// Periodic excitation trajectories (Swevers, Ganseman, Tukel, De Schutter and
// Van Brussel, "Optimal robot excitation and identification", IEEE TRA 1997):
// per series j (a joint, or a tendon for kind = tension)
//   q_j(t)   = q0_j + sum_{l=1..H} ( a_jl/(l wf) sin(l wf t) - b_jl/(l wf) cos(l wf t) )
//   qd_j(t)  = sum_l ( a_jl cos(l wf t) + b_jl sin(l wf t) )
//   qdd_j(t) = sum_l l wf ( -a_jl sin(l wf t) + b_jl cos(l wf t) ),   wf = 2 pi base_frequency_hz.
// The file (.exc) has the robot files' syntax:
//   kind = joint | tension, robot = NAME, num_joints = n, harmonics = H,
//   base_frequency_hz = F, q0 = [n], fourier_a = [n*H], fourier_b = [n*H]
//   (joint-major: a_11..a_1H, a_21..).
// Start at rest: qd(0) = sum_l a_jl = 0 and qdd(0) = wf sum_l l b_jl = 0; the
// optimizer keeps both by eliminating a_j1 and b_j1.
#pragma once

#include <Eigen/Dense>
#include <string>

#include "rcs_ident/model.hpp"

namespace rcs_ident {

struct Excitation {
  std::string kind = "joint";  // joint | tension
  std::string robot;
  int n = 0, H = 0;
  double f0_hz = 0;            // base frequency
  Eigen::VectorXd q0;          // rad or N
  Eigen::MatrixXd a, b;        // n x H
  double wf() const { return 2 * M_PI * f0_hz; }
  double period_s() const { return 1.0 / f0_hz; }
  void eval(double t, Eigen::VectorXd* q, Eigen::VectorXd* qd, Eigen::VectorXd* qdd) const;
};

Excitation read_excitation(const std::string& path);  // throws std::runtime_error("file:line: ..")
Excitation parse_excitation(const std::string& text, const std::string& name);
std::string format_excitation(const Excitation& e, const std::string& comment);
void write_excitation(const Excitation& e, const std::string& path, const std::string& comment);

struct ExciteOptions {
  int harmonics = 5;
  double f0_hz = 0.1;
  double qdd_max = 0;        // rad/s^2 for every joint; 0: per joint default_qdd_max()
  double margin = 0.05;      // share of each joint range kept free at both ends
  double qd_share = 0.9;     // |qd| <= qd_share * qd_max_rad_s
  double f_min = 5, f_max = 40;  // N, tension excitation
  int iterations = 3000;     // cost evaluations
  unsigned seed = 1;
  int samples = 200;         // points per period where the condition number and the limits are evaluated
  bool progress = false;
};

struct ExciteResult {
  Excitation exc;
  double cond = 0;           // the cost: condition number of the base regressor (columns scaled to unit
                             // norm); tendon: RMS(tau) / min_i RMS(Y_i theta_i)
  Eigen::VectorXd qdd_max;   // the acceleration limits used, rad/s^2
  int evaluations = 0;
};

// Minimizes the condition number of the base regressor stacked over one
// period (columns scaled to unit norm: the condition of the parameters'
// information, independent of their units), by a seeded (1+1) evolution
// strategy with a 1/5-success step rule over the free coefficients. Every
// candidate is made feasible by construction: per joint the shape is centred
// in [q_min, q_max] (q0) and scaled by the largest factor that keeps the
// position inside the range minus the margin, |qd| <= qd_share qd_max and
// |qdd| <= qdd_max (checked on the sample grid, which is 4x finer than the
// highest harmonic needs); the result is rescaled on a grid 100x finer.
// Tendon robot: tensions f(t) within [f_min, f_max], the joints' response
// simulated (RK4, 1 ms) from the static equilibrium of f(0); the [k, f_v]
// columns are orthogonal over a period (alpha vs alpha_dot), so instead of the
// condition number the cost is RMS(tau) / min_i RMS(Y_i theta_i): the torque
// over the smaller parameter's share of it (that parameter's relative std
// under torque noise proportional to the torque RMS).
ExciteResult excite(const IdentModel& m, const ExciteOptions& opt);

// The stated acceleration limit: qdd_max_j = 1.25 s^-1 * qd_max_rad_s_j (none
// of the robot files has one): the Puma 560 5 rad/s^2 for joints 1-3 (of the
// order of the 2.4 rad/s^2 peak of jtraj(qz, qr) in 2 s) and 10 for the
// wrist, arm2 25 rad/s^2.
Eigen::VectorXd default_qdd_max(const IdentModel& m);

}  // namespace rcs_ident
