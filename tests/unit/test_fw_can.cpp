// The CAN protocol: worst-case bus load against hand counts of the
// frame fields, and the codec like hand code (bytes, round trips, each error).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

extern "C" {
#include "fw_busload.h"
#include "fw_can.h"
}

namespace {

// ---- bus load: hand counts ----

// Classic standard frame, field by field (Bosch CAN 2.0 part A).
int hand_classic_std(int n)
{
    int stuffed = 1 /*SOF*/ + 11 /*ID*/ + 1 /*RTR*/ + 1 /*IDE*/ + 1 /*r0*/ + 4 /*DLC*/ + 8 * n + 15 /*CRC*/;
    // Worst case: a stuff bit after the first 5 bits, then one every 4 bits.
    int stuff = 0;
    for (int run = 5; run <= stuffed; run += 4)
        ++stuff;
    return stuffed + stuff + 1 /*CRC del*/ + 1 /*ACK*/ + 1 /*ACK del*/ + 7 /*EOF*/ + 3 /*IFS*/;
}

TEST(BusLoad, ClassicEightByteFrameIs135BitsAtAnyRate)
{
    EXPECT_EQ(fw_busload_classic_bits(0, 8), 135);
    EXPECT_EQ(hand_classic_std(8), 135);   // 44 + 64 + 24 + 3, design.md
    for (double rate : {125e3, 250e3, 500e3, 1e6}) {
        fw_bus_rates r{rate, 0.0};
        fw_bus_frame f{0, 0, 0, 8, 1};
        EXPECT_NEAR(fw_busload_frame_time_s(&r, &f), 135.0 / rate, 1e-15);
    }
}

TEST(BusLoad, ClassicZeroByteFrameAndAllLengthsMatchHandCountAndBriefFormula)
{
    EXPECT_EQ(fw_busload_classic_bits(0, 0), 55);   // 34 stuffed + 8 stuff + 13
    for (int n = 0; n <= 8; ++n) {
        EXPECT_EQ(fw_busload_classic_bits(0, n), hand_classic_std(n)) << n;
        EXPECT_EQ(fw_busload_classic_bits(0, n), 47 + 8 * n + (34 + 8 * n - 1) / 4) << n;
    }
    EXPECT_EQ(fw_busload_classic_bits(0, 9), -1);
    EXPECT_EQ(fw_busload_classic_bits(0, -1), -1);
}

TEST(BusLoad, ClassicExtendedFrame)
{
    // SOF 1, ID-A 11, SRR 1, IDE 1, ID-B 18, RTR 1, r1 1, r0 1, DLC 4, data 64, CRC 15 = 118 stuffed;
    // stuff bits after bit 5, 9, ..., 117: 29; + 13.
    EXPECT_EQ(fw_busload_classic_bits(1, 8), 118 + 29 + 13);
    EXPECT_EQ(fw_busload_classic_bits(1, 0), 54 + 13 + 13);
}

TEST(BusLoad, CanFdFrameTwoPhasesByHand)
{
    // 12 data bytes, 11-bit ID. Nominal rate: SOF, ID 11, RRS, IDE, FDF, res, BRS = 17 bits,
    // worst-case stuff bits after bits 5, 9, 13, 17 = 4, then CRC del, ACK, ACK del, EOF 7, IFS 3 = 13.
    int nominal = 17 + 4 + 13;
    // Data rate: ESI 1, DLC 4, data 96; dynamic stuff bits over the 118 bits SOF..data:
    // after 5, 9, ..., 117 = 29, less the 4 counted above; stuff count 4, CRC-17,
    // fixed stuff bits before the stuff count and every 4 bits: 21 bits -> 6.
    int data = 1 + 4 + 96 + (29 - 4) + 4 + 17 + 6;
    int nb = 0, db = 0;
    ASSERT_EQ(fw_busload_fd_bits(0, 12, &nb, &db), 0);
    EXPECT_EQ(nb, nominal);
    EXPECT_EQ(db, data);
    EXPECT_EQ(db, 153);
    fw_bus_rates r{1e6, 5e6};
    fw_bus_frame f{1, 0, 1, 12, 1};
    EXPECT_NEAR(fw_busload_frame_time_s(&r, &f), 34e-6 + 153 / 5e6, 1e-15);
    // Without BRS all at the nominal rate.
    f.brs = 0;
    EXPECT_NEAR(fw_busload_frame_time_s(&r, &f), (34 + 153) / 1e6, 1e-15);

    // 64 bytes: CRC-21, 25 bits of stuff count + CRC -> 7 fixed stuff bits;
    // dynamic stuff over 17 + 5 + 512 = 534 bits: floor(533 / 4) = 133.
    ASSERT_EQ(fw_busload_fd_bits(0, 64, &nb, &db), 0);
    EXPECT_EQ(nb, 34);
    EXPECT_EQ(db, 1 + 4 + 512 + (133 - 4) + 4 + 21 + 7);
    // 0 bytes: dynamic stuff over 22 bits: 5, less 4.
    ASSERT_EQ(fw_busload_fd_bits(0, 0, &nb, &db), 0);
    EXPECT_EQ(db, 1 + 4 + 1 + 4 + 17 + 6);
    // Not a CAN FD length.
    EXPECT_EQ(fw_busload_fd_bits(0, 9, &nb, &db), -1);
    EXPECT_EQ(fw_busload_fd_bits(0, 65, &nb, &db), -1);
    EXPECT_EQ(fw_busload_fd_len_round_up(34), 48);
    EXPECT_EQ(fw_busload_fd_len_round_up(13), 16);
}

TEST(BusLoad, BudgetOfSevenEightByteFramesAt1MbitAnd1kHz)
{
    fw_bus_rates r{1e6, 0.0};
    fw_busload_result res{};
    fw_bus_frame f{0, 0, 0, 8, 5};
    EXPECT_EQ(fw_busload_tick(&r, &f, 1, 1000.0, &res), FW_BUSLOAD_OK);
    EXPECT_NEAR(res.load, 0.675, 1e-12);
    f.per_tick = 7;
    EXPECT_EQ(fw_busload_tick(&r, &f, 1, 1000.0, &res), FW_BUSLOAD_WARN);   // 945 bits: 94.5 %
    EXPECT_NEAR(res.load, 0.945, 1e-12);
    EXPECT_EQ(res.nominal_bits, 945);
    f.per_tick = 8;
    EXPECT_EQ(fw_busload_tick(&r, &f, 1, 1000.0, &res), FW_BUSLOAD_REFUSED);   // 1080 bits
    EXPECT_NEAR(res.load, 1.08, 1e-12);
    EXPECT_EQ(fw_busload_tick(&r, &f, 1, 0.0, &res), FW_BUSLOAD_INVALID);
    fw_bus_frame bad{0, 0, 0, 9, 1};
    EXPECT_EQ(fw_busload_tick(&r, &bad, 1, 1000.0, &res), FW_BUSLOAD_INVALID);
}

TEST(BusLoad, PumaOneStateAndOneCommandFramePerJointIsRefused)
{
    fw_bus_rates r{1e6, 0.0};
    fw_busload_result res{};
    // As the design notes count it: 12 full frames.
    fw_bus_frame naive8{0, 0, 0, 8, 12};
    EXPECT_EQ(fw_busload_tick(&r, &naive8, 1, 1000.0, &res), FW_BUSLOAD_REFUSED);
    EXPECT_NEAR(res.load, 12 * 135 / 1000.0, 1e-12);
    // With our layouts: a 6-byte state and a 4-byte (header + one torque) command per joint.
    fw_bus_frame naive[2] = {{0, 0, 0, 6, 6}, {0, 0, 0, 4, 6}};
    EXPECT_EQ(fw_busload_tick(&r, naive, 2, 1000.0, &res), FW_BUSLOAD_REFUSED);
    EXPECT_NEAR(res.load, (6 * hand_classic_std(6) + 6 * hand_classic_std(4)) / 1000.0, 1e-12);
    EXPECT_NEAR(res.load, 1.26, 1e-12);
}

fw_can_cfg cfg_of(fw_can_robot robot, fw_can_variant v, int n = 0)
{
    fw_can_cfg c{};
    c.robot = robot;
    c.variant = v;
    c.n_joints = robot == FW_CAN_ROBOT_ARM2 ? 2 : robot == FW_CAN_ROBOT_PUMA560 ? 6 : n;
    c.n_tendons = robot == FW_CAN_ROBOT_XJOINT ? 2 : 0;
    c.period_s = 1e-3;
    return c;
}

double set_load(const fw_can_cfg &c, int buses, int bus, fw_busload_status *st)
{
    fw_bus_frame set[16];
    int n = fw_can_frame_set(&c, buses, bus, set, 16);
    EXPECT_GT(n, 0);
    fw_bus_rates r{1e6, 5e6};
    fw_busload_result res{};
    *st = fw_busload_tick(&r, set, n, 1000.0, &res);
    return res.load;
}

TEST(BusLoad, OurFrameSetsAt1kHz)
{
    fw_busload_status st;
    // arm2 classic: 2 x 6-byte state (115 bits) + 6-byte command (115).
    EXPECT_NEAR(set_load(cfg_of(FW_CAN_ROBOT_ARM2, FW_CAN_CLASSIC), 1, 0, &st), 3 * 115e-3, 1e-12);
    EXPECT_EQ(st, FW_BUSLOAD_OK);
    // puma classic on one bus: 6 x 115 + 2 x 135 = 960 bits: fits, warned.
    EXPECT_NEAR(set_load(cfg_of(FW_CAN_ROBOT_PUMA560, FW_CAN_CLASSIC), 1, 0, &st), 0.960, 1e-12);
    EXPECT_EQ(st, FW_BUSLOAD_WARN);
    // on two buses: 3 x 115 + 135 = 480 each.
    for (int b = 0; b < 2; ++b) {
        EXPECT_NEAR(set_load(cfg_of(FW_CAN_ROBOT_PUMA560, FW_CAN_CLASSIC), 2, b, &st), 0.480, 1e-12);
        EXPECT_EQ(st, FW_BUSLOAD_OK);
    }
    // puma CAN FD 1/5 Mbit/s: a 48-byte state (34 + 518 bits) and a 16-byte command (34 + 193).
    EXPECT_NEAR(set_load(cfg_of(FW_CAN_ROBOT_PUMA560, FW_CAN_FDBUS), 1, 0, &st),
                (68 / 1e6 + (518 + 193) / 5e6) * 1000.0, 1e-12);
    EXPECT_EQ(st, FW_BUSLOAD_OK);
    EXPECT_NEAR(set_load(cfg_of(FW_CAN_ROBOT_XJOINT, FW_CAN_CLASSIC, 6), 1, 0, &st), 7 * 115e-3, 1e-12);
    EXPECT_EQ(st, FW_BUSLOAD_WARN);
    fw_bus_frame set[16];
    auto fd = cfg_of(FW_CAN_ROBOT_ARM2, FW_CAN_FDBUS);
    EXPECT_EQ(fw_can_frame_set(&fd, 2, 0, set, 16), FW_CAN_E_CFG);
}

// ---- codec ----

TEST(Codec, StateBytesAreLittleEndianAsTheDbcSays)
{
    auto c = cfg_of(FW_CAN_ROBOT_ARM2, FW_CAN_CLASSIC);
    fw_state s{};
    s.seq = 21;   // counter 5
    s.n = 2;
    s.q_rad[0] = 0x123456 * 1e-5;
    s.qd_rad_s[0] = 0x789AB * 1e-4;
    s.q_rad[1] = -1e-5;
    s.qd_rad_s[1] = -2e-4;
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    int n = 0;
    ASSERT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &n), 0);
    ASSERT_EQ(n, 2);
    EXPECT_EQ(f[0].id, 0x120u);
    EXPECT_EQ(f[1].id, 0x121u);
    ASSERT_EQ(f[0].len, 6);
    // 5 | 0x123456 << 4 | 0x789AB << 28 = 0x789AB1234565
    const uint8_t want0[6] = {0x65, 0x45, 0x23, 0xB1, 0x9A, 0x78};
    EXPECT_EQ(std::memcmp(f[0].data, want0, 6), 0);
    // q raw -1 = 0xFFFFFF, qd raw -2 = 0xFFFFE: 5 | 0xFFFFFF << 4 | 0xFFFFE << 28 = 0xFFFFEFFFFFF5
    const uint8_t want1[6] = {0xF5, 0xFF, 0xFF, 0xEF, 0xFF, 0xFF};
    EXPECT_EQ(std::memcmp(f[1].data, want1, 6), 0);
}

TEST(Codec, CommandBytes)
{
    auto c = cfg_of(FW_CAN_ROBOT_ARM2, FW_CAN_CLASSIC);
    fw_command cmd{};
    cmd.state_seq = 26;   // echo 0xA
    cmd.n = 2;
    cmd.mode = FW_MODE_TORQUE;
    cmd.tau_nm[0] = 1.0;
    cmd.tau_nm[1] = -0.01;
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    int n = 0;
    ASSERT_EQ(fw_can_encode_command(&c, &cmd, 3, f, FW_CAN_MAX_FRAMES, &n), 0);
    ASSERT_EQ(n, 1);
    EXPECT_EQ(f[0].id, 0x110u);
    ASSERT_EQ(f[0].len, 6);
    const uint8_t want[6] = {0xA3, 0x00, 0x64, 0x00, 0xFF, 0xFF};
    EXPECT_EQ(std::memcmp(f[0].data, want, 6), 0);
}

struct Case {
    fw_can_robot robot;
    int n;
};

TEST(Codec, RoundTripsAtTheResolutionForEveryRobotAndVariant)
{
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> uq(-83.8, 83.8), uqd(-52.4, 52.4), ut(-327.6, 327.6), uf(0.0, 655.3);
    const Case cases[] = {{FW_CAN_ROBOT_ARM2, 2}, {FW_CAN_ROBOT_PUMA560, 6}, {FW_CAN_ROBOT_XJOINT, 2},
                          {FW_CAN_ROBOT_XJOINT, 3}, {FW_CAN_ROBOT_XJOINT, 4}, {FW_CAN_ROBOT_XJOINT, 5},
                          {FW_CAN_ROBOT_XJOINT, 6}};
    for (const Case &cs : cases) {
        for (fw_can_variant v : {FW_CAN_CLASSIC, FW_CAN_FDBUS}) {
            auto c = cfg_of(cs.robot, v, cs.n);
            fw_can_rx rxs, rxc;
            ASSERT_EQ(fw_can_rx_init(&rxs, &c), 0);
            ASSERT_EQ(fw_can_rx_init(&rxc, &c), 0);
            for (int64_t seq = 100; seq < 140; ++seq) {
                fw_state s{};
                s.seq = seq;
                s.n = cs.n;
                for (int j = 0; j < cs.n; ++j) {
                    s.q_rad[j] = uq(rng);
                    s.qd_rad_s[j] = uqd(rng);
                }
                fw_can_frame f[FW_CAN_MAX_FRAMES];
                int nf = 0;
                ASSERT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &nf), 0);
                EXPECT_EQ(nf, v == FW_CAN_FDBUS ? 1 : cs.n);
                fw_state out{};
                for (int i = 0; i < nf; ++i) {
                    EXPECT_LE(f[i].len, v == FW_CAN_FDBUS ? 64 : 8);
                    int rc = fw_can_rx_state(&rxs, &f[i], &out);
                    EXPECT_EQ(rc, i == nf - 1 ? FW_CAN_READY : FW_CAN_OK) << cs.n << " " << v << " " << i;
                }
                EXPECT_EQ(out.n, cs.n);
                EXPECT_EQ(out.seq & 15, seq & 15);
                EXPECT_NEAR(out.t_s, out.seq * 1e-3, 1e-12);
                for (int j = 0; j < cs.n; ++j) {
                    EXPECT_NEAR(out.q_rad[j], s.q_rad[j], 0.5e-5 + 1e-12);
                    EXPECT_NEAR(out.qd_rad_s[j], s.qd_rad_s[j], 0.5e-4 + 1e-12);
                }
                fw_command cmd{};
                cmd.state_seq = seq;
                cmd.mode = (seq % 3) ? FW_MODE_TORQUE : FW_MODE_SAFE;
                if (cs.robot == FW_CAN_ROBOT_XJOINT) {
                    cmd.num_tendons = 2;
                    cmd.tension_n[0] = uf(rng);
                    cmd.tension_n[1] = uf(rng);
                } else {
                    cmd.n = cs.n;
                    for (int j = 0; j < cs.n; ++j)
                        cmd.tau_nm[j] = ut(rng);
                }
                ASSERT_EQ(fw_can_encode_command(&c, &cmd, (unsigned)seq, f, FW_CAN_MAX_FRAMES, &nf), 0);
                fw_command co{};
                int rc = 0;
                for (int i = 0; i < nf; ++i)
                    rc = fw_can_rx_command(&rxc, &f[i], seq + 3, &co);
                ASSERT_EQ(rc, FW_CAN_READY);
                EXPECT_EQ(co.state_seq, seq);
                EXPECT_EQ(co.mode, cmd.mode);
                EXPECT_EQ(co.n, cmd.n);
                EXPECT_EQ(co.num_tendons, cmd.num_tendons);
                for (int j = 0; j < cmd.n; ++j)
                    EXPECT_NEAR(co.tau_nm[j], cmd.tau_nm[j], 0.5e-2 + 1e-12);
                for (int j = 0; j < cmd.num_tendons; ++j)
                    EXPECT_NEAR(co.tension_n[j], cmd.tension_n[j], 0.5e-2 + 1e-12);
            }
            EXPECT_EQ(rxs.complete, 40);
            EXPECT_EQ(rxs.missed + rxs.repeated + rxs.dropped + rxs.bad_range, 0);
        }
    }
}

class Rx : public ::testing::Test {
protected:
    fw_can_cfg c = cfg_of(FW_CAN_ROBOT_ARM2, FW_CAN_CLASSIC);
    fw_can_rx rx{};
    fw_state out{};
    void SetUp() override { ASSERT_EQ(fw_can_rx_init(&rx, &c), 0); }
    void frames(int64_t seq, fw_can_frame *f)
    {
        fw_state s{};
        s.seq = seq;
        s.n = 2;
        s.q_rad[0] = 0.1 * (double)seq;
        s.q_rad[1] = -0.2;
        int nf = 0;
        ASSERT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &nf), 0);
        ASSERT_EQ(nf, 2);
    }
    int feed(int64_t seq)
    {
        fw_can_frame f[FW_CAN_MAX_FRAMES];
        frames(seq, f);
        int rc = fw_can_rx_state(&rx, &f[0], &out);
        if (rc != FW_CAN_OK)
            return 100 + rc;
        return fw_can_rx_state(&rx, &f[1], &out);
    }
};

TEST_F(Rx, UnknownId)
{
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    frames(1, f);
    f[0].id = 0x220;   // the Puma's joint 1 on the arm2's receiver
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_E_ID);
    f[0].id = 0x110;   // a command frame on the state receiver
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_E_ID);
    EXPECT_EQ(rx.bad_id, 2);
}

TEST_F(Rx, WrongDlcOrFdFlag)
{
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    frames(1, f);
    f[0].len = 8;
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_E_DLC);
    f[0].len = 5;
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_E_DLC);
    f[0].len = 6;
    f[0].fd = 1;
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_E_DLC);
    EXPECT_EQ(rx.bad_dlc, 3);
    f[0].fd = 0;
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_OK);
}

TEST_F(Rx, CounterRepeatedIsRejected)
{
    EXPECT_EQ(feed(7), FW_CAN_READY);
    EXPECT_EQ(out.seq, 7);
    // The same state again: stale.
    EXPECT_EQ(feed(7), 100 + FW_CAN_E_REPEATED);
    // A frame twice within one set.
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    frames(8, f);
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_OK);
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_E_REPEATED);
    EXPECT_EQ(fw_can_rx_state(&rx, &f[1], &out), FW_CAN_READY);
    EXPECT_EQ(out.seq, 8);
    // 16 ticks later the counter is the same: indistinguishable from a repeat.
    EXPECT_EQ(feed(24), 100 + FW_CAN_E_REPEATED);
    EXPECT_EQ(rx.repeated, 3);
}

TEST_F(Rx, CounterSkippedIsReportedAndTheNewestStateUsed)
{
    EXPECT_EQ(feed(1), FW_CAN_READY);
    EXPECT_EQ(feed(4), FW_CAN_READY | FW_CAN_SKIPPED);
    EXPECT_EQ(out.seq, 4);
    EXPECT_NEAR(out.q_rad[0], 0.4, 1e-12);
    EXPECT_EQ(rx.missed, 2);
    EXPECT_EQ(feed(5), FW_CAN_READY);
}

TEST_F(Rx, CounterBehindTheLastSetIsStaleAndRejected)
{
    EXPECT_EQ(feed(10), FW_CAN_READY);
    // A state from 1 and 7 ticks ago (counter step 15 and 9): stale, rejected.
    EXPECT_EQ(feed(9), 100 + FW_CAN_E_STALE);
    EXPECT_EQ(feed(3), 100 + FW_CAN_E_STALE);
    EXPECT_EQ(rx.stale, 2);
    EXPECT_EQ(rx.collecting, 0);
    // Up to 7 lost states (step 8) are still new data.
    EXPECT_EQ(feed(18), FW_CAN_READY | FW_CAN_SKIPPED);
    EXPECT_EQ(out.seq, 18);
    EXPECT_EQ(rx.missed, 7);
    // 8 lost (step 9) cannot be told from a stale state: refused until the
    // counter comes round into the window, then unwrapped 16 short.
    EXPECT_EQ(feed(27), 100 + FW_CAN_E_STALE);
    EXPECT_EQ(feed(34), 100 + FW_CAN_E_REPEATED);
    EXPECT_EQ(feed(35), FW_CAN_READY);
    EXPECT_EQ(out.seq, 35 - 16);
}

TEST(Codec, FdStateFrameCarriesASixteenBitCounter)
{
    auto c = cfg_of(FW_CAN_ROBOT_ARM2, FW_CAN_FDBUS);
    fw_state s{};
    s.seq = 0x12345;   // counter 0x2345 (seq mod 65536)
    s.n = 2;
    s.q_rad[0] = -1e-5;   // raw 0xFFFFFF
    s.qd_rad_s[0] = 0;
    s.q_rad[1] = 0x0ABCDE * 1e-5;
    s.qd_rad_s[1] = 1e-4;  // raw 1
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    int n = 0;
    ASSERT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &n), 0);
    ASSERT_EQ(n, 1);
    EXPECT_EQ(f[0].id, 0x152u);
    ASSERT_EQ(f[0].len, 16);   // 16 + 2 x 44 = 104 bits = 13 bytes -> CAN FD 16
    // 0x2345 @0, 0xFFFFFF @16, 0 @40, 0x0ABCDE @60, 1 @84, then zeros
    const uint8_t want[16] = {0x45, 0x23, 0xFF, 0xFF, 0xFF, 0x00, 0x00, 0xE0,
                              0xCD, 0xAB, 0x10, 0x00, 0x00, 0x00, 0x00, 0x00};
    EXPECT_EQ(std::memcmp(f[0].data, want, 16), 0);
}

// CAN FD: one state frame with a 16-bit counter. Lost states and stale data
// are told apart over half the counter's range, so seq and t stay the
// plant's across a silence (the classic 4-bit counter loses 96 of 100).
class RxFd : public ::testing::Test {
protected:
    fw_can_cfg c = cfg_of(FW_CAN_ROBOT_ARM2, FW_CAN_FDBUS);
    fw_can_rx rx{};
    fw_state out{};
    void SetUp() override { ASSERT_EQ(fw_can_rx_init(&rx, &c), 0); }
    int feed(int64_t seq)
    {
        fw_state s{};
        s.seq = seq;
        s.n = 2;
        s.q_rad[0] = 1e-5 * (double)(seq % 1000);
        fw_can_frame f[FW_CAN_MAX_FRAMES];
        int nf = 0;
        EXPECT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &nf), 0);
        EXPECT_EQ(nf, 1);
        return fw_can_rx_state(&rx, &f[0], &out);
    }
};

TEST_F(RxFd, AHundredStateSilenceKeepsSeqAndTimeInStep)
{
    EXPECT_EQ(feed(500), FW_CAN_READY);
    EXPECT_EQ(feed(501), FW_CAN_READY);
    EXPECT_EQ(feed(602), FW_CAN_READY | FW_CAN_SKIPPED);   // 100 states lost
    EXPECT_EQ(out.seq, 602);
    EXPECT_NEAR(out.t_s, 0.602, 1e-12);
    EXPECT_NEAR(out.q_rad[0], 602e-5, 1e-12);
    EXPECT_EQ(rx.missed, 100);
    EXPECT_EQ(feed(603), FW_CAN_READY);
    EXPECT_EQ(out.seq, 603);
}

TEST_F(RxFd, StaleDataIsToldFromLostStates)
{
    EXPECT_EQ(feed(1000), FW_CAN_READY);
    // replayed or reordered states from 1, 8, 100 and 32767 ticks ago: stale
    for (int64_t back : {1, 8, 100, 32767}) EXPECT_EQ(feed(1000 - back), FW_CAN_E_STALE) << back;
    EXPECT_EQ(rx.stale, 4);
    EXPECT_EQ(feed(1000), FW_CAN_E_REPEATED);
    // 32767 lost states (step 32768) are still new data ...
    EXPECT_EQ(feed(1000 + 32768), FW_CAN_READY | FW_CAN_SKIPPED);
    EXPECT_EQ(out.seq, 1000 + 32768);
    EXPECT_EQ(rx.missed, 32767);
    // ... one more (step 32769) is behind by 32767: refused as stale
    EXPECT_EQ(feed(1000 + 32768 + 32769), FW_CAN_E_STALE);
    // 65536 later the counter repeats: indistinguishable from a repeat
    EXPECT_EQ(feed(1000 + 32768 + 65536), FW_CAN_E_REPEATED);
}

TEST_F(RxFd, SeqUnwrapsThroughTheCounterWrap)
{
    for (int64_t s = 65530; s < 65550; ++s) {
        ASSERT_EQ(feed(s), FW_CAN_READY) << s;
        EXPECT_EQ(out.seq, s);   // the first set gives its counter, 65530
    }
    EXPECT_EQ(feed(65549 + 40), FW_CAN_READY | FW_CAN_SKIPPED);   // a gap across no wrap
    EXPECT_EQ(out.seq, 65589);
    // a gap across the next wrap (131072): 200 lost
    for (int64_t s = 65590; s < 131000; ++s) ASSERT_EQ(feed(s), FW_CAN_READY) << s;
    EXPECT_EQ(feed(131000 + 201), FW_CAN_READY | FW_CAN_SKIPPED);
    EXPECT_EQ(out.seq, 131201);
    EXPECT_NEAR(out.t_s, 131.201, 1e-9);
}

TEST_F(Rx, ClassicCounterLosesAMultipleOfSixteenAcrossALongSilence)
{
    // The same 100-state silence over classic frames: the 4-bit counter comes
    // round 6 times, the states come in again 96 short (STATE_FD's counter
    // keeps them in step: RxFd above).
    EXPECT_EQ(feed(4), FW_CAN_READY);
    EXPECT_EQ(feed(105), FW_CAN_READY | FW_CAN_SKIPPED);   // counter step 5: 4 lost, it says
    EXPECT_EQ(out.seq, 105 - 96);
    EXPECT_EQ(rx.missed, 4);
}

TEST_F(Rx, SeqUnwrapsThroughTheCounterWrap)
{
    for (int64_t s = 13; s < 40; ++s) {
        ASSERT_EQ(feed(s), FW_CAN_READY);
        EXPECT_EQ(out.seq, s);   // the first set gives its counter, 13
    }
}

TEST_F(Rx, IncompleteSetIsDropped)
{
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    EXPECT_EQ(feed(1), FW_CAN_READY);
    frames(2, f);
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_OK);   // joint 2 of state 2 is lost
    EXPECT_EQ(feed(3), FW_CAN_READY | FW_CAN_SKIPPED | FW_CAN_DROPPED);
    EXPECT_EQ(out.seq, 3);
    EXPECT_NEAR(out.q_rad[0], 0.3, 1e-12);
    EXPECT_EQ(rx.dropped, 1);
    EXPECT_EQ(rx.missed, 1);
}

TEST_F(Rx, InvalidRawValueIsOutOfRange)
{
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    frames(1, f);
    fw_can_put_bits(f[0].data, 4, 24, 0x800000u);
    EXPECT_EQ(fw_can_rx_state(&rx, &f[0], &out), FW_CAN_E_RANGE);
    frames(1, f);
    fw_can_put_bits(f[1].data, 28, 20, 0x80000u);
    EXPECT_EQ(fw_can_rx_state(&rx, &f[1], &out), FW_CAN_E_RANGE);
    EXPECT_EQ(rx.bad_range, 2);
    EXPECT_EQ(rx.collecting, 0);   // a rejected frame leaves the counters alone
}

TEST(Codec, EncodeRefusesOutOfRangeAndNonFinite)
{
    auto c = cfg_of(FW_CAN_ROBOT_ARM2, FW_CAN_CLASSIC);
    fw_can_frame f[FW_CAN_MAX_FRAMES];
    int nf = 7;
    fw_state s{};
    s.n = 2;
    s.q_rad[0] = 83.88607;
    s.qd_rad_s[1] = -52.4287;
    EXPECT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &nf), 0);   // the range's ends
    s.q_rad[0] = 83.8861;
    EXPECT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &nf), FW_CAN_E_RANGE);
    EXPECT_EQ(nf, 0);
    s.q_rad[0] = NAN;
    EXPECT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &nf), FW_CAN_E_RANGE);
    s.q_rad[0] = 0;
    s.qd_rad_s[1] = -52.43;
    EXPECT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &nf), FW_CAN_E_RANGE);
    s.qd_rad_s[1] = 0;
    s.n = 3;
    EXPECT_EQ(fw_can_encode_state(&c, &s, f, FW_CAN_MAX_FRAMES, &nf), FW_CAN_E_CFG);
    s.n = 2;
    EXPECT_EQ(fw_can_encode_state(&c, &s, f, 1, &nf), FW_CAN_E_ARG);

    fw_command cmd{};
    cmd.n = 2;
    cmd.tau_nm[1] = 327.68;
    EXPECT_EQ(fw_can_encode_command(&c, &cmd, 0, f, FW_CAN_MAX_FRAMES, &nf), FW_CAN_E_RANGE);
    cmd.tau_nm[1] = INFINITY;
    EXPECT_EQ(fw_can_encode_command(&c, &cmd, 0, f, FW_CAN_MAX_FRAMES, &nf), FW_CAN_E_RANGE);
    auto x = cfg_of(FW_CAN_ROBOT_XJOINT, FW_CAN_FDBUS, 3);
    fw_command t{};
    t.num_tendons = 2;
    t.tension_n[0] = -0.01;   // tendons only pull
    EXPECT_EQ(fw_can_encode_command(&x, &t, 0, f, FW_CAN_MAX_FRAMES, &nf), FW_CAN_E_RANGE);
    t.tension_n[0] = 655.35;  // raw 65535 is the invalid marker
    EXPECT_EQ(fw_can_encode_command(&x, &t, 0, f, FW_CAN_MAX_FRAMES, &nf), FW_CAN_E_RANGE);
    t.tension_n[0] = 655.34;
    EXPECT_EQ(fw_can_encode_command(&x, &t, 0, f, FW_CAN_MAX_FRAMES, &nf), 0);
}

TEST(Codec, CommandDecodeErrors)
{
    auto c = cfg_of(FW_CAN_ROBOT_PUMA560, FW_CAN_CLASSIC);
    fw_can_rx rx;
    ASSERT_EQ(fw_can_rx_init(&rx, &c), 0);
    fw_command cmd{}, out{};
    cmd.n = 6;
    cmd.state_seq = 50;
    for (int j = 0; j < 6; ++j)
        cmd.tau_nm[j] = j - 2.5;
    fw_can_frame f[FW_CAN_MAX_FRAMES], g[FW_CAN_MAX_FRAMES];
    int nf = 0;
    ASSERT_EQ(fw_can_encode_command(&c, &cmd, 9, f, FW_CAN_MAX_FRAMES, &nf), 0);
    ASSERT_EQ(nf, 2);
    EXPECT_EQ(f[0].id, 0x210u);
    EXPECT_EQ(f[1].id, 0x211u);
    EXPECT_EQ(f[0].len, 8);
    // Mode 7 is no mode.
    std::memcpy(g, f, sizeof g);
    fw_can_put_bits(g[0].data, 8, 8, 7);
    EXPECT_EQ(fw_can_rx_command(&rx, &g[0], 52, &out), FW_CAN_E_RANGE);
    // Torque raw -32768 is invalid.
    std::memcpy(g, f, sizeof g);
    fw_can_put_bits(g[1].data, 16, 16, 0x8000u);
    EXPECT_EQ(fw_can_rx_command(&rx, &g[1], 52, &out), FW_CAN_E_RANGE);
    // The two frames of one command name different states.
    std::memcpy(g, f, sizeof g);
    fw_can_put_bits(g[1].data, 4, 4, 3);
    EXPECT_EQ(fw_can_rx_command(&rx, &g[0], 52, &out), FW_CAN_OK);
    EXPECT_EQ(fw_can_rx_command(&rx, &g[1], 52, &out), FW_CAN_E_RANGE);
    EXPECT_EQ(fw_can_rx_command(&rx, &f[1], 52, &out), FW_CAN_READY);
    EXPECT_EQ(out.state_seq, 50);
    EXPECT_NEAR(out.tau_nm[5], 2.5, 1e-12);
    // The same command again is stale.
    EXPECT_EQ(fw_can_rx_command(&rx, &f[0], 52, &out), FW_CAN_E_REPEATED);
    // Unknown ID and wrong DLC.
    std::memcpy(g, f, sizeof g);
    g[0].id = 0x212;
    EXPECT_EQ(fw_can_rx_command(&rx, &g[0], 52, &out), FW_CAN_E_ID);
    g[0].id = 0x210;
    g[0].len = 7;
    EXPECT_EQ(fw_can_rx_command(&rx, &g[0], 52, &out), FW_CAN_E_DLC);
}

TEST(Codec, CommandSeqIsRecoveredAtBothEndsOfInt64)
{
    // The 4-bit echo names the newest seq at or before the reference whose
    // low bits match; near INT64_MIN that seq wraps to the top (mod 2^64).
    auto c = cfg_of(FW_CAN_ROBOT_ARM2, FW_CAN_CLASSIC);
    struct Case { int64_t state_seq, ref_seq, want; };
    const Case cases[] = {
        {INT64_MAX, INT64_MAX, INT64_MAX},
        {INT64_MAX - 20, INT64_MAX, INT64_MAX - 4},   // echo 0xb, ref ends in 0xf: 4 back
        {INT64_MIN, INT64_MIN + 3, INT64_MIN},
        {INT64_MAX, INT64_MIN + 3, INT64_MAX},                 // echo 15 > ref's 3: wraps
    };
    for (const Case &k : cases) {
        fw_can_rx rx;
        ASSERT_EQ(fw_can_rx_init(&rx, &c), 0);
        fw_command cmd{}, out{};
        cmd.n = 2;
        cmd.state_seq = k.state_seq;
        fw_can_frame f[FW_CAN_MAX_FRAMES];
        int nf = 0;
        ASSERT_EQ(fw_can_encode_command(&c, &cmd, 1, f, FW_CAN_MAX_FRAMES, &nf), 0);
        int rc = FW_CAN_OK;
        for (int i = 0; i < nf; ++i) rc = fw_can_rx_command(&rx, &f[i], k.ref_seq, &out);
        ASSERT_EQ(rc, FW_CAN_READY);
        EXPECT_EQ(out.state_seq, k.want) << k.state_seq << " " << k.ref_seq;
    }
}

TEST(Codec, ConfigurationChecks)
{
    auto c = cfg_of(FW_CAN_ROBOT_XJOINT, FW_CAN_CLASSIC, 7);
    EXPECT_EQ(fw_can_cfg_check(&c), FW_CAN_E_CFG);
    c.n_joints = 1;
    EXPECT_EQ(fw_can_cfg_check(&c), FW_CAN_E_CFG);
    c = cfg_of(FW_CAN_ROBOT_PUMA560, FW_CAN_FDBUS);
    EXPECT_EQ(fw_can_cfg_check(&c), 0);
    uint32_t ids[8];
    uint8_t lens[8];
    ASSERT_EQ(fw_can_state_frames(&c, ids, lens, 8), 1);
    EXPECT_EQ(ids[0], 0x256u);
    EXPECT_EQ(lens[0], 48);   // 4 + 6 x 44 = 268 bits = 34 bytes -> 48
    ASSERT_EQ(fw_can_command_frames(&c, ids, lens, 8), 1);
    EXPECT_EQ(ids[0], 0x240u);
    EXPECT_EQ(lens[0], 16);   // 2 + 12 = 14 -> 16
    c.period_s = 0;
    EXPECT_EQ(fw_can_cfg_check(&c), FW_CAN_E_CFG);
}


// The public field helpers against the definition, one bit at a time: bit b
// of a frame is bit b % 8 of byte b / 8; no other bit changes.
TEST(Codec, FieldHelpersFollowTheBitDefinition)
{
    std::mt19937_64 rng(3);
    for (int k = 0; k < 20000; ++k) {
        uint8_t d[FW_CAN_MAX_LEN], want[FW_CAN_MAX_LEN];
        for (auto& b : d)
            b = static_cast<uint8_t>(rng());
        const int len = static_cast<int>(rng() % 33), start = static_cast<int>(rng() % (8 * FW_CAN_MAX_LEN - 31));
        const uint32_t v = static_cast<uint32_t>(rng());
        uint32_t got_want = 0;
        std::memcpy(want, d, sizeof d);
        for (int i = 0; i < len; ++i) {
            const int b = start + i;
            got_want |= static_cast<uint32_t>(d[b / 8] >> (b % 8) & 1u) << i;
            want[b / 8] = static_cast<uint8_t>((want[b / 8] & ~(1u << (b % 8))) | (v >> i & 1u) << (b % 8));
        }
        ASSERT_EQ(fw_can_get_bits(d, start, len), got_want) << start << " " << len;
        fw_can_put_bits(d, start, len, v);
        ASSERT_EQ(0, std::memcmp(d, want, sizeof d)) << start << " " << len;
    }
}

}  // namespace
