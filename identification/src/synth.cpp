#include "rcs_ident/synth.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

#include "rcs/arm_command_t.hpp"
#include "rcs/arm_state_t.hpp"
#include "rcs/dynamics.hpp"
#include "rcs/integrator.hpp"
#include "rcs/tendon_command_t.hpp"
#include "rcs_ident/lcm_log.hpp"

namespace rcs_ident {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using rcs::VecN;

namespace {

// The simulator's serial-arm friction (host/sim/plant.hpp, SerialPlant).
VecN serial_friction(const rcs::SerialLink& m, const VecN& qd) {
  VecN f = VecN::Zero(m.n);
  for (int j = 0; j < m.n; ++j) {
    const rcs::Link& l = m.links[j];
    const double s = std::tanh(qd(j) / 0.01);
    f(j) = l.B_link * qd(j) + (s > 0 ? s * l.Tc_pos_link : -s * l.Tc_neg_link);
  }
  return f;
}

VecN plant_accel(const IdentModel& m, const VecN& q, const VecN& qd, const VecN& u) {
  if (m.kind() == ModelKind::Arm2)
    return rcs::fdyn_accel(m.arm2, q, qd, u, Eigen::Vector2d::Zero());
  if (m.kind() == ModelKind::Serial) {
    rcs::DynOptions o;
    o.friction = false;
    return rcs::accel(m.serial, q, qd, u - serial_friction(m.serial, qd), o);
  }
  return rcs::forward_dynamics(m.xjoint, q, qd, rcs::Tension(u(0), u(1)));
}

// Inverse dynamics of the truth by the host functions (the feedforward).
VecN inverse_dynamics(const IdentModel& m, const VecN& q, const VecN& qd, const VecN& qdd) {
  if (m.kind() == ModelKind::Arm2) {
    const Eigen::Vector2d q2 = q, qd2 = qd, qdd2 = qdd;
    return rcs::inertia(m.arm2, q2) * qdd2 + rcs::bias(m.arm2, q2, qd2) + rcs::friction(m.arm2, qd2);
  }
  rcs::DynOptions o;
  o.friction = false;
  return rcs::rne(m.serial, q, qd, qdd, o) + serial_friction(m.serial, qd);
}

MatrixXd inertia_matrix(const IdentModel& m, const VecN& q) {
  if (m.kind() == ModelKind::Arm2) return rcs::inertia(m.arm2, Eigen::Vector2d(q));
  return rcs::inertia(m.serial, q);
}

}  // namespace

void tendon_response(const IdentModel& m, const Excitation& e, double duration, double dt, MatrixXd* Q,
                     MatrixXd* QD, MatrixXd* QDD) {
  const int n = m.n();
  const long N = static_cast<long>(std::llround(duration / dt));
  VectorXd f;
  e.eval(0, &f, nullptr, nullptr);
  const rcs::XJointStatic st = rcs::static_equilibrium(m.xjoint, rcs::Tension(f(0), f(1)));
  VecN q = st.alpha, qd = VecN::Zero(n);
  Q->resize(N, n);
  QD->resize(N, n);
  QDD->resize(N, n);
  for (long k = 0; k < N; ++k) {
    e.eval(k * dt, &f, nullptr, nullptr);
    const rcs::Tension u(std::max(0.0, f(0)), std::max(0.0, f(1)));
    Q->row(k) = q.transpose();
    QD->row(k) = qd.transpose();
    QDD->row(k) = rcs::forward_dynamics(m.xjoint, q, qd, u).transpose();
    rcs::rk4_integrate(q, qd, 0.0, dt, 1,
                       [&](double, const VecN& a, const VecN& ad) -> VecN { return rcs::forward_dynamics(m.xjoint, a, ad, u); });
  }
}

SynthResult synthesize(const IdentModel& m, const Excitation& exc, const SynthOptions& opt) {
  const bool tendon = m.kind() == ModelKind::Tendon;
  const int n = m.n(), nu = tendon ? 2 : n;
  if (exc.n != nu)
    throw std::invalid_argument("excitation has " + std::to_string(exc.n) + " series, the robot needs " +
                                std::to_string(nu));
  if (tendon != (exc.kind == "tension"))
    throw std::invalid_argument("excitation kind '" + exc.kind + "' does not fit robot " + m.robot());
  const double dt = opt.period_s;
  const long N = static_cast<long>(std::llround(opt.duration_s / dt)) + 1;
  // Pass 1: the noise-free run.
  MatrixXd Q(N, n), QD(N, n), U(N, nu), TAU(N, n);  // U, TAU: input / joint torque over [t_k, t_{k+1}]
  VecN q, qd;
  VectorXd r, rd, rdd;
  exc.eval(0, &r, &rd, &rdd);
  if (tendon) {
    q = rcs::static_equilibrium(m.xjoint, rcs::Tension(r(0), r(1))).alpha;
  } else {
    q = r;
  }
  qd = VecN::Zero(n);
  MatrixXd Kp, Kd;
  if (!tendon) {
    const double w = 2 * M_PI * 5;
    const VectorXd Md = inertia_matrix(m, q).diagonal();
    Kp = (w * w * Md).asDiagonal();
    Kd = (2 * 0.7 * w * Md).asDiagonal();
  }
  SynthResult res;
  for (long k = 0; k < N; ++k) {
    const double t = k * dt;
    exc.eval(t, &r, &rd, &rdd);
    VecN u;
    if (tendon) {
      u = VecN(2);
      u << std::max(0.0, r(0)), std::max(0.0, r(1));
      TAU.row(k) = (rcs::tendon_matrix(m.xjoint, q) * rcs::Tension(u(0), u(1))).transpose();
    } else {
      res.max_tracking_error = std::max(res.max_tracking_error, (VectorXd(q) - r).cwiseAbs().maxCoeff());
      u = inverse_dynamics(m, r, rd, rdd) + Kp * (r - VectorXd(q)) + Kd * (rd - VectorXd(qd));
      TAU.row(k) = u.transpose();
    }
    Q.row(k) = q.transpose();
    QD.row(k) = qd.transpose();
    U.row(k) = u.transpose();
    rcs::rk4_integrate(q, qd, t, dt, opt.substeps,
                       [&](double, const VecN& a, const VecN& ad) -> VecN { return plant_accel(m, a, ad, u); });
    if (!q.allFinite()) throw std::runtime_error("synthetic run diverged at t = " + std::to_string(t) + " s");
  }
  res.tau_rms = (TAU.colwise().squaredNorm() / N).cwiseSqrt().transpose();
  // Tension noise on the varying part (the mean tension produces little torque).
  const VectorXd u_rms = ((U.rowwise() - U.colwise().mean()).colwise().squaredNorm() / N).cwiseSqrt().transpose();
  // Pass 2: the sensor model and the log.
  std::mt19937_64 rng(opt.seed);
  std::normal_distribution<double> normal;
  const double step = opt.encoder_counts > 0 ? 2 * M_PI / static_cast<double>(opt.encoder_counts) : 0;
  LcmLogWriter w;
  const char self_test[] = "self test";
  w.add(kLcmSelfTestChannel, 0, self_test, sizeof self_test);
  auto dropped = [&](long k) {
    for (const auto& d : opt.drop_seq)
      if (k >= d.first && k <= d.second) return true;
    return false;
  };
  for (long k = 0; k < N; ++k) {
    const int64_t t_us = static_cast<int64_t>(std::llround(k * dt * 1e6));
    rcs::arm_state_t s{}, truth{};
    s.seq = truth.seq = k;
    s.t_us = truth.t_us = t_us;
    s.num_joints = truth.num_joints = n;
    for (int j = 0; j < n; ++j) {
      double qs = Q(k, j) + (opt.q_noise_rad > 0 ? opt.q_noise_rad * normal(rng) : 0.0);
      if (step > 0) qs = std::round(qs / step) * step;
      const double tau = k > 0 ? TAU(k - 1, j) : 0.0;
      s.q_rad[j] = qs;
      s.qd_rad_s[j] = QD(k, j);
      s.tau_applied_nm[j] = tau + (opt.tau_noise_rel > 0 ? opt.tau_noise_rel * res.tau_rms(j) * normal(rng) : 0.0);
      truth.q_rad[j] = Q(k, j);
      truth.qd_rad_s[j] = QD(k, j);
      truth.tau_applied_nm[j] = tau;
    }
    if (dropped(k)) continue;
    w.add_message("ARM_STATE", t_us, s);
    w.add_message("ARM_TRUTH", t_us, truth);
    if (tendon) {
      rcs::tendon_command_t c{};
      c.seq = k;
      c.state_seq = k;
      c.t_us = t_us;
      c.num_tendons = 2;
      c.mode = rcs::tendon_command_t::MODE_TENSION;
      for (int i = 0; i < 2; ++i)
        c.tension_n[i] = U(k, i) + (opt.tau_noise_rel > 0 ? opt.tau_noise_rel * u_rms(i) * normal(rng) : 0.0);
      w.add_message("TENDON_COMMAND", t_us, c);
    } else {
      rcs::arm_command_t c{};
      c.seq = k;
      c.state_seq = k;
      c.t_us = t_us;
      c.num_joints = n;
      c.mode = rcs::arm_command_t::MODE_TORQUE;
      for (int j = 0; j < n; ++j) c.tau_nm[j] = U(k, j);
      w.add_message("ARM_COMMAND", t_us, c);
    }
  }
  res.log = w.bytes();
  return res;
}

}  // namespace rcs_ident
