#include "rcs/serial_link.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace rcs {
namespace {

// Required keys of a serial_dh robot file (host/robots/puma560.robot).
const char* const kRequired[] = {
    "robot", "model", "convention", "num_joints", "gravity_vector_m_s2", "joint_prismatic", "dh_a_m", "dh_d_m",
    "dh_alpha_rad", "dh_offset", "q_min_rad", "q_max_rad", "mass_kg", "com_m", "inertia_kgm2",
    "motor_inertia_kgm2", "gear_ratio", "viscous_motor_nm_s_rad", "coulomb_pos_motor_nm", "coulomb_neg_motor_nm",
    "tau_max_nm", "qd_max_rad_s"};
const char* const kOptional[] = {"dh_theta_rad", "base_transform", "tool_transform", "payload_mass_max_kg",
                                 "payload_com_m"};

// Reports a bad value of `key` (the robot-file key it came from) on link j
// (-1: not per link).
using Fail = std::function<void(const char* key, int j, const std::string& why)>;

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

void check_rigid(const Eigen::Matrix4d& T, const char* key, const Fail& fail) {
  const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
  if (!T.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-9 ||
      R.determinant() < 0 || T.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
    fail(key, -1, "must be a rigid transform (orthonormal R with det +1, last row 0 0 0 1)");
}

// All checks of a model; `fail` must not return.
void validate(SerialLink& m, const LoadOptions& opt, const Fail& fail, std::vector<std::string>* warnings) {
  if (m.n < 1 || m.n > kMaxJoints) fail("num_joints", -1, "must be 1.." + std::to_string(kMaxJoints));
  if (!m.gravity.allFinite()) fail("gravity_vector_m_s2", -1, "must be finite");
  check_rigid(m.base, "base_transform", fail);
  check_rigid(m.tool, "tool_transform", fail);
  for (int j = 0; j < m.n; ++j) {
    const Link& L = m.links[j];
    if (!std::isfinite(L.a)) fail("dh_a_m", j, "must be finite");
    if (!std::isfinite(L.d)) fail("dh_d_m", j, "must be finite");
    if (!std::isfinite(L.alpha)) fail("dh_alpha_rad", j, "must be finite");
    if (!std::isfinite(L.offset)) fail("dh_offset", j, "must be finite");
    if (!std::isfinite(L.theta) || (!L.prismatic && L.theta != 0))
      fail("dh_theta_rad", j, "must be finite, and 0 for a revolute joint (its angle is q + offset)");
    if (!(L.qlim[0] < L.qlim[1])) fail("q_max_rad", j, "must be above q_min_rad");
    if (!(L.m >= 0) || !std::isfinite(L.m)) fail("mass_kg", j, "must be >= 0, got " + num(L.m));
    if (!L.r.allFinite()) fail("com_m", j, "must be finite");
    if (!L.I.allFinite() || (L.I - L.I.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1 + L.I.cwiseAbs().maxCoeff()))
      fail("inertia_kgm2", j, "must be a finite symmetric tensor");
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.compute(L.I, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d ev = es.eigenvalues();  // ascending
    const double tol = 1e-12 + 1e-9 * ev.cwiseAbs().maxCoeff();
    if (ev(0) < -tol)
      fail("inertia_kgm2", j, "is not positive semidefinite (principal moments " + num(ev(0)) + ", " + num(ev(1)) +
                                  ", " + num(ev(2)) + ")");
    if (L.m > 0 && ev(0) + ev(1) < ev(2) - tol) {
      const std::string why = "breaks the triangle inequality of its principal moments: " + num(ev(0)) + " + " +
                              num(ev(1)) + " < " + num(ev(2)) + " (no rigid body has this inertia)";
      if (opt.strict_inertia) fail("inertia_kgm2", j, why);
      if (warnings) warnings->push_back("link " + std::to_string(j + 1) + ": inertia_kgm2 " + why);
    }
    if (!(L.Jm >= 0) || !std::isfinite(L.Jm)) fail("motor_inertia_kgm2", j, "must be >= 0");
    if (!(L.G != 0) || !std::isfinite(L.G)) fail("gear_ratio", j, "must be finite and non-zero");
    if (!(L.B >= 0) || !std::isfinite(L.B)) fail("viscous_motor_nm_s_rad", j, "must be >= 0");
    if (!(L.Tc_pos >= 0) || !std::isfinite(L.Tc_pos)) fail("coulomb_pos_motor_nm", j, "must be >= 0");
    if (!(L.Tc_neg <= 0) || !std::isfinite(L.Tc_neg))
      fail("coulomb_neg_motor_nm", j, "must be <= 0 (the toolbox's Tc-, applied for qd < 0)");
  }
  for (int j = 0; j < m.tau_max.size(); ++j)
    if (!(m.tau_max(j) > 0) || !std::isfinite(m.tau_max(j))) fail("tau_max_nm", j, "must be > 0");
  for (int j = 0; j < m.qd_max.size(); ++j)
    if (!(m.qd_max(j) > 0) || !std::isfinite(m.qd_max(j))) fail("qd_max_rad_s", j, "must be > 0");
}

void derive(SerialLink& m) {
  for (int j = 0; j < m.n; ++j) {
    Link& L = m.links[j];
    L.ca = std::cos(L.alpha);
    L.sa = std::sin(L.alpha);
    L.ct = std::cos(L.theta);
    L.st = std::sin(L.theta);
    // Referred to the link side as the toolbox does (paper, Table 1 columns 16-20).
    L.Jm_link = L.G * L.G * L.Jm;
    L.B_link = L.G * L.G * L.B;
    L.Tc_pos_link = std::abs(L.G) * L.Tc_pos;
    L.Tc_neg_link = std::abs(L.G) * L.Tc_neg;
  }
}

}  // namespace

void payload(SerialLink& model, double mass, const Eigen::Vector3d& p) {
  if (!(mass >= 0) || !p.allFinite()) throw std::invalid_argument("payload: mass must be >= 0 and p finite");
  Link& L = model.links[model.n - 1];
  const double mt = L.m + mass;
  if (mt == 0) return;
  const Eigen::Vector3d c = (L.m * L.r + mass * p) / mt;
  // Parallel-axis shift of both bodies to the joint COM c.
  auto shift = [](double m, const Eigen::Vector3d& x) {
    return Eigen::Matrix3d(m * (x.squaredNorm() * Eigen::Matrix3d::Identity() - x * x.transpose()));
  };
  L.I = L.I + shift(L.m, L.r - c) + shift(mass, p - c);
  L.r = c;
  L.m = mt;
}

const VecN* SerialLink::pose(const std::string& key) const {
  for (const auto& p : poses)
    if (p.first == key) return &p.second;
  return nullptr;
}

VecN SerialLink::qlim_min() const {
  VecN v(n);
  for (int j = 0; j < n; ++j) v(j) = links[j].qlim[0];
  return v;
}

VecN SerialLink::qlim_max() const {
  VecN v(n);
  for (int j = 0; j < n; ++j) v(j) = links[j].qlim[1];
  return v;
}

void finalize(SerialLink& model, const LoadOptions& opt) {
  const Fail fail = [](const char* key, int j, const std::string& why) {
    throw std::invalid_argument((j >= 0 ? "link " + std::to_string(j + 1) + ": " : std::string()) + key + " " + why);
  };
  model.warnings.clear();
  validate(model, opt, fail, &model.warnings);
  for (const auto& p : model.poses)
    if (p.second.size() != model.n) fail(("pose_" + p.first).c_str(), -1, "must have num_joints values");
  derive(model);
}

SerialLink load_serial_link(const RobotFile& f, const LoadOptions& opt) {
  for (const std::string& k : f.keys()) {
    bool ok = k.rfind("pose_", 0) == 0 && k.size() > 5;
    for (const char* r : kRequired) ok = ok || k == r;
    for (const char* r : kOptional) ok = ok || k == r;
    ok = ok || is_simulator_key(k);
    if (!ok) {
      std::string known;
      for (const char* r : kRequired) known += std::string(known.empty() ? "" : ", ") + r;
      for (const char* r : kOptional) known += std::string(", ") + r;
      throw std::runtime_error(f.where(k) + ": unknown key '" + k + "' for model serial_dh (known: " + known +
                               ", sim_integrator, sim_substeps, pose_<name>)");
    }
  }
  for (const char* k : kRequired)
    if (!f.has(k)) throw std::runtime_error(f.path() + ": missing required key '" + k + "' for model serial_dh");
  auto bad = [&](const char* key, const std::string& why) { throw std::runtime_error(f.where(key) + ": '" + key + "' " + why); };

  if (f.string("model") != "serial_dh") bad("model", "must be serial_dh for a serial-link DH robot");
  SerialLink m;
  m.name = f.string("robot");
  const std::string conv = f.string("convention");
  if (conv == "standard") m.convention = Convention::Standard;
  else if (conv == "modified") m.convention = Convention::Modified;
  else bad("convention", "must be standard or modified, got '" + conv + "'");
  const double nj = f.number("num_joints");
  if (nj != std::floor(nj) || nj < 1 || nj > kMaxJoints) bad("num_joints", "must be an integer 1.." + std::to_string(kMaxJoints));
  m.n = static_cast<int>(nj);
  const std::size_t n = static_cast<std::size_t>(m.n);

  const std::vector<double> g = f.vector("gravity_vector_m_s2", 3);
  m.gravity = Eigen::Vector3d(g[0], g[1], g[2]);
  const std::vector<double> prism = f.vector("joint_prismatic", n), a = f.vector("dh_a_m", n),
                            d = f.vector("dh_d_m", n), alpha = f.vector("dh_alpha_rad", n),
                            off = f.vector("dh_offset", n), qmin = f.vector("q_min_rad", n),
                            qmax = f.vector("q_max_rad", n), mass = f.vector("mass_kg", n),
                            com = f.vector("com_m", 3 * n), in = f.vector("inertia_kgm2", 6 * n),
                            jm = f.vector("motor_inertia_kgm2", n), gr = f.vector("gear_ratio", n),
                            b = f.vector("viscous_motor_nm_s_rad", n), tcp = f.vector("coulomb_pos_motor_nm", n),
                            tcn = f.vector("coulomb_neg_motor_nm", n);
  const std::vector<double> theta = f.has("dh_theta_rad") ? f.vector("dh_theta_rad", n) : std::vector<double>(n, 0.0);
  for (std::size_t j = 0; j < n; ++j) {
    if (prism[j] != 0 && prism[j] != 1) bad("joint_prismatic", "values must be 0 (revolute) or 1 (prismatic)");
    Link& L = m.links[j];
    L.prismatic = prism[j] == 1;
    L.a = a[j];
    L.d = d[j];
    L.alpha = alpha[j];
    L.offset = off[j];
    L.theta = theta[j];
    L.qlim[0] = qmin[j];
    L.qlim[1] = qmax[j];
    L.m = mass[j];
    L.r = Eigen::Vector3d(com[3 * j], com[3 * j + 1], com[3 * j + 2]);
    const double* I = &in[6 * j];  // Ixx Iyy Izz Ixy Iyz Ixz
    L.I << I[0], I[3], I[5], I[3], I[1], I[4], I[5], I[4], I[2];
    L.Jm = jm[j];
    L.G = gr[j];
    L.B = b[j];
    L.Tc_pos = tcp[j];
    L.Tc_neg = tcn[j];
  }
  m.tau_max = Eigen::Map<const Eigen::VectorXd>(f.vector("tau_max_nm", n).data(), m.n);
  m.qd_max = Eigen::Map<const Eigen::VectorXd>(f.vector("qd_max_rad_s", n).data(), m.n);
  for (const char* key : {"base_transform", "tool_transform"}) {
    if (!f.has(key)) continue;
    const std::vector<double> t = f.vector(key, 16);
    (std::string(key) == "base_transform" ? m.base : m.tool) = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(t.data());
  }
  if (f.has("payload_mass_max_kg")) {
    m.payload_mass_max = f.number("payload_mass_max_kg");
    if (!(m.payload_mass_max >= 0) || !std::isfinite(m.payload_mass_max)) bad("payload_mass_max_kg", "must be >= 0");
  }
  if (f.has("payload_com_m")) {
    const std::vector<double> c = f.vector("payload_com_m", 3);
    m.payload_com = Eigen::Vector3d(c[0], c[1], c[2]);
  }
  for (const std::string& k : f.keys())
    if (k.rfind("pose_", 0) == 0) {
      const std::vector<double> q = f.vector(k, n);
      m.poses.emplace_back(k.substr(5), Eigen::Map<const Eigen::VectorXd>(q.data(), m.n));
    }

  const Fail fail = [&](const char* key, int j, const std::string& why) {
    const std::string where = f.has(key) ? f.where(key) : f.path();
    throw std::runtime_error(where + ": '" + key + "' " + (j >= 0 ? "of link " + std::to_string(j + 1) + " " : "") + why);
  };
  std::vector<std::string> warnings;
  validate(m, opt, fail, &warnings);
  for (const std::string& w : warnings) m.warnings.push_back(f.where("inertia_kgm2") + ": " + w);
  derive(m);
  return m;
}

SerialLink load_serial_link_file(const std::string& path, const LoadOptions& opt) {
  return load_serial_link(load_robot_file(path), opt);
}

}  // namespace rcs
