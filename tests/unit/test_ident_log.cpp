// The LCM event-log reader (rcs_ident/lcm_log.hpp) and the run reader
// (rcs_ident/signals.hpp) on good and bad logs, and the speed check:
// rcs-ident identify on a truncated log, a wrong channel, a wrong type
// fingerprint and an empty log exits non-zero with a clear message (popen, as
// a user sees it). The good logs are written by hand here (big-endian header,
// see host/tools/lcmlog.py), independent of LcmLogWriter.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "cli_proc.hpp"
#include "rcs/arm_state_t.hpp"
#include "rcs/tendon_command_t.hpp"
#include "rcs_ident/lcm_log.hpp"
#include "rcs_ident/signals.hpp"
#include "test_ident_util.hpp"

using namespace rcs_ident;
using namespace ident_test;

namespace {

void be(std::vector<uint8_t>& o, uint64_t v, int n) {
  for (int i = n - 1; i >= 0; --i) o.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

void event(std::vector<uint8_t>& o, int64_t num, int64_t t, const std::string& ch, const std::vector<uint8_t>& d) {
  be(o, 0xEDA1DA01u, 4);
  be(o, static_cast<uint64_t>(num), 8);
  be(o, static_cast<uint64_t>(t), 8);
  be(o, ch.size(), 4);
  be(o, d.size(), 4);
  o.insert(o.end(), ch.begin(), ch.end());
  o.insert(o.end(), d.begin(), d.end());
}

template <class Msg>
std::vector<uint8_t> encode(const Msg& m) {
  std::vector<uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

rcs::arm_state_t state(int64_t k, int n) {
  rcs::arm_state_t s{};
  s.seq = k;
  s.t_us = k * 1000;
  s.num_joints = n;
  for (int j = 0; j < n; ++j) {
    s.q_rad[j] = 0.1 * j + 1e-3 * k;
    s.tau_applied_nm[j] = 1.0 + j;
  }
  return s;
}

std::vector<uint8_t> good_log(int states, int n = 2) {
  std::vector<uint8_t> o;
  int64_t num = 0;
  event(o, num++, 0, "LCM_SELF_TEST", {1, 2, 3});
  for (int k = 0; k < states; ++k) event(o, num++, k * 1000, "ARM_STATE", encode(state(k, n)));
  return o;
}

std::string error_of(const std::vector<uint8_t>& log, int n = 2) {
  try {
    read_run(log.data(), log.size(), "x.lcmlog", n);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

void write(const std::string& path, const std::vector<uint8_t>& b) {
  FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_TRUE(f);
  if (!b.empty()) {
    ASSERT_EQ(std::fwrite(b.data(), 1, b.size(), f), b.size());
  }
  std::fclose(f);
}

}  // namespace

TEST(IdentLog, ParsesEventsSkipsSelfTestAndReportsNumberGaps) {
  std::vector<uint8_t> o = good_log(5);
  event(o, 9, 5000, "ARM_STATE", encode(state(5, 2)));  // event numbers 6..8 lost
  const LogContents c = parse_lcm_log(o.data(), o.size());
  EXPECT_EQ(c.events.size(), 6u);
  EXPECT_EQ(c.self_test_skipped, 1);
  ASSERT_EQ(c.event_number_gaps.size(), 1u);
  EXPECT_EQ(c.event_number_gaps[0].first, 5);
  EXPECT_EQ(c.event_number_gaps[0].second, 9);
  EXPECT_EQ(c.events[0].channel, "ARM_STATE");
  EXPECT_EQ(c.events[2].timestamp_us, 2000);
}

TEST(IdentLog, WriterMatchesTheHandWrittenFormat) {
  LcmLogWriter w;
  const uint8_t st[] = {1, 2, 3};
  w.add("LCM_SELF_TEST", 0, st, 3);
  for (int k = 0; k < 4; ++k) w.add_message("ARM_STATE", k * 1000, state(k, 2));
  EXPECT_EQ(w.bytes(), good_log(4));
}

TEST(IdentLog, BadLogsGiveClearErrors) {
  const std::vector<uint8_t> good = good_log(10);
  EXPECT_NE(error_of({}).find("empty log"), std::string::npos);
  std::vector<uint8_t> cut(good.begin(), good.end() - 7);
  EXPECT_NE(error_of(cut).find("truncated last event"), std::string::npos) << error_of(cut);
  std::vector<uint8_t> cut_header(good.begin(), good.begin() + 10);
  EXPECT_NE(error_of(cut_header).find("truncated"), std::string::npos);
  {
    std::vector<uint8_t> b = good;
    const std::size_t second = 28 + 13 + 3;  // after the self-test event
    b[second] = 0x00;
    const std::string e = error_of(b);
    EXPECT_NE(e.find("bad sync word"), std::string::npos) << e;
    EXPECT_NE(e.find("byte 44"), std::string::npos) << e;
  }
  {
    std::vector<uint8_t> b = good;
    b[28 + 13 + 3 + 24] = 0x7F;  // data length of the second event: absurd
    EXPECT_NE(error_of(b).find("absurd lengths"), std::string::npos) << error_of(b);
  }
  // Missing channel, named with the channels present.
  {
    std::vector<uint8_t> o;
    for (int k = 0; k < 5; ++k) event(o, k, k * 1000, "ARM_TRUTH", encode(state(k, 2)));
    const std::string e = error_of(o);
    EXPECT_NE(e.find("channel ARM_STATE not in the log"), std::string::npos) << e;
    EXPECT_NE(e.find("ARM_TRUTH"), std::string::npos) << e;
  }
  // Wrong type on the state channel.
  {
    std::vector<uint8_t> o;
    rcs::tendon_command_t c{};
    c.num_tendons = 2;
    for (int k = 0; k < 5; ++k) event(o, k, k * 1000, "ARM_STATE", encode(c));
    EXPECT_NE(error_of(o).find("wrong type fingerprint on channel ARM_STATE"), std::string::npos) << error_of(o);
  }
  // Right fingerprint, cut message.
  {
    std::vector<uint8_t> o;
    std::vector<uint8_t> m = encode(state(0, 2));
    m.resize(20);
    event(o, 0, 0, "ARM_STATE", m);
    EXPECT_NE(error_of(o).find("malformed rcs.arm_state_t"), std::string::npos) << error_of(o);
  }
  EXPECT_NE(error_of(good, 6).find("num_joints = 2, the robot has 6"), std::string::npos) << error_of(good, 6);
  EXPECT_NE(error_of(good_log(2)).find("too short"), std::string::npos) << error_of(good_log(2));
}

TEST(IdentLog, GapsSplitSegmentsAndRepeatsAreDropped) {
  std::vector<uint8_t> o;
  int64_t num = 0;
  for (int k : {0, 1, 2, 2, 3, 7, 8, 9}) event(o, num++, k * 1000, "ARM_STATE", encode(state(k, 2)));
  const RunLog r = read_run(o.data(), o.size(), "g", 2);
  EXPECT_EQ(r.states, 8);
  EXPECT_EQ(r.duplicates, 1);
  ASSERT_EQ(r.gaps.size(), 1u);
  EXPECT_EQ(r.gaps[0].seq_before, 3);
  EXPECT_EQ(r.gaps[0].seq_after, 7);
  ASSERT_EQ(r.segments.size(), 2u);
  EXPECT_EQ(r.segments[0].q.rows(), 4);
  EXPECT_NEAR(r.dt, 1e-3, 1e-12);
  // Far too short to filter: a clear error, not a crash.
  try {
    process_run(r);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("run too short"), std::string::npos) << e.what();
  }
}

TEST(IdentLog, FilterIsZeroPhaseWithTheStatedGain) {
  // A sine at f: amplitude gain |H|^2 = 1 / (1 + (f/fc)^8) (-6 dB at fc) and no phase shift (filtfilt).
  const double fs = 1000, fc = 10;
  for (double f : {2.0, 10.0, 20.0}) {
    const long N = 20000;
    Eigen::MatrixXd x(N, 1);
    for (long i = 0; i < N; ++i) x(i, 0) = std::sin(2 * M_PI * f * i / fs);
    const Eigen::MatrixXd y = filtfilt_butter4(x, fc, fs);
    // Least squares of y on sin and cos in the middle (away from the ends).
    double ss = 0, sc = 0;
    for (long i = 5000; i < 15000; ++i) {
      ss += y(i, 0) * std::sin(2 * M_PI * f * i / fs);
      sc += y(i, 0) * std::cos(2 * M_PI * f * i / fs);
    }
    const double gain = std::hypot(ss, sc) / 5000.0, phase = std::atan2(sc, ss);
    EXPECT_NEAR(gain, 1.0 / (1 + std::pow(f / fc, 8)), 2e-3) << f;
    EXPECT_NEAR(phase, 0.0, 1e-3) << f;
  }
}

TEST(IdentCli, BadLogsExitNonZeroWithClearErrors) {
  const std::string bin = std::string(RCS_BIN_DIR) + "/rcs-ident";
  const std::string robot = robots() + "arm2.robot";
  auto run = [&](const std::string& log) {
    return rcs_test::sh(bin + " identify --quiet --robot " + robot + " --log " + log + " 2>&1");
  };
  const std::vector<uint8_t> good = good_log(10);
  struct Case {
    const char* name;
    std::vector<uint8_t> bytes;
    const char* message;
  };
  std::vector<uint8_t> wrong_type, wrong_channel;
  rcs::tendon_command_t c{};
  for (int k = 0; k < 5; ++k) event(wrong_type, k, k * 1000, "ARM_STATE", encode(c));
  for (int k = 0; k < 5; ++k) event(wrong_channel, k, k * 1000, "ARM_STATE_X", encode(state(k, 2)));
  const std::vector<Case> cases = {
      {"truncated", std::vector<uint8_t>(good.begin(), good.end() - 5), "truncated last event"},
      {"wrong_channel", wrong_channel, "channel ARM_STATE not in the log (channels present: ARM_STATE_X)"},
      {"wrong_type", wrong_type, "wrong type fingerprint on channel ARM_STATE"},
      {"empty", {}, "empty log file"},
      {"short", good, "run too short"},
  };
  for (const Case& k : cases) {
    const std::string path = temp_path(std::string(k.name) + ".lcmlog");
    write(path, k.bytes);
    const rcs_test::Proc p = run(path);
    EXPECT_EQ(p.status, 1) << k.name << ": " << p.out;
    EXPECT_NE(p.out.find(k.message), std::string::npos) << k.name << ": " << p.out;
    std::remove(path.c_str());
  }
  const rcs_test::Proc missing = run("/nonexistent/run.lcmlog");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.out.find("cannot open log"), std::string::npos) << missing.out;
  // Bad command lines: exit 2.
  EXPECT_EQ(rcs_test::sh(bin + " identify --robot " + robot + " 2>&1").status, 2);
  EXPECT_EQ(rcs_test::sh(bin + " identify --bogus 2>&1").status, 2);
  EXPECT_EQ(rcs_test::sh(bin + " frobnicate 2>&1").status, 2);
  const rcs_test::Proc help = rcs_test::sh(bin + " --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("rcs-ident identify"), std::string::npos);
}

TEST(IdentLog, RandomCorruptionsThrowOrPassNeverCrash) {
  // Seeded byte flips, truncations and length edits of a good log: every
  // outcome is a result or a std::exception (the fuzz target's contract).
  const std::vector<uint8_t> good = good_log(300);
  std::mt19937_64 rng(42);
  int errors = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> b = good;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % b.size();
      switch (rng() % 3) {
        case 0: b[at] ^= static_cast<uint8_t>(1u << (rng() % 8)); break;
        case 1: b.resize(at + 1); break;
        default: b[at] = 0xFF; break;
      }
    }
    try {
      const RunLog r = read_run(b.data(), b.size(), "fuzz", 2);
      FilterOptions fo;
      fo.cutoff_hz = 100;  // short logs: let some reach the filter
      process_run(r, fo);
    } catch (const std::exception&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
}
