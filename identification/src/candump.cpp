#include "rcs_ident/candump.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "rcs/dbc.hpp"
#include "rcs_ident/output.hpp"

namespace rcs_ident {

namespace {

// Joint index (0-based) of a signal: Q_3 -> 2, or Q in message ..._STATE_3.
int joint_of(const std::string& sig, const std::string& base, const std::string& msg) {
  if (sig.rfind(base + "_", 0) == 0) return std::atoi(sig.c_str() + base.size() + 1) - 1;
  if (sig == base) {
    const std::size_t u = msg.rfind('_');
    if (u != std::string::npos && std::isdigit(static_cast<unsigned char>(msg[u + 1]))) return std::atoi(msg.c_str() + u + 1) - 1;
  }
  return -1;
}

}  // namespace

RunLog read_candump(const std::string& path, const std::string& dbc_path, const std::string& robot, int n, double dt) {
  const rcs::Dbc db = rcs::load_dbc(dbc_path);
  std::string prefix;
  for (char c : robot) prefix += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  prefix += "_";
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  RunLog run;
  run.name = path;
  run.n = n;
  run.dt = dt;
  std::vector<Eigen::VectorXd> qs, taus;   // per state k; tau: the command answering it
  std::vector<bool> answered;
  Eigen::VectorXd q(n), tau(n);
  std::vector<bool> qset(n, false), tset(n, false);
  int lineno = 0, frames = 0;
  for (std::string line; std::getline(in, line);) {
    ++lineno;
    if (line.empty()) continue;
    std::istringstream ls(line);
    std::string ts, iface, frame;
    ls >> ts >> iface >> frame;
    const std::size_t h = frame.find('#');
    if (ts.empty() || ts[0] != '(' || h == std::string::npos)
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": not a candump -L line");
    const uint32_t id = static_cast<uint32_t>(std::stoul(frame.substr(0, h), nullptr, 16));
    std::string hex = frame.substr(h + 1);
    if (!hex.empty() && hex[0] == '#') hex = hex.substr(2);  // CAN FD: "##" then one flags nibble
    if (hex.size() % 2) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": odd data length");
    std::vector<uint8_t> data;
    for (std::size_t i = 0; i < hex.size(); i += 2) data.push_back(static_cast<uint8_t>(std::stoul(hex.substr(i, 2), nullptr, 16)));
    const rcs::DbcMessage* mp = db.by_id(id);
    if (!mp || mp->name.rfind(prefix, 0) != 0) continue;
    const rcs::DbcMessage& m = *mp;
    const std::map<std::string, double> values = rcs::dbc_decode(m, data.data(), static_cast<int>(data.size()));
    const bool state = m.name.find("_STATE") != std::string::npos, cmd = m.name.find("_CMD") != std::string::npos;
    ++frames;
    for (const rcs::DbcSignal& s : m.signals) {
      const int j = joint_of(s.name, state ? "Q" : "TAU", m.name);
      if (j < 0 || j >= n) continue;
      const double v = values.at(s.name);
      if (state) {
        q(j) = v;
        qset[j] = true;
      } else if (cmd) {
        tau(j) = v;
        tset[j] = true;
      }
    }
    if (state && std::all_of(qset.begin(), qset.end(), [](bool b) { return b; })) {
      qs.push_back(q);
      taus.push_back(Eigen::VectorXd::Zero(n));
      answered.push_back(false);
      std::fill(qset.begin(), qset.end(), false);
      std::fill(tset.begin(), tset.end(), false);
    }
    if (cmd && !qs.empty() && std::all_of(tset.begin(), tset.end(), [](bool b) { return b; })) {
      taus.back() = tau;
      answered.back() = true;
      std::fill(tset.begin(), tset.end(), false);
    }
  }
  if (qs.size() < 3)
    throw std::runtime_error(path + ": " + std::to_string(qs.size()) + " complete state frame sets of " + robot + " (" +
                             std::to_string(frames) + " frames of its): too short a run, or another robot's bus");
  run.states = static_cast<long>(qs.size());
  // Segments: state k (k >= 1) with the answer to state k-1.
  std::vector<long> idx;
  auto flush = [&]() {
    if (idx.size() >= 2) {
      Segment s;
      s.seq0 = idx.front();
      const long N = static_cast<long>(idx.size());
      s.t.resize(N);
      s.q.resize(N, n);
      s.tau.resize(N, n);
      for (long i = 0; i < N; ++i) {
        s.t(i) = idx[i] * dt;
        s.q.row(i) = qs[idx[i]].transpose();
        s.tau.row(i) = taus[idx[i] - 1].transpose();
      }
      run.segments.push_back(std::move(s));
    }
    idx.clear();
  };
  for (long k = 1; k < static_cast<long>(qs.size()); ++k) {
    if (!answered[k - 1]) {
      if (!idx.empty()) run.gaps.push_back({idx.back(), k, idx.back() * dt, k * dt});
      flush();
      continue;
    }
    idx.push_back(k);
  }
  flush();
  run.channels = {"CAN " + prefix + "*"};
  return run;
}

}  // namespace rcs_ident
