#include "start.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <exception>

namespace rcs_sim {

namespace {

using rcs::VecN;

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

// q(0) from the options: "" or the reason it cannot be had.
std::string start_q(const Options& o, const Plant& plant, VecN* q0) {
  const int n = plant.n();
  *q0 = VecN::Zero(n);
  if (o.have_q0) {
    if (static_cast<int>(o.q0.size()) != n)
      return format("--q0 has %zu values; %s has %d joints", o.q0.size(), plant.robot().c_str(), n);
    for (int i = 0; i < n; ++i) (*q0)(i) = o.q0[i];
  } else if (!o.start_pose.empty()) {
    if (!plant.pose(o.start_pose, q0))
      return format("--start-pose %s: %s has no such pose", o.start_pose.c_str(), plant.robot().c_str());
  } else if (plant.tendon_driven() && !o.have_xy) {
    *q0 = VecN::Zero(n);  // the tendon robot's rest configuration
  } else if (!plant.from_xy(o.xy[0], o.xy[1], o.elbow_pos, q0)) {
    if (o.have_xy || n == 2) return format("--start-xy %g,%g is out of the arm's reach", o.xy[0], o.xy[1]);
    return "give the start: --q0 or --start-pose NAME";
  }
  return "";
}

std::string start_qd(const Options& o, const Plant& plant, VecN* qd0) {
  const int n = plant.n();
  *qd0 = VecN::Zero(n);
  if (!o.have_qd0) return "";
  if (static_cast<int>(o.qd0.size()) != n)
    return format("--qd0 has %zu values; %s has %d joints", o.qd0.size(), plant.robot().c_str(), n);
  for (int i = 0; i < n; ++i) (*qd0)(i) = o.qd0[i];
  return "";
}

std::string within_limits(const Plant& plant, const VecN& q0, const VecN& qd0) {
  const VecN qmin = plant.q_min(), qmax = plant.q_max(), qdmax = plant.qd_max();
  for (int i = 0; i < plant.n(); ++i) {
    if (q0(i) < qmin(i) || q0(i) > qmax(i))
      return format("initial q%d = %g rad is outside [%g, %g] of the robot file", i + 1, q0(i), qmin(i), qmax(i));
    if (std::abs(qd0(i)) > qdmax(i))
      return format("--qd0: |qd%d| = %g rad/s exceeds qd_max %g", i + 1, qd0(i), qdmax(i));
  }
  return "";
}

}  // namespace

int make_run_plant(const Options& o, std::unique_ptr<Plant>* plant, VecN* q0, VecN* qd0, std::string* why) {
  try {
    *plant = make_plant(o.robot, o.plant);
    SensorModel check(o.sensor, (*plant)->n());  // the per-joint counts against the robot
  } catch (const OptionError& e) {
    *why = std::string(e.what()) + " (see --help)";
    return kUsage;
  } catch (const std::exception& e) {
    *why = std::string("robot file: ") + e.what();
    return kUsage;
  }
  *why = start_q(o, **plant, q0);
  if (why->empty()) *why = start_qd(o, **plant, qd0);
  if (why->empty()) *why = within_limits(**plant, *q0, *qd0);
  return why->empty() ? kOk : kUsage;
}

}  // namespace rcs_sim
