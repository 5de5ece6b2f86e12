// The option table (fw_setup_option: one key, '-' or '_', a value in range
// or a one-line error) and the configuration builder (fw_setup_build: the
// pure function from options and robot file to fw_ctrl_config), shared by
// rcs-fw and the microcontroller image. Expected values come from the
// geometry and the sampled-data condition worked out here, not from the code.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

extern "C" {
#include "fw_setup.h"
#include "robot_load.h"
}

#ifndef RCS_ROOT
#define RCS_ROOT "."
#endif

namespace {

struct Fw {
    fw_setup s;
    char err[512] = "";
    explicit Fw(const char *robot = RCS_ROOT "/host/robots/arm2.robot")
    {
        std::memset(&s, 0, sizeof s);
        fw_setup_defaults(&s);
        EXPECT_EQ(0, fw_robot_load(robot, &s.model, err, sizeof err)) << err;
    }
    int opt(const char *key, const char *val) { return fw_setup_option(&s, key, val, err, sizeof err); }
    int build() { return fw_setup_build(&s, err, sizeof err); }
};

TEST(OptionTable, DashAndUnderscoreNameTheSameOption)
{
    const char *pairs[][3] = {{"stale-ticks", "stale_ticks", "7"}, {"wait-state", "wait_state", "3"},
                              {"lockstep-timeout", "lockstep_timeout", "0.5"}, {"d-bound", "d_bound", "0.25"},
                              {"from-q", "from_q", "0.1,0.2"}, {"f-max", "f_max", "55"}};
    for (const auto &p : pairs) {
        Fw a, b;
        ASSERT_EQ(0, a.opt(p[0], p[2])) << a.err;
        ASSERT_EQ(0, b.opt(p[1], p[2])) << b.err;
        EXPECT_EQ(0, std::memcmp(&a.s.opt, &b.s.opt, sizeof a.s.opt)) << p[0];
        Fw d;   // and the option did change something
        EXPECT_NE(0, std::memcmp(&a.s.opt, &d.s.opt, sizeof a.s.opt)) << p[0];
    }
    Fw a;
    ASSERT_EQ(0, a.opt("stale-ticks", "7"));
    EXPECT_EQ(a.s.opt.stale_ticks, 7);
}

TEST(OptionTable, BadInputIsAOneLineErrorNamingTheOption)
{
    const char *bad[][2] = {{"stale-ticks", "-1"},  {"stale-ticks", "2.5"}, {"stale-ticks", "10001"},
                            {"duration", "0"},      {"duration", "nan"},    {"alpha", "-0.1"},
                            {"gain", "-3"},         {"gain", "fast"},       {"C", "1,2,3,4,5,6,7,8"},
                            {"C", "1,,2"},          {"controller", "pid"},  {"clock", "wall"},
                            {"elbow", "up"},        {"output", "alpha8"},   {"tensions", "-1,5"},
                            {"traj", "spline"},     {"cycles", "0"},        {"no-such-option", "1"}};
    for (const auto &b : bad) {
        Fw a;
        EXPECT_EQ(-1, a.opt(b[0], b[1])) << b[0] << " " << b[1];
        const std::string msg = a.err;
        EXPECT_NE(msg.find(std::string("--") + b[0]), std::string::npos) << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
}

TEST(OptionTable, ValuesInRangeAreTaken)
{
    Fw a;
    ASSERT_EQ(0, a.opt("C", "5,6"));
    EXPECT_EQ(a.s.opt.nC, 2);
    EXPECT_EQ(a.s.opt.C[1], 6.0);
    ASSERT_EQ(0, a.opt("gain", "321.5"));
    ASSERT_EQ(0, a.opt("duration", "86400"));
    EXPECT_EQ(a.s.opt.duration_s, 86400.0);
    ASSERT_EQ(0, a.opt("output", "gamma"));
}

// Forward kinematics of the 2-link arm from the robot file's link lengths.
void fk(const fw_model &m, const double *q, double *x, double *y)
{
    const double l1 = m.u.arm2.l_m[0], l2 = m.u.arm2.l_m[1];
    *x = l1 * std::cos(q[0]) + l2 * std::cos(q[0] + q[1]);
    *y = l1 * std::sin(q[0]) + l2 * std::sin(q[0] + q[1]);
}

TEST(ConfigBuilder, Arm2PaperScenarioEndPointsAndFeasibleGain)
{
    Fw a;
    for (auto kv : {std::pair<const char *, const char *>{"from-xy", "0,0.3"}, {"to-xy", "0.3554,0"},
                    {"elbow", "pos"}, {"tf", "3"}, {"phi", "0.5,0.5"}, {"controller", "smc_pi_sat"}})
        ASSERT_EQ(0, a.opt(kv.first, kv.second)) << a.err;
    ASSERT_EQ(0, a.build()) << a.err;
    const fw_ctrl_config &c = a.s.cfg;
    EXPECT_EQ(c.kind, FW_CTRL_SMC);
    EXPECT_EQ(c.traj.n, 2);
    EXPECT_EQ(c.traj.tf_s, 3.0);
    double x, y;
    fk(a.s.model, c.traj.q0_rad, &x, &y);
    EXPECT_NEAR(x, 0.0, 1e-12);
    EXPECT_NEAR(y, 0.3, 1e-12);
    EXPECT_GT(c.traj.q0_rad[1], 0.0);          // elbow pos: q2 > 0
    fk(a.s.model, c.traj.qf_rad, &x, &y);
    EXPECT_NEAR(x, 0.3554, 1e-12);
    EXPECT_NEAR(y, 0.0, 1e-12);
    // The boundary layer sampled at Ts with no delay, s+ = (1 - Ts K / Phi) s,
    // is stable for Ts K / Phi < 2; the feasible gain keeps half of that:
    // K = Phi / Ts = 0.5 / 1e-3 (the nominal model is the firmware's own, lambda = 1).
    EXPECT_NEAR(c.smc.K[0], 0.5 / 1e-3, 1e-9);
    EXPECT_NEAR(c.smc.K[1], 0.5 / 1e-3, 1e-9);
    EXPECT_EQ(c.smc.Ts_s, 1e-3);
    EXPECT_EQ(a.s.data.configured, 1);
}

TEST(ConfigBuilder, RealtimeAssumesOneTickOfDelayAndHalvesTheGain)
{
    Fw a;
    ASSERT_EQ(0, a.opt("clock", "realtime"));
    ASSERT_EQ(0, a.opt("phi", "0.5"));
    ASSERT_EQ(0, a.build()) << a.err;
    EXPECT_EQ(a.s.delay_ticks, 1);
    EXPECT_NEAR(a.s.cfg.smc.K[0], 0.25 / 1e-3, 1e-9);   // the delayed loop's limit is half
}

TEST(ConfigBuilder, GainChoicesAndComputedTorque)
{
    Fw paper, value, ctc;
    ASSERT_EQ(0, paper.opt("gain", "paper"));
    ASSERT_EQ(0, paper.build()) << paper.err;
    EXPECT_EQ(paper.s.cfg.smc.K[0], paper.s.bound.K_bound);   // the bound of eq. (13) itself
    EXPECT_GT(paper.s.bound.K_bound, paper.s.K_feasible);
    ASSERT_EQ(0, value.opt("gain", "321.5"));
    ASSERT_EQ(0, value.build()) << value.err;
    EXPECT_EQ(value.s.cfg.smc.K[1], 321.5);
    ASSERT_EQ(0, ctc.opt("controller", "ctc"));
    ASSERT_EQ(0, ctc.opt("kp", "100,200"));
    ASSERT_EQ(0, ctc.opt("kd", "20"));
    ASSERT_EQ(0, ctc.build()) << ctc.err;
    EXPECT_EQ(ctc.s.cfg.kind, FW_CTRL_CTC);
    EXPECT_EQ(ctc.s.cfg.ctc.kp[1], 200.0);
    EXPECT_EQ(ctc.s.cfg.ctc.kd[1], 20.0);      // one value for every joint
}

TEST(ConfigBuilder, OptionsThatDoNotFitTheRobotAreRefused)
{
    const char *bad[][2] = {{"C", "1,2,3"}, {"from-pose", "nosuchpose"}, {"controller", "tendon_ctc"},
                            {"to-q", "0.1,0.2,0.3"}};
    for (const auto &b : bad) {
        Fw a;
        ASSERT_EQ(0, a.opt(b[0], b[1])) << a.err;
        EXPECT_EQ(-1, a.build()) << b[0] << " " << b[1];
        EXPECT_GT(std::strlen(a.err), 0u);
        EXPECT_EQ(std::string(a.err).find('\n'), std::string::npos) << a.err;
    }
}

}  // namespace
