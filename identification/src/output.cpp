#include "rcs_ident/output.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace rcs_ident {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

std::string jnum(double v) { return std::isfinite(v) ? num(v) : "null"; }

std::string jstr(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
      continue;
    }
    o += c;
  }
  return o + "\"";
}

std::string jvec(const VectorXd& v) {
  std::string s = "[";
  for (int i = 0; i < v.size(); ++i) s += (i ? ", " : "") + jnum(v(i));
  return s + "]";
}

int find(const std::vector<std::string>& names, const std::string& n) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == n) return static_cast<int>(i);
  return -1;
}

}  // namespace

RobotFileUpdate robot_file_update(const IdentModel& m, const Parametrization& p, const VectorXd& x,
                                  const VectorXd* theta) {
  RobotFileUpdate u;
  auto val = [&](const std::string& name) {
    const int i = find(p.names, name);
    if (i < 0) throw std::logic_error("no parameter " + name);
    return x(i);
  };
  auto nonneg = [&](double v, const std::string& what) {
    if (v < 0) {
      u.notes.push_back(what + " estimated " + num(v) + " < 0: written as 0");
      return 0.0;
    }
    return v;
  };
  if (m.kind() == ModelKind::Arm2) {
    const rcs::Arm2Model& a = m.arm2;
    std::vector<double> fv(2), fc(2);
    for (int j = 0; j < 2; ++j) {
      fv[j] = nonneg(val("fv" + std::to_string(j + 1)), "viscous_nm_s_rad[" + std::to_string(j) + "]");
      fc[j] = nonneg(val("fc" + std::to_string(j + 1)), "coulomb_nm[" + std::to_string(j) + "]");
    }
    u.values["viscous_nm_s_rad"] = list(fv);
    u.values["coulomb_nm"] = list(fc);
    u.values["coulomb_vel_scale_rad_s"] = num(m.coulomb_vel_scale());
    if (p.mode == "payload") {
      const double mt = nonneg(val("m_t"), "payload_mass_kg"), Jt = nonneg(val("J_t"), "payload_inertia_kgm2");
      u.values["payload_mass_kg"] = num(mt);
      u.values["payload_inertia_kgm2"] = num(Jt);
      if (mt > a.m_t_max) {
        u.values["payload_mass_max_kg"] = num(mt);
        u.notes.push_back("payload_mass_max_kg raised to the estimate (the loader needs max >= payload)");
      }
      if (Jt > a.J_t_max) {
        u.values["payload_inertia_max_kgm2"] = num(Jt);
        u.notes.push_back("payload_inertia_max_kgm2 raised to the estimate");
      }
    } else {
      // The masses are free (not identifiable): the file's, unless they make
      // an inertia about the COM negative; then the smallest that does not.
      const double l1 = a.l[0], ZZ1R = val("ZZ1R"), MX1R = val("MX1R"), ZZ2 = val("ZZ2"), MX2 = val("MX2");
      double m1 = theta ? (*theta)(2) : a.m[0], m2 = theta ? (*theta)(5) : a.m[1];
      if (ZZ2 > 0 && ZZ2 - MX2 * MX2 / m2 < 0) {
        m2 = MX2 * MX2 / ZZ2;
        u.notes.push_back("mass_kg[1] raised from " + num(a.m[1]) + " to " + num(m2) + " (J2 >= 0)");
      }
      const double S1 = MX1R - m2 * l1, Z1 = ZZ1R - m2 * l1 * l1;
      if (Z1 > 0 && S1 * S1 / m1 > Z1) {
        m1 = S1 * S1 / Z1;
        u.notes.push_back("mass_kg[0] raised from " + num(a.m[0]) + " to " + num(m1) + " (J1 >= 0)");
      }
      const double lg2 = MX2 / m2, J2 = ZZ2 - m2 * lg2 * lg2;
      const double lg1 = S1 / m1, J1 = Z1 - m1 * lg1 * lg1;
      u.values["mass_kg"] = list({m1, m2});
      u.values["com_distance_m"] = list({nonneg(lg1, "com_distance_m[0]"), nonneg(lg2, "com_distance_m[1]")});
      u.values["inertia_com_kgm2"] = list({nonneg(J1, "inertia_com_kgm2[0]"), nonneg(J2, "inertia_com_kgm2[1]")});
      u.values["payload_mass_kg"] = "0";
      u.values["payload_inertia_kgm2"] = "0";
      u.notes.push_back("base parameters: m1, m2 are not identifiable; mass_kg as noted, the payload folded into "
                        "link 2 (payload 0); com_distance_m and inertia_com_kgm2 give the identified ZZ1R, MX1R, "
                        "ZZ2, MX2");
    }
  } else if (m.kind() == ModelKind::Serial) {
    const rcs::SerialLink& s = m.serial;
    const int n = s.n;
    const MatrixXd& map = p.base.map;
    const VectorXd th0 = m.theta_file();
    const VectorXd th = theta ? *theta : VectorXd(th0 + map.completeOrthogonalDecomposition().solve(x - map * th0));
    std::vector<double> mass, com, inertia, jm, B, tcp, tcn;
    for (int j = 0; j < n; ++j) {
      const VectorXd ph = th.segment(10 * j, 10);
      const double M = ph(9);
      Eigen::Vector3d r = Eigen::Vector3d::Zero();
      if (M > 1e-9) r = ph.segment<3>(6) / M;
      Eigen::Matrix3d IO;
      IO << ph(0), ph(1), ph(2), ph(1), ph(3), ph(4), ph(2), ph(4), ph(5);
      const Eigen::Matrix3d Ic = IO - std::max(M, 0.0) * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
      mass.push_back(nonneg(M, "mass_kg[" + std::to_string(j) + "]"));
      for (int k = 0; k < 3; ++k) com.push_back(r(k));
      for (double v : {Ic(0, 0), Ic(1, 1), Ic(2, 2), Ic(0, 1), Ic(1, 2), Ic(0, 2)}) inertia.push_back(v);
      const double G = s.links[j].G;
      jm.push_back(nonneg(th(10 * n + j) / (G * G), "motor_inertia_kgm2[" + std::to_string(j) + "]"));
      B.push_back(nonneg(val("fv" + std::to_string(j + 1)) / (G * G), "viscous_motor_nm_s_rad[" + std::to_string(j) + "]"));
      tcp.push_back(nonneg(val("fcp" + std::to_string(j + 1)) / std::abs(G), "coulomb_pos_motor_nm[" + std::to_string(j) + "]"));
      const double cn = val("fcn" + std::to_string(j + 1)) / std::abs(G);
      if (cn > 0) u.notes.push_back("coulomb_neg_motor_nm[" + std::to_string(j) + "] estimated > 0: written as 0");
      tcn.push_back(std::min(cn, 0.0));
    }
    u.values["mass_kg"] = list(mass);
    u.values["com_m"] = list(com);
    u.values["inertia_kgm2"] = list(inertia);
    u.values["motor_inertia_kgm2"] = list(jm);
    u.values["viscous_motor_nm_s_rad"] = list(B);
    u.values["coulomb_pos_motor_nm"] = list(tcp);
    u.values["coulomb_neg_motor_nm"] = list(tcn);
    u.notes.push_back("base parameters: the standard parameters written are the smallest change of the robot file's "
                      "that gives the identified base parameters (the others are not identifiable)");
  } else {
    u.values["spring_stiffness_n_m"] = num(nonneg(val("k"), "spring_stiffness_n_m"));
    u.values["pivot_viscous_nm_s_rad"] = num(nonneg(val("fv"), "pivot_viscous_nm_s_rad"));
  }
  return u;
}

std::string rewrite_robot_file(const std::string& text, const RobotFileUpdate& u, const std::string& header) {
  std::istringstream in(text);
  std::string out;
  std::istringstream hs(header);
  for (std::string line; std::getline(hs, line);) out += "# " + line + "\n";
  std::map<std::string, bool> done;
  for (std::string line; std::getline(in, line);) {
    const std::size_t eq = line.find('='), hash = line.find('#');
    if (eq != std::string::npos && (hash == std::string::npos || eq < hash)) {
      std::string key = line.substr(0, eq);
      key.erase(0, key.find_first_not_of(" \t"));
      key.erase(key.find_last_not_of(" \t") + 1);
      auto it = u.values.find(key);
      if (it != u.values.end()) {
        std::string comment = hash != std::string::npos ? "   " + line.substr(hash) : "";
        line = key + " = " + it->second + comment;
        done[key] = true;
      }
    }
    out += line + "\n";
  }
  for (const auto& kv : u.values)
    if (!done.count(kv.first)) out += kv.first + " = " + kv.second + "\n";
  return out;
}

std::string report_text(const ReportInput& r) {
  const IdentModel& m = *r.model;
  const Parametrization& p = *r.par;
  const Estimate& e = *r.est;
  std::ostringstream o;
  char b[512];
  o << r.tool_version << ": identification of " << m.robot() << " (" << r.robot_file << ")\n";
  o << "log: " << r.log << "\n";
  std::snprintf(b, sizeof b,
                "samples: %ld states (%ld repeated), %zu segments, %zu gaps; %.3f s usable after trimming; "
                "%ld samples fitted (fc %.3g Hz, every %d-th of %.0f Hz)\n",
                r.run->states, r.run->duplicates, r.run->segments.size(), r.run->gaps.size(), r.samples->duration_s,
                static_cast<long>(r.samples->t.size()), r.cutoff_hz, r.decimate, 1.0 / r.run->dt);
  o << b;
  for (const Gap& g : r.run->gaps) {
    std::snprintf(b, sizeof b, "  gap: seq %lld -> %lld (t %.4f -> %.4f s)\n", static_cast<long long>(g.seq_before),
                  static_cast<long long>(g.seq_after), g.t_before, g.t_after);
    o << b;
  }
  if (r.run->event_number_gaps)
    o << "  the log file skips event numbers " << r.run->event_number_gaps << " times (lost messages)\n";
  o << "mode: " << p.mode << ", loss " << r.loss << ", torque source " << r.torque_source
    << ", Coulomb tanh velocity scale " << m.coulomb_vel_scale() << " rad/s\n";
  std::snprintf(b, sizeof b, "condition number %.4g (columns scaled: %.4g), chi2/dof %.4g, %d iterations, %.3f s\n",
                e.cond, e.cond_scaled, e.chi2_reduced, e.iterations, e.solve_s);
  o << b;
  o << "noise sigma per joint (N m):";
  for (int j = 0; j < e.sigma.size(); ++j) o << " " << num(e.sigma(j));
  o << "\n\n";
  std::snprintf(b, sizeof b, "%-8s %14s %12s %9s %14s  %s\n", "param", "estimate", "std", "rel std", "file value",
                "combination");
  o << b;
  for (std::size_t i = 0; i < p.names.size(); ++i) {
    const double rel = std::abs(e.x(i)) > 0 ? e.stddev(i) / std::abs(e.x(i)) : NAN;
    std::snprintf(b, sizeof b, "%-8s %14.7g %12.4g %8.3g%% %14.7g  %s\n", p.names[i].c_str(), e.x(i), e.stddev(i),
                  100 * rel, p.x_file(i), p.combination[i].c_str());
    o << b;
  }
  if (r.validation) {
    o << "\nvalidation on " << r.validation_log << ": torque RMS per joint\n";
    for (int j = 0; j < r.validation->rms_measured.size(); ++j) {
      std::snprintf(b, sizeof b, "  joint %d: measured %.5g N m, error %.5g N m (%.3f%%)\n", j + 1,
                    r.validation->rms_measured(j), r.validation->rms_error(j), 100 * r.validation->rel_error(j));
      o << b;
    }
  }
  for (const std::string& s : r.notes) o << "note: " << s << "\n";
  std::snprintf(b, sizeof b, "time: read and filter %.3f s, total %.3f s\n", r.read_s, r.total_s);
  o << b;
  return o.str();
}

std::string report_json(const ReportInput& r) {
  const IdentModel& m = *r.model;
  const Parametrization& p = *r.par;
  const Estimate& e = *r.est;
  std::ostringstream o;
  o << "{\n  \"tool\": " << jstr(r.tool_version) << ",\n  \"robot\": " << jstr(m.robot())
    << ",\n  \"robot_file\": " << jstr(r.robot_file) << ",\n  \"log\": " << jstr(r.log) << ",\n  \"mode\": " << jstr(p.mode)
    << ",\n  \"loss\": " << jstr(r.loss) << ",\n  \"torque_source\": " << jstr(r.torque_source)
    << ",\n  \"filter\": {\"kind\": \"butterworth4 filtfilt\", \"cutoff_hz\": " << jnum(r.cutoff_hz)
    << ", \"decimate\": " << r.decimate << ", \"sample_rate_hz\": " << jnum(1.0 / r.run->dt) << "}"
    << ",\n  \"coulomb_vel_scale_rad_s\": " << jnum(m.coulomb_vel_scale()) << ",\n  \"states\": " << r.run->states
    << ",\n  \"samples_fitted\": " << r.samples->t.size() << ",\n  \"usable_s\": " << jnum(r.samples->duration_s)
    << ",\n  \"gaps\": [";
  for (std::size_t i = 0; i < r.run->gaps.size(); ++i) {
    const Gap& g = r.run->gaps[i];
    o << (i ? ", " : "") << "{\"seq_before\": " << g.seq_before << ", \"seq_after\": " << g.seq_after
      << ", \"t_before_s\": " << jnum(g.t_before) << ", \"t_after_s\": " << jnum(g.t_after) << "}";
  }
  o << "],\n  \"condition_number\": " << jnum(e.cond) << ",\n  \"condition_number_scaled\": " << jnum(e.cond_scaled)
    << ",\n  \"chi2_reduced\": " << jnum(e.chi2_reduced) << ",\n  \"iterations\": " << e.iterations
    << ",\n  \"solve_s\": " << jnum(e.solve_s) << ",\n  \"read_s\": " << jnum(r.read_s)
    << ",\n  \"total_s\": " << jnum(r.total_s) << ",\n  \"covariance_ok\": " << (e.covariance_ok ? "true" : "false")
    << ",\n  \"sigma_nm\": " << jvec(e.sigma) << ",\n  \"parameters\": [\n";
  for (std::size_t i = 0; i < p.names.size(); ++i)
    o << "    {\"name\": " << jstr(p.names[i]) << ", \"combination\": " << jstr(p.combination[i])
      << ", \"estimate\": " << jnum(e.x(i)) << ", \"std\": " << jnum(e.stddev(i))
      << ", \"file_value\": " << jnum(p.x_file(i)) << "}" << (i + 1 < p.names.size() ? ",\n" : "\n");
  o << "  ]";
  if (r.validation) {
    const Validation& v = *r.validation;
    o << ",\n  \"validation\": {\"log\": " << jstr(r.validation_log) << ", \"rms_measured_nm\": " << jvec(v.rms_measured)
      << ", \"rms_error_nm\": " << jvec(v.rms_error) << ", \"rel_error\": " << jvec(v.rel_error)
      << ",\n    \"t_s\": " << jvec(v.t) << ",\n    \"tau_measured_nm\": [";
    for (int j = 0; j < v.tau_measured.cols(); ++j) o << (j ? ", " : "") << jvec(v.tau_measured.col(j));
    o << "],\n    \"tau_predicted_nm\": [";
    for (int j = 0; j < v.tau_predicted.cols(); ++j) o << (j ? ", " : "") << jvec(v.tau_predicted.col(j));
    o << "]}";
  }
  o << ",\n  \"notes\": [";
  for (std::size_t i = 0; i < r.notes.size(); ++i) o << (i ? ", " : "") << jstr(r.notes[i]);
  o << "]\n}\n";
  return o.str();
}

void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << text;
  if (!out) throw std::runtime_error(path + ": write failed");
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace rcs_ident
