// rcs-sim's port to the firmware: the seq a CAN echo's low bits name, and
// LcmPort's verdict on commands built by hand from the LCM types' definitions
// (lcmtypes/arm_command_t.lcm, tendon_command_t.lcm) over a private LCM port.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "lcm_port.hpp"
#include "port.hpp"
#include "rcs/arm_command_t.hpp"
#include "rcs/tendon_command_t.hpp"

namespace {

using rcs_sim::seq_from_low_bits;

TEST(SimPort, LowBitsNameTheNewestStateAtOrBeforeTheAwaitedOne) {
  EXPECT_EQ(seq_from_low_bits(35, 3, 16), 35);   // 35 = 2 * 16 + 3
  EXPECT_EQ(seq_from_low_bits(35, 2, 16), 34);
  EXPECT_EQ(seq_from_low_bits(35, 4, 16), 20);   // 36 is not sent yet: the one before with bits 4
  EXPECT_EQ(seq_from_low_bits(16, 15, 16), 15);
  EXPECT_EQ(seq_from_low_bits(0, 3, 16), -13);   // before the run: no such state
  EXPECT_EQ(seq_from_low_bits(70000, 70000 % 65536, 65536), 70000);
}

TEST(SimPort, InputsValid) {
  EXPECT_TRUE(rcs_sim::inputs_valid(Eigen::Vector2d(-1.0, 2.0), false));
  EXPECT_FALSE(rcs_sim::inputs_valid(Eigen::Vector2d(-1.0, 2.0), true));  // a tendon only pulls
  EXPECT_TRUE(rcs_sim::inputs_valid(Eigen::Vector2d(0.0, 2.0), true));
  EXPECT_FALSE(rcs_sim::inputs_valid(Eigen::Vector2d(NAN, 2.0), false));
  EXPECT_FALSE(rcs_sim::inputs_valid(Eigen::Vector2d(1.0, INFINITY), true));
}

std::string private_url() {
  return "udpm://239.255.76.67:" + std::to_string(7700 + (getpid() * 37 + 11) % 8000) + "?ttl=0";
}

struct Taken {
  std::vector<std::vector<double>> u;
  std::vector<int64_t> seq;
};

// Receives until `expected` commands arrived (or 3 s passed).
void receive_all(rcs_sim::LcmPort* port, int64_t expected, Taken* t) {
  const rcs_sim::CommandSink sink = [t](const rcs::VecN& u, int64_t seq) {
    t->u.emplace_back(u.data(), u.data() + u.size());
    t->seq.push_back(seq);
  };
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (port->counters().received < expected && std::chrono::steady_clock::now() < end)
    ASSERT_GE(port->receive(100, 0, sink), 0);
}

template <class Msg>
void publish(lcm::LCM* lcm, const std::string& channel, const Msg& m) {
  ASSERT_EQ(lcm->publish(channel, &m), 0);
}

// The firmware's side: a second LCM on the same private URL.
class LcmPortTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(fw.good()); }
  lcm::LCM fw{private_url()};
};

rcs::arm_command_t arm_command(int64_t state_seq, double tau_1, double tau_2) {
  rcs::arm_command_t c{};
  c.state_seq = state_seq;
  c.num_joints = 2;
  c.mode = rcs::arm_command_t::MODE_TORQUE;
  c.tau_nm[0] = tau_1;
  c.tau_nm[1] = tau_2;
  return c;
}

TEST_F(LcmPortTest, ArmCommandsBadOnesCounted) {
  rcs_sim::LcmPort port(private_url(), 2, false);
  const rcs::arm_command_t good = arm_command(41, 1.5, -0.25);
  rcs::arm_command_t joints = good, mode = good, nan_unused = good, safe = good;
  joints.num_joints = 3;
  mode.mode = 7;
  nan_unused.tau_nm[6] = NAN;  // beyond num_joints, still a broken sender
  safe.mode = rcs::arm_command_t::MODE_SAFE;
  safe.state_seq = 42;
  publish(&fw, "ARM_COMMAND", good);
  publish(&fw, "ARM_COMMAND", joints);
  publish(&fw, "ARM_COMMAND", mode);
  publish(&fw, "ARM_COMMAND", nan_unused);
  const uint8_t junk[5] = {1, 2, 3, 4, 5};
  fw.publish("ARM_COMMAND", junk, sizeof junk);
  publish(&fw, "ARM_COMMAND", safe);
  Taken t;
  receive_all(&port, 6, &t);
  EXPECT_EQ(port.counters().received, 6);
  EXPECT_EQ(port.counters().rejected, 4);
  EXPECT_EQ(port.counters().malformed, 1);
  ASSERT_EQ(t.seq, (std::vector<int64_t>{41, 42}));
  EXPECT_EQ(t.u[0], (std::vector<double>{1.5, -0.25}));
  Taken none;
  EXPECT_EQ(port.receive(0, 0, [&](const rcs::VecN&, int64_t) { none.seq.push_back(0); }), 0);  // nothing pending
}

TEST_F(LcmPortTest, TendonCommandsOnlyPull) {
  rcs_sim::LcmPort port(private_url(), 2, true);
  rcs::tendon_command_t good{};
  good.state_seq = 7;
  good.num_tendons = 2;
  good.mode = rcs::tendon_command_t::MODE_TENSION;
  good.tension_n[0] = 12.0;  // f_L; f_R = 0: slack is allowed, pushing is not
  rcs::tendon_command_t push = good, nan_unused = good, count = good;
  push.tension_n[1] = -0.5;
  nan_unused.tension_n[3] = NAN;
  count.num_tendons = 3;
  publish(&fw, "TENDON_COMMAND", push);
  publish(&fw, "TENDON_COMMAND", nan_unused);
  publish(&fw, "TENDON_COMMAND", count);
  publish(&fw, "TENDON_COMMAND", good);
  publish(&fw, "ARM_COMMAND", rcs::arm_command_t{});  // not the tendon robot's channel
  Taken t;
  receive_all(&port, 4, &t);
  EXPECT_EQ(port.counters().received, 4);
  EXPECT_EQ(port.counters().rejected, 3);
  EXPECT_EQ(port.counters().malformed, 0);
  ASSERT_EQ(t.seq, (std::vector<int64_t>{7}));
  EXPECT_EQ(t.u[0], (std::vector<double>{12.0, 0.0}));
}

}  // namespace
