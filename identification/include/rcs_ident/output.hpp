// What rcs-ident writes: the identified robot file (the project's one
// parameter format: the input robot file with the identified keys' values
// replaced in place, comments kept, so the simulator and the firmware load it
// as they load host/robots/*.robot) and the report (text and JSON).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "rcs_ident/identify.hpp"

namespace rcs_ident {

// key -> new value text ("0.123" or "[0.1, 0.2]"); notes: what was held or clipped.
struct RobotFileUpdate {
  std::map<std::string, std::string> values;
  std::vector<std::string> notes;
};

// From the estimate to the robot file's keys:
//  arm2 payload: payload_mass_kg, payload_inertia_kgm2 (and their _max keys
//    raised if the estimate exceeds them), viscous_nm_s_rad, coulomb_nm;
//  arm2 base: the base parameters do not fix m1 and m2 (nor the payload
//    split): those stay as in the file (payload 0) and com_distance_m,
//    inertia_com_kgm2 follow from MX2 = m2 lg2, ZZ2 = J2 + m2 lg2^2,
//    MX1R = m1 lg1 + m2 l1, ZZ1R = J1 + m1 lg1^2 + m2 l1^2: the same dynamics;
//  serial base: theta = theta_file + pinv(map) (beta - map theta_file), the
//    smallest change of the file's standard parameters that gives the
//    identified base parameters, then m, COM, I about the COM, Jm = Ia / G^2
//    and the friction motor side (B = fv / G^2, Tc = fc / |G|);
//  tendon: spring_stiffness_n_m, pivot_viscous_nm_s_rad.
// `theta` (optional, base mode): the full standard parameters of the fit
// (--consistent) written instead of the smallest change (arm2: its masses).
RobotFileUpdate robot_file_update(const IdentModel& m, const Parametrization& p, const Eigen::VectorXd& x,
                                  const Eigen::VectorXd* theta = nullptr);

// Replaces `key = value` lines (keeps a trailing comment), appends missing keys.
std::string rewrite_robot_file(const std::string& text, const RobotFileUpdate& u, const std::string& header);

struct ReportInput {
  std::string tool_version = "rcs-ident 1";
  std::string robot_file, log, validation_log;
  const IdentModel* model = nullptr;
  const Parametrization* par = nullptr;
  const Estimate* est = nullptr;
  const RunLog* run = nullptr;
  const Samples* samples = nullptr;
  const Validation* validation = nullptr;  // may be null
  double cutoff_hz = 0;
  int decimate = 0;
  std::string loss, torque_source;
  double read_s = 0, total_s = 0;
  std::vector<std::string> notes;
};
std::string report_text(const ReportInput& r);
std::string report_json(const ReportInput& r);

void write_text_file(const std::string& path, const std::string& text);
std::string read_text_file(const std::string& path);

}  // namespace rcs_ident
