// The sweep trajectory of fw_traj (kind `sweep`) against independent
// derivations: qd and qdd are the central differences of q and qd over every
// phase (ramp in, cruise, ramp out, dwell), each sweep moves its joint by
// v (ramp_s + cruise_s) (the smoothstep's mean is 1/2) while the others hold,
// the cruise is at v exactly; the loader reads a file written here and
// refuses positions outside the limits and speeds above qd_max. 10 ms.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <unistd.h>

extern "C" {
#include "excitation_load.h"
#include "fw_traj.h"
#include "robot_load.h"
}

namespace {

fw_traj three_sweeps()
{
    fw_traj tr{};
    tr.shape = FW_TRAJ_SWEEP;
    tr.n = 2;
    tr.q0_rad[0] = -1.0;
    tr.q0_rad[1] = 0.5;
    fw_traj_sweep& w = tr.sweep;
    w.count = 3;
    w.ramp_s = 0.2;
    w.dwell_s = 0.1;
    const int joint[3] = {0, 0, 1};
    const double v[3] = {0.5, -0.25, 1.0}, c[3] = {1.0, 0.5, 0.3};
    for (int k = 0; k < 3; ++k) {
        w.joint[k] = joint[k];
        w.vel_rad_s[k] = v[k];
        w.cruise_s[k] = c[k];
    }
    EXPECT_EQ(0, fw_traj_sweep_setup(&tr));
    return tr;
}

std::string root(const char* rel) { return std::string(RCS_ROOT) + "/" + rel; }

}  // namespace

TEST(Sweep, DerivativesAgreeWithFiniteDifferences)
{
    const fw_traj tr = three_sweeps();
    EXPECT_NEAR(tr.tf_s, 3 * 0.5 + 1.0 + 0.5 + 0.3, 1e-12);
    const double h = 1e-6;
    for (double t = 0.003; t < tr.tf_s; t += 0.0137) {
        fw_setpoint a, b, c;
        fw_traj_eval(&tr, t - h, &a);
        fw_traj_eval(&tr, t, &b);
        fw_traj_eval(&tr, t + h, &c);
        for (int j = 0; j < 2; ++j) {
            EXPECT_NEAR(b.qd_rad_s[j], (c.q_rad[j] - a.q_rad[j]) / (2 * h), 1e-6) << "t " << t << " joint " << j;
            EXPECT_NEAR(b.qdd_rad_s2[j], (c.qd_rad_s[j] - a.qd_rad_s[j]) / (2 * h), 2e-4) << "t " << t;
        }
    }
}

TEST(Sweep, EachSweepMovesItsJointByVTimesRampPlusCruise)
{
    const fw_traj tr = three_sweeps();
    fw_setpoint s;
    fw_traj_eval(&tr, 0.2 + 0.5, &s);  // the first cruise
    EXPECT_DOUBLE_EQ(s.qd_rad_s[0], 0.5);
    EXPECT_DOUBLE_EQ(s.qdd_rad_s2[0], 0.0);
    EXPECT_NEAR(s.q_rad[0], -1.0 + 0.5 * (0.1 + 0.5), 1e-12);
    fw_traj_eval(&tr, 1.5, &s);  // end of sweep 1
    EXPECT_NEAR(s.q_rad[0], -1.0 + 0.5 * 1.2, 1e-12);
    EXPECT_NEAR(s.q_rad[1], 0.5, 0);
    fw_traj_eval(&tr, tr.tf_s + 1, &s);  // held at the end
    EXPECT_NEAR(s.q_rad[0], -1.0 + 0.5 * 1.2 - 0.25 * 0.7, 1e-12);
    EXPECT_NEAR(s.q_rad[1], 0.5 + 1.0 * 0.5, 1e-12);
    EXPECT_EQ(s.qd_rad_s[0], 0.0);
    fw_traj_eval(&tr, NAN, &s);  // at rest at q0
    EXPECT_EQ(s.q_rad[0], -1.0);
    EXPECT_EQ(s.qd_rad_s[1], 0.0);
}

TEST(Sweep, LoaderReadsAFileAndRefusesOutOfLimits)
{
    char err[512];
    fw_model m;
    ASSERT_EQ(0, fw_robot_load(root("host/robots/arm2.robot").c_str(), &m, err, sizeof err)) << err;
    auto write = [](const std::string& vel, const std::string& cruise) {
        const std::string path = "/tmp/test_fw_traj_sweep_" + std::to_string(getpid()) + ".exc";
        FILE* f = std::fopen(path.c_str(), "w");
        std::fprintf(f, "kind = sweep\nrobot = arm2\nnum_joints = 2\nnum_sweeps = 2\nramp_s = 0.2\ndwell_s = 0.2\n"
                        "q0 = [-2.8, -2.8]\nsweep_joint = [1, 2]\nsweep_vel_rad_s = %s\nsweep_cruise_s = %s\n",
                     vel.c_str(), cruise.c_str());
        std::fclose(f);
        return path;
    };
    fw_traj tr;
    int tension = -1;
    std::string p = write("[0.5, 1.0]", "[1.0, 2.0]");
    ASSERT_EQ(0, fw_excitation_load(p.c_str(), &m, 1, &tr, &tension, err, sizeof err)) << err;
    EXPECT_EQ(tr.shape, FW_TRAJ_SWEEP);
    EXPECT_EQ(tension, 0);
    EXPECT_NEAR(tr.tf_s, 2 * 0.6 + 3.0, 1e-12);
    p = write("[0.5, 3.0]", "[1.0, 2.0]");  // joint 2: -2.8 + 3 * 2.2 > pi
    EXPECT_EQ(-1, fw_excitation_load(p.c_str(), &m, 1, &tr, &tension, err, sizeof err));
    EXPECT_NE(std::string(err).find("joint 2 reaches q"), std::string::npos) << err;
    p = write("[25, 0.5]", "[0.01, 1.0]");  // above qd_max 20
    EXPECT_EQ(-1, fw_excitation_load(p.c_str(), &m, 1, &tr, &tension, err, sizeof err));
    EXPECT_NE(std::string(err).find("above qd_max"), std::string::npos) << err;
    std::remove(p.c_str());
}
