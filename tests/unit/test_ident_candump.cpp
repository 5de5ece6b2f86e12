// The CAN-bus reader of rcs-ident (rcs_ident/candump.hpp) on frames packed by
// hand here (little-endian bit fields written bit by bit from rcs.dbc's
// layout: ARM2_STATE_FD_2J COUNTER 0|16, Q_1 16|24, Q_2 60|24 signed x 1e-5 rad;
// ARM2_CMD_FD TAU_1 16|16, TAU_2 32|16 signed x 0.01 N m): the values come
// back at the DBC's resolution, state k is paired with the command answering
// state k-1, a state without an answer splits the run; bad lines are errors.
// A few ms.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "rcs_ident/candump.hpp"
#include "test_ident_util.hpp"

using namespace rcs_ident;

namespace {

void put(std::vector<uint8_t>& d, int start, int len, long raw) {
  const uint64_t u = static_cast<uint64_t>(raw) & ((uint64_t(1) << len) - 1);
  for (int b = 0; b < len; ++b)
    if ((u >> b) & 1) d[static_cast<std::size_t>((start + b) / 8)] |= static_cast<uint8_t>(1u << ((start + b) % 8));
}

std::string hex(const std::vector<uint8_t>& d) {
  std::string s;
  char c[3];
  for (uint8_t b : d) {
    std::snprintf(c, sizeof c, "%02X", b);
    s += c;
  }
  return s;
}

std::string state_line(double t, double q1, double q2, long counter = 0) {
  std::vector<uint8_t> d(16, 0);
  put(d, 0, 16, counter);
  put(d, 16, 24, std::lround(q1 / 1e-5));
  put(d, 60, 24, std::lround(q2 / 1e-5));
  char b[200];
  std::snprintf(b, sizeof b, "(%.6f) vcan0 152##1%s\n", t, hex(d).c_str());  // 338 = 0x152, FD
  return b;
}

std::string cmd_line(double t, double tau1, double tau2) {
  std::vector<uint8_t> d(6, 0);
  put(d, 16, 16, std::lround(tau1 / 0.01));
  put(d, 32, 16, std::lround(tau2 / 0.01));
  char b[200];
  std::snprintf(b, sizeof b, "(%.6f) vcan0 140##1%s\n", t, hex(d).c_str());  // 320 = 0x140
  return b;
}

}  // namespace

TEST(Candump, StateAndCommandFramesDecodeAndAlign) {
  const std::string path = ident_test::temp_path("can.log");
  {
    std::ofstream f(path);
    for (int k = 0; k < 8; ++k) {
      f << state_line(k * 1e-3, -1.234564 + k * 0.01, 0.5 + k * 0.02, k);
      if (k != 3) f << cmd_line(k * 1e-3 + 2e-4, -12.3456 + k, 0.04 * k);
      f << "(0.0) vcan0 7FF#00\n";  // another node's frame: ignored
    }
  }
  const RunLog r = read_candump(path, std::string(RCS_SOURCE_DIR) + "/firmware/can/rcs.dbc", "arm2", 2);
  EXPECT_EQ(r.states, 8);
  // States 1..7 with the answer to the previous one; state 3 has none: states 1-3 and 5-7.
  ASSERT_EQ(r.segments.size(), 2u);
  ASSERT_EQ(r.gaps.size(), 1u);
  const Segment& a = r.segments[0];
  ASSERT_EQ(a.t.size(), 3);
  EXPECT_NEAR(a.q(0, 0), -1.23456 + 0.01, 1e-12);  // rounded to 1e-5 rad
  EXPECT_NEAR(a.q(0, 1), 0.52, 1e-12);
  EXPECT_NEAR(a.tau(0, 0), -12.35, 1e-12);           // the command answering state 0, at 0.01 N m
  EXPECT_NEAR(a.tau(2, 1), 0.08, 1e-12);
  EXPECT_NEAR(a.t(1), 2e-3, 1e-15);
  EXPECT_EQ(r.segments[1].seq0, 5);
  std::remove(path.c_str());
}

TEST(Candump, BadInputIsAnError) {
  const std::string dbc = std::string(RCS_SOURCE_DIR) + "/firmware/can/rcs.dbc";
  const std::string path = ident_test::temp_path("bad.log");
  {
    std::ofstream f(path);
    f << "not a candump line\n";
  }
  EXPECT_THROW(read_candump(path, dbc, "arm2", 2), std::runtime_error);
  {
    std::ofstream f(path);
    f << state_line(0, 0, 0);
  }
  EXPECT_THROW(read_candump(path, dbc, "arm2", 2), std::runtime_error);  // too short
  const std::string bad_dbc = ident_test::temp_path("big_endian.dbc");
  {
    std::ofstream f(bad_dbc);
    f << "BO_ 1 X: 8 N\n SG_ A : 0|8@0+ (1,0) [0|1] \"\" N\n";
  }
  EXPECT_THROW(read_candump(path, bad_dbc, "arm2", 2), std::runtime_error);
  std::remove(bad_dbc.c_str());
  std::remove(path.c_str());
}
