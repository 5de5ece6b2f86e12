#include "rcs_ident/replay.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>
#include <thread>

#include "rcs_ident/lcm_log.hpp"
#include "rcs_ident/signals.hpp"

namespace rcs_ident {

namespace {

// fork + exec with stdout to /dev/null and stderr to `err`; `lower`: nice 10
// (as host/tools/scenario.py runs lockstep programs below the logger).
pid_t spawn(const std::vector<std::string>& argv, const std::string& url, const std::string& err, bool lower) {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    if (lower && nice(10) == -1) {}
    setenv("LCM_DEFAULT_URL", url.c_str(), 1);
    FILE* n = std::freopen("/dev/null", "w", stdout);
    FILE* e = std::freopen(err.c_str(), "w", stderr);
    (void)n;
    (void)e;
    std::vector<char*> a;
    for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    std::fprintf(stderr, "cannot run %s\n", a[0]);
    _exit(127);
  }
  return pid;
}

int wait_for(pid_t pid) {
  int st = 0;
  if (waitpid(pid, &st, 0) < 0) return -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

}  // namespace

void replay(const ReplayOptions& o) {
  const std::string url = o.lcm_url.empty()
                              ? "udpm://239.255.76.67:" + std::to_string(7700 + (getpid() * 37 + 4001) % 8000) +
                                    "?ttl=0&recv_buf_size=4194304"
                              : o.lcm_url;
  const std::string dur = std::to_string(o.duration_s);
  std::remove(o.log_path.c_str());
  const std::string lerr = o.log_path + ".logger.err", ferr = o.log_path + ".fw.err", serr = o.log_path + ".sim.err";
  const pid_t logger = spawn({o.bin_dir + "/rcs-logger", "--quiet", "--lcm-url", url, o.log_path}, url, lerr, false);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::vector<std::string> fw = {o.bin_dir + "/rcs-fw", "--robot", o.fw_robot, "--clock", "lockstep", "--duration",
                                 dur, "--lcm-url", url};
  fw.insert(fw.end(), o.fw_args.begin(), o.fw_args.end());
  std::vector<std::string> sim = {o.bin_dir + "/rcs-sim", "--robot", o.plant_robot, "--clock", "lockstep",
                                  "--duration", dur, "--lcm-url", url};
  sim.insert(sim.end(), o.sim_args.begin(), o.sim_args.end());
  const pid_t f = spawn(fw, url, ferr, true);
  const pid_t s = spawn(sim, url, serr, true);  // rcs-sim waits for the firmware's CTRL_CONFIG
  const int src = wait_for(s);
  if (src != 0) kill(f, SIGTERM);
  const int frc = wait_for(f);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the logger flushes every 100 ms
  kill(logger, SIGINT);
  wait_for(logger);
  if (src != 0) throw std::runtime_error("replay against " + o.plant_robot + ": rcs-sim exit " + std::to_string(src) + ": " + last_line(serr));
  if (frc != 0) throw std::runtime_error("replay against " + o.plant_robot + ": rcs-fw exit " + std::to_string(frc) + ": " + last_line(ferr));
  for (const std::string& p : {lerr, ferr, serr}) std::remove(p.c_str());
}

ReplayComparison compare_runs(const std::string& reference_log, const std::string& replay_log, int n) {
  ReadOptions ro;
  ro.state_channel = "ARM_TRUTH";
  const RunLog a = read_run_file(reference_log, n, ro), b = read_run_file(replay_log, n, ro);
  struct Row {
    double t;
    Eigen::VectorXd q, tau;
  };
  std::map<int64_t, Row> rb;
  for (const Segment& s : b.segments)
    for (long i = 0; i < s.t.size(); ++i) rb[s.seq0 + i] = {s.t(i), s.q.row(i).transpose(), s.tau.row(i).transpose()};
  std::vector<double> t;
  std::vector<Eigen::VectorXd> qa, qb, ta, tb;
  for (const Segment& s : a.segments)
    for (long i = 0; i < s.t.size(); ++i) {
      auto it = rb.find(s.seq0 + i);
      if (it == rb.end()) continue;
      t.push_back(s.t(i));
      qa.push_back(s.q.row(i).transpose());
      ta.push_back(s.tau.row(i).transpose());
      qb.push_back(it->second.q);
      tb.push_back(it->second.tau);
    }
  if (t.size() < 10)
    throw std::runtime_error(replay_log + ": only " + std::to_string(t.size()) + " states in common with " + reference_log);
  ReplayComparison c;
  const long N = static_cast<long>(t.size());
  c.matched = N;
  c.t = Eigen::Map<Eigen::VectorXd>(t.data(), N);
  c.q_ref.resize(N, n);
  c.q.resize(N, n);
  c.tau_ref.resize(N, n);
  c.tau.resize(N, n);
  for (long i = 0; i < N; ++i) {
    c.q_ref.row(i) = qa[i].transpose();
    c.q.row(i) = qb[i].transpose();
    c.tau_ref.row(i) = ta[i].transpose();
    c.tau.row(i) = tb[i].transpose();
  }
  const Eigen::MatrixXd dq = c.q - c.q_ref, dt = c.tau - c.tau_ref;
  c.q_rms = (dq.colwise().squaredNorm() / N).cwiseSqrt().transpose();
  c.tau_rms = (dt.colwise().squaredNorm() / N).cwiseSqrt().transpose();
  c.q_max = dq.cwiseAbs().colwise().maxCoeff().transpose();
  c.tau_max = dt.cwiseAbs().colwise().maxCoeff().transpose();
  return c;
}

}  // namespace rcs_ident
