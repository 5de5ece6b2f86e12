// The firmware's allocation-free C RNE equals
// the host library's rne (two independent implementations reading the same
// robot file) to 1e-9 on 1,000 seeded random states, with and without the
// drive terms; the inertia matrices agree too.
#include <gtest/gtest.h>

#include <random>

#include "rcs/dynamics.hpp"
#include "rcs/serial_link.hpp"

extern "C" {
#include "fw_model.h"
#include "fw_serial.h"
#include "robot_load.h"
}

namespace {

void check_robot(const char *path)
{
    fw_model f;
    char err[512];
    ASSERT_EQ(0, fw_robot_load(path, &f, err, sizeof err)) << err;
    const rcs::SerialLink h = rcs::load_serial_link_file(path);
    ASSERT_EQ(f.n, h.n);
    const int n = f.n;
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> U(-M_PI, M_PI), V(-3.0, 3.0), A(-10.0, 10.0);
    double worst = 0.0;
    for (int k = 0; k < 1000; ++k) {
        rcs::VecN q(n), qd(n), qdd(n);
        for (int i = 0; i < n; ++i) { q(i) = U(rng); qd(i) = V(rng); qdd(i) = A(rng); }
        for (int variant = 0; variant < 2; ++variant) {
            rcs::DynOptions opt;
            opt.motor_inertia = opt.friction = variant == 0;
            const int flags = variant == 0 ? (FW_RNE_MOTOR_INERTIA | FW_RNE_FRICTION) : 0;
            double tau[FW_MAX_JOINTS];
            fw_serial_rne(&f.u.serial, q.data(), qd.data(), qdd.data(), nullptr, flags, tau);
            const rcs::VecN th = rcs::rne(h, q, qd, qdd, opt);
            for (int i = 0; i < n; ++i) {
                ASSERT_NEAR(tau[i], th(i), 1e-9) << path << " state " << k << " joint " << i << " variant " << variant;
                worst = std::max(worst, std::fabs(tau[i] - th(i)));
            }
        }
        double M[FW_MAX_DOF2];
        fw_serial_inertia(&f.u.serial, q.data(), FW_RNE_MOTOR_INERTIA, M);
        const rcs::MatN Mh = rcs::inertia(h, q);
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) ASSERT_NEAR(M[i * n + j], Mh(i, j), 1e-9) << path << " M(" << i << "," << j << ")";
    }
    ::testing::Test::RecordProperty("worst_abs_difference_nm", std::to_string(worst));
}

TEST(RneAgree, FirmwareEqualsHostOnThePuma560)
{
    check_robot(RCS_ROOT "/host/robots/puma560.robot");
}

TEST(RneAgree, FirmwareEqualsHostOnThe1995Puma)
{
    check_robot(RCS_ROOT "/host/robots/puma560_1995.robot");
}

}  // namespace
