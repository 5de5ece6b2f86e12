// fuzz_can_rx: the CAN receivers of the firmware core (fw_can_rx_state,
// fw_can_rx_command in firmware/core/fw_can.c) for every robot and both
// variants, and the simulator's DBC decoding (dbc_decode, host/src/dbc.cpp)
// with firmware/can/rcs.dbc, on the same frames.
//
// Input: byte 0 picks the configuration (arm2, puma560, xjoint n = 2..6, each
// classic or CAN FD); then frames, each [flags][id low byte][len][len bytes]:
// flags bit 0 the FD flag, bits 1-3 the ID's high bits (11-bit IDs), len taken
// mod 65 as can_port.c refuses longer frames. Every frame goes to a state
// receiver and to a command receiver (ref_seq: the newest state accepted).
//
// Invariants (abort() on violation):
//  - results are known codes: a refusal is one of FW_CAN_E_*, an acceptance
//    only READY / SKIPPED / DROPPED bits;
//  - the bytes past the frame's len do not matter: two receivers fed the same
//    frames, one with 0x00 and one with 0xFF past len, stay identical;
//  - a refused frame changes nothing but the receiver's counts;
//  - a complete state has n joints, q and qd finite within the DBC ranges, a
//    seq 1..15 above the last one and t_s = seq * period; a complete command
//    has mode torque or safe, torques (tensions) finite within the DBC range,
//    and state_seq the latest seq <= ref_seq with STATE_ECHO = seq mod 16;
//  - the DBC knows every frame the firmware accepts, with the same length, and
//    decodes to the values the firmware took from it;
//  - dbc_decode reads only len bytes (an exact-size heap copy), throws
//    std::invalid_argument exactly when len is short, and gives finite values.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include "rcs/dbc.hpp"

extern "C" {
#include "fw_can.h"
}

#define CHECK(c)                                                                            \
  do {                                                                                      \
    if (!(c)) {                                                                             \
      std::fprintf(stderr, "invariant failed: %s (%s:%d)\n", #c, __FILE__, __LINE__);       \
      std::abort();                                                                         \
    }                                                                                       \
  } while (0)

namespace {

const rcs::Dbc& dbc() {
  static const rcs::Dbc d = rcs::load_dbc(RCS_ROOT "/firmware/can/rcs.dbc");
  return d;
}

fw_can_cfg config(uint8_t b) {
  fw_can_cfg c{};
  const int k = b % 14;
  c.variant = k % 2 ? FW_CAN_FDBUS : FW_CAN_CLASSIC;
  c.period_s = 1e-3;
  if (k < 2) {
    c.robot = FW_CAN_ROBOT_ARM2;
    c.n_joints = 2;
  } else if (k < 4) {
    c.robot = FW_CAN_ROBOT_PUMA560;
    c.n_joints = 6;
  } else {
    c.robot = FW_CAN_ROBOT_XJOINT;
    c.n_joints = 2 + (k - 4) / 2;
    c.n_tendons = FW_MAX_TENDONS;
  }
  return c;
}

bool known_error(int r) {
  return r == FW_CAN_E_ID || r == FW_CAN_E_DLC || r == FW_CAN_E_REPEATED || r == FW_CAN_E_RANGE || r <= -7;
}

bool known_accept(int r) { return r >= 0 && (r & ~(FW_CAN_READY | FW_CAN_SKIPPED | FW_CAN_DROPPED)) == 0; }

// Everything before the counts (fw_can_rx ends with them, `complete` first).
bool same_but_counts(const fw_can_rx& a, const fw_can_rx& b) {
  return std::memcmp(&a, &b, offsetof(fw_can_rx, complete)) == 0;
}

// The DBC message of an accepted frame and its decoded signals.
std::map<std::string, double> dbc_of(const fw_can_frame& f) {
  const rcs::DbcMessage* m = dbc().by_id(f.id);
  CHECK(m != nullptr);
  CHECK(m->length == f.len);
  return rcs::dbc_decode(*m, f.data, f.len);
}

void check_in_dbc_range(const std::map<std::string, double>& v, const rcs::DbcMessage& m) {
  for (const auto& s : m.signals) {
    const double x = v.at(s.name);
    CHECK(std::isfinite(x));
    CHECK(x >= s.min - 1e-9 && x <= s.max + 1e-9);
  }
}

// Any frame through the DBC decoder, from an exact-size heap copy.
void dbc_any(const fw_can_frame& f) {
  const rcs::DbcMessage* m = dbc().by_id(f.id);
  if (!m) return;
  std::unique_ptr<uint8_t[]> buf(new uint8_t[f.len ? f.len : 1]);
  std::memcpy(buf.get(), f.data, f.len);
  bool threw = false;
  try {
    for (const auto& kv : rcs::dbc_decode(*m, buf.get(), f.len)) CHECK(std::isfinite(kv.second));
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  CHECK(threw == (f.len < m->length));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const fw_can_cfg cfg = config(data[0]);
  const double q_max = FW_CAN_Q_RAW_MAX * FW_CAN_Q_RES, qd_max = FW_CAN_QD_RAW_MAX * FW_CAN_QD_RES;
  const double tau_max = FW_CAN_TAU_RAW_MAX * FW_CAN_TAU_RES, f_max = FW_CAN_TENSION_RAW_MAX * FW_CAN_TENSION_RES;
  // [0]: fed 0x00 past len, [1]: fed 0xFF past len.
  fw_can_rx srx[2], crx[2];
  for (int i = 0; i < 2; ++i) {
    CHECK(fw_can_rx_init(&srx[i], &cfg) == 0);
    CHECK(fw_can_rx_init(&crx[i], &cfg) == 0);
  }
  bool have_seq = false;
  int64_t last_seq = 0, ref_seq = 0;
  size_t at = 1;
  while (at + 3 <= size) {
    fw_can_frame f[2];
    std::memset(&f[0], 0x00, sizeof f[0]);
    std::memset(&f[1], 0xFF, sizeof f[1]);
    const uint8_t flags = data[at], len = static_cast<uint8_t>(data[at + 2] % (FW_CAN_MAX_LEN + 1));
    at += 3;
    const size_t have = size - at < len ? size - at : len;
    for (int i = 0; i < 2; ++i) {
      f[i].id = static_cast<uint32_t>((flags >> 1) & 7u) << 8 | data[at - 2];
      f[i].fd = flags & 1u;
      f[i].len = len;
      std::memset(f[i].data, 0, len);   // a short input: the rest of the frame is zero
      std::memcpy(f[i].data, data + at, have);
    }
    at += have;
    dbc_any(f[0]);

    // State receiver.
    fw_can_rx s_before;   // memcpy, not =: same_but_counts compares the padding too
    std::memcpy(&s_before, &srx[0], sizeof s_before);
    fw_state out[2];
    std::memset(out, 0, sizeof out);
    const int rs = fw_can_rx_state(&srx[0], &f[0], &out[0]);
    CHECK(fw_can_rx_state(&srx[1], &f[1], &out[1]) == rs);
    CHECK(std::memcmp(&srx[0], &srx[1], sizeof srx[0]) == 0);
    CHECK(std::memcmp(&out[0], &out[1], sizeof out[0]) == 0);
    if (rs < 0) {
      CHECK(known_error(rs));
      CHECK(same_but_counts(s_before, srx[0]));
    } else {
      CHECK(known_accept(rs));
      const auto v = dbc_of(f[0]);
      check_in_dbc_range(v, *dbc().by_id(f[0].id));
      // COUNTER: 4 bits, STATE_FD 16 bits, little endian from bit 0
      const bool fd = cfg.variant == FW_CAN_FDBUS;
      const unsigned counter_mask = fd ? 0xFFFFu : 15u;
      const unsigned counter = (f[0].data[0] | static_cast<unsigned>(f[0].data[1]) << 8) & counter_mask;
      CHECK(static_cast<unsigned>(v.at("COUNTER")) == counter);
      // The joints of this frame as the firmware holds them now.
      const int j0 = fd ? 0 : static_cast<int>(f[0].id - fw_can_base_id(cfg.robot) - FW_CAN_OFS_STATE);
      const int j1 = fd ? cfg.n_joints : j0 + 1;
      for (int j = j0; j < j1; ++j) {
        const std::string sfx = fd ? "_" + std::to_string(j + 1) : "";
        CHECK(std::fabs(v.at("Q" + sfx) - srx[0].state.q_rad[j]) <= 1e-12);
        CHECK(std::fabs(v.at("QD" + sfx) - srx[0].state.qd_rad_s[j]) <= 1e-12);
      }
      if (rs & FW_CAN_READY) {
        const fw_state& s = out[0];
        CHECK(s.n == cfg.n_joints);
        for (int j = 0; j < s.n; ++j) {
          CHECK(std::isfinite(s.q_rad[j]) && std::fabs(s.q_rad[j]) <= q_max + 1e-9);
          CHECK(std::isfinite(s.qd_rad_s[j]) && std::fabs(s.qd_rad_s[j]) <= qd_max + 1e-9);
        }
        CHECK((static_cast<uint64_t>(s.seq) & counter_mask) == counter);
        // new data is at most half the counter's range ahead (fw_can.h)
        if (have_seq) CHECK(s.seq - last_seq >= 1 && s.seq - last_seq <= (fd ? FW_CAN_FD_MAX_STEP : FW_CAN_MAX_STEP));
        CHECK(s.t_s == static_cast<double>(s.seq) * cfg.period_s);
        have_seq = true;
        last_seq = ref_seq = s.seq;
      }
    }

    // Command receiver.
    fw_can_rx c_before;
    std::memcpy(&c_before, &crx[0], sizeof c_before);
    fw_command cmd[2];
    std::memset(cmd, 0, sizeof cmd);
    const int rc = fw_can_rx_command(&crx[0], &f[0], ref_seq, &cmd[0]);
    CHECK(fw_can_rx_command(&crx[1], &f[1], ref_seq, &cmd[1]) == rc);
    CHECK(std::memcmp(&crx[0], &crx[1], sizeof crx[0]) == 0);
    CHECK(std::memcmp(&cmd[0], &cmd[1], sizeof cmd[0]) == 0);
    if (rc < 0) {
      CHECK(known_error(rc));
      CHECK(same_but_counts(c_before, crx[0]));
    } else {
      CHECK(known_accept(rc));
      const auto v = dbc_of(f[0]);
      check_in_dbc_range(v, *dbc().by_id(f[0].id));
      if (rc & FW_CAN_READY) {
        const fw_command& c = cmd[0];
        CHECK(c.mode == FW_MODE_TORQUE || c.mode == FW_MODE_SAFE);
        const bool tendon = cfg.robot == FW_CAN_ROBOT_XJOINT;
        CHECK(c.n == (tendon ? 0 : cfg.n_joints) && c.num_tendons == (tendon ? cfg.n_tendons : 0));
        for (int i = 0; i < c.n; ++i) CHECK(std::isfinite(c.tau_nm[i]) && std::fabs(c.tau_nm[i]) <= tau_max + 1e-9);
        for (int i = 0; i < c.num_tendons; ++i)
          CHECK(std::isfinite(c.tension_n[i]) && c.tension_n[i] >= 0 && c.tension_n[i] <= f_max + 1e-9);
        CHECK(c.state_seq <= ref_seq && c.state_seq > ref_seq - 16);
        CHECK(static_cast<unsigned>(v.at("STATE_ECHO")) == (static_cast<uint64_t>(c.state_seq) & 15u));
      }
    }
  }
  return 0;
}
