// The plants rcs-sim integrates: qdd = plant.accel(t, q, qd, tau). One per
// robot model of the robot files (host/robots/*.robot):
//   planar2r   the SMC paper's 2-link arm, eq. (2): qdd = H^-1 (tau - tau_f - h) + d(t)
//   serial_dh  a serial-link arm (the toolbox's Puma 560), eq. (6) of the
//              toolbox paper solved for qdd, with an optional point-mass payload
//              rigidly on the last link and the drives' friction.
//   xjoint     the under-actuated tendon-driven X-joint robot of the tendon
//              paper, eq. (1); its inputs are the two tendon tensions.
#pragma once

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "rcs/arm2.hpp"
#include "rcs/dynamics.hpp"
#include "rcs/integrator.hpp"
#include "rcs/robot_file.hpp"
#include "rcs/serial_link.hpp"
#include "rcs/tendon.hpp"
#include "rcs/vec_math.hpp"

namespace rcs_sim {

using rcs::VecN;
using Params = std::vector<std::pair<std::string, double>>;

struct PlantOptions {
  double payload_mass = NAN, payload_inertia = NAN;  // NAN: keep the robot file's
  Eigen::Vector3d payload_com = Eigen::Vector3d::Zero();
  double dist_amp = 0, dist_omega = 0;               // d_i(t) = amp sin(omega t), rad/s^2
  std::string friction = "toolbox";                  // serial: toolbox | viscous | none
  double coulomb_smoothing = 0.01;                   // serial: rad/s, see SerialPlant
  std::vector<double> friction_scale;                // serial: drive friction x s_j (1 value or n; empty: 1)
  double pulley_radius = NAN;                        // tendon robot: NAN keeps the robot file's r
  // Friction and stiffness overrides for identification runs (empty / NAN: the robot file's).
  std::vector<double> viscous, coulomb;              // arm2: N m s/rad, N m (1 value or 2)
  std::vector<double> stribeck_static, stribeck_vel; // arm2: F_s (N m), v_str (rad/s); empty: no Stribeck term
  double spring_stiffness = NAN;                     // tendon robot: N/m
  double pivot_viscous = NAN;                        // tendon robot: N m s/rad
};

// An option that does not fit the robot (reported as a usage error, not a file error).
struct OptionError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

class Plant {
 public:
  virtual ~Plant() = default;
  virtual int n() const = 0;
  // Inputs: joint torques (n of them), or tendon tensions for a tendon robot.
  virtual bool tendon_driven() const { return false; }
  virtual int num_inputs() const { return n(); }
  // The joint torques the inputs produce (for ARM_STATE.tau_applied_nm).
  virtual VecN joint_torque(const VecN& /*q*/, const VecN& u) const { return u; }
  virtual const std::string& robot() const = 0;
  virtual VecN accel(double t, const VecN& q, const VecN& qd, const VecN& tau) = 0;
  virtual void describe(Params* p) const = 0;  // everything for PLANT_CONFIG
  virtual VecN q_min() const = 0;
  virtual VecN q_max() const = 0;
  virtual VecN qd_max() const = 0;
  // A named start pose ("qz", ..) or a tip position; false when unknown/unreachable.
  virtual bool pose(const std::string& name, VecN* q) const = 0;
  virtual bool from_xy(double x, double y, bool elbow_pos, VecN* q) const = 0;
  // Fault injection (--inject-payload-step-*): the true payload becomes kg from
  // now on (arm2: m_t at the tip, J_t kept; serial arms: the point mass at
  // --payload-com on the last link; the tendon robot: a mass on its top bar).
  // False if the plant has none.
  virtual bool set_payload(double /*kg*/) { return false; }
  virtual double payload_kg() const { return NAN; }
  // The robot file's sim_integrator and sim_substeps: the step rule and its
  // steps per period unless --integrator / --substeps say.
  rcs::StepRule sim_integrator() const { return sim_integrator_; }
  int sim_substeps() const { return sim_substeps_; }
  void set_sim_integrator(rcs::StepRule r, int substeps) {
    sim_integrator_ = r;
    sim_substeps_ = substeps;
  }

 private:
  rcs::StepRule sim_integrator_ = rcs::StepRule::RK4;
  int sim_substeps_ = 10;
};

// sim_integrator (default rk4) and sim_substeps (default 10) of a robot file:
// chosen per robot in docs/integrator.md.
inline void set_robot_integrator(const rcs::RobotFile& file, Plant* plant) {
  rcs::StepRule rule = rcs::StepRule::RK4;
  if (file.has("sim_integrator") && !rcs::parse_step_rule(file.string("sim_integrator"), &rule))
    throw std::runtime_error(file.where("sim_integrator") + ": 'sim_integrator' must be rk4 or tsit5");
  int n = 10;
  if (file.has("sim_substeps")) {
    const double v = file.number("sim_substeps");
    if (v != std::floor(v) || v < 1 || v > 100000)
      throw std::runtime_error(file.where("sim_substeps") + ": 'sim_substeps' must be a whole number in [1, 100000]");
    n = static_cast<int>(v);
  }
  plant->set_sim_integrator(rule, n);
}

// d(t); no sin() when there is none (accel calls it at every stage).
inline double disturbance(const PlantOptions& o, double t) {
  return o.dist_amp == 0 ? 0.0 : o.dist_amp * std::sin(o.dist_omega * t);
}

class Arm2Plant : public Plant {
 public:
  Arm2Plant(const rcs::RobotFile& file, const PlantOptions& o) : a_(rcs::load_arm2(file)), o_(o) {
    // The command line gives the truth of the scenario; the file holds the nominal payload.
    if (!std::isnan(o.payload_mass)) a_.m_t = o.payload_mass;
    if (!std::isnan(o.payload_inertia)) a_.J_t = o.payload_inertia;
    override2("--viscous", o.viscous, a_.viscous);
    override2("--coulomb", o.coulomb, a_.coulomb);
    if (o.stribeck_static.empty() != o.stribeck_vel.empty())
      throw OptionError("--stribeck and --stribeck-vel go together");
    override2("--stribeck", o.stribeck_static, fs_);
    override2("--stribeck-vel", o.stribeck_vel, vstr_);
    for (int i = 0; i < 2 && !o.stribeck_vel.empty(); ++i)
      if (!(vstr_[i] > 0)) throw OptionError("--stribeck-vel values must be > 0");
  }
  int n() const override { return 2; }
  const std::string& robot() const override { return a_.robot; }
  VecN accel(double t, const VecN& q, const VecN& qd, const VecN& tau) override {
    const double d = disturbance(o_, t);
    const Eigen::Vector2d a = rcs::fdyn_accel(a_, q, qd, tau - stribeck_excess(qd), Eigen::Vector2d(d, d));
    return a;
  }
  // Stribeck friction (Armstrong-Helouvry): per joint
  //   tau_f = f_v qd + (F_c + (F_s - F_c) exp(-(qd / v_str)^2)) tanh(qd / v_s),
  // the file's viscous + Coulomb part in rcs::friction, the excess over it here.
  Eigen::Vector2d stribeck_excess(const VecN& qd) const {
    Eigen::Vector2d f = Eigen::Vector2d::Zero();
    if (o_.stribeck_vel.empty()) return f;
    for (int i = 0; i < 2; ++i)
      f(i) = (fs_[i] - a_.coulomb[i]) * std::exp(-(qd(i) / vstr_[i]) * (qd(i) / vstr_[i])) *
             std::tanh(qd(i) / a_.coulomb_vel_scale);
    return f;
  }
  void describe(Params* p) const override {
    auto add2 = [&](const std::string& name, const double v[2]) {
      p->emplace_back(name + "_1", v[0]);
      p->emplace_back(name + "_2", v[1]);
    };
    p->emplace_back("gravity_m_s2", a_.gravity);
    add2("link_length_m", a_.l);
    add2("com_distance_m", a_.lg);
    add2("mass_kg", a_.m);
    add2("inertia_com_kgm2", a_.J);
    p->emplace_back("payload_mass_kg", a_.m_t);
    p->emplace_back("payload_inertia_kgm2", a_.J_t);
    p->emplace_back("payload_mass_max_kg", a_.m_t_max);
    p->emplace_back("payload_inertia_max_kgm2", a_.J_t_max);
    add2("viscous_nm_s_rad", a_.viscous);
    add2("coulomb_nm", a_.coulomb);
    p->emplace_back("coulomb_vel_scale_rad_s", a_.coulomb_vel_scale);
    if (!o_.stribeck_vel.empty()) {
      add2("stribeck_static_nm", fs_);
      add2("stribeck_vel_rad_s", vstr_);
    }
    p->emplace_back("disturbance_amp_rad_s2", o_.dist_amp);
    p->emplace_back("disturbance_omega_rad_s", o_.dist_omega);
  }
  VecN q_min() const override { return Eigen::Vector2d(a_.q_min[0], a_.q_min[1]); }
  VecN q_max() const override { return Eigen::Vector2d(a_.q_max[0], a_.q_max[1]); }
  VecN qd_max() const override { return Eigen::Vector2d(a_.qd_max[0], a_.qd_max[1]); }
  bool pose(const std::string&, VecN*) const override { return false; }
  bool set_payload(double kg) override {
    a_.m_t = kg;
    return true;
  }
  double payload_kg() const override { return a_.m_t; }
  bool from_xy(double x, double y, bool elbow_pos, VecN* q) const override {
    Eigen::Vector2d q2;
    if (!rcs::ikine_tip(a_, x, y, elbow_pos, &q2)) return false;
    *q = q2;
    return true;
  }

 private:
  // One value for both joints or one per joint, each >= 0.
  static void override2(const char* opt, const std::vector<double>& v, double out[2]) {
    if (v.empty()) return;
    if (v.size() > 2) throw OptionError(std::string(opt) + " takes 1 or 2 values for the 2-link arm");
    for (int i = 0; i < 2; ++i) {
      const double x = v[v.size() == 1 ? 0 : i];
      if (!(x >= 0) || !std::isfinite(x)) throw OptionError(std::string(opt) + " values must be finite and >= 0");
      out[i] = x;
    }
  }
  rcs::Arm2Model a_;
  PlantOptions o_;
  double fs_[2] = {0, 0}, vstr_[2] = {1, 1};
};

// The payload of a serial arm: a point mass at `com` (last link frame) merged
// into the last link (parallel-axis theorem about the new centre of mass).
inline void add_point_mass(rcs::Link* l, double mass, const Eigen::Vector3d& com) {
  if (!(mass > 0)) return;
  const double m0 = l->m, mt = m0 + mass;
  const Eigen::Vector3d c = (m0 * l->r + mass * com) / mt;
  auto shift = [](double m, const Eigen::Vector3d& d) {
    return Eigen::Matrix3d(m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  l->I = l->I + shift(m0, l->r - c) + shift(mass, com - c);
  l->m = mt;
  l->r = c;
}

class SerialPlant : public Plant {
 public:
  SerialPlant(const rcs::RobotFile& file, const PlantOptions& o) : m_(rcs::load_serial_link(file)), o_(o) {
    if (o.friction != "toolbox" && o.friction != "viscous" && o.friction != "none")
      throw std::invalid_argument("--friction must be toolbox, viscous or none, not '" + o.friction + "'");
    if (!(o.coulomb_smoothing > 0)) throw std::invalid_argument("--coulomb-smoothing must be > 0");
    const std::size_t ns = o.friction_scale.size();
    if (ns != 0 && ns != 1 && ns != static_cast<std::size_t>(m_.n))
      throw OptionError("--friction-scale takes 1 or " + std::to_string(m_.n) + " values, not " + std::to_string(ns));
    viscous_ = o.friction != "none";
    coulomb_ = o.friction == "toolbox";
    scale_ = VecN::Ones(m_.n);
    for (int j = 0; j < m_.n; ++j)
      if (ns) scale_(j) = o.friction_scale[ns == 1 ? 0 : static_cast<std::size_t>(j)];
    payload_ = std::isnan(o.payload_mass) ? 0.0 : o.payload_mass;
    last_link_ = m_.links[m_.n - 1];
    add_point_mass(&m_.links[m_.n - 1], payload_, o.payload_com);
    rcs::finalize(m_);
  }
  bool set_payload(double kg) override {
    m_.links[m_.n - 1] = last_link_;
    payload_ = kg;
    add_point_mass(&m_.links[m_.n - 1], payload_, o_.payload_com);
    rcs::finalize(m_);
    return true;
  }
  double payload_kg() const override { return payload_; }
  int n() const override { return m_.n; }
  const std::string& robot() const override { return m_.name; }
  // Rigid body and motor inertia by the host library; friction here: viscous
  // G^2 B qd and Coulomb |G| Tc+/- with sgn(qd) smoothed as tanh(qd / s). The
  // toolbox's Coulomb term is discontinuous at qd = 0, which a fixed-step
  // integrator turns into chatter of joints at rest; s = 0.01 rad/s keeps
  // the friction torque within 1% of the toolbox's above 0.03 rad/s.
  VecN accel(double t, const VecN& q, const VecN& qd, const VecN& tau) override {
    const int n = m_.n;
    double sgn[rcs::kMaxJoints];  // the smoothed sgn(qd)
    if (coulomb_) coulomb_sign(qd, sgn);
    VecN tau_net(n);  // tau minus friction
    for (int j = 0; j < n; ++j) {
      const rcs::Link& l = m_.links[j];
      double f = viscous_ ? l.B_link * qd(j) : 0.0;
      if (coulomb_) f += sgn[j] > 0 ? sgn[j] * l.Tc_pos_link : -sgn[j] * l.Tc_neg_link;
      tau_net(j) = tau(j) - f * scale_(j);
    }
    rcs::DynOptions opt;
    opt.motor_inertia = true;
    opt.friction = false;
    VecN a = rcs::accel(m_, d_, q, qd, tau_net, opt);
    const double d = disturbance(o_, t);
    for (int j = 0; j < m_.n; ++j) a(j) += d;
    return a;
  }
  void describe(Params* p) const override {
    p->emplace_back("num_joints", m_.n);
    p->emplace_back("payload_mass_kg", payload_);
    for (int k = 0; k < 3; ++k) p->emplace_back("payload_com_m_" + std::to_string(k + 1), o_.payload_com(k));
    p->emplace_back("friction_toolbox", o_.friction == "toolbox" ? 1 : 0);
    p->emplace_back("friction_viscous", o_.friction != "none" ? 1 : 0);
    p->emplace_back("coulomb_smoothing_rad_s", o_.coulomb_smoothing);
    for (int j = 0; j < m_.n; ++j) p->emplace_back("friction_scale_" + std::to_string(j + 1), scale_(j));
    p->emplace_back("disturbance_amp_rad_s2", o_.dist_amp);
    p->emplace_back("disturbance_omega_rad_s", o_.dist_omega);
    for (int j = 0; j < m_.n; ++j) p->emplace_back("mass_kg_" + std::to_string(j + 1), m_.links[j].m);
  }
  VecN q_min() const override { return m_.qlim_min(); }
  VecN q_max() const override { return m_.qlim_max(); }
  VecN qd_max() const override { return m_.qd_max.size() ? m_.qd_max : VecN::Constant(m_.n, 1e300); }
  bool pose(const std::string& name, VecN* q) const override {
    const VecN* p = m_.pose(name);
    if (!p) return false;
    *q = *p;
    return true;
  }
  bool from_xy(double, double, bool, VecN*) const override { return false; }

 private:
  // tanh(qd / s) for all joints in one call (rcs/vec_math.hpp); exactly +-1
  // for |qd / s| > 20, where tanh is 1.0 in double from 19.1 on.
  void coulomb_sign(const VecN& qd, double* sgn) const {
    const int n = m_.n;
    double x[rcs::kMaxJoints];
    for (int j = 0; j < n; ++j) x[j] = qd(j) / o_.coulomb_smoothing;
    rcs::tanh_n(x, n, sgn);
    for (int j = 0; j < n; ++j)
      if (std::abs(x[j]) > 20) sgn[j] = std::copysign(1.0, x[j]);
  }

  VecN scale_;                 // --friction-scale per joint
  bool viscous_ = true, coulomb_ = true;  // o_.friction, decided once (accel runs at every stage)
  rcs::SerialLink m_;
  rcs::SerialLinkData d_;
  PlantOptions o_;
  double payload_ = 0;
  rcs::Link last_link_;   // the last link without payload (set_payload)
};

class TendonPlant : public Plant {
 public:
  TendonPlant(const rcs::RobotFile& file, const PlantOptions& o) : m_(rcs::load_xjoint(file)), o_(o) {
    if (!std::isnan(o.pulley_radius)) m_.r = o.pulley_radius;   // e.g. r = 0, point routing, for the paper's comparison
    if (!std::isnan(o.spring_stiffness)) m_.k = o.spring_stiffness;
    if (!std::isnan(o.pivot_viscous)) m_.fv = o.pivot_viscous;
    rcs::finalize(m_);
    m_top0_ = m_.m_top;
  }
  bool set_payload(double kg) override {
    payload_ = kg;
    m_.m_top = m_top0_ + kg;
    rcs::finalize(m_);
    return true;
  }
  double payload_kg() const override { return payload_; }
  int n() const override { return m_.n; }
  bool tendon_driven() const override { return true; }
  int num_inputs() const override { return 2; }
  VecN joint_torque(const VecN& q, const VecN& u) const override {
    return rcs::tendon_matrix(m_, q) * rcs::Tension(u(0), u(1));
  }
  const std::string& robot() const override { return m_.name; }
  // eq. (1); a negative tension never gets here (the simulator rejects the
  // command), and forward_dynamics would refuse it too.
  VecN accel(double t, const VecN& q, const VecN& qd, const VecN& u) override {
    VecN a = rcs::forward_dynamics(m_, q, qd, rcs::Tension(u(0), u(1)));
    const double d = disturbance(o_, t);
    for (int j = 0; j < m_.n; ++j) a(j) += d;
    return a;
  }
  void describe(Params* p) const override {
    p->emplace_back("num_joints", m_.n);
    p->emplace_back("bar_length_m", m_.b);
    p->emplace_back("diagonal_length_m", m_.L);
    p->emplace_back("pulley_radius_m", m_.r);
    p->emplace_back("top_bar_mass_kg", m_.m_top);
    p->emplace_back("diagonal_bar_mass_kg", m_.m_diag);
    p->emplace_back("spring_stiffness_n_m", m_.k);
    p->emplace_back("spring_rest_length_m", m_.l0);
    p->emplace_back("pivot_viscous_nm_s_rad", m_.fv);
    p->emplace_back("gravity_m_s2", m_.gravity);
    p->emplace_back("disturbance_amp_rad_s2", o_.dist_amp);
  }
  VecN q_min() const override { return VecN::Constant(m_.n, -M_PI / 2); }
  VecN q_max() const override { return VecN::Constant(m_.n, M_PI / 2); }
  VecN qd_max() const override { return VecN::Constant(m_.n, 1e300); }
  bool pose(const std::string& name, VecN* q) const override {
    if (name != "zero") return false;
    *q = VecN::Zero(m_.n);
    return true;
  }
  bool from_xy(double, double, bool, VecN*) const override { return false; }

 private:
  rcs::XJointRobot m_;
  PlantOptions o_;
  double m_top0_ = 0, payload_ = 0;   // set_payload: a mass on the top bar
};

inline std::unique_ptr<Plant> make_plant(const std::string& path, const PlantOptions& o) {
  const rcs::RobotFile file = rcs::load_robot_file(path);
  const std::string model = file.has("model") ? file.string("model") : "";
  if ((!o.stribeck_static.empty() || !o.stribeck_vel.empty()) && model != "planar2r")
    throw OptionError("--stribeck/--stribeck-vel are the 2-link arm's");
  if (!o.friction_scale.empty() && model != "serial_dh")
    throw OptionError("--friction-scale is the serial arms' (the 2-link arm takes --viscous/--coulomb)");
  if ((!o.viscous.empty() || !o.coulomb.empty()) && model != "planar2r")
    throw OptionError("--viscous/--coulomb are the 2-link arm's (a serial arm takes --friction)");
  if ((!std::isnan(o.spring_stiffness) || !std::isnan(o.pivot_viscous)) && model != "xjoint")
    throw OptionError("--spring-stiffness/--pivot-viscous are the tendon robot's");
  std::unique_ptr<Plant> plant;
  if (model == "planar2r") plant = std::make_unique<Arm2Plant>(file, o);
  else if (model == "serial_dh") plant = std::make_unique<SerialPlant>(file, o);
  else if (model == "xjoint") plant = std::make_unique<TendonPlant>(file, o);
  else throw std::runtime_error(path + ": model '" + model + "' has no plant (planar2r, serial_dh or xjoint)");
  set_robot_integrator(file, plant.get());
  return plant;
}

// ---- Sensor model (identification logs): what ARM_STATE reports; ARM_TRUTH stays exact.
// q: Gaussian noise, then rounded to the encoder's step 2 pi / counts (link
// side, per revolution); qd: Gaussian noise (no quantization: a drive's
// velocity estimate); tau_applied: Gaussian noise (the torque measurement).
// One std::mt19937_64 from --seed: a run is reproducible draw for draw.
struct SensorOptions {
  long long encoder_counts = 0;   // 0: no quantization
  double q_noise_rad = 0, qd_noise_rad_s = 0;
  std::vector<double> tau_noise_nm;  // empty: none; 1 value: every joint
  unsigned long long seed = 1;
};

class SensorModel {
 public:
  SensorModel(const SensorOptions& o, int n) : o_(o), n_(n), rng_(o.seed) {
    if (!o.tau_noise_nm.empty() && o.tau_noise_nm.size() != 1 && static_cast<int>(o.tau_noise_nm.size()) != n)
      throw OptionError("--tau-noise-nm has " + std::to_string(o.tau_noise_nm.size()) + " values; the robot has " +
                        std::to_string(n) + " joints (give 1 or " + std::to_string(n) + ")");
    tau_sd_ = VecN::Zero(n);
    for (int j = 0; j < n && !o.tau_noise_nm.empty(); ++j) tau_sd_(j) = o.tau_noise_nm[o.tau_noise_nm.size() == 1 ? 0 : j];
  }
  double step_rad() const { return o_.encoder_counts > 0 ? 2.0 * M_PI / static_cast<double>(o_.encoder_counts) : 0.0; }
  // One sample per joint and quantity, in a fixed order; a zero sigma draws nothing.
  void sense(const VecN& q, const VecN& qd, const VecN& tau, VecN* qs, VecN* qds, VecN* taus) {
    *qs = q;
    *qds = qd;
    *taus = tau;
    const double step = step_rad();
    for (int j = 0; j < n_; ++j) {
      (*qs)(j) += gauss(o_.q_noise_rad);
      if (step > 0) (*qs)(j) = step * std::round((*qs)(j) / step);
      (*qds)(j) += gauss(o_.qd_noise_rad_s);
      (*taus)(j) += gauss(tau_sd_(j));
    }
  }
  void describe(Params* p) const {
    p->emplace_back("encoder_counts", static_cast<double>(o_.encoder_counts));
    p->emplace_back("encoder_step_rad", step_rad());
    p->emplace_back("q_noise_rad", o_.q_noise_rad);
    p->emplace_back("qd_noise_rad_s", o_.qd_noise_rad_s);
    for (int j = 0; j < n_; ++j) p->emplace_back("tau_noise_nm_" + std::to_string(j + 1), tau_sd_(j));
    p->emplace_back("noise_seed", static_cast<double>(o_.seed));
  }

 private:
  double gauss(double sd) { return sd > 0 ? std::normal_distribution<double>(0.0, sd)(rng_) : 0.0; }
  SensorOptions o_;
  int n_;
  VecN tau_sd_;
  std::mt19937_64 rng_;
};

}  // namespace rcs_sim
