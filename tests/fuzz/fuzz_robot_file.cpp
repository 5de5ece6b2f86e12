// fuzz_robot_file: the host's robot-file parser (RobotFile::parse,
// host/src/robot_file.cpp) and the model loaders the simulator and the tools
// build from it (load_arm2, load_serial_link, load_xjoint), then the models'
// dynamics at the middle of the joint range and at the file's poses: the
// loaders accept any finite number, the dynamics are where bad ones bite.
//
// Invariants (abort() on violation; anything else thrown is a crash too):
//  - parse succeeds or throws std::runtime_error("fuzz.robot:LINE: ...");
//  - a parsed file lists each key once, has() it, and exactly one typed
//    accessor (number, vector of its size, string) takes it; numbers finite;
//  - a loader succeeds or throws std::runtime_error / std::invalid_argument;
//  - an accepted model has n in range, q_min < q_max, the file's poses of n
//    values, and its dynamics evaluate without undefined behaviour (UBSan),
//    with results of the right size.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "rcs/arm2.hpp"
#include "rcs/dynamics.hpp"
#include "rcs/kinematics.hpp"
#include "rcs/robot_file.hpp"
#include "rcs/serial_link.hpp"
#include "rcs/tendon.hpp"

#define CHECK(c)                                                                            \
  do {                                                                                      \
    if (!(c)) {                                                                             \
      std::fprintf(stderr, "invariant failed: %s (%s:%d)\n", #c, __FILE__, __LINE__);       \
      std::abort();                                                                         \
    }                                                                                       \
  } while (0)

namespace {

const std::string kName = "fuzz.robot";

bool starts_with(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

void check_file(const rcs::RobotFile& f) {
  for (std::size_t i = 0; i < f.keys().size(); ++i) {
    const std::string& k = f.keys()[i];
    CHECK(f.has(k));
    for (std::size_t j = 0; j < i; ++j) CHECK(f.keys()[j] != k);
    int kinds = 0;
    try {
      CHECK(std::isfinite(f.number(k)));
      ++kinds;
    } catch (const std::runtime_error&) {
    }
    try {
      f.string(k);
      ++kinds;
    } catch (const std::runtime_error&) {
    }
    for (std::size_t n = 1; n <= 64; ++n) {
      try {
        for (double v : f.vector(k, n)) CHECK(std::isfinite(v));
        ++kinds;
        break;
      } catch (const std::runtime_error&) {
      }
    }
    // A list of more than 64 numbers takes none of the sizes tried.
    CHECK(kinds <= 1);
  }
}

void exercise_arm2(const rcs::Arm2Model& a) {
  for (int i = 0; i < 2; ++i) CHECK(a.q_min[i] < a.q_max[i]);
  const Eigen::Vector2d q(0.5 * (a.q_min[0] + a.q_max[0]), 0.5 * (a.q_min[1] + a.q_max[1]));
  const Eigen::Vector2d qd(0.5, -0.5), tau(1.0, -1.0), d(0.0, 0.0);
  rcs::inertia(a, q);
  rcs::bias(a, q, qd);
  rcs::friction(a, qd);
  rcs::fdyn_accel(a, q, qd, tau, d);
  rcs::kinetic_energy(a, q, qd);
  rcs::potential_energy(a, q);
}

void exercise_serial_at(const rcs::SerialLink& m, const rcs::VecN& q) {
  CHECK(q.size() == m.n);
  const rcs::VecN qd = rcs::VecN::Constant(m.n, 0.5), qdd = rcs::VecN::Constant(m.n, -1.0);
  CHECK(rcs::rne(m, q, qd, qdd).size() == m.n);
  CHECK(rcs::inertia(m, q).rows() == m.n);
  rcs::gravload(m, q);
  rcs::coriolis(m, q, qd);
  rcs::fkine(m, q);
  rcs::jacob0(m, q);
  try {
    rcs::accel(m, q, qd, rcs::VecN::Zero(m.n));
  } catch (const std::exception&) {
    // a singular inertia is reported, not a crash
  }
}

void exercise_serial(const rcs::SerialLink& m) {
  CHECK(m.n >= 1 && m.n <= rcs::kMaxJoints);
  const rcs::VecN lo = m.qlim_min(), hi = m.qlim_max();
  CHECK(lo.size() == m.n && hi.size() == m.n);
  for (int i = 0; i < m.n; ++i) CHECK(lo(i) <= hi(i));
  exercise_serial_at(m, 0.5 * (lo + hi));
  for (const auto& p : m.poses) exercise_serial_at(m, p.second);
}

void exercise_xjoint(const rcs::XJointRobot& m) {
  CHECK(m.n >= 2 && m.n <= rcs::kMaxXJoints);
  const rcs::XVec a = rcs::XVec::Constant(m.n, 0.1), ad = rcs::XVec::Constant(m.n, 0.2);
  CHECK(rcs::mass_matrix(m, a).rows() == m.n);
  rcs::coriolis_vector(m, a, ad);
  rcs::spring_term(m, a);
  rcs::tendon_matrix(m, a);
  rcs::friction(m, a, ad);
  rcs::forward_dynamics(m, a, ad, rcs::Tension(10.0, 12.0));
  rcs::energy(m, a, ad);
}

// True if load() returns, false if it refuses the file as documented.
template <class Load>
bool loads(Load&& load) {
  try {
    load();
    return true;
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  rcs::RobotFile f;
  try {
    f = rcs::RobotFile::parse(text, kName);
  } catch (const std::runtime_error& e) {
    CHECK(starts_with(e.what(), kName + ":"));
    return 0;
  }
  check_file(f);
  if (!f.has("model")) return 0;
  std::string model;
  try {
    model = f.string("model");
  } catch (const std::runtime_error&) {
    return 0;
  }
  if (model == "planar2r") {
    rcs::Arm2Model a;
    if (loads([&] { a = rcs::load_arm2(f); })) exercise_arm2(a);
  } else if (model == "serial_dh") {
    rcs::SerialLink m;
    if (loads([&] { m = rcs::load_serial_link(f); })) exercise_serial(m);
    rcs::LoadOptions strict;
    strict.strict_inertia = true;
    if (loads([&] { m = rcs::load_serial_link(f, strict); })) exercise_serial(m);
  } else if (model == "xjoint") {
    rcs::XJointRobot x;
    if (loads([&] { x = rcs::load_xjoint(f); })) exercise_xjoint(x);
  }
  return 0;
}
