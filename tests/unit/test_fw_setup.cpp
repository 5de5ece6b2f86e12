// The option table (fw_options.h: every row parsed, range-checked, stored
// only when accepted, both spellings, its default and its --help line;
// fw_setup_option: one key, '-' or '_', a value in range or a one-line
// error) and the configuration builder (fw_setup_build: the
// pure function from options and robot file to fw_ctrl_config), shared by
// rcs-fw and the microcontroller image. Expected values come from the
// geometry and the sampled-data condition worked out here, not from the code.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "cli_proc.hpp"

extern "C" {
#include "fw_limits.h"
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

// ---- the table, row by row

std::string dashed(const char *name) { return name; }
std::string underscored(const char *name)
{
    std::string k = name;
    for (char &c : k) if (c == '-') c = '_';
    return k;
}

fw_options defaults()
{
    fw_options o;
    std::memset(&o, 0x5a, sizeof o);   // every byte written by the defaults, not left over
    fw_options_defaults(&o);
    return o;
}

int set(fw_options *o, const std::string &key, const std::string &val, std::string *msg = nullptr)
{
    char err[512] = "";
    const int rc = fw_options_set(o, key.c_str(), val.c_str(), err, sizeof err);
    if (msg) *msg = err;
    return rc;
}

// A value the row accepts and that differs from its default, chosen from the
// row's kind and range (a few special rows by name).
std::string valid_value(const fw_option &r)
{
    const std::string name = r.name;
    if (name == "output") return "gamma";
    if (name == "gain") return "300";
    if (name == "from-pose" || name == "to-pose") return "qz";
    char buf[64];
    switch (r.kind) {
    case FW_OPT_FLAG: return "1";
    case FW_OPT_STRING: return "some_name";
    case FW_OPT_WORD:
    case FW_OPT_ENUM:
        for (int i = 0; r.choices[i]; ++i)
            if (!r.def || std::strcmp(r.def, r.choices[i])) return r.choices[i];
        return "";
    case FW_OPT_INT: std::snprintf(buf, sizeof buf, "%.0f", r.hi); return buf;
    case FW_OPT_NUMBER:
        std::snprintf(buf, sizeof buf, "%.17g", (r.range & FW_HI) ? r.lo + 0.375 * (r.hi - r.lo) : r.lo + 7.25);
        return buf;
    case FW_OPT_LIST: return "1.5,2.5";
    case FW_OPT_FILE: return "";
    }
    return "";
}

// Values the row refuses: malformed, and beyond its range where it has one.
std::vector<std::string> bad_values(const fw_option &r)
{
    char buf[64];
    std::vector<std::string> v = {"x1"};
    switch (r.kind) {
    case FW_OPT_FLAG: v.push_back("2"); break;
    case FW_OPT_STRING:
        v = {std::string(r.size, 'a')};           // one character too many
        if (r.lo >= 1) v.push_back("");
        break;
    case FW_OPT_WORD:
    case FW_OPT_ENUM: v.push_back(""); v.push_back("-1"); break;
    case FW_OPT_INT:
        v.push_back("1.5");
        std::snprintf(buf, sizeof buf, "%.0f", r.hi + 1);
        v.push_back(buf);
        std::snprintf(buf, sizeof buf, "%.0f", r.lo - 1);
        v.push_back(buf);
        break;
    case FW_OPT_NUMBER:
    case FW_OPT_LIST:
        v.push_back("1,,2");
        v.push_back("");
        if (r.kind == FW_OPT_NUMBER) v.push_back("1,2");
        else v.push_back("1,2,3,4,5,6,7,8");
        if (r.range & (FW_LO | FW_LO_OPEN)) {
            std::snprintf(buf, sizeof buf, "%.17g", r.range & FW_LO_OPEN ? r.lo : r.lo - 0.5);
            v.push_back(buf);
        }
        if (r.range & FW_HI) {
            std::snprintf(buf, sizeof buf, "%.17g", r.hi + 0.5);
            v.push_back(buf);
        }
        break;
    case FW_OPT_FILE: break;
    }
    return v;
}

TEST(OptionTable, EveryRowTakesAValidValueIntoItsOwnField)
{
    for (int i = 0; i < fw_option_count; ++i) {
        const fw_option &r = fw_option_table[i];
        if (r.kind == FW_OPT_FILE) continue;       // read by the platform (rcs-fw --config)
        fw_options o = defaults();
        const fw_options before = o;
        std::string msg;
        ASSERT_EQ(0, set(&o, r.name, valid_value(r), &msg)) << r.name << " " << valid_value(r) << ": " << msg;
        EXPECT_NE(0, std::memcmp(reinterpret_cast<const char *>(&o) + r.field,
                                 reinterpret_cast<const char *>(&before) + r.field, r.size))
            << r.name << " did not change its field";
        if (r.given) {
            EXPECT_EQ(1, *reinterpret_cast<const int *>(reinterpret_cast<const char *>(&o) + r.given)) << r.name;
        }
    }
}

TEST(OptionTable, ARefusedValueLeavesTheOptionsByteForByteUnchanged)
{
    int checked = 0;
    for (int i = 0; i < fw_option_count; ++i) {
        const fw_option &r = fw_option_table[i];
        if (r.kind == FW_OPT_FILE) continue;
        for (const std::string &bad : bad_values(r)) {
            for (const std::string &key : {dashed(r.name), underscored(r.name)}) {
                fw_options o = defaults();
                ASSERT_EQ(0, set(&o, r.name, valid_value(r)));    // not the default: a partial write would show
                const fw_options before = o;
                std::string msg;
                EXPECT_EQ(-1, set(&o, key, bad, &msg)) << key << " '" << bad << "'";
                EXPECT_EQ(0, std::memcmp(&o, &before, sizeof o)) << key << " '" << bad << "' changed the options";
                EXPECT_EQ(0u, msg.find("bad value '" + bad + "' for --" + key + ": expected ")) << msg;
                EXPECT_EQ(std::string::npos, msg.find('\n')) << msg;
                ++checked;
            }
        }
    }
    EXPECT_GT(checked, 2 * fw_option_count);
}

TEST(OptionTable, BothSpellingsOfEveryNameAreTheSameOption)
{
    for (int i = 0; i < fw_option_count; ++i) {
        const fw_option &r = fw_option_table[i];
        if (r.kind == FW_OPT_FILE) continue;
        std::vector<std::string> names = {dashed(r.name), underscored(r.name)};
        if (r.alias) { names.push_back(dashed(r.alias)); names.push_back(underscored(r.alias)); }
        fw_options want = defaults();
        ASSERT_EQ(0, set(&want, r.name, valid_value(r)));
        for (const std::string &k : names) {
            EXPECT_EQ(&r, fw_option_find(k.c_str())) << k;
            fw_options o = defaults();
            ASSERT_EQ(0, set(&o, k, valid_value(r))) << k;
            EXPECT_EQ(0, std::memcmp(&o, &want, sizeof o)) << k;
        }
    }
    EXPECT_EQ(nullptr, fw_option_find("stale-ticks-"));
    EXPECT_EQ(nullptr, fw_option_find("stale"));
    EXPECT_EQ(nullptr, fw_option_find("Stale-ticks"));   // the case is part of the name (--C)
}

TEST(OptionTable, NamesAreUniqueAndEveryRowIsWellFormed)
{
    std::vector<const char *> names;
    for (int i = 0; i < fw_option_count; ++i) {
        const fw_option &r = fw_option_table[i];
        names.push_back(r.name);
        if (r.alias) names.push_back(r.alias);
        EXPECT_EQ(nullptr, std::strchr(r.name, '_')) << r.name << ": long names are written with '-'";
        EXPECT_TRUE(r.help && r.help[0]) << r.name;
        EXPECT_TRUE(r.on & (FW_ON_APP | FW_ON_IMAGE | FW_ON_BRIDGE)) << r.name;
        if (r.on & FW_ON_IMAGE) {
            EXPECT_TRUE(r.on & FW_ON_APP) << r.name << ": the image takes only rcs-fw's options";
        }
        // rcs-mcu refuses rcs-fw's own valued options as files the image cannot read
        if (r.on == FW_ON_APP && r.kind != FW_OPT_FLAG && r.kind != FW_OPT_FILE) {
            EXPECT_EQ(0, std::strncmp(r.value, "FILE", 4)) << r.name;
        }
        if (r.kind == FW_OPT_WORD) {
            for (int k = 0; r.choices[k]; ++k) EXPECT_LT(std::strlen(r.choices[k]), r.size) << r.name;
        }
        if (r.kind == FW_OPT_LIST) {
            EXPECT_GE(r.size, sizeof(double) * FW_MAX_JOINTS) << r.name;
        }
        if (r.kind != FW_OPT_FILE) {
            EXPECT_LE(r.field + r.size, sizeof(fw_options)) << r.name;
        }
        if (r.def) {   // the default is a value the row takes
            fw_options o = defaults();
            std::string msg;
            EXPECT_EQ(0, set(&o, r.name, r.def, &msg)) << r.name << ": " << msg;
        }
    }
    for (size_t a = 0; a < names.size(); ++a)
        for (size_t b = a + 1; b < names.size(); ++b) {
            EXPECT_FALSE(fw_option_name_eq(names[a], names[b])) << names[a];
        }
}

TEST(OptionTable, ConfigIsReadByThePlatformAndDoesNotNest)
{
    const fw_option *r = fw_option_find("config");
    ASSERT_NE(nullptr, r);
    EXPECT_EQ(FW_OPT_FILE, r->kind);
    fw_options o = defaults();
    const fw_options before = o;
    std::string msg;
    EXPECT_EQ(-1, set(&o, "config", "x.conf", &msg));
    EXPECT_EQ("config files do not nest", msg);
    EXPECT_EQ(0, std::memcmp(&o, &before, sizeof o));
}

// The limits' defaults are fw_limits.h's (the state machine's source).
TEST(OptionTable, LimitDefaultsAreTheStateMachinesOwn)
{
    const fw_options o = defaults();
    EXPECT_EQ(o.arm_ticks, FW_DEFAULT_ARM_TICKS);
    EXPECT_EQ(o.joint_margin_rad, FW_DEFAULT_JOINT_MARGIN_RAD);
    EXPECT_EQ(o.velocity_margin, FW_DEFAULT_VELOCITY_MARGIN);
    EXPECT_EQ(o.torque_limit_ms, FW_DEFAULT_TORQUE_LIMIT_MS);
    EXPECT_EQ(o.link_window_ticks, FW_DEFAULT_LINK_WINDOW_TICKS);
    EXPECT_EQ(o.link_quality_min, FW_DEFAULT_LINK_QUALITY_MIN);
    EXPECT_EQ(o.frozen_ticks, FW_DEFAULT_FROZEN_TICKS);
    EXPECT_EQ(o.frozen_motion_rad, FW_DEFAULT_FROZEN_MOTION_RAD);
    EXPECT_EQ(o.safe_ramp_ticks, FW_DEFAULT_SAFE_RAMP_TICKS);
    EXPECT_EQ(o.overrun_budget, -2);     // by thread: set once the real-time setup is known
    EXPECT_EQ(o.delay_ticks, -1);        // by clock
    EXPECT_EQ(o.cpu, -1);                // not pinned
    EXPECT_EQ(o.nsafe_damping, 0);       // the robot's
    EXPECT_EQ(o.ntau_rate, 0);           // off
    EXPECT_EQ(o.duration_set, 0);
    EXPECT_EQ(o.D_set, 0);
}

// ---- --help, generated from the table

std::string help_text(unsigned on)
{
    const size_t n = fw_options_help(nullptr, 0, on);
    std::string s(n + 1, '\0');
    EXPECT_EQ(n, fw_options_help(&s[0], s.size(), on));
    s.resize(n);
    return s;
}

// The text of row name's entry: from its "  --name" line to the next option line.
std::string entry(const std::string &help, const char *name)
{
    const std::string head = std::string("\n  --") + name;
    size_t a = ("\n" + help).find(head + " ");
    if (a == std::string::npos) a = ("\n" + help).find(head + "\n");
    if (a == std::string::npos) return "";
    const size_t b = help.find("\n  --", a + 1);
    return help.substr(a, b == std::string::npos ? std::string::npos : b - a);
}

TEST(OptionHelp, EveryRowHasItsLineWithinTheWidth)
{
    const std::string all = help_text(FW_ON_APP | FW_ON_IMAGE | FW_ON_BRIDGE);
    for (int i = 0; i < fw_option_count; ++i) {
        EXPECT_NE("", entry(all, fw_option_table[i].name)) << fw_option_table[i].name;
    }
    size_t start = 0;
    for (size_t nl; (nl = all.find('\n', start)) != std::string::npos; start = nl + 1) {
        const std::string line = all.substr(start, nl - start);
        if (line.find("  --") == 0 && line.find("  ", 4) != std::string::npos) continue;   // a long head
        EXPECT_LE(line.size(), 100u) << line;
    }
    // a small buffer gets a terminated prefix and the full length
    char small[40];
    EXPECT_EQ(all.size(), fw_options_help(small, sizeof small, FW_ON_APP | FW_ON_IMAGE | FW_ON_BRIDGE));
    EXPECT_EQ(all.substr(0, sizeof small - 1), std::string(small));
}

// The defaults --help states, read back from its text and given as options,
// leave fw_options_defaults' values as they are.
TEST(OptionHelp, TheDefaultsItStatesAreTheDefaults)
{
    const std::string all = help_text(FW_ON_APP | FW_ON_IMAGE | FW_ON_BRIDGE);
    int stated = 0;
    for (int i = 0; i < fw_option_count; ++i) {
        const fw_option &r = fw_option_table[i];
        std::string e = entry(all, r.name);
        for (char &c : e) if (c == '\n') c = ' ';
        const size_t at = e.find("(default ");
        if (!r.def) continue;            // none, or one in words (the robot's, by clock ..)
        ASSERT_NE(std::string::npos, at) << r.name << ": its default is not in --help";
        std::string word = e.substr(at + 9);
        word = word.substr(0, word.find(')'));
        fw_options o = defaults();
        const fw_options want = o;
        ASSERT_EQ(0, set(&o, r.name, word)) << r.name << " " << word;
        if (r.given) *reinterpret_cast<int *>(reinterpret_cast<char *>(&o) + r.given) = 0;
        EXPECT_EQ(0, std::memcmp(&o, &want, sizeof o)) << r.name << ": --help says the default is " << word;
        ++stated;
    }
    EXPECT_GT(stated, 30);
}

TEST(OptionHelp, RcsFwHelpListsEveryOneOfItsOptions)
{
    const rcs_test::Proc p = rcs_test::sh(std::string(RCS_BIN_DIR) + "/rcs-fw --help");
    ASSERT_EQ(0, p.status);
    EXPECT_EQ(0u, p.out.find("usage: rcs-fw --robot FILE [options]\n"));
    EXPECT_NE(std::string::npos, p.out.find(help_text(FW_ON_APP)));   // the generated lines, verbatim
    for (int i = 0; i < fw_option_count; ++i) {
        const fw_option &r = fw_option_table[i];
        if (r.on & FW_ON_APP) {
            EXPECT_NE("", entry(p.out, r.name)) << r.name;
        }
    }
    EXPECT_NE(std::string::npos, p.out.find("\nExit status: 0 run completed without fault"));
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
