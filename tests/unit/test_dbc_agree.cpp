// The protocol has one description, firmware/can/rcs.dbc. The simulator codes
// frames from it (rcs/dbc.hpp); the firmware has a hand-written codec
// (fw_can.h). Frames made by one side must decode on the other.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "rcs/dbc.hpp"

extern "C" {
#include "fw_can.h"
}

namespace {

const char* kDbc = RCS_ROOT "/firmware/can/rcs.dbc";

TEST(DbcAgree, FirmwareStateFramesDecodeByTheDbc) {
  const rcs::Dbc dbc = rcs::load_dbc(kDbc);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> Q(-3.0, 3.0), QD(-10.0, 10.0);
  struct Case { fw_can_robot robot; int n; } cases[] = {{FW_CAN_ROBOT_ARM2, 2}, {FW_CAN_ROBOT_PUMA560, 6}};
  for (const auto& c : cases)
    for (int variant = 0; variant < 2; ++variant) {
      fw_can_cfg cfg{};
      cfg.robot = c.robot;
      cfg.variant = variant ? FW_CAN_FDBUS : FW_CAN_CLASSIC;
      cfg.n_joints = c.n;
      cfg.period_s = 1e-3;
      for (int k = 0; k < 50; ++k) {
        fw_state s{};
        s.n = c.n;
        s.seq = k;
        for (int j = 0; j < c.n; ++j) { s.q_rad[j] = Q(rng); s.qd_rad_s[j] = QD(rng); }
        fw_can_frame f[FW_CAN_MAX_FRAMES];
        int count = 0;
        ASSERT_EQ(0, fw_can_encode_state(&cfg, &s, f, FW_CAN_MAX_FRAMES, &count));
        int joint = 0;
        for (int i = 0; i < count; ++i) {
          const rcs::DbcMessage* m = dbc.by_id(f[i].id);
          ASSERT_NE(nullptr, m) << f[i].id;
          ASSERT_EQ(m->length, f[i].len);
          const auto v = rcs::dbc_decode(*m, f[i].data, f[i].len);
          EXPECT_EQ(v.at("COUNTER"), k % (variant ? 65536 : 16));   // STATE_FD: 16 bits
          if (m->signal("Q")) {   // one joint per classic frame
            EXPECT_NEAR(v.at("Q"), s.q_rad[joint], 0.5e-5 + 1e-12);
            EXPECT_NEAR(v.at("QD"), s.qd_rad_s[joint], 0.5e-4 + 1e-12);
            ++joint;
          } else {
            for (int j = 0; j < c.n; ++j) {
              EXPECT_NEAR(v.at("Q_" + std::to_string(j + 1)), s.q_rad[j], 0.5e-5 + 1e-12);
              EXPECT_NEAR(v.at("QD_" + std::to_string(j + 1)), s.qd_rad_s[j], 0.5e-4 + 1e-12);
            }
          }
        }
      }
    }
}

TEST(DbcAgree, DbcCommandFramesDecodeInTheFirmware) {
  const rcs::Dbc dbc = rcs::load_dbc(kDbc);
  fw_can_cfg cfg{};
  cfg.robot = FW_CAN_ROBOT_ARM2;
  cfg.variant = FW_CAN_FDBUS;
  cfg.n_joints = 2;
  cfg.period_s = 1e-3;
  fw_can_rx rx;
  ASSERT_EQ(0, fw_can_rx_init(&rx, &cfg));
  const rcs::DbcMessage* m = dbc.by_name("ARM2_CMD_FD");
  ASSERT_NE(nullptr, m);
  const auto data = rcs::dbc_encode(*m, {{"COUNTER", 3}, {"STATE_ECHO", 7}, {"MODE", 0}, {"TAU_1", 1.234}, {"TAU_2", -5.5}});
  fw_can_frame f{};
  f.id = m->id;
  f.len = static_cast<uint8_t>(data.size());
  f.fd = 1;
  std::copy(data.begin(), data.end(), f.data);
  fw_command cmd{};
  const int r = fw_can_rx_command(&rx, &f, 23, &cmd);
  ASSERT_GE(r, 0);
  ASSERT_TRUE(r & FW_CAN_READY);
  EXPECT_EQ(cmd.state_seq, 23);   // the latest seq <= 23 with seq mod 16 = 7
  EXPECT_NEAR(cmd.tau_nm[0], 1.234, 0.005);
  EXPECT_NEAR(cmd.tau_nm[1], -5.5, 0.005);
  EXPECT_THROW(rcs::dbc_encode(*m, {{"COUNTER", 3}}), std::invalid_argument);
  EXPECT_THROW(rcs::dbc_encode(*m, {{"COUNTER", 3}, {"STATE_ECHO", 7}, {"MODE", 0}, {"TAU_1", 400.0}, {"TAU_2", 0}}),
               std::invalid_argument);
}


// ---- bit for bit, every robot, joint count and variant ----

struct Layout { fw_can_robot robot; int n; };
const Layout kLayouts[] = {{FW_CAN_ROBOT_ARM2, 2},   {FW_CAN_ROBOT_PUMA560, 6}, {FW_CAN_ROBOT_XJOINT, 2},
                           {FW_CAN_ROBOT_XJOINT, 3}, {FW_CAN_ROBOT_XJOINT, 4},  {FW_CAN_ROBOT_XJOINT, 5},
                           {FW_CAN_ROBOT_XJOINT, 6}};

fw_can_cfg layout_cfg(const Layout& l, int variant) {
  fw_can_cfg cfg{};
  cfg.robot = l.robot;
  cfg.variant = variant ? FW_CAN_FDBUS : FW_CAN_CLASSIC;
  cfg.n_joints = l.n;
  cfg.n_tendons = l.robot == FW_CAN_ROBOT_XJOINT ? FW_MAX_TENDONS : 0;
  cfg.period_s = 1e-3;
  return cfg;
}

// A value inside [-max, max] * res ([0, max] * res): uniform, a range end, or
// halfway between two raw values (the rounding ties).
double pick(std::mt19937_64& rng, double res, long max, bool unsigned_) {
  std::uniform_int_distribution<long> raw(unsigned_ ? 0 : -max + 1, max - 1);
  switch (rng() % 4) {
    case 0: return (unsigned_ || rng() % 2 ? 1.0 : -1.0) * static_cast<double>(max) * res;
    case 1: return (static_cast<double>(raw(rng)) + (unsigned_ || rng() % 2 ? 0.5 : -0.5)) * res;
    default: return std::uniform_real_distribution<double>(unsigned_ ? 0.0 : -max * res, max * res)(rng);
  }
}

// The DBC's value of every signal name a frame of this tick can carry.
using Values = std::map<std::string, double>;

// The signals of message m from the tick's values (a classic state frame's
// Q / QD are those of the joint its ID names).
Values frame_values(const rcs::DbcMessage& m, const Values& tick, uint32_t state_id0) {
  Values v;
  for (const auto& s : m.signals) {
    std::string key = s.name;
    if (key == "Q" || key == "QD") key += "_" + std::to_string(m.id - state_id0 + 1);
    v[s.name] = tick.at(key);
  }
  return v;
}

TEST(DbcAgree, FirmwareFramesAreTheDbcEncodingBitForBit) {
  const rcs::Dbc dbc = rcs::load_dbc(kDbc);
  std::mt19937_64 rng(11);
  int frames = 0;
  for (const auto& l : kLayouts)
    for (int variant = 0; variant < 2; ++variant) {
      const fw_can_cfg cfg = layout_cfg(l, variant);
      const uint32_t state_id0 = fw_can_base_id(l.robot) + FW_CAN_OFS_STATE;
      for (int k = 0; k < 300; ++k) {
        Values tick;
        fw_state s{};
        s.n = l.n;
        s.seq = static_cast<int64_t>(rng() >> 1);
        tick["COUNTER"] = static_cast<double>(s.seq % (variant ? 65536 : 16));
        for (int j = 0; j < l.n; ++j) {
          s.q_rad[j] = tick["Q_" + std::to_string(j + 1)] = pick(rng, FW_CAN_Q_RES, FW_CAN_Q_RAW_MAX, false);
          s.qd_rad_s[j] = tick["QD_" + std::to_string(j + 1)] = pick(rng, FW_CAN_QD_RES, FW_CAN_QD_RAW_MAX, false);
        }
        fw_can_frame f[2 * FW_CAN_MAX_FRAMES];   // the state's frames, then the command's
        int count = 0;
        ASSERT_EQ(0, fw_can_encode_state(&cfg, &s, f, FW_CAN_MAX_FRAMES, &count));
        fw_command c{};
        c.state_seq = static_cast<int64_t>(rng() >> 1);
        c.mode = rng() % 2 ? FW_MODE_SAFE : FW_MODE_TORQUE;
        const unsigned counter = static_cast<unsigned>(rng());
        Values cmd{{"COUNTER", counter % 16}, {"STATE_ECHO", c.state_seq % 16}, {"MODE", c.mode}};
        if (l.robot == FW_CAN_ROBOT_XJOINT) {
          c.num_tendons = FW_MAX_TENDONS;
          for (int i = 0; i < c.num_tendons; ++i)
            c.tension_n[i] = cmd["TENSION_" + std::to_string(i + 1)] =
                pick(rng, FW_CAN_TENSION_RES, FW_CAN_TENSION_RAW_MAX, true);
        } else {
          c.n = l.n;
          for (int i = 0; i < c.n; ++i)
            c.tau_nm[i] = cmd["TAU_" + std::to_string(i + 1)] = pick(rng, FW_CAN_TAU_RES, FW_CAN_TAU_RAW_MAX, false);
        }
        int ccount = 0;
        ASSERT_EQ(0, fw_can_encode_command(&cfg, &c, counter, f + count, FW_CAN_MAX_FRAMES, &ccount));
        for (int i = 0; i < count + ccount; ++i) {
          const rcs::DbcMessage* m = dbc.by_id(f[i].id);
          ASSERT_NE(nullptr, m) << f[i].id;
          ASSERT_EQ(m->length, f[i].len);
          const auto want = rcs::dbc_encode(*m, frame_values(*m, i < count ? tick : cmd, state_id0));
          ASSERT_EQ(std::vector<uint8_t>(f[i].data, f[i].data + f[i].len), want) << m->name << " k " << k;
          for (int b = f[i].len; b < FW_CAN_MAX_LEN; ++b) ASSERT_EQ(0, f[i].data[b]) << m->name;
          ++frames;
        }
      }
    }
  EXPECT_GT(frames, 10000);
}

TEST(DbcAgree, DbcFramesDecodeInTheFirmwareToTheDbcValues) {
  const rcs::Dbc dbc = rcs::load_dbc(kDbc);
  std::mt19937_64 rng(12);
  for (const auto& l : kLayouts)
    for (int variant = 0; variant < 2; ++variant) {
      const fw_can_cfg cfg = layout_cfg(l, variant);
      const uint32_t state_id0 = fw_can_base_id(l.robot) + FW_CAN_OFS_STATE;
      uint32_t ids[FW_CAN_MAX_FRAMES], cids[FW_CAN_MAX_FRAMES];
      const int ns = fw_can_state_frames(&cfg, ids, nullptr, FW_CAN_MAX_FRAMES);
      const int nc = fw_can_command_frames(&cfg, cids, nullptr, FW_CAN_MAX_FRAMES);
      ASSERT_GT(ns, 0);
      ASSERT_GT(nc, 0);
      fw_can_rx srx, crx;
      ASSERT_EQ(0, fw_can_rx_init(&srx, &cfg));
      ASSERT_EQ(0, fw_can_rx_init(&crx, &cfg));
      for (int k = 0; k < 300; ++k) {
        // Raw values straight from the DBC's ranges, scaled as the DBC scales them.
        Values tick{{"COUNTER", k % (variant ? 65536 : 16)}}, cmd{{"COUNTER", (k + 5) % 16}, {"STATE_ECHO", k % 16}, {"MODE", k % 3 == 0}};
        for (int j = 0; j < l.n; ++j) {
          tick["Q_" + std::to_string(j + 1)] = pick(rng, FW_CAN_Q_RES, FW_CAN_Q_RAW_MAX, false);
          tick["QD_" + std::to_string(j + 1)] = pick(rng, FW_CAN_QD_RES, FW_CAN_QD_RAW_MAX, false);
          cmd["TAU_" + std::to_string(j + 1)] = pick(rng, FW_CAN_TAU_RES, FW_CAN_TAU_RAW_MAX, false);
        }
        for (int i = 0; i < FW_MAX_TENDONS; ++i)
          cmd["TENSION_" + std::to_string(i + 1)] = pick(rng, FW_CAN_TENSION_RES, FW_CAN_TENSION_RAW_MAX, true);
        fw_state out{};
        fw_command cout{};
        int rc = 0;
        Values got_state, got_cmd;
        for (int i = 0; i < ns + nc; ++i) {
          const bool is_state = i < ns;
          const rcs::DbcMessage* m = dbc.by_id(is_state ? ids[i] : cids[i - ns]);
          ASSERT_NE(nullptr, m);
          const auto data = rcs::dbc_encode(*m, frame_values(*m, is_state ? tick : cmd, state_id0));
          fw_can_frame f{};
          f.id = m->id;
          f.len = static_cast<uint8_t>(data.size());
          f.fd = static_cast<uint8_t>(variant);
          std::copy(data.begin(), data.end(), f.data);
          for (const auto& [name, v] : rcs::dbc_decode(*m, f.data, f.len)) {
            std::string key = name;
            if (key == "Q" || key == "QD") key += "_" + std::to_string(m->id - state_id0 + 1);
            (is_state ? got_state : got_cmd)[key] = v;
          }
          rc = is_state ? fw_can_rx_state(&srx, &f, &out) : fw_can_rx_command(&crx, &f, k, &cout);
          ASSERT_GE(rc, 0) << m->name << " k " << k;
          if (i == ns - 1 || i == ns + nc - 1) {
            ASSERT_TRUE(rc & FW_CAN_READY) << m->name << " k " << k;
          }
        }
        // Exact: the firmware scales raw * resolution as the DBC's raw * factor + 0.
        for (int j = 0; j < l.n; ++j) {
          EXPECT_EQ(out.q_rad[j], got_state.at("Q_" + std::to_string(j + 1))) << k << " " << j;
          EXPECT_EQ(out.qd_rad_s[j], got_state.at("QD_" + std::to_string(j + 1))) << k << " " << j;
        }
        EXPECT_EQ(out.seq, k);   // unwrapped from the counters (the first set gives its counter, 0)
        EXPECT_EQ(static_cast<int>(cout.mode), static_cast<int>(got_cmd.at("MODE")));
        EXPECT_EQ(cout.state_seq, k);
        if (l.robot == FW_CAN_ROBOT_XJOINT) {
          for (int i = 0; i < FW_MAX_TENDONS; ++i)
            EXPECT_EQ(cout.tension_n[i], got_cmd.at("TENSION_" + std::to_string(i + 1))) << k << " " << i;
        } else {
          for (int j = 0; j < l.n; ++j)
            EXPECT_EQ(cout.tau_nm[j], got_cmd.at("TAU_" + std::to_string(j + 1))) << k << " " << j;
        }
      }
    }
}

}  // namespace
