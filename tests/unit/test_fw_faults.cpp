// The core pieces against hand computations: the safe-reaction ramp,
// the torque rate limiter, the sliding windows of link quality and overrun
// budget, and the state machine of the tick (init -> armed -> running ->
// fault -> reset), every fault reason the core raises.
#include <gtest/gtest.h>

#include <cmath>

extern "C" {
#include "fw_arm2.h"
#include "fw_controller.h"
#include "fw_limits.h"
#include "fw_model.h"
#include "robot_load.h"
}

#ifndef RCS_ROOT
#define RCS_ROOT "."
#endif

namespace {

// ---- the pieces ----

TEST(SafeRamp, LinearFromTheLastCommandToZeroWithDamping)
{
    // R = 4, tau_last = 8, D = 0.5, qd = 2: (1 - (j+1)/4) 8 - 1 = 5, 3, 1, -1, then 0.
    const double want[] = {5.0, 3.0, 1.0, -1.0, 0.0, 0.0};
    for (int j = 0; j < 6; ++j) EXPECT_DOUBLE_EQ(want[j], fw_safe_ramp(j, 4, 8.0, 0.5, 2.0, 50.0)) << j;
    // without damping the last ramp tick is already zero
    EXPECT_DOUBLE_EQ(0.0, fw_safe_ramp(3, 4, 8.0, 0.0, 0.0, 50.0));
    // the damping opposes the velocity, clamped at tau_max
    EXPECT_DOUBLE_EQ(-10.0, fw_safe_ramp(3, 4, 0.0, 20.0, 3.0, 10.0));
    EXPECT_DOUBLE_EQ(10.0, fw_safe_ramp(3, 4, 0.0, 20.0, -3.0, 10.0));
    // R = 0: zero at once
    EXPECT_DOUBLE_EQ(0.0, fw_safe_ramp(0, 0, 8.0, 0.5, 2.0, 50.0));
}

TEST(RateLimit, StepIsBoundedAndCounted)
{
    int c = 0;
    EXPECT_DOUBLE_EQ(1.5, fw_rate_limit(1.5, 1.0, 2.0, &c));
    EXPECT_EQ(0, c);
    EXPECT_DOUBLE_EQ(3.0, fw_rate_limit(10.0, 1.0, 2.0, &c));
    EXPECT_EQ(1, c);
    c = 0;
    EXPECT_DOUBLE_EQ(-1.0, fw_rate_limit(-10.0, 1.0, 2.0, &c));
    EXPECT_EQ(1, c);
    c = 0;
    EXPECT_DOUBLE_EQ(-10.0, fw_rate_limit(-10.0, 1.0, 0.0, &c)) << "0: no limit";
    EXPECT_EQ(0, c);
}

TEST(Window, ShareOfTheLastTicks)
{
    static fw_window w;
    fw_window_init(&w, 5);
    EXPECT_DOUBLE_EQ(1.0, fw_window_share(&w));
    const int seq[] = {1, 0, 0, 1, 0, 1, 1};   // windows: .. [1 0 0 1 0] -> [0 0 1 0 1] -> [0 1 0 1 1]
    for (int k = 0; k < 4; ++k) fw_window_push(&w, seq[k]);
    EXPECT_FALSE(fw_window_full(&w));
    EXPECT_DOUBLE_EQ(2.0 / 4.0, fw_window_share(&w));
    fw_window_push(&w, seq[4]);
    EXPECT_TRUE(fw_window_full(&w));
    EXPECT_DOUBLE_EQ(2.0 / 5.0, fw_window_share(&w));
    fw_window_push(&w, seq[5]);
    EXPECT_EQ(2, w.ones);
    fw_window_push(&w, seq[6]);
    EXPECT_EQ(3, w.ones);
    fw_window_mark_last(&w);               // already set: no change
    EXPECT_EQ(3, w.ones);
    fw_window_push(&w, 0);                 // [1 0 1 1 0]
    fw_window_mark_last(&w);               // [1 0 1 1 1]
    EXPECT_EQ(4, w.ones);
}

TEST(Window, LargeWindowOverManyTicks)
{
    static fw_window w;
    fw_window_init(&w, 1000);
    for (int k = 0; k < 5000; ++k) fw_window_push(&w, k % 3 == 0);   // every 3rd
    EXPECT_TRUE(fw_window_full(&w));
    // ticks 4000..4999: k % 3 == 0 for 4002, 4005, .., 4998: 333 ticks
    EXPECT_EQ(333, w.ones);
    fw_window_init(&w, 100000);
    EXPECT_EQ(FW_WINDOW_MAX, w.size);
}

// ---- the tick ----

fw_model load_arm2()
{
    fw_model m;
    char err[512];
    if (fw_robot_load(RCS_ROOT "/host/robots/arm2.robot", &m, err, sizeof err) != 0) ADD_FAILURE() << err;
    return m;
}

struct Faults : ::testing::Test {
    fw_model m;
    fw_ctrl_config c{};
    fw_ctrl_data d{};
    fw_command cmd{};
    void SetUp() override
    {
        m = load_arm2();
        c.model = &m;
        c.period_s = 1e-3;
        c.stale_limit_ticks = 20;
        c.traj.n = 2;
        c.traj.tf_s = 3.0;
        ASSERT_EQ(0, fw_arm2_ikine(&m.u.arm2, 0.0, 0.3, 1, c.traj.q0_rad));
        ASSERT_EQ(0, fw_arm2_ikine(&m.u.arm2, 0.3554, 0.0, 1, c.traj.qf_rad));
        c.smc.n = 2; c.smc.kind = FW_SMC_PI_SAT; c.smc.Ts_s = 1e-3;
        for (int i = 0; i < 2; ++i) { c.smc.C[i] = 5; c.smc.Phi[i] = 0.5; c.smc.KI[i] = 75; c.smc.K[i] = 500; }
        // the app's defaults
        c.arm_ticks = 10;
        c.joint_margin_rad = 0.05;
        c.velocity_margin = 0.1;
        c.torque_limit_ticks = 50;
        c.link_window_ticks = 1000;
        c.link_quality_min = 0.5;
        c.overrun_budget = 10;
        c.safe_ramp_ticks = 100;
        for (int i = 0; i < 2; ++i) { c.safe_damping_nm_s_rad[i] = 0.5; c.tau_rate_max_nm_s[i] = 2000; }
        ASSERT_EQ(0, fw_ctrl_init(&c, &d));
    }
    fw_state state(int64_t seq)
    {
        fw_state s{};
        s.seq = seq; s.t_s = seq * 1e-3; s.n = 2;
        s.q_rad[0] = c.traj.q0_rad[0]; s.q_rad[1] = c.traj.q0_rad[1];
        return s;
    }
    int64_t seq = 0;
    int good(int k = 1)
    {
        int r = 0;
        for (int i = 0; i < k; ++i) { fw_state s = state(seq++); r = fw_ctrl_tick(&c, &d, &s, &cmd); }
        return r;
    }
};

TEST_F(Faults, InitArmedRunning)
{
    EXPECT_EQ(FW_RUN_INIT, d.state);
    EXPECT_EQ(0, fw_ctrl_tick(&c, &d, nullptr, &cmd));
    EXPECT_EQ(FW_RUN_INIT, d.state) << "no state yet";
    for (int k = 0; k < 10; ++k) {
        ASSERT_EQ(1, good());
        EXPECT_EQ(FW_RUN_ARMED, d.state) << k;
        EXPECT_EQ(FW_MODE_TORQUE, cmd.mode);
        // the trajectory's clock runs from the first state; at rest at its start
        EXPECT_NEAR(c.traj.q0_rad[0], d.sp.q_rad[0], 1e-4 * std::fabs(c.traj.qf_rad[0] - c.traj.q0_rad[0]));
        EXPECT_DOUBLE_EQ(k * 1e-3, d.sp.t_s);
    }
    ASSERT_EQ(1, good());
    EXPECT_EQ(FW_RUN_RUNNING, d.state);
    EXPECT_DOUBLE_EQ(10e-3, d.sp.t_s) << "running continues the same clock";
}

TEST_F(Faults, AMissInArmedRestartsTheCount)
{
    good(5);
    fw_ctrl_tick(&c, &d, nullptr, &cmd);
    good(10);
    EXPECT_EQ(FW_RUN_ARMED, d.state);
    good(1);
    EXPECT_EQ(FW_RUN_RUNNING, d.state);
}

TEST_F(Faults, JointLimitAndVelocityLimitWithTheirMargins)
{
    good(20);
    fw_state s = state(seq++);
    s.q_rad[1] = m.q_max_rad[1] + 0.049;   // inside the margin
    fw_ctrl_tick(&c, &d, &s, &cmd);
    EXPECT_EQ(FW_RUN_RUNNING, d.state);
    s = state(seq++);
    s.q_rad[1] = m.q_max_rad[1] + 0.051;
    fw_ctrl_tick(&c, &d, &s, &cmd);
    EXPECT_EQ(FW_RUN_FAULT, d.state);
    EXPECT_STREQ("joint_limit", fw_fault_name(d.fault));
    EXPECT_EQ(FW_MODE_SAFE, cmd.mode);

    ASSERT_EQ(0, fw_ctrl_init(&c, &d));
    good(20);
    s = state(seq++);
    s.qd_rad_s[0] = -20.0 * 1.099;
    fw_ctrl_tick(&c, &d, &s, &cmd);
    EXPECT_EQ(FW_RUN_RUNNING, d.state);
    s = state(seq++);
    s.qd_rad_s[0] = -20.0 * 1.101;
    fw_ctrl_tick(&c, &d, &s, &cmd);
    EXPECT_STREQ("velocity_limit", fw_fault_name(d.fault));
}

TEST_F(Faults, FrozenStateWhenQStopsWhileQdSaysTheJointsMove)
{
    c.frozen_ticks = 20;
    c.frozen_motion_rad = 1e-3;
    for (int i = 0; i < 2; ++i) c.traj.qf_rad[i] = c.traj.q0_rad[i];   // a setpoint at rest
    ASSERT_EQ(0, fw_ctrl_init(&c, &d));
    // At rest: q identical to the bit for 2 s with qd noise of 2e-3 rad/s on
    // each joint (mean 4e-3 rad/s summed, 1e-3 rad needs 0.05 rad/s): no fault.
    for (int k = 0; k < 2000; ++k) {
        fw_state s = state(seq++);
        s.qd_rad_s[0] = (k % 2 ? 2e-3 : -2e-3);
        s.qd_rad_s[1] = (k % 3 ? 2e-3 : -2e-3);
        fw_ctrl_tick(&c, &d, &s, &cmd);
    }
    EXPECT_EQ(FW_RUN_RUNNING, d.state);
    EXPECT_EQ(1999, d.frozen_run);
    // A q that moves resets the run.
    fw_state s = state(seq++);
    s.q_rad[0] += 3.8e-4;
    fw_ctrl_tick(&c, &d, &s, &cmd);
    EXPECT_EQ(0, d.frozen_run);
    // Frozen at qd = 0.06 rad/s: 0.06 * 1e-3 * 20 = 1.2e-3 rad > 1e-3 by the
    // 20th repeated state (17 repeats: 1.02e-3 rad but below 20 states).
    const double q0 = s.q_rad[0];
    for (int k = 1; k <= 19; ++k) {
        s = state(seq++);
        s.q_rad[0] = q0;
        s.qd_rad_s[0] = 0.06;
        fw_ctrl_tick(&c, &d, &s, &cmd);
        ASSERT_EQ(FW_RUN_RUNNING, d.state) << k;
    }
    s = state(seq++);
    s.q_rad[0] = q0;
    s.qd_rad_s[0] = 0.06;
    fw_ctrl_tick(&c, &d, &s, &cmd);
    EXPECT_EQ(FW_RUN_FAULT, d.state);
    EXPECT_STREQ("frozen_state", fw_fault_name(d.fault));
    EXPECT_EQ(FW_MODE_SAFE, cmd.mode);
    // the reset is refused until q moves again
    EXPECT_EQ(0, fw_ctrl_reset(&c, &d));
    s = state(seq++);
    s.q_rad[0] = q0 + 3.8e-4;
    fw_ctrl_tick(&c, &d, &s, &cmd);
    EXPECT_EQ(1, fw_ctrl_reset(&c, &d));
}

TEST_F(Faults, FrozenRunCountsASeqJumpAcrossTheWholeInt64Range)
{
    // Sequence numbers come off the wire: a repeat of q from seq -2^63 to
    // 2^63 - 1 spans 2^64 - 1 ticks, which int64 cannot hold.
    c.frozen_ticks = 20;
    c.frozen_motion_rad = 1e-3;
    ASSERT_EQ(0, fw_ctrl_init(&c, &d));
    fw_state s = state(0);
    s.seq = INT64_MIN;
    s.qd_rad_s[0] = 0.5;
    fw_ctrl_tick(&c, &d, &s, &cmd);
    s.seq = INT64_MAX;
    fw_ctrl_tick(&c, &d, &s, &cmd);
    EXPECT_EQ(1, d.frozen_run);
    EXPECT_DOUBLE_EQ(0.5 * 1e-3 * 18446744073709551615.0, d.frozen_motion_rad);
}

TEST_F(Faults, TorqueLimitAfterTheClampActsLongerThanTheLimit)
{
    for (int i = 0; i < 2; ++i) c.smc.K[i] = 1e6;   // saturates far from the setpoint
    c.tau_rate_max_nm_s[0] = c.tau_rate_max_nm_s[1] = 0.0;
    ASSERT_EQ(0, fw_ctrl_init(&c, &d));
    int k = 0;
    for (; k < 200 && d.state != FW_RUN_FAULT; ++k) {
        fw_state s = state(seq++);
        s.q_rad[0] += 0.5;
        fw_ctrl_tick(&c, &d, &s, &cmd);
    }
    // clamped from the first tick: 50 clamped ticks are allowed, the 51st faults
    EXPECT_EQ(51, k);
    EXPECT_STREQ("torque_limit", fw_fault_name(d.fault));
    EXPECT_EQ(2 * 51, d.torque_clamps) << "both joints (H couples them), every tick the law ran";
}

TEST_F(Faults, RateLimiterCountsAndBoundsTheStep)
{
    good(30);
    const double before = cmd.tau_nm[0];
    fw_state s = state(seq++);
    s.q_rad[0] += 0.3;                      // the law asks for a big step
    fw_ctrl_tick(&c, &d, &s, &cmd);
    EXPECT_NEAR(std::fabs(cmd.tau_nm[0] - before), 2000 * 1e-3, 1e-12);
    EXPECT_GE(d.torque_rate_clamps, 1);
}

TEST_F(Faults, SafeRampCompletesWithinTheRampTicksAndLatches)
{
    good(50);
    const double last[2] = {cmd.tau_nm[0], cmd.tau_nm[1]};
    ASSERT_GT(std::fabs(last[0]), 0.1);
    // stale: 21 missed ticks fault; bridged ticks have no measured velocity
    for (int k = 0; k < 21; ++k) fw_ctrl_tick(&c, &d, nullptr, &cmd);
    ASSERT_EQ(FW_RUN_FAULT, d.state);
    EXPECT_STREQ("stale_state", fw_fault_name(d.fault));
    const double last_sent[2] = {d.tau_fault_nm[0], d.tau_fault_nm[1]};
    EXPECT_EQ(FW_MODE_SAFE, cmd.mode);
    EXPECT_NEAR(cmd.tau_nm[0], 0.99 * last_sent[0], 1e-12);
    for (int j = 1; j < 100; ++j) {
        fw_ctrl_tick(&c, &d, nullptr, &cmd);
        EXPECT_NEAR(cmd.tau_nm[1], (1.0 - (j + 1) / 100.0) * last_sent[1], 1e-12) << j;
    }
    EXPECT_EQ(0.0, cmd.tau_nm[0]);
    EXPECT_EQ(0.0, cmd.tau_nm[1]);
    // fresh states again: damping on measured velocity, still latched
    for (int k = 0; k < 50; ++k) good();
    EXPECT_EQ(FW_RUN_FAULT, d.state);
    EXPECT_EQ(FW_MODE_SAFE, cmd.mode);
    EXPECT_EQ(0.0, cmd.tau_nm[0]);
    (void)last;
}

TEST_F(Faults, ResetIsRefusedWhileTheConditionPersistsThenArmsAndRuns)
{
    EXPECT_EQ(0, fw_ctrl_reset(&c, &d)) << "nothing to reset";
    EXPECT_EQ(1, d.resets_refused);
    good(30);
    for (int k = 0; k < 25; ++k) fw_ctrl_tick(&c, &d, nullptr, &cmd);
    ASSERT_STREQ("stale_state", fw_fault_name(d.fault));
    EXPECT_EQ(0, fw_ctrl_reset(&c, &d)) << "still no state";
    EXPECT_EQ(FW_RUN_FAULT, d.state);
    EXPECT_EQ(2, d.resets_refused);
    good();
    ASSERT_EQ(1, fw_ctrl_reset(&c, &d));
    EXPECT_EQ(1, d.resets_accepted);
    EXPECT_EQ(FW_RUN_ARMED, d.state);
    EXPECT_STREQ("", fw_fault_name(d.fault));
    for (int k = 0; k < 10; ++k) { good(); EXPECT_EQ(FW_RUN_ARMED, d.state); }
    good();
    EXPECT_EQ(FW_RUN_RUNNING, d.state);
    EXPECT_EQ(FW_MODE_TORQUE, cmd.mode);
    EXPECT_EQ(c.traj.q0_rad[0], d.sp.q_rad[0]) << "after a reset the pose of the reset is held";
    EXPECT_EQ(0.0, d.sp.qd_rad_s[0]);
}

TEST_F(Faults, NonfiniteStateResetNeedsAFiniteState)
{
    good(20);
    fw_state s = state(seq++);
    s.q_rad[0] = NAN;
    fw_ctrl_tick(&c, &d, &s, &cmd);
    ASSERT_STREQ("nonfinite_state", fw_fault_name(d.fault));
    EXPECT_EQ(0, fw_ctrl_reset(&c, &d));
    good();
    EXPECT_EQ(1, fw_ctrl_reset(&c, &d));
}

TEST_F(Faults, BusOffLatchesSafeAtOnceAndResetsOnceStatesComeBack)
{
    good(30);
    ASSERT_EQ(FW_RUN_RUNNING, d.state);
    const double tau = cmd.tau_nm[0];
    fw_ctrl_fault(&d, FW_FAULT_BUS_OFF);      // the app, on a CAN_ERR_BUSOFF error frame
    ASSERT_STREQ("bus_off", fw_fault_name(d.fault));
    fw_ctrl_tick(&c, &d, nullptr, &cmd);
    EXPECT_EQ(FW_MODE_SAFE, cmd.mode) << "the very next tick answers safe";
    EXPECT_EQ(tau, d.tau_fault_nm[0]) << "the ramp starts from the last command sent";
    EXPECT_NEAR(0.99 * tau, cmd.tau_nm[0], 1e-12) << "the ramp's first step (no measured velocity: no damping)";
    fw_ctrl_fault(&d, FW_FAULT_STALE_STATE);
    EXPECT_STREQ("bus_off", fw_fault_name(d.fault)) << "latched: the first reason stays";
    EXPECT_EQ(0, fw_ctrl_reset(&c, &d)) << "still off the bus (no fresh state)";
    good();
    EXPECT_EQ(1, fw_ctrl_reset(&c, &d));
    EXPECT_EQ(FW_RUN_ARMED, d.state);
}

TEST_F(Faults, LinkQualityOnlyOnceTheWindowIsFull)
{
    for (int i = 0; i < 2; ++i) c.traj.qf_rad[i] = c.traj.q0_rad[i];   // the plant here stands still
    ASSERT_EQ(0, fw_ctrl_init(&c, &d));
    // every 3rd state: 1/3 < 0.5, bridged within the stale limit
    int k = 0;
    for (; k < 3000 && d.state != FW_RUN_FAULT; ++k) {
        if (k % 3 == 0) { fw_state s = state(k); fw_ctrl_tick(&c, &d, &s, &cmd); }
        else fw_ctrl_tick(&c, &d, nullptr, &cmd);
    }
    EXPECT_EQ(1000, k) << "the 1000th tick fills the window";
    EXPECT_STREQ("link_quality", fw_fault_name(d.fault));
    EXPECT_NEAR(fw_ctrl_link_quality(&d), 334.0 / 1000.0, 1e-12);
    EXPECT_EQ(0, fw_ctrl_reset(&c, &d)) << "still a poor link";
    for (int j = 0; j < 400; ++j, ++k) { fw_state s = state(k); fw_ctrl_tick(&c, &d, &s, &cmd); }
    EXPECT_GE(fw_ctrl_link_quality(&d), 0.5);
    EXPECT_EQ(1, fw_ctrl_reset(&c, &d));
}

TEST_F(Faults, OverrunBudgetInTheLast1000Ticks)
{
    for (int i = 0; i < 2; ++i) c.traj.qf_rad[i] = c.traj.q0_rad[i];   // the plant here stands still
    ASSERT_EQ(0, fw_ctrl_init(&c, &d));
    good(20);
    // 10 overruns spread over 1000 ticks: within the budget
    for (int k = 0; k < 1000; ++k) {
        good();
        if (k % 100 == 0) fw_ctrl_overrun(&c, &d);
    }
    EXPECT_EQ(FW_RUN_RUNNING, d.state);
    EXPECT_EQ(10, d.overrun.ones);
    good(5);                                 // the first overrun (k = 0) has left the window
    EXPECT_EQ(9, d.overrun.ones);
    fw_ctrl_overrun(&c, &d);
    fw_ctrl_overrun(&c, &d);                 // twice on one tick counts once
    EXPECT_EQ(10, d.overrun.ones);
    good();
    fw_ctrl_overrun(&c, &d);                 // the 11th in the window
    EXPECT_EQ(FW_RUN_FAULT, d.state);
    EXPECT_STREQ("overrun_budget", fw_fault_name(d.fault));
    EXPECT_EQ(0, fw_ctrl_reset(&c, &d));
    good(1000);
    EXPECT_EQ(1, fw_ctrl_reset(&c, &d));
    EXPECT_EQ(13, d.overruns);
}

TEST_F(Faults, ZeroedLimitsKeepThePlainBehaviour)
{
    fw_ctrl_config z{};
    z.model = &m; z.period_s = 1e-3; z.stale_limit_ticks = 20; z.traj = c.traj; z.smc = c.smc;
    ASSERT_EQ(0, fw_ctrl_init(&z, &d));
    fw_state s = state(0);
    ASSERT_EQ(1, fw_ctrl_tick(&z, &d, &s, &cmd));
    EXPECT_EQ(FW_RUN_RUNNING, d.state) << "arm_ticks = 0: running at the first state";
    for (int k = 0; k < 21; ++k) fw_ctrl_tick(&z, &d, nullptr, &cmd);
    EXPECT_EQ(FW_RUN_FAULT, d.state);
    EXPECT_EQ(0.0, cmd.tau_nm[0]) << "safe_ramp_ticks = 0: zero torque at once";
}

TEST_F(Faults, BadLimitSettingsAreRejected)
{
    fw_ctrl_config b = c;
    b.link_quality_min = 1.5;
    EXPECT_EQ(-1, fw_ctrl_init(&b, &d));
    b = c;
    b.tau_rate_max_nm_s[1] = NAN;
    EXPECT_EQ(-1, fw_ctrl_init(&b, &d));
    b = c;
    b.safe_ramp_ticks = -1;
    EXPECT_EQ(-1, fw_ctrl_init(&b, &d));
}

}  // namespace
