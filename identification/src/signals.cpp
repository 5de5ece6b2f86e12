#include "rcs_ident/signals.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "rcs/arm_command_t.hpp"
#include "rcs/arm_state_t.hpp"
#include "rcs/tendon_command_t.hpp"
#include "rcs_ident/lcm_log.hpp"

namespace rcs_ident {

namespace {

int64_t fingerprint(const uint8_t* p, std::size_t size) {
  if (size < 8) return 0;
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return static_cast<int64_t>(v);
}

template <class Msg>
Msg decode(const uint8_t* base, const LogEvent& ev, const std::string& name, const char* type) {
  const uint8_t* p = base + ev.data_offset;
  if (fingerprint(p, ev.data_size) != Msg::getHash())
    throw std::runtime_error(name + ": wrong type fingerprint on channel " + ev.channel + " (event " +
                             std::to_string(ev.event_number) + "): not rcs." + type);
  Msg m{};
  if (m.decode(p, 0, static_cast<int>(ev.data_size)) < 0)
    throw std::runtime_error(name + ": malformed rcs." + type + " on channel " + ev.channel + " (event " +
                             std::to_string(ev.event_number) + ", " + std::to_string(ev.data_size) + " bytes)");
  return m;
}

}  // namespace

RunLog read_run(const uint8_t* data, std::size_t size, const std::string& name, int n, const ReadOptions& opt) {
  if (opt.torque_source != "state" && opt.torque_source != "command" && opt.torque_source != "tension")
    throw std::invalid_argument("torque source must be state, command or tension, not '" + opt.torque_source + "'");
  const LogContents log = parse_lcm_log(data, size, name);
  RunLog run;
  run.name = name;
  run.n = n;
  run.event_number_gaps = static_cast<long>(log.event_number_gaps.size());
  std::set<std::string> chans;
  for (const LogEvent& e : log.events) chans.insert(e.channel);
  run.channels.assign(chans.begin(), chans.end());
  auto missing = [&](const std::string& ch) {
    std::string present;
    for (const std::string& c : run.channels) present += (present.empty() ? "" : ", ") + c;
    return std::runtime_error(name + ": channel " + ch + " not in the log (channels present: " +
                              (present.empty() ? "none" : present) + ")");
  };
  if (!chans.count(opt.state_channel)) throw missing(opt.state_channel);
  const bool tension = opt.torque_source == "tension";
  const bool from_cmd = opt.torque_source == "command" || tension;
  run.tensions = tension;
  if (from_cmd && !chans.count(opt.command_channel)) throw missing(opt.command_channel);

  struct S {
    double t;
    Eigen::VectorXd q, tau;
  };
  std::map<int64_t, S> states;
  std::map<int64_t, Eigen::VectorXd> cmds;  // by state_seq
  for (const LogEvent& e : log.events) {
    if (e.channel == opt.state_channel) {
      const rcs::arm_state_t s = decode<rcs::arm_state_t>(data, e, name, "arm_state_t");
      if (s.num_joints != n)
        throw std::runtime_error(name + ": " + e.channel + " has num_joints = " + std::to_string(s.num_joints) +
                                 ", the robot has " + std::to_string(n) + " joints (wrong robot file or log?)");
      ++run.states;
      if (states.count(s.seq)) {
        ++run.duplicates;
        continue;
      }
      S st{s.t_us * 1e-6, Eigen::Map<const Eigen::VectorXd>(s.q_rad, n),
           Eigen::Map<const Eigen::VectorXd>(s.tau_applied_nm, n)};
      if (!st.q.allFinite() || !st.tau.allFinite() || !std::isfinite(st.t))
        throw std::runtime_error(name + ": non-finite values in " + e.channel + " seq " + std::to_string(s.seq));
      states.emplace(s.seq, std::move(st));
    } else if (tension && e.channel == opt.command_channel) {
      const rcs::tendon_command_t c = decode<rcs::tendon_command_t>(data, e, name, "tendon_command_t");
      if (c.num_tendons != 2)
        throw std::runtime_error(name + ": " + e.channel + " has num_tendons = " + std::to_string(c.num_tendons) +
                                 ", the X-joint robot has 2");
      const Eigen::Vector2d f(c.tension_n[0], c.tension_n[1]);
      if (!f.allFinite()) throw std::runtime_error(name + ": non-finite tension in " + e.channel);
      cmds[c.state_seq] = f;
    } else if (from_cmd && e.channel == opt.command_channel) {
      const rcs::arm_command_t c = decode<rcs::arm_command_t>(data, e, name, "arm_command_t");
      if (c.num_joints != n)
        throw std::runtime_error(name + ": " + e.channel + " has num_joints = " + std::to_string(c.num_joints) +
                                 ", the robot has " + std::to_string(n));
      const Eigen::VectorXd tau = Eigen::Map<const Eigen::VectorXd>(c.tau_nm, n);
      if (!tau.allFinite()) throw std::runtime_error(name + ": non-finite torque in " + e.channel);
      cmds[c.state_seq] = tau;  // the newest answer to a state is the one held
    }
  }
  if (states.size() < 3) throw std::runtime_error(name + ": only " + std::to_string(states.size()) + " states on " +
                                                  opt.state_channel + ": too short a run");
  // Median sample period.
  std::vector<double> dts;
  for (auto it = states.begin(), nx = std::next(it); nx != states.end(); ++it, ++nx)
    if (nx->first == it->first + 1) dts.push_back(nx->second.t - it->second.t);
  if (dts.empty()) throw std::runtime_error(name + ": no two consecutive states (seq) in the log");
  std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
  run.dt = dts[dts.size() / 2];
  if (!(run.dt > 0)) throw std::runtime_error(name + ": state times do not increase");

  // Segments of consecutive seq (with, for the command source, the command
  // answering the previous state).
  std::vector<std::pair<int64_t, const S*>> seg;
  auto flush = [&]() {
    if (seg.size() >= 2) {
      Segment s;
      s.seq0 = seg.front().first;
      const long N = static_cast<long>(seg.size());
      s.t.resize(N);
      s.q.resize(N, n);
      s.tau.resize(N, tension ? 2 : n);
      for (long i = 0; i < N; ++i) {
        s.t(i) = seg[i].second->t;
        s.q.row(i) = seg[i].second->q.transpose();
        s.tau.row(i) = (from_cmd ? cmds.at(seg[i].first - 1) : seg[i].second->tau).transpose();
      }
      run.segments.push_back(std::move(s));
    }
    seg.clear();
  };
  int64_t prev = 0;
  double prev_t = 0;
  bool first = true;
  for (const auto& kv : states) {
    const bool has_torque = !from_cmd || cmds.count(kv.first - 1);
    if (!first && (kv.first != prev + 1 || !has_torque)) {
      run.gaps.push_back({prev, kv.first, prev_t, kv.second.t});
      flush();
    }
    if (has_torque) seg.emplace_back(kv.first, &kv.second);
    prev = kv.first;
    prev_t = kv.second.t;
    first = false;
  }
  flush();
  return run;
}

RunLog read_run_file(const std::string& path, int n, const ReadOptions& opt) {
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  return read_run(bytes.data(), bytes.size(), path, n, opt);
}

Eigen::MatrixXd filtfilt_butter4(const Eigen::MatrixXd& x, double fc, double fs) {
  if (!(fc > 0 && fc < 0.5 * fs)) throw std::invalid_argument("filter cutoff must be in (0, fs/2)");
  // Two biquad sections of the 4th-order Butterworth, Q = 1 / (2 cos(pi/8)), 1 / (2 cos(3 pi/8)).
  struct Biquad {
    double b0, b1, b2, a1, a2;
  };
  Biquad sec[2];
  const double K = std::tan(M_PI * fc / fs);
  for (int i = 0; i < 2; ++i) {
    const double Q = 1.0 / (2.0 * std::cos(M_PI * (2 * i + 1) / 8.0));
    const double norm = 1.0 / (1.0 + K / Q + K * K);
    sec[i].b0 = K * K * norm;
    sec[i].b1 = 2 * sec[i].b0;
    sec[i].b2 = sec[i].b0;
    sec[i].a1 = 2 * (K * K - 1) * norm;
    sec[i].a2 = (1 - K / Q + K * K) * norm;
  }
  const long N = x.rows();
  const long pad = std::min<long>(N - 1, static_cast<long>(std::ceil(3.0 * fs / fc)));
  Eigen::MatrixXd y(N, x.cols());
  std::vector<double> ext(static_cast<std::size_t>(N + 2 * pad));
  for (long c = 0; c < x.cols(); ++c) {
    // Odd reflection about the end points keeps value and slope continuous.
    for (long i = 0; i < pad; ++i) ext[i] = 2 * x(0, c) - x(pad - i, c);
    for (long i = 0; i < N; ++i) ext[pad + i] = x(i, c);
    for (long i = 0; i < pad; ++i) ext[pad + N + i] = 2 * x(N - 1, c) - x(N - 2 - i, c);
    for (int dir = 0; dir < 2; ++dir) {
      for (const Biquad& f : sec) {
        // Direct form II transposed, started in the steady state of the first input (DC gain 1).
        const double x0 = ext.front();
        double z1 = (1 - f.b0) * x0, z2 = (f.b2 - f.a2) * x0;
        for (double& v : ext) {
          const double in = v, out = f.b0 * in + z1;
          z1 = f.b1 * in - f.a1 * out + z2;
          z2 = f.b2 * in - f.a2 * out;
          v = out;
        }
      }
      std::reverse(ext.begin(), ext.end());
    }
    for (long i = 0; i < N; ++i) y(i, c) = ext[pad + i];
  }
  return y;
}

Samples process_run(const RunLog& run, const FilterOptions& opt) {
  const double fs = 1.0 / run.dt, fc = opt.cutoff_hz;
  if (!(fc > 0 && fc < 0.25 * fs))
    throw std::invalid_argument("--cutoff-hz must be in (0, fs/4) = (0, " + std::to_string(0.25 * fs) + ")");
  const int D = opt.decimate > 0 ? opt.decimate : std::max(1, static_cast<int>(std::floor(fs / (2 * fc))));
  const long edge = static_cast<long>(std::ceil(fs / fc));
  const int n = run.n;
  std::vector<double> t;
  std::vector<Eigen::VectorXd> q, qd, qdd, tau, coul, use;
  const double guard = opt.reversal_guard_s < 0 ? 1.0 / fc : opt.reversal_guard_s;
  Samples out;
  const double dt = run.dt;
  for (const Segment& s : run.segments) {
    const long N = s.q.rows();
    if (N < 2 * edge + 3 * D + 2) {
      ++out.segments_dropped;
      continue;
    }
    ++out.segments_used;
    // Torque centred on t_k: mean of the holds over [t_{k-1}, t_k] and [t_k, t_{k+1}].
    const Eigen::MatrixXd qf = filtfilt_butter4(s.q.topRows(N - 1), fc, fs);
    Eigen::MatrixXd tc(N - 1, n);
    if (run.tensions && !opt.input_torque) throw std::invalid_argument("torque source tension needs the model's Z(q)");
    for (long k = 0; k + 1 < N; ++k) {
      const Eigen::VectorXd u = 0.5 * (s.tau.row(k) + s.tau.row(k + 1)).transpose();
      tc.row(k) = (run.tensions ? opt.input_torque(qf.row(k).transpose(), u) : u).transpose();
    }
    const Eigen::MatrixXd tf = filtfilt_butter4(tc, fc, fs);
    Eigen::MatrixXd sw = Eigen::MatrixXd::Zero(N - 1, 4 * n);
    for (long k = 1; k + 1 < N - 1; ++k)
      for (int j = 0; j < n; ++j) {
        const double v = (qf(k + 1, j) - qf(k - 1, j)) / (2 * dt), th = std::tanh(v / opt.coulomb_vel_scale);
        sw(k, 4 * j) = th;
        sw(k, 4 * j + 1) = std::max(th, 0.0);
        sw(k, 4 * j + 2) = std::max(-th, 0.0);
        if (opt.stribeck_vel > 0) sw(k, 4 * j + 3) = std::exp(-(v / opt.stribeck_vel) * (v / opt.stribeck_vel)) * th;
      }
    sw.row(0) = sw.row(1);
    sw.row(N - 2) = sw.row(N - 3);
    const Eigen::MatrixXd swf = filtfilt_butter4(sw, fc, fs);
    // Distance (in samples) to the nearest velocity reversal of each joint.
    const long g = static_cast<long>(std::ceil(guard * fs));
    Eigen::MatrixXi near = Eigen::MatrixXi::Zero(N - 1, n);
    if (g > 0)
      for (int j = 0; j < n; ++j)
        for (long k = 2; k + 1 < N - 1; ++k)
          if ((qf(k + 1, j) - qf(k - 1, j)) * (qf(k, j) - qf(k - 2, j)) <= 0)
            for (long i = std::max(0L, k - g); i < std::min(N - 1, k + g + 1); ++i) near(i, j) = 1;
    for (long k = edge; k < N - 1 - edge; k += D) {
      t.push_back(s.t(k));
      q.push_back(qf.row(k).transpose());
      qd.push_back(((qf.row(k + 1) - qf.row(k - 1)) / (2 * dt)).transpose());
      qdd.push_back(((qf.row(k + 1) - 2 * qf.row(k) + qf.row(k - 1)) / (dt * dt)).transpose());
      tau.push_back(tf.row(k).transpose());
      coul.push_back(swf.row(k).transpose());
      Eigen::VectorXd u(n);
      for (int j = 0; j < n; ++j) u(j) = near(k, j) ? 0.0 : 1.0;
      out.rows_masked += static_cast<long>(n - u.sum());
      use.push_back(u);
    }
    out.duration_s += (N - 1 - 2 * edge) * dt;
  }
  if (t.empty()) {
    throw std::runtime_error(run.name + ": run too short: no gap-free segment longer than " +
                             std::to_string(((2 * edge + 3 * D + 2) * dt)) + " s (" +
                             std::to_string(run.segments.size()) + " segments, " + std::to_string(run.gaps.size()) +
                             " gaps)");
  }
  const long M = static_cast<long>(t.size());
  out.t.resize(M);
  out.q.resize(M, n);
  out.qd.resize(M, n);
  out.qdd.resize(M, n);
  out.tau.resize(M, n);
  out.coulomb.resize(M, 4 * n);
  out.use.resize(M, n);
  for (long i = 0; i < M; ++i) {
    out.t(i) = t[i];
    out.q.row(i) = q[i].transpose();
    out.qd.row(i) = qd[i].transpose();
    out.qdd.row(i) = qdd[i].transpose();
    out.tau.row(i) = tau[i].transpose();
    out.coulomb.row(i) = coul[i].transpose();
    out.use.row(i) = use[i].transpose();
  }
  return out;
}

}  // namespace rcs_ident
