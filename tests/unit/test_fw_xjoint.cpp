// The firmware's allocation-free C model of the X-joint tendon robot
// (firmware/core/fw_xjoint.c) against the host library (rcs/tendon.hpp, an
// independent implementation: second-order jets and Christoffel symbols, where
// the firmware carries velocity-product accelerations), and against checks of
// its own: finite differences of its tendon lengths, energies and pivot angles,
// the Hessian of its kinetic energy, the kinetic energy from finite-difference
// velocities of its body poses, the loop closure of every X-joint, Lagrange's
// c from differences of M, and the loader's errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include "rcs/tendon.hpp"

extern "C" {
#include "fw_linalg.h"
#include "fw_model.h"
#include "fw_xjoint.h"
#include "robot_load.h"
}

namespace {

const char *kRobot = RCS_ROOT "/host/robots/xjoint2.robot";
constexpr double kDeg = M_PI / 180.0;

fw_xjoint_model fw_robot(int n, double r = -1.0, double gravity = -1.0)
{
    fw_model f;
    char err[512];
    EXPECT_EQ(0, fw_robot_load(kRobot, &f, err, sizeof err)) << err;
    fw_xjoint_model m = f.u.xjoint;
    m.n = n;
    if (r >= 0.0) m.r_m = r;
    if (gravity >= 0.0) m.gravity_m_s2 = gravity;
    fw_xjoint_prepare(&m);
    const char *field = nullptr;
    EXPECT_EQ(0, fw_xjoint_check(&m, &field)) << field;
    return m;
}

rcs::XJointRobot host_robot(int n, double r = -1.0, double gravity = -1.0)
{
    rcs::XJointRobot h = rcs::with_num_joints(rcs::load_xjoint_file(kRobot), n);
    if (r >= 0.0) h.r = r;
    if (gravity >= 0.0) h.gravity = gravity;
    rcs::finalize(h);
    return h;
}

struct State {
    double a[FW_XJOINT_MAX_JOINTS], ad[FW_XJOINT_MAX_JOINTS];
};

State random_state(std::mt19937 &rng, int n)
{
    std::uniform_real_distribution<double> A(-40.0 * kDeg, 40.0 * kDeg), V(-5.0, 5.0);
    State s{};
    for (int i = 0; i < n; ++i) s.a[i] = A(rng);
    for (int i = 0; i < n; ++i) s.ad[i] = V(rng);
    return s;
}

rcs::XVec vec(int n, const double *x)
{
    rcs::XVec v(n);
    for (int i = 0; i < n; ++i) v(i) = x[i];
    return v;
}

// max |a - b| / max |b| over n entries.
double rel_err(int n, const double *a, const double *b)
{
    double d = 0.0, s = 0.0;
    for (int i = 0; i < n; ++i) {
        d = std::max(d, std::fabs(a[i] - b[i]));
        s = std::max(s, std::fabs(b[i]));
    }
    return d / std::max(s, 1e-300);
}

// ---- 1. one robot file, two loaders ---------------------------------------------------
TEST(FwXJoint, LoaderReadsTheRobotFileLikeTheHost)
{
    fw_model f;
    char err[512];
    ASSERT_EQ(0, fw_robot_load(kRobot, &f, err, sizeof err)) << err;
    const rcs::XJointRobot h = rcs::load_xjoint_file(kRobot);
    const fw_xjoint_model &x = f.u.xjoint;
    EXPECT_EQ(f.kind, FW_ROBOT_XJOINT);
    EXPECT_EQ(std::string(f.name), h.name);
    EXPECT_EQ(f.n, h.n);
    EXPECT_EQ(x.n, h.n);
    EXPECT_EQ(x.b_m, h.b);
    EXPECT_EQ(x.L_m, h.L);
    EXPECT_EQ(x.r_m, h.r);
    EXPECT_EQ(x.m_top_kg, h.m_top);
    EXPECT_EQ(x.m_diag_kg, h.m_diag);
    EXPECT_EQ(x.k_n_m, h.k);
    EXPECT_EQ(x.l0_m, h.l0);
    EXPECT_EQ(x.fv_nms_rad, h.fv);
    EXPECT_EQ(x.gravity_m_s2, h.gravity);
    for (int i = 0; i < 2; ++i) {
        EXPECT_EQ(x.step_before_n[i], h.step_before(i));
        EXPECT_EQ(x.step_after_n[i], h.step_after(i));
        EXPECT_EQ(x.step_steady_deg[i], h.step_steady_deg(i));
    }
    EXPECT_DOUBLE_EQ(x.h_m, h.h);
    EXPECT_DOUBLE_EQ(x.I_top_kgm2, h.I_top);
    EXPECT_DOUBLE_EQ(x.I_diag_kgm2, h.I_diag);
    // the file's values, so that a loader reading nothing cannot pass
    EXPECT_EQ(x.b_m, 0.05);
    EXPECT_EQ(x.L_m, 0.1);
    EXPECT_EQ(x.r_m, 0.0038);
    EXPECT_EQ(x.m_top_kg, 0.162);
    EXPECT_EQ(x.m_diag_kg, 0.026);
    EXPECT_EQ(x.k_n_m, 600.0);
    EXPECT_DOUBLE_EQ(x.l0_m, std::sqrt(0.1 * 0.1 - 0.05 * 0.05));
    EXPECT_EQ(x.fv_nms_rad, 0.02);
    EXPECT_EQ(x.step_after_n[0], 20.0);
    EXPECT_EQ(x.step_steady_deg[1], 12.4);
}

// xjoint3..6.robot: `extends = xjoint2` with their own robot and num_joints.
// Both loaders must give xjoint2's parameters with n from the extending file.
TEST(FwXJoint, TheNJointFilesExtendXJoint2InBothLoaders)
{
    fw_model base;
    char err[512];
    ASSERT_EQ(0, fw_robot_load(kRobot, &base, err, sizeof err)) << err;
    const fw_xjoint_model &b = base.u.xjoint;
    for (int n = 3; n <= 6; ++n) {
        const std::string path = RCS_ROOT "/host/robots/xjoint" + std::to_string(n) + ".robot";
        fw_model f;
        ASSERT_EQ(0, fw_robot_load(path.c_str(), &f, err, sizeof err)) << err;
        const rcs::XJointRobot h = rcs::load_xjoint_file(path);
        const fw_xjoint_model &x = f.u.xjoint;
        EXPECT_EQ(std::string(f.name), "xjoint" + std::to_string(n));
        EXPECT_EQ(h.name, "xjoint" + std::to_string(n));
        EXPECT_EQ(f.n, n);
        EXPECT_EQ(x.n, n);
        EXPECT_EQ(h.n, n);
        const double fw[] = {x.b_m, x.L_m, x.r_m, x.m_top_kg, x.m_diag_kg, x.k_n_m, x.l0_m, x.fv_nms_rad, x.gravity_m_s2,
                             x.step_after_n[0], x.step_steady_deg[1]};
        const double fw2[] = {b.b_m, b.L_m, b.r_m, b.m_top_kg, b.m_diag_kg, b.k_n_m, b.l0_m, b.fv_nms_rad, b.gravity_m_s2,
                              b.step_after_n[0], b.step_steady_deg[1]};
        const double host[] = {h.b, h.L, h.r, h.m_top, h.m_diag, h.k, h.l0, h.fv, h.gravity, h.step_after(0),
                               h.step_steady_deg(1)};
        for (size_t i = 0; i < sizeof fw / sizeof fw[0]; ++i) {
            EXPECT_EQ(fw[i], fw2[i]) << n << " " << i;
            EXPECT_EQ(host[i], fw2[i]) << n << " " << i;
        }
    }
}

TEST(FwXJoint, ExtendsIsOneLevelAndNamesASibling)
{
    const std::string dir = ::testing::TempDir();
    auto write = [&](const std::string &name, const std::string &text) {
        FILE *fp = std::fopen((dir + name).c_str(), "wb");
        ASSERT_NE(fp, nullptr);
        std::fputs(text.c_str(), fp);
        std::fclose(fp);
    };
    write("xj_mid.robot", "extends = xjoint2\nrobot = xj_mid\n");
    write("xj_top.robot", "extends = xj_mid\nrobot = xj_top\n");
    write("xj_path.robot", "extends = sub/xjoint2\nrobot = xj_path\n");
    write("xj_none.robot", "extends = xj_nosuch\nrobot = xj_none\n");
    fw_model f;
    char err[512];
    struct {
        const char *file, *why, *host_why;
    } cases[] = {{"xj_top.robot", "extends nothing", "extends nothing"},
                 {"xj_path.robot", "no '/'", "not a path"},
                 {"xj_none.robot", "cannot open", "cannot open"}};
    for (const auto &c : cases) {
        const std::string path = dir + c.file;
        EXPECT_EQ(-1, fw_robot_load(path.c_str(), &f, err, sizeof err)) << c.file;
        EXPECT_NE(std::strstr(err, c.why), nullptr) << err;
        try {
            rcs::load_xjoint_file(path);
            ADD_FAILURE() << c.file << ": the host loaded it";
        } catch (const std::exception &e) {
            EXPECT_NE(std::string(e.what()).find(c.host_why), std::string::npos) << e.what();
        }
    }
}

// The robot file with `edit` applied (a line replaced, appended or removed).
int load_text(const std::string &text, fw_model *f, char *err, size_t errlen)
{
    static fw_pf pf;
    if (fw_pf_parse(&pf, "test.robot", text.c_str(), text.size(), err, errlen)) return -1;
    return fw_robot_from_pf(&pf, f, err, errlen);
}

std::string robot_text()
{
    FILE *fp = std::fopen(kRobot, "rb");
    EXPECT_NE(fp, nullptr);
    std::string s;
    char buf[4096];
    size_t k;
    while (fp && (k = std::fread(buf, 1, sizeof buf, fp)) > 0) s.append(buf, k);
    if (fp) std::fclose(fp);
    return s;
}

std::string replace_line(std::string s, const std::string &key, const std::string &line)
{
    const size_t p = s.find("\n" + key + " ");
    EXPECT_NE(p, std::string::npos) << key;
    const size_t e = s.find('\n', p + 1);
    return s.substr(0, p + 1) + line + s.substr(e);
}

TEST(FwXJoint, LoaderRefusesWhatTheHostRefuses)
{
    const std::string base = robot_text();
    fw_model f;
    char err[512];
    ASSERT_EQ(0, load_text(base, &f, err, sizeof err)) << err;
    struct Bad {
        std::string text, want;
    } bad[] = {
        {base + "paint = red\n", "unknown key"},
        {base + "tau_max_nm = [1, 1]\n", "unknown key"},
        {replace_line(base, "spring_rest_length_m", "spring_rest_length_m = bent"), "straight"},
        {replace_line(base, "spring_rest_length_m", "spring_rest_length_m = [0.08, 0.08]"), "spring_rest_length_m"},
        {replace_line(base, "pulley_radius_m", "pulley_radius_m = 0.05"), "pulley_radius_m"},
        {replace_line(base, "diagonal_length_m", "diagonal_length_m = 0.04"), "diagonal_length_m"},
        {replace_line(base, "top_bar_mass_kg", "top_bar_mass_kg = 0"), "top_bar_mass_kg"},
        {replace_line(base, "pivot_viscous_nm_s_rad", "pivot_viscous_nm_s_rad = -1"), "pivot_viscous_nm_s_rad"},
        {replace_line(base, "num_joints", "num_joints = 7"), "num_joints"},
        {replace_line(base, "num_joints", "num_joints = 1"), "num_joints"},
        {replace_line(base, "step_tension_after_n", "step_tension_after_n = [20, -1]"), "step_tension_after_n"},
        {replace_line(base, "step_steady_state_deg", "step_steady_state_deg = [14]"), "step_steady_state_deg"},
        {replace_line(base, "gravity_m_s2", "# no gravity"), "gravity_m_s2"},
    };
    for (const Bad &b : bad) {
        err[0] = '\0';
        EXPECT_EQ(-1, load_text(b.text, &f, err, sizeof err)) << b.want;
        EXPECT_NE(std::string(err).find(b.want), std::string::npos) << err;
    }
    // a numeric rest length, 6 joints, and the optional keys left out (the host's defaults)
    std::string ok = replace_line(base, "spring_rest_length_m", "spring_rest_length_m = 0.08");
    ok = replace_line(ok, "num_joints", "num_joints = 6");
    for (const char *k : {"step_tension_before_n", "step_tension_after_n", "step_steady_state_deg"})
        ok = replace_line(ok, k, "# left out");
    ASSERT_EQ(0, load_text(ok, &f, err, sizeof err)) << err;
    EXPECT_EQ(f.n, 6);
    EXPECT_EQ(f.u.xjoint.l0_m, 0.08);
    const rcs::XJointRobot defaults;
    for (int i = 0; i < 2; ++i) {
        EXPECT_EQ(f.u.xjoint.step_before_n[i], defaults.step_before(i));
        EXPECT_EQ(f.u.xjoint.step_after_n[i], defaults.step_after(i));
        EXPECT_EQ(f.u.xjoint.step_steady_deg[i], defaults.step_steady_deg(i));
    }
}

// ---- 2. the firmware's model equals the host's -------------------------------------------
void agree_with_host(int n, double r, double gravity, double *worst)
{
    const fw_xjoint_model m = fw_robot(n, r, gravity);
    const rcs::XJointRobot h = host_robot(n, r, gravity);
    std::mt19937 rng(7000 + n);
    for (int k = 0; k < 1000; ++k) {
        const State s = random_state(rng, n);
        const rcs::XVec a = vec(n, s.a), ad = vec(n, s.ad);
        double M[FW_MAX_DOF2], hv[FW_MAX_JOINTS], Z[2 * FW_MAX_JOINTS];
        double c[FW_MAX_JOINTS], g[FW_MAX_JOINTS], fr[FW_MAX_JOINTS];
        fw_xjoint_dynamics(&m, s.a, s.ad, M, hv, Z);
        fw_xjoint_terms(&m, s.a, s.ad, nullptr, c, g, fr, nullptr);
        const rcs::XMat Mh = rcs::mass_matrix(h, a);
        const rcs::XVec ch = rcs::coriolis_vector(h, a, ad), gh = rcs::spring_term(h, a), fh = rcs::friction(h, a, ad);
        const rcs::XVec hh = ch + gh + fh;
        const rcs::XMat2 Zh = rcs::tendon_matrix(h, a);
        double Mr[FW_MAX_DOF2], Zr[2 * FW_MAX_JOINTS];
        for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j) Mr[i * n + j] = Mh(i, j);
            Zr[2 * i] = Zh(i, 0);
            Zr[2 * i + 1] = Zh(i, 1);
        }
        const double e[6] = {rel_err(n * n, M, Mr), rel_err(n, hv, hh.data()), rel_err(2 * n, Z, Zr),
                             rel_err(n, c, ch.data()), rel_err(n, g, gh.data()), rel_err(n, fr, fh.data())};
        const char *name[6] = {"M", "h", "Z", "c", "g", "f_r"};
        for (int q = 0; q < 6; ++q) {
            ASSERT_LT(e[q], 1e-9) << name[q] << " n = " << n << " r = " << r << " gravity = " << gravity
                                  << " state " << k;
            worst[q] = std::max(worst[q], e[q]);
        }
        // and the poses the terms come from
        fw_xjoint_kin fk;
        fw_xjoint_kinematics(&m, s.a, &fk);
        const rcs::XJointKinematics hk = rcs::kinematics(h, a);
        for (int i = 0; i <= n; ++i) {
            EXPECT_NEAR(fk.bar[i][0], hk.bar[i].p.x(), 1e-15);
            EXPECT_NEAR(fk.bar[i][1], hk.bar[i].p.y(), 1e-15);
            EXPECT_NEAR(fk.bar[i][2], hk.bar[i].theta, 1e-14);
        }
        for (int i = 0; i < n; ++i) {
            EXPECT_NEAR(fk.diag_left[i][0], hk.diag_left[i].p.x(), 1e-15);
            EXPECT_NEAR(fk.diag_right[i][1], hk.diag_right[i].p.y(), 1e-15);
            EXPECT_NEAR(fk.diag_left[i][2], hk.diag_left[i].theta, 1e-14);
            EXPECT_NEAR(fk.diag_right[i][2], hk.diag_right[i].theta, 1e-14);
            EXPECT_NEAR(fk.phi[i], hk.phi(i), 1e-14);
            EXPECT_NEAR(fk.psi[i], hk.psi(i), 1e-14);
            EXPECT_NEAR(fk.side_left[i], hk.side_left(i), 1e-15);
            EXPECT_NEAR(fk.side_right[i], hk.side_right(i), 1e-15);
        }
        double l[2];
        fw_xjoint_lengths(&m, s.a, l);
        EXPECT_NEAR(l[0], hk.l(0), 1e-15);
        EXPECT_NEAR(l[1], hk.l(1), 1e-15);
        EXPECT_NEAR(fk.l[0], hk.l(0), 1e-15);
        const rcs::XJointEnergy en = rcs::energy(h, a, ad);
        EXPECT_NEAR(fw_xjoint_kinetic_energy(&m, s.a, s.ad), en.kinetic, 1e-12 * en.kinetic);
        EXPECT_NEAR(fw_xjoint_potential_energy(&m, s.a), en.spring + en.gravity, 1e-15);
    }
}

TEST(FwXJoint, EqualsTheHostOn1000RandomStates)
{
    double worst[6] = {0, 0, 0, 0, 0, 0};
    for (int n : {2, 4, 6}) agree_with_host(n, -1.0, -1.0, worst);       // the file: r = 3.8 mm, no gravity
    agree_with_host(2, -1.0, 9.81, worst);                                 // gravity on
    agree_with_host(4, 0.0, 9.81, worst);                                  // point routing
    char s[256];
    std::snprintf(s, sizeof s, "M %.2e, h %.2e, Z %.2e, c %.2e, g %.2e, f_r %.2e", worst[0], worst[1], worst[2],
                  worst[3], worst[4], worst[5]);
    std::printf("worst relative difference to the host: %s\n", s);
    ::testing::Test::RecordProperty("worst_relative_difference", s);
}

// ---- 3. checks of the firmware model on its own ------------------------------------------
TEST(FwXJoint, ZIsMinusTheGradientOfTheTendonLengths)
{
    for (int n : {2, 4, 6})
        for (double r : {-1.0, 0.0}) {
            const fw_xjoint_model m = fw_robot(n, r);
            std::mt19937 rng(11 + n);
            double worst = 0.0;
            for (int k = 0; k < 200; ++k) {
                State s = random_state(rng, n);
                double Z[2 * FW_MAX_JOINTS];
                fw_xjoint_dynamics(&m, s.a, s.ad, nullptr, nullptr, Z);
                const double eps = 1e-6;
                for (int i = 0; i < n; ++i) {
                    double lp[2], lm[2];
                    const double a0 = s.a[i];
                    s.a[i] = a0 + eps;
                    fw_xjoint_lengths(&m, s.a, lp);
                    s.a[i] = a0 - eps;
                    fw_xjoint_lengths(&m, s.a, lm);
                    s.a[i] = a0;
                    for (int t = 0; t < 2; ++t) {
                        const double fd = -(lp[t] - lm[t]) / (2 * eps);
                        ASSERT_NEAR(Z[2 * i + t], fd, 1e-9) << "n " << n << " joint " << i << " tendon " << t;
                        worst = std::max(worst, std::fabs(Z[2 * i + t] - fd));
                    }
                }
            }
            EXPECT_LT(worst, 1e-9);
            std::printf("n %d, r %s: max |Z - central differences of l| = %.2e m\n", n, r < 0 ? "file" : "0", worst);
        }
}

TEST(FwXJoint, ZAtTheStraightPoseIsTheRoutingsMomentArms)
{
    const fw_xjoint_model m = fw_robot(4);
    const double a[4] = {0, 0, 0, 0};
    double Z[8];
    fw_xjoint_dynamics(&m, a, nullptr, nullptr, nullptr, Z);
    const double b = m.b_m, r = m.r_m, h = m.h_m;
    // d s_L / d alpha = -b/2 at alpha = 0; the first segment scales it by sqrt(h^2 - r^2)/h
    EXPECT_NEAR(Z[0], b / 2 * std::sqrt(h * h - r * r) / h - r / 2, 1e-15);
    EXPECT_NEAR(Z[1], -Z[0], 1e-15);
    for (int i = 1; i < 4; ++i) {
        EXPECT_NEAR(Z[2 * i], b / 2 - r, 1e-15);
        EXPECT_NEAR(Z[2 * i + 1], -(b / 2 - r), 1e-15);
    }
    EXPECT_GT(Z[0], Z[2]);   // the first joint gets the larger moment arm (alpha_1 > alpha_2)
}

TEST(FwXJoint, MassMatrixIsTheHessianOfTheKineticEnergyAndPositiveDefinite)
{
    for (int n : {2, 4, 6}) {
        const fw_xjoint_model m = fw_robot(n);
        std::mt19937 rng(23 + n);
        for (int k = 0; k < 200; ++k) {
            const State s = random_state(rng, n);
            double M[FW_MAX_DOF2], L[FW_MAX_DOF2], eig[FW_MAX_JOINTS];
            fw_xjoint_dynamics(&m, s.a, s.ad, M, nullptr, nullptr);
            // T is quadratic in alpha_dot: polarization gives the Hessian exactly
            double T[FW_MAX_JOINTS], e[FW_MAX_JOINTS];
            for (int i = 0; i < n; ++i) {
                std::fill(e, e + n, 0.0);
                e[i] = 1.0;
                T[i] = fw_xjoint_kinetic_energy(&m, s.a, e);
            }
            double scale = 0.0;
            for (int i = 0; i < n * n; ++i) scale = std::max(scale, std::fabs(M[i]));
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    std::fill(e, e + n, 0.0);
                    e[i] += 1.0;
                    e[j] += 1.0;
                    const double Hij = i == j ? 2.0 * T[i] : fw_xjoint_kinetic_energy(&m, s.a, e) - T[i] - T[j];
                    ASSERT_NEAR(M[i * n + j], Hij, 1e-12 * scale) << "n " << n << " M(" << i << "," << j << ")";
                    ASSERT_EQ(M[i * n + j], M[j * n + i]);
                }
            ASSERT_EQ(0, fw_cholesky(n, M, L));
            ASSERT_EQ(0, fw_sym_eigenvalues(n, M, eig));
            EXPECT_GT(*std::min_element(eig, eig + n), 1e-6 * scale);
            // and T = 1/2 alpha_dot^T M alpha_dot at the state's own rates
            double Mv[FW_MAX_JOINTS], t2 = 0.0;
            fw_matvec(n, M, s.ad, Mv);
            for (int i = 0; i < n; ++i) t2 += 0.5 * s.ad[i] * Mv[i];
            ASSERT_NEAR(fw_xjoint_kinetic_energy(&m, s.a, s.ad), t2, 1e-12 * t2);
        }
    }
}

// Poses of every body (x, y, theta) and its mass and inertia.
struct Body {
    double x, y, th, mass, inertia;
};
int bodies(const fw_xjoint_model &m, const double *a, Body *out)
{
    fw_xjoint_kin k;
    fw_xjoint_kinematics(&m, a, &k);
    int c = 0;
    for (int i = 0; i < m.n; ++i) {
        out[c++] = {k.bar[i + 1][0], k.bar[i + 1][1], k.bar[i + 1][2], m.m_top_kg, m.I_top_kgm2};
        out[c++] = {k.diag_left[i][0], k.diag_left[i][1], k.diag_left[i][2], m.m_diag_kg, m.I_diag_kgm2};
        out[c++] = {k.diag_right[i][0], k.diag_right[i][1], k.diag_right[i][2], m.m_diag_kg, m.I_diag_kgm2};
    }
    return c;
}

TEST(FwXJoint, KineticEnergyEqualsFiniteDifferenceVelocitiesOfTheBodies)
{
    for (int n : {2, 5}) {
        const fw_xjoint_model m = fw_robot(n);
        std::mt19937 rng(31 + n);
        for (int k = 0; k < 200; ++k) {
            const State s = random_state(rng, n);
            const double eps = 1e-6;
            double ap[FW_XJOINT_MAX_JOINTS], am[FW_XJOINT_MAX_JOINTS];
            for (int i = 0; i < n; ++i) {
                ap[i] = s.a[i] + eps * s.ad[i];
                am[i] = s.a[i] - eps * s.ad[i];
            }
            Body bp[3 * FW_XJOINT_MAX_JOINTS], bm[3 * FW_XJOINT_MAX_JOINTS];
            const int nb = bodies(m, ap, bp);
            bodies(m, am, bm);
            double T = 0.0;
            for (int q = 0; q < nb; ++q) {
                const double vx = (bp[q].x - bm[q].x) / (2 * eps), vy = (bp[q].y - bm[q].y) / (2 * eps);
                const double w = (bp[q].th - bm[q].th) / (2 * eps);
                T += 0.5 * (bp[q].mass * (vx * vx + vy * vy) + bp[q].inertia * w * w);
            }
            ASSERT_NEAR(fw_xjoint_kinetic_energy(&m, s.a, s.ad), T, 1e-7 * T) << "n " << n << " state " << k;
        }
    }
}

TEST(FwXJoint, EveryXJointClosesAndPhiMinusPsiIsAlpha)
{
    const fw_xjoint_model m = fw_robot(6);
    std::mt19937 rng(41);
    for (int k = 0; k < 200; ++k) {
        const State s = random_state(rng, 6);
        fw_xjoint_kin f;
        fw_xjoint_kinematics(&m, s.a, &f);
        const double hb = 0.5 * m.b_m, hL = 0.5 * m.L_m;
        for (int i = 0; i < 6; ++i) {
            const double *base = f.bar[i], *top = f.bar[i + 1], *dl = f.diag_left[i], *dr = f.diag_right[i];
            // bar ends: left = midpoint - b/2 (cos, sin), right = + b/2
            const double Ax = base[0] - hb * std::cos(base[2]), Ay = base[1] - hb * std::sin(base[2]);
            const double Bx = base[0] + hb * std::cos(base[2]), By = base[1] + hb * std::sin(base[2]);
            const double Cx = top[0] - hb * std::cos(top[2]), Cy = top[1] - hb * std::sin(top[2]);
            const double Dx = top[0] + hb * std::cos(top[2]), Dy = top[1] + hb * std::sin(top[2]);
            // AD runs from A to D, BC from B to C (its angle points from B to C)
            EXPECT_NEAR(dl[0] - hL * std::cos(dl[2]), Ax, 1e-15);
            EXPECT_NEAR(dl[1] - hL * std::sin(dl[2]), Ay, 1e-15);
            EXPECT_NEAR(dl[0] + hL * std::cos(dl[2]), Dx, 1e-15);
            EXPECT_NEAR(dl[1] + hL * std::sin(dl[2]), Dy, 1e-15);
            EXPECT_NEAR(dr[0] - hL * std::cos(dr[2]), Bx, 1e-15);
            EXPECT_NEAR(dr[1] - hL * std::sin(dr[2]), By, 1e-15);
            EXPECT_NEAR(dr[0] + hL * std::cos(dr[2]), Cx, 1e-15);
            EXPECT_NEAR(dr[1] + hL * std::sin(dr[2]), Cy, 1e-15);
            EXPECT_NEAR(std::hypot(Cx - Ax, Cy - Ay), f.side_left[i], 1e-15);
            EXPECT_NEAR(std::hypot(Dx - Bx, Dy - By), f.side_right[i], 1e-15);
            EXPECT_NEAR(f.phi[i] - f.psi[i], s.a[i], 1e-14);
            EXPECT_NEAR(top[2] - base[2], s.a[i], 1e-14);
        }
    }
}

TEST(FwXJoint, CoriolisIsLagrangesFromDifferencesOfMAndT)
{
    // c_i = (dM/dt alpha_dot)_i - dT/dalpha_i: central differences of the firmware's
    // own M (along alpha_dot) and T (along each alpha_i), step 1e-5.
    double worst = 0.0;
    for (int n : {2, 4, 6}) {
        const fw_xjoint_model m = fw_robot(n);
        std::mt19937 rng(53 + n);
        for (int k = 0; k < 200; ++k) {
            State s = random_state(rng, n);
            const double eps = 1e-5;
            double c[FW_MAX_JOINTS], Mp[FW_MAX_DOF2], Mm[FW_MAX_DOF2], ap[6], am[6];
            fw_xjoint_terms(&m, s.a, s.ad, nullptr, c, nullptr, nullptr, nullptr);
            for (int i = 0; i < n; ++i) {
                ap[i] = s.a[i] + eps * s.ad[i];
                am[i] = s.a[i] - eps * s.ad[i];
            }
            fw_xjoint_dynamics(&m, ap, nullptr, Mp, nullptr, nullptr);
            fw_xjoint_dynamics(&m, am, nullptr, Mm, nullptr, nullptr);
            double cl[FW_MAX_JOINTS];
            for (int i = 0; i < n; ++i) {
                cl[i] = 0.0;
                for (int j = 0; j < n; ++j) cl[i] += (Mp[i * n + j] - Mm[i * n + j]) / (2 * eps) * s.ad[j];
                const double a0 = s.a[i];
                s.a[i] = a0 + eps;
                const double Tp = fw_xjoint_kinetic_energy(&m, s.a, s.ad);
                s.a[i] = a0 - eps;
                const double Tm = fw_xjoint_kinetic_energy(&m, s.a, s.ad);
                s.a[i] = a0;
                cl[i] -= (Tp - Tm) / (2 * eps);
            }
            const double e = rel_err(n, c, cl);
            ASSERT_LT(e, 1e-6) << "n " << n << " state " << k;
            worst = std::max(worst, e);
        }
    }
    std::printf("c against Lagrange from central differences of M and T: worst relative %.2e\n", worst);
    ::testing::Test::RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(FwXJoint, SpringTermIsTheGradientOfThePotential)
{
    for (double gravity : {0.0, 9.81})
        for (int n : {2, 6}) {
            const fw_xjoint_model m = fw_robot(n, -1.0, gravity);
            std::mt19937 rng(61 + n);
            for (int k = 0; k < 200; ++k) {
                State s = random_state(rng, n);
                double g[FW_MAX_JOINTS], fd[FW_MAX_JOINTS];
                fw_xjoint_terms(&m, s.a, s.ad, nullptr, nullptr, g, nullptr, nullptr);
                const double eps = 1e-6;
                for (int i = 0; i < n; ++i) {
                    const double a0 = s.a[i];
                    s.a[i] = a0 + eps;
                    const double Vp = fw_xjoint_potential_energy(&m, s.a);
                    s.a[i] = a0 - eps;
                    const double Vm = fw_xjoint_potential_energy(&m, s.a);
                    s.a[i] = a0;
                    fd[i] = (Vp - Vm) / (2 * eps);
                }
                ASSERT_LT(rel_err(n, g, fd), 1e-7) << "gravity " << gravity << " n " << n << " state " << k;
            }
        }
    // at rest in the straight pose the springs are at their free length
    const fw_xjoint_model m = fw_robot(3);
    const double a[3] = {0, 0, 0};
    double g[3];
    fw_xjoint_terms(&m, a, nullptr, nullptr, nullptr, g, nullptr, nullptr);
    for (double v : g) EXPECT_NEAR(v, 0.0, 1e-15);
}

TEST(FwXJoint, FrictionIsThePivotsViscousFriction)
{
    const fw_xjoint_model m = fw_robot(4);
    std::mt19937 rng(71);
    for (int k = 0; k < 200; ++k) {
        State s = random_state(rng, 4);
        double fr[4], h[4], c[4], g[4];
        fw_xjoint_terms(&m, s.a, s.ad, nullptr, c, g, fr, nullptr);
        fw_xjoint_dynamics(&m, s.a, s.ad, nullptr, h, nullptr);
        const double eps = 1e-6;
        for (int i = 0; i < 4; ++i) {
            ASSERT_EQ(h[i], c[i] + g[i] + fr[i]);
            fw_xjoint_kin kp, km;
            const double a0 = s.a[i];
            s.a[i] = a0 + eps;
            fw_xjoint_kinematics(&m, s.a, &kp);
            s.a[i] = a0 - eps;
            fw_xjoint_kinematics(&m, s.a, &km);
            s.a[i] = a0;
            const double dphi = (kp.phi[i] - km.phi[i]) / (2 * eps), dpsi = (kp.psi[i] - km.psi[i]) / (2 * eps);
            const double want = m.fv_nms_rad * (2 * dphi * dphi + 2 * dpsi * dpsi) * s.ad[i];
            ASSERT_NEAR(fr[i], want, 1e-8 * std::fabs(want) + 1e-15) << "joint " << i;
        }
    }
    // straight: phi' = 1/2, psi' = -1/2, so f_r = f_v alpha_dot
    const double a[4] = {0, 0, 0, 0}, ad[4] = {1, -2, 3, -4};
    double fr[4];
    fw_xjoint_terms(&m, a, ad, nullptr, nullptr, nullptr, fr, nullptr);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(fr[i], m.fv_nms_rad * ad[i], 1e-16);
}

TEST(FwXJoint, AtRestHIsTheSpringTermAndOutputsAreOptional)
{
    const fw_xjoint_model m = fw_robot(3);
    const double a[3] = {0.3, -0.2, 0.5}, zero[3] = {0, 0, 0};
    double h0[3], h1[3], M0[9], M1[9], Z0[6], Z1[6];
    fw_xjoint_dynamics(&m, a, nullptr, M0, h0, Z0);
    fw_xjoint_dynamics(&m, a, zero, M1, h1, Z1);
    double g[3];
    fw_xjoint_terms(&m, a, nullptr, nullptr, nullptr, g, nullptr, nullptr);
    for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(h0[i], h1[i]);
        EXPECT_EQ(h0[i], g[i]);
        EXPECT_EQ(Z0[2 * i], Z1[2 * i]);
    }
    for (int i = 0; i < 9; ++i) EXPECT_EQ(M0[i], M1[i]);
    fw_xjoint_dynamics(&m, a, zero, nullptr, nullptr, nullptr);   // nothing asked: no write
}

}  // namespace
