#include "rcs_ident/screen.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "rcs/controller_status_t.hpp"
#include "rcs_ident/lcm_log.hpp"

namespace rcs_ident {

namespace {

// First fault on the status channel: (plant time, reason), or t < 0.
std::pair<double, std::string> first_fault(const uint8_t* data, std::size_t size, const std::string& name,
                                           const std::string& channel) {
  const LogContents log = parse_lcm_log(data, size, name);
  for (const LogEvent& e : log.events) {
    if (e.channel != channel) continue;
    rcs::controller_status_t s{};
    if (s.decode(data + e.data_offset, 0, static_cast<int>(e.data_size)) < 0)
      throw std::runtime_error(name + ": malformed rcs.controller_status_t on " + channel + " (event " +
                               std::to_string(e.event_number) + ")");
    if (s.state == rcs::controller_status_t::STATE_FAULT) return {s.t_us * 1e-6, s.fault_reason};
  }
  return {-1.0, ""};
}

Eigen::VectorXd torque_limits(const IdentModel& m) {
  if (m.kind() == ModelKind::Arm2) return Eigen::Vector2d(m.arm2.tau_max[0], m.arm2.tau_max[1]);
  if (m.kind() == ModelKind::Serial && m.serial.tau_max.size() == m.n()) return m.serial.tau_max;
  return Eigen::VectorXd();  // none (tendon robot: tensions, clipped by the firmware's [f_min, f_max])
}

Segment slice(const Segment& s, long a, long b) {  // [a, b)
  Segment o;
  o.seq0 = s.seq0 + a;
  o.t = s.t.segment(a, b - a);
  o.q = s.q.middleRows(a, b - a);
  o.tau = s.tau.middleRows(a, b - a);
  return o;
}

}  // namespace

ScreenResult screen_run(RunLog* run, const IdentModel& m, const uint8_t* data, std::size_t size,
                        const ScreenOptions& opt) {
  ScreenResult r;
  char b[400];
  // 1. Controller fault.
  const auto fault = first_fault(data, size, run->name, opt.status_channel);
  if (fault.first >= 0) {
    r.fault_t_s = fault.first;
    r.fault_reason = fault.second;
    std::vector<Segment> kept;
    long cut = 0;
    for (const Segment& s : run->segments) {
      long k = 0;
      while (k < s.t.size() && s.t(k) < fault.first) ++k;
      cut += s.t.size() - k;
      if (k >= 2) kept.push_back(k == s.t.size() ? s : slice(s, 0, k));
    }
    run->segments = std::move(kept);
    r.cut_states += cut;
    std::snprintf(b, sizeof b, "controller fault '%s' at t = %.3f s: the %ld states from then on cut",
                  fault.second.c_str(), fault.first, cut);
    r.cuts.push_back(b);
    if (run->segments.empty()) throw std::runtime_error(run->name + ": refused: controller fault '" + fault.second +
                                                        "' before the run had two states");
  }
  // 2. Torque saturation.
  const Eigen::VectorXd lim = torque_limits(m);
  if (lim.size() == m.n() && !run->tensions && (lim.array() > 0).all()) {
    const long guard = std::max(1L, std::lround(opt.guard_s / run->dt));
    std::vector<Segment> kept;
    long total = 0, pieces_cut = 0;
    for (const Segment& s : run->segments) {
      const long N = s.t.size();
      total += N;
      std::vector<char> bad(N, 0);
      long nsat = 0;
      for (long i = 0; i < N; ++i) {
        bool sat = false;
        for (int j = 0; j < m.n(); ++j) sat = sat || std::abs(s.tau(i, j)) >= (1 - opt.sat_margin) * lim(j);
        if (!sat) continue;
        ++nsat;
        for (long k = std::max(0L, i - guard); k < std::min(N, i + guard + 1); ++k) bad[k] = 1;
      }
      r.saturated_states += nsat;
      if (nsat == 0) {
        kept.push_back(s);
        continue;
      }
      long i = 0;
      while (i < N) {
        while (i < N && bad[i]) {
          ++r.cut_states;
          ++i;
        }
        const long a = i;
        while (i < N && !bad[i]) ++i;
        if (i - a >= 2) kept.push_back(slice(s, a, i));
      }
      ++pieces_cut;
    }
    if (r.saturated_states > 0) {
      const double share = static_cast<double>(r.saturated_states) / std::max(1L, total);
      if (share > opt.max_saturated_share) {
        std::snprintf(b, sizeof b,
                      "%s: refused: the torque is at its limit (tau_max_nm) in %.0f %% of the states (more than %.0f %%): "
                      "an excitation within the drive limits is needed",
                      run->name.c_str(), 100 * share, 100 * opt.max_saturated_share);
        throw std::runtime_error(b);
      }
      std::snprintf(b, sizeof b,
                    "torque saturation (|tau| >= %.1f %% of tau_max_nm) in %ld states: cut with %.3f s either side, "
                    "%zu clean pieces kept",
                    100 * (1 - opt.sat_margin), r.saturated_states, opt.guard_s, kept.size());
      r.cuts.push_back(b);
      run->segments = std::move(kept);
      if (run->segments.empty()) throw std::runtime_error(run->name + ": refused: no clean piece left after the torque saturation cuts");
    }
  }
  return r;
}

}  // namespace rcs_ident
