// rcs-ident excite (an excitation designed for identification) and
// rcs-ident synth (a synthetic run of it with known truth).
#include <cstdio>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "rcs_ident/excitation.hpp"
#include "rcs_ident/identify.hpp"
#include "rcs_ident/output.hpp"
#include "rcs_ident/stribeck.hpp"
#include "rcs_ident/synth.hpp"

using namespace rcs_ident;

namespace rcs_ident_cli {

namespace {

int cmd_excite_sweep(const Args& a, int argc, char** argv) {
  SweepOptions o;
  if (a.has("--v-min")) o.v_min = rcs::parse_double("--v-min", a.get("--v-min"));
  if (a.has("--v-max")) o.v_max = rcs::parse_double("--v-max", a.get("--v-max"));
  if (a.has("--levels")) o.levels = static_cast<int>(rcs::parse_long("--levels", a.get("--levels"), 2, 32));
  if (a.has("--margin")) o.margin = rcs::parse_double("--margin", a.get("--margin"));
  if (a.has("--cruise-max")) o.cruise_max_s = rcs::parse_double("--cruise-max", a.get("--cruise-max"));
  if (!(o.v_min > 0) || o.v_max < 0 || (o.v_max > 0 && o.v_max <= o.v_min)) throw UsageError("need 0 < --v-min < --v-max");
  if (!(o.margin >= 0 && o.margin < 0.5)) throw UsageError("--margin must be in [0, 0.5)");
  if (!(o.cruise_max_s >= o.cruise_min_s)) throw UsageError("--cruise-max must be >= 0.5 s");
  const std::string out = a.need("--out");
  const IdentModel m = IdentModel::load(a.need("--robot"));
  const SweepDesign d = design_sweep(m, o);
  std::string cmd = "rcs-ident";
  for (int i = 1; i < argc; ++i) cmd += std::string(" ") + argv[i];
  char c[300];
  std::snprintf(c, sizeof c,
                "joint-by-joint constant-velocity sweeps (+v then -v), %d speeds from %g rad/s (geometric), ramp %g s, "
                "dwell %g s; %zu sweeps, %.1f s.\nPlayed by rcs-fw --trajectory fourier --excitation FILE (kind = sweep).",
                o.levels, o.v_min, o.ramp_s, o.dwell_s, d.joint.size(), d.duration_s());
  write_text_file(out, format_sweep(d, std::string(c) + "\n" + cmd));
  std::printf("%s: sweep, %zu sweeps, %.1f s\n", out.c_str(), d.joint.size(), d.duration_s());
  return 0;
}

}  // namespace

int cmd_excite(int argc, char** argv) {
  const Args a = parse(argc, argv, 2,
                       {"--robot", "--harmonics", "--base-frequency-hz", "--qdd-max", "--margin", "--f-min", "--f-max",
                        "--iterations", "--seed", "--out", "--v-min", "--v-max", "--levels", "--cruise-max"},
                       {"--quiet", "--sweep"});
  if (a.has("--sweep")) return cmd_excite_sweep(a, argc, argv);
  ExciteOptions o;
  if (a.has("--harmonics")) o.harmonics = static_cast<int>(rcs::parse_long("--harmonics", a.get("--harmonics"), 2, 30));
  if (a.has("--base-frequency-hz")) o.f0_hz = rcs::parse_double("--base-frequency-hz", a.get("--base-frequency-hz"));
  if (!(o.f0_hz > 0 && o.f0_hz <= 10)) throw UsageError("--base-frequency-hz must be in (0, 10]");
  if (a.has("--qdd-max")) o.qdd_max = rcs::parse_double("--qdd-max", a.get("--qdd-max"));
  if (a.has("--margin")) o.margin = rcs::parse_double("--margin", a.get("--margin"));
  if (!(o.margin >= 0 && o.margin < 0.5)) throw UsageError("--margin must be in [0, 0.5)");
  if (a.has("--f-min")) o.f_min = rcs::parse_double("--f-min", a.get("--f-min"));
  if (a.has("--f-max")) o.f_max = rcs::parse_double("--f-max", a.get("--f-max"));
  if (!(o.f_min >= 0 && o.f_max > o.f_min)) throw UsageError("need 0 <= --f-min < --f-max");
  if (a.has("--iterations")) o.iterations = static_cast<int>(rcs::parse_long("--iterations", a.get("--iterations"), 1, 1000000));
  if (a.has("--seed")) o.seed = static_cast<unsigned>(rcs::parse_long("--seed", a.get("--seed"), 0, 1L << 31));
  o.progress = !a.has("--quiet");
  const std::string out = a.need("--out");
  const IdentModel m = IdentModel::load(a.need("--robot"));
  const ExciteResult r = excite(m, o);
  char c[512];
  if (r.exc.kind == "tension")
    std::snprintf(c, sizeof c,
                  "tensions within [%g, %g] N; cost RMS(tau) / min(RMS(k g_1), RMS(f_v D_1 alpha_dot)) along the "
                  "response %.4g,\n%d evaluations, seed %u",
                  o.f_min, o.f_max, r.cond, r.evaluations, o.seed);
  else
  {
    std::string acc;
    for (int j = 0; j < r.qdd_max.size(); ++j) acc += (j ? ", " : "") + std::to_string(r.qdd_max(j)).substr(0, 6);
    std::snprintf(c, sizeof c,
                  "limits: q_min/q_max_rad of the robot file minus %g of the range, |qd| <= %g qd_max_rad_s, "
                  "|qdd| <= [%s] rad/s^2;\ncondition number of the base regressor %.4g (columns scaled), %d "
                  "evaluations, seed %u",
                  o.margin, o.qd_share, acc.c_str(), r.cond, r.evaluations, o.seed);
  }
  std::string cmd = "rcs-ident";
  for (int i = 1; i < argc; ++i) cmd += std::string(" ") + argv[i];
  write_excitation(r.exc, out, std::string(c) + "\n" + cmd);
  std::printf("%s: %s, %s %.4g\n", out.c_str(), r.exc.kind.c_str(),
              r.exc.kind == "tension" ? "torque over the smaller parameter's share" : "condition number", r.cond);
  return 0;
}

int cmd_synth(int argc, char** argv) {
  const Args a = parse(argc, argv, 2,
                       {"--robot", "--excitation", "--duration", "--encoder-counts", "--tau-noise-rel", "--q-noise-rad",
                        "--seed", "--out"},
                       {});
  SynthOptions o;
  if (a.has("--duration")) o.duration_s = rcs::parse_double("--duration", a.get("--duration"));
  if (!(o.duration_s > 0 && o.duration_s <= 3600)) throw UsageError("--duration must be in (0, 3600]");
  if (a.has("--encoder-counts")) o.encoder_counts = rcs::parse_long("--encoder-counts", a.get("--encoder-counts"), 0, 1L << 40);
  if (a.has("--tau-noise-rel")) o.tau_noise_rel = rcs::parse_double("--tau-noise-rel", a.get("--tau-noise-rel"));
  if (a.has("--q-noise-rad")) o.q_noise_rad = rcs::parse_double("--q-noise-rad", a.get("--q-noise-rad"));
  if (o.tau_noise_rel < 0 || o.q_noise_rad < 0) throw UsageError("noise levels must be >= 0");
  if (a.has("--seed")) o.seed = static_cast<uint64_t>(rcs::parse_long("--seed", a.get("--seed"), 0, 1L << 62));
  const IdentModel m = IdentModel::load(a.need("--robot"));
  const Excitation e = read_excitation(a.need("--excitation"));
  const std::string out = a.need("--out");
  const SynthResult r = synthesize(m, e, o);
  FILE* f = std::fopen(out.c_str(), "wb");
  if (!f || std::fwrite(r.log.data(), 1, r.log.size(), f) != r.log.size() || std::fclose(f) != 0)
    throw std::runtime_error(out + ": cannot write");
  std::printf("%s: %.1f s, %zu bytes, max tracking error %.3g rad\n", out.c_str(), o.duration_s, r.log.size(),
              r.max_tracking_error);
  return 0;
}

}  // namespace rcs_ident_cli
