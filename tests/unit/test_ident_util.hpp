// Helpers of the identification tests: a truth robot file (a robot file of
// host/robots/ with some keys' values replaced), and the whole pipeline of
// rcs-ident identify run in-process on LCM log bytes.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <map>
#include <string>

#include "rcs_ident/excitation.hpp"
#include "rcs_ident/identify.hpp"
#include "rcs_ident/output.hpp"
#include "rcs_ident/signals.hpp"
#include "rcs_ident/synth.hpp"

namespace ident_test {

inline std::string robots() { return std::string(RCS_SOURCE_DIR) + "/host/robots/"; }
inline std::string excitations() { return std::string(RCS_SOURCE_DIR) + "/identification/excitations/"; }

inline std::string temp_path(const std::string& name) {
  return "/tmp/rcs_ident_test_" + std::to_string(getpid()) + "_" + name;
}

// Writes `base` (a robot file of host/robots/) with the given keys replaced.
inline std::string truth_file(const std::string& base, const std::map<std::string, std::string>& values,
                              const std::string& name) {
  rcs_ident::RobotFileUpdate u;
  u.values = values;
  const std::string text = rcs_ident::rewrite_robot_file(rcs_ident::read_text_file(robots() + base), u, "test truth");
  const std::string path = temp_path(name);
  rcs_ident::write_text_file(path, text);
  return path;
}

struct Fit {
  rcs_ident::RunLog run;
  rcs_ident::Samples samples;
  rcs_ident::Estimate est;
};

inline rcs_ident::Samples samples_of(const rcs_ident::IdentModel& m, const std::vector<uint8_t>& log) {
  rcs_ident::ReadOptions ro;
  rcs_ident::FilterOptions fo;
  m.configure(&ro, &fo);
  const rcs_ident::RunLog run = rcs_ident::read_run(log.data(), log.size(), "synthetic", m.n(), ro);
  return rcs_ident::process_run(run, fo);
}

inline Fit fit(const rcs_ident::IdentModel& m, const rcs_ident::Parametrization& p, const std::vector<uint8_t>& log,
               rcs_ident::SolveOptions so = {}) {
  Fit f;
  rcs_ident::ReadOptions ro;
  rcs_ident::FilterOptions fo;
  m.configure(&ro, &fo);
  f.run = rcs_ident::read_run(log.data(), log.size(), "synthetic", m.n(), ro);
  f.samples = rcs_ident::process_run(f.run, fo);
  so.threads = 1;
  f.est = rcs_ident::identify(m, p, f.samples, so);
  return f;
}

}  // namespace ident_test
