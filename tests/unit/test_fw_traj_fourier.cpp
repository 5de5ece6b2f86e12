// The Fourier excitation of fw_traj (kind `fourier`) against independent
// derivations: the series written out with std::sin/cos of l wf t (no phase
// reduction, no recurrence), central differences of q and qd, periodicity and
// the hold at q(0) outside the played cycles; the loader on the sample files,
// and the tendon robot's open-loop tension playback with its clipping.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

extern "C" {
#include "excitation_load.h"
#include "fw_tendon.h"
#include "fw_traj.h"
#include "robot_load.h"
}

namespace {

const double kPi = 3.14159265358979323846;

struct Series {
    int n, H;
    double f_hz;
    fw_traj tr;
};

// Random coefficients; `rest` makes sum_l a = 0 and sum_l l b = 0 (start at rest).
Series random_series(int n, int H, double f_hz, int cycles, bool rest, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(-0.5, 0.5);
    Series s{n, H, f_hz, {}};
    s.tr.shape = FW_TRAJ_FOURIER;
    s.tr.n = n;
    s.tr.fourier.harmonics = H;
    for (int j = 0; j < n; ++j) {
        s.tr.q0_rad[j] = U(rng);
        double sa = 0, slb = 0;
        for (int l = 0; l < H; ++l) {
            s.tr.fourier.a[j][l] = U(rng);
            s.tr.fourier.b[j][l] = U(rng);
            sa += s.tr.fourier.a[j][l];
            slb += (l + 1) * s.tr.fourier.b[j][l];
        }
        if (rest) {
            s.tr.fourier.a[j][H - 1] -= sa;
            s.tr.fourier.b[j][H - 1] -= slb / H;
        }
    }
    EXPECT_EQ(0, fw_traj_fourier_setup(&s.tr, f_hz, cycles));
    return s;
}

// The series as the file format defines it.
void direct(const Series& s, double t, double* q, double* qd, double* qdd)
{
    const double wf = 2 * kPi * s.f_hz;
    for (int j = 0; j < s.n; ++j) {
        q[j] = s.tr.q0_rad[j];
        qd[j] = qdd[j] = 0;
        for (int l = 1; l <= s.H; ++l) {
            const double a = s.tr.fourier.a[j][l - 1], b = s.tr.fourier.b[j][l - 1];
            const double sn = std::sin(l * wf * t), cs = std::cos(l * wf * t);
            q[j] += a / (l * wf) * sn - b / (l * wf) * cs;
            qd[j] += a * cs + b * sn;
            qdd[j] += -a * l * wf * sn + b * l * wf * cs;
        }
    }
}

TEST(Fourier, MatchesTheSeriesWrittenOut)
{
    const Series s = random_series(7, FW_TRAJ_MAX_HARMONICS, 0.37, 3, false, 1);
    EXPECT_NEAR(s.tr.tf_s, 3 / 0.37, 1e-12);
    double q[7], qd[7], qdd[7];
    for (int k = 1; k < 400; ++k) {
        const double t = s.tr.tf_s * k / 400.0;
        fw_setpoint sp;
        fw_traj_eval(&s.tr, t, &sp);
        direct(s, t, q, qd, qdd);
        EXPECT_DOUBLE_EQ(sp.t_s, t);
        for (int j = 0; j < 7; ++j) {
            EXPECT_NEAR(sp.q_rad[j], q[j], 1e-12) << "t " << t << " j " << j;
            EXPECT_NEAR(sp.qd_rad_s[j], qd[j], 1e-12);
            EXPECT_NEAR(sp.qdd_rad_s2[j], qdd[j], 1e-11);
        }
    }
}

TEST(Fourier, DerivativesAgreeWithFiniteDifferences)
{
    const Series s = random_series(3, 5, 0.1, 2, true, 2);
    const double h = 1e-5;   // truncation ~ h^2 |q'''| / 6 ~ 1e-10, rounding ~ eps |q| / h ~ 1e-11
    for (int k = 1; k < 200; ++k) {
        const double t = s.tr.tf_s * k / 200.0;
        fw_setpoint m, p, c;
        fw_traj_eval(&s.tr, t - h, &m);
        fw_traj_eval(&s.tr, t + h, &p);
        fw_traj_eval(&s.tr, t, &c);
        for (int j = 0; j < 3; ++j) {
            EXPECT_NEAR(c.qd_rad_s[j], (p.q_rad[j] - m.q_rad[j]) / (2 * h), 1e-8) << t;
            EXPECT_NEAR(c.qdd_rad_s2[j], (p.qd_rad_s[j] - m.qd_rad_s[j]) / (2 * h), 1e-8) << t;
        }
    }
}

TEST(Fourier, IsPeriodicAndHeldAtRestAtTheStartOutsideTheCycles)
{
    const Series s = random_series(2, 6, 0.25, 3, true, 3);
    const double T = 4.0;
    double q0[2], qd0[2], qdd0[2];
    direct(s, 0.0, q0, qd0, qdd0);
    for (int j = 0; j < 2; ++j) {           // the rest constraints hold
        EXPECT_NEAR(qd0[j], 0, 1e-14);
        EXPECT_NEAR(qdd0[j], 0, 1e-14);
    }
    for (int k = 1; k < 100; ++k) {         // q(t + T) = q(t), q(t + 2T) = q(t)
        const double t = T * k / 100.0;
        fw_setpoint a, b, c;
        fw_traj_eval(&s.tr, t, &a);
        fw_traj_eval(&s.tr, t + T, &b);
        fw_traj_eval(&s.tr, t + 2 * T, &c);
        for (int j = 0; j < 2; ++j) {
            EXPECT_NEAR(a.q_rad[j], b.q_rad[j], 1e-12);
            EXPECT_NEAR(a.q_rad[j], c.q_rad[j], 1e-12);
            EXPECT_NEAR(a.qd_rad_s[j], c.qd_rad_s[j], 1e-12);
        }
    }
    // q(T) = q(0): approached from inside a cycle boundary and at the end
    for (double t : {T - 1e-9, T, 2 * T, 3 * T - 1e-9}) {
        fw_setpoint sp;
        fw_traj_eval(&s.tr, t, &sp);
        for (int j = 0; j < 2; ++j) {
            EXPECT_NEAR(sp.q_rad[j], q0[j], 1e-9) << t;
            EXPECT_NEAR(sp.qd_rad_s[j], 0, 1e-8) << t;
        }
    }
    // held at q(0) at rest before t = 0 and after the last cycle (also for a NaN time)
    for (double t : {-1.0, -1e-12, 0.0, 3 * T, 3 * T + 0.1, 1e6, std::nan("")}) {
        fw_setpoint sp;
        fw_traj_eval(&s.tr, t, &sp);
        for (int j = 0; j < 2; ++j) {
            EXPECT_NEAR(sp.q_rad[j], q0[j], 1e-14) << t;
            EXPECT_EQ(sp.qd_rad_s[j], 0.0) << t;
            EXPECT_EQ(sp.qdd_rad_s2[j], 0.0) << t;
        }
    }
}

TEST(Fourier, SetupRefusesOutOfRangeSeries)
{
    fw_traj tr{};
    tr.shape = FW_TRAJ_FOURIER;
    tr.n = 1;
    tr.fourier.harmonics = 5;
    EXPECT_EQ(0, fw_traj_fourier_setup(&tr, 0.1, 1));
    EXPECT_NEAR(tr.tf_s, 10.0, 1e-12);
    EXPECT_EQ(-1, fw_traj_fourier_setup(&tr, 0.0, 1));
    EXPECT_EQ(-1, fw_traj_fourier_setup(&tr, std::nan(""), 1));
    EXPECT_EQ(-1, fw_traj_fourier_setup(&tr, 0.1, 0));
    tr.fourier.harmonics = 0;
    EXPECT_EQ(-1, fw_traj_fourier_setup(&tr, 0.1, 1));
    tr.fourier.harmonics = FW_TRAJ_MAX_HARMONICS + 1;
    EXPECT_EQ(-1, fw_traj_fourier_setup(&tr, 0.1, 1));
}

std::string root(const char* rel) { return std::string(RCS_ROOT) + "/" + rel; }

TEST(ExcitationFile, SampleFilesLoadAndStartAtTheirDocumentedPoint)
{
    char err[512];
    for (const char* robot : {"arm2", "puma560"}) {
        fw_model m;
        ASSERT_EQ(0, fw_robot_load(root((std::string("host/robots/") + robot + ".robot").c_str()).c_str(), &m, err,
                                   sizeof err)) << err;
        for (const char* suffix : {"_excitation.exc", "_excitation_val.exc"}) {
            const std::string path = root((std::string("host/robots/") + robot + suffix).c_str());
            fw_traj tr;
            int tension = -1;
            ASSERT_EQ(0, fw_excitation_load(path.c_str(), &m, 2, &tr, &tension, err, sizeof err)) << err;
            EXPECT_EQ(tension, 0);
            EXPECT_EQ(tr.n, m.n);
            EXPECT_EQ(tr.fourier.harmonics, 5);
            EXPECT_NEAR(tr.tf_s, 20.0, 1e-12);
            // q(0) = q0 - sum_l b_l / (l wf)
            fw_setpoint sp;
            fw_traj_eval(&tr, 0.0, &sp);
            for (int j = 0; j < m.n; ++j) {
                double q = tr.q0_rad[j];
                for (int l = 1; l <= 5; ++l) q -= tr.fourier.b[j][l - 1] / (l * 2 * kPi * 0.1);
                EXPECT_NEAR(sp.q_rad[j], q, 1e-12);
            }
        }
    }
    fw_model x;
    ASSERT_EQ(0, fw_robot_load(root("host/robots/xjoint2.robot").c_str(), &x, err, sizeof err)) << err;
    fw_traj tr;
    int tension = -1;
    ASSERT_EQ(0, fw_excitation_load(root("host/robots/xjoint2_excitation.exc").c_str(), &x, 1, &tr, &tension, err,
                                    sizeof err)) << err;
    EXPECT_EQ(tension, 1);
    EXPECT_EQ(tr.n, 2);
    // a joint excitation is not the tendon robot's, nor another robot's
    EXPECT_EQ(-1, fw_excitation_load(root("host/robots/arm2_excitation.exc").c_str(), &x, 1, &tr, &tension, err,
                                     sizeof err));
    EXPECT_NE(std::string(err).find("not xjoint2"), std::string::npos) << err;
}

TEST(ExcitationFile, TensionSeriesIsPlayedOpenLoopAndClipped)
{
    Series s = random_series(2, 3, 1.0, 1, true, 4);
    s.tr.q0_rad[0] = 30.0;   // f0 in N; the series swings ~ +-0.2 N around it
    s.tr.q0_rad[1] = 59.95;  // near f_max = 60: clipped part of the time
    fw_tendon_params p{};
    p.open_loop = 1;
    p.output = FW_TENDON_GAMMA;
    p.f_min_n = 10;
    p.f_max_n = 60;
    p.f_series = &s.tr;
    fw_tendon_data d{};
    fw_xjoint_model m{};
    fw_state x{};
    x.n = 2;
    int clipped = 0, ticks = 0;
    for (int k = 0; k < 1000; ++k) {
        fw_setpoint sp{};
        sp.t_s = k * 1e-3;
        fw_setpoint want;
        fw_traj_eval(&s.tr, sp.t_s, &want);
        ASSERT_EQ(FW_TENDON_OK, fw_tendon_law(&m, &p, &d, &x, &sp));
        ++ticks;
        EXPECT_NEAR(d.f.f_n[0], want.q_rad[0], 1e-12);
        EXPECT_EQ(d.f.f_raw_n[1], want.q_rad[1]);
        EXPECT_EQ(d.f.f_n[1], std::fmin(want.q_rad[1], 60.0));
        EXPECT_EQ(d.f.saturated, want.q_rad[1] > 60.0 ? 1 : 0);
        clipped += d.f.saturated;
    }
    EXPECT_GT(clipped, 0);
    EXPECT_LT(clipped, ticks);
}

}  // namespace
