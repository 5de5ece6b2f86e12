// rcs-batch: one lockstep run of the firmware and the plant in one process,
// no socket. The firmware is rcs-fw's (its option table, its setup, its tick:
// firmware/app), the plant rcs-sim's (its option table, its plant tick:
// host/sim/plant_step.hpp); their messages, encoded as over LCM, go into one
// lcm-logger file, so the run's log is the one the two programs give over LCM.
// The parts: batch_run (the loop), batch_port (the seam), log_writer.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "batch_run.hpp"
#include "firmware.hpp"
#include "start.hpp"

namespace {

using rcs_batch::TickCosts;

enum Exit { kOk = 0, kError = 1, kUsage = 2, kFault = 3, kStopped = 4 };

const char kUsageText[] =
    "usage: rcs-batch [--log FILE] [--profile | --time] --fw FIRMWARE_OPTIONS... --sim SIMULATOR_OPTIONS...\n"
    "One lockstep closed loop in one process: rcs-fw's tick and rcs-sim's plant tick alternate,\n"
    "each built from its own options (rcs-fw --help, rcs-sim --help: give --robot, --duration and\n"
    "the rest to both, as to the two programs), the state and the command handed over as the\n"
    "encoded ARM_STATE and ARM_COMMAND. Every message both would publish on LCM goes to FILE in\n"
    "lcm-logger's format (host/tools/analyze_run.py reads it). Lockstep clock only; no --inject-*.\n"
    "  --log FILE    the run's log (default: none; the messages are still encoded)\n"
    "  --profile     where a tick's time goes, one JSON line on stdout (per tick in us: fw_tick,\n"
    "                plant_step, state_out, command_in, total; log_write is part of fw_tick and\n"
    "                state_out); the clock reads add about 0.3 us per tick\n"
    "  --time        the loop's wall and CPU time and its ratio to real time only, as one JSON line\n"
    "                (per_tick_us holds the total): no clock reads inside the loop\n"
    "  --fw ...      the firmware's options, up to --sim\n"
    "  --sim ...     the simulator's options, to the end\n"
    "  --help        this text\n"
    "Exit: 0 run completed without fault, 1 runtime error (the log file), 2 bad arguments or files,\n"
    "3 the controller ended in a fault, 4 the controller stopped answering.\n";

fw_app g_app;

struct Args {
  std::string log;
  bool profile = false, time = false, help = false;
  std::vector<char*> fw, sim;  // each with a program name first, as argv
};

// The command line: own options, then --fw ... --sim ...; "" or the error.
std::string split_args(int argc, char** argv, Args* a) {
  static char fw_name[] = "rcs-fw", sim_name[] = "rcs-sim";
  a->fw = {fw_name};
  a->sim = {sim_name};
  std::vector<char*>* into = nullptr;
  bool saw_fw = false, saw_sim = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--fw" && !saw_sim) {
      into = &a->fw;
      saw_fw = true;
    } else if (arg == "--sim" && !saw_sim) {
      into = &a->sim;
      saw_sim = true;
    } else if (into) {
      into->push_back(argv[i]);
    } else if (arg == "--help" || arg == "-h") {
      a->help = true;
    } else if (arg == "--profile") {
      a->profile = true;
    } else if (arg == "--time") {
      a->time = true;
    } else if (arg == "--log") {
      if (i + 1 >= argc) return "--log needs a FILE";
      a->log = argv[++i];
    } else {
      return "unknown option '" + arg + "' (see --help)";
    }
  }
  if (a->help) return "";
  if (a->profile && a->time) return "--profile and --time exclude each other";
  if (!saw_fw || !saw_sim) return "give the firmware's options after --fw and the simulator's after --sim";
  return "";
}

// rcs-fw's setup from its options (as rcs-fw's main); -1 with the message on stderr.
int firmware_setup(fw_app* a, std::vector<char*>& argv) {
  char err[512];
  fw_setup_defaults(&a->s);
  a->s.load_excitation = fw_excitation_load;
  const int parsed = fw_app_parse_args(&a->s, static_cast<int>(argv.size()), argv.data(), err, sizeof err);
  if (parsed > 0) {
    std::fprintf(stderr, "rcs-batch: --fw --help: see rcs-fw --help\n");
    return -1;
  }
  if (parsed < 0 || fw_app_setup(&a->s, err, sizeof err)) {
    std::fprintf(stderr, "rcs-batch: firmware: %s\n", err);
    return -1;
  }
  if (std::strcmp(a->s.opt.clock, "lockstep") != 0 || a->s.opt.rt || a->s.opt.require_rt || a->s.opt.cpu >= 0 ||
      std::strcmp(a->s.opt.transport, "lcm") != 0) {
    std::fprintf(stderr, "rcs-batch: firmware: batch runs the lockstep clock only, without --rt, --cpu or --transport\n");
    return -1;
  }
  static char rt[256];
  fw_app_rt_setup(a, rt, sizeof rt);  // nothing asked: the rt_* figures of CTRL_CONFIG, as rcs-fw's
  fw_hist_reset(&a->period_hist);
  fw_hist_reset(&a->compute_hist);
  return 0;
}

// rcs-sim's options and plant (as rcs-sim's main); -1 with the message on stderr.
int simulator_setup(std::vector<char*>& argv, rcs_sim::Options* o, std::unique_ptr<rcs_sim::Plant>* plant,
                    rcs::VecN* q0, rcs::VecN* qd0) {
  try {
    if (!rcs_sim::parse_args(static_cast<int>(argv.size()), argv.data(), o)) {
      std::fprintf(stderr, "rcs-batch: --sim --help: see rcs-sim --help\n");
      return -1;
    }
  } catch (const rcs_sim::UsageError& e) {
    std::fprintf(stderr, "rcs-batch: simulator: %s (see rcs-sim --help)\n", e.what());
    return -1;
  }
  if (o->realtime || o->transport != "lcm" || o->faults.any()) {
    std::fprintf(stderr, "rcs-batch: simulator: batch runs the lockstep clock only, without --transport or --inject-*\n");
    return -1;
  }
  std::string why;
  if (rcs_sim::make_run_plant(*o, plant, q0, qd0, &why) != rcs_sim::kOk) {
    std::fprintf(stderr, "rcs-batch: simulator: %s\n", why.c_str());
    return -1;
  }
  return 0;
}

void print_profile(const TickCosts& c, double plant_s, bool sections) {
  const double k = c.ticks > 0 ? 1e3 * static_cast<double>(c.ticks) : 1.0;  // ns -> us per tick
  const int64_t other = c.total_ns - c.fw_ns - c.plant_ns - c.state_ns - c.command_ns;
  std::printf("{\"ticks\": %lld, \"plant_s\": %.6f, \"wall_s\": %.6f, \"ratio_real_time\": %.2f, \"cpu_s\": %.6f, "
              "\"ratio_real_time_cpu\": %.2f, \"per_tick_us\": ",
              static_cast<long long>(c.ticks), plant_s, c.total_ns * 1e-9,
              c.total_ns > 0 ? plant_s / (c.total_ns * 1e-9) : 0.0, c.cpu_ns * 1e-9,
              c.cpu_ns > 0 ? plant_s / (c.cpu_ns * 1e-9) : 0.0);
  if (!sections) {
    std::printf("{\"total\": %.3f}}\n", c.total_ns / k);
    return;
  }
  std::printf(
      "{\"fw_tick\": %.3f, \"plant_step\": %.3f, \"state_out\": %.3f, \"command_in\": %.3f, \"other\": %.3f, "
      "\"total\": %.3f, \"log_write\": %.3f}}\n",
      c.fw_ns / k, c.plant_ns / k, c.state_ns / k, c.command_ns / k, other / k, c.total_ns / k, c.log_ns / k);
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  const std::string bad = split_args(argc, argv, &args);
  if (!bad.empty()) {
    std::fprintf(stderr, "rcs-batch: %s\n", bad.c_str());
    return kUsage;
  }
  if (args.help) {
    std::fputs(kUsageText, stdout);
    return kOk;
  }
  fw_app* a = &g_app;
  rcs_sim::Options o;
  std::unique_ptr<rcs_sim::Plant> plant;
  rcs::VecN q0, qd0;
  if (firmware_setup(a, args.fw) || simulator_setup(args.sim, &o, &plant, &q0, &qd0)) return kUsage;
  if (plant->n() != a->s.model.n) {
    std::fprintf(stderr, "rcs-batch: the firmware's robot has %d joints, the simulator's %d\n", a->s.model.n,
                 plant->n());
    return kUsage;
  }
  if (!a->s.opt.quiet) fw_app_print_setup(a);
  rcs_batch::LogWriter log(args.log);
  if (!log.good()) {
    std::fprintf(stderr, "rcs-batch: cannot write %s: %s\n", args.log.c_str(), std::strerror(errno));
    return kError;
  }
  TickCosts costs;
  rcs_batch::BatchResult r;
  try {
    r = rcs_batch::run_batch(a, o, *plant, q0, qd0, log, args.profile || args.time ? &costs : nullptr, args.profile);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcs-batch: %s\n", e.what());
    return kError;
  }
  if (!a->s.opt.quiet) fw_app_print_summary(a);
  if (!log.close()) {
    std::fprintf(stderr, "rcs-batch: writing %s failed\n", args.log.c_str());
    return kError;
  }
  if (args.profile || args.time) print_profile(costs, static_cast<double>(r.steps) * o.period_us * 1e-6, args.profile);
  if (r.sim_code != rcs_sim::kOk) return r.sim_code == rcs_sim::kStopped ? kStopped : kError;
  return r.fw_fault ? kFault : kOk;
}
