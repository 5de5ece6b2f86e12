#include "commands.hpp"

namespace rcs_ident_cli {

Args parse(int argc, char** argv, int first, const std::vector<std::string>& with_value,
           const std::vector<std::string>& flags) {
  Args a;
  for (int i = first; i < argc; ++i) {
    std::string opt = argv[i], val;
    bool inline_val = false;
    if (opt.rfind("--", 0) == 0 && opt.find('=') != std::string::npos) {
      val = opt.substr(opt.find('=') + 1);
      opt = opt.substr(0, opt.find('='));
      inline_val = true;
    }
    bool is_flag = false, is_val = false;
    for (const auto& f : flags) is_flag = is_flag || f == opt;
    for (const auto& f : with_value) is_val = is_val || f == opt;
    if (is_flag) {
      if (inline_val) throw UsageError(opt + " takes no value");
      a.kv[opt] = "1";
      continue;
    }
    if (!is_val) throw UsageError("unknown argument '" + opt + "'");
    if (!inline_val) {
      if (i + 1 >= argc) throw UsageError(opt + " needs a value");
      val = argv[++i];
    }
    a.kv[opt] = val;
  }
  return a;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// --friction stribeck: the sweep's plateaus, per joint f_v, F_c, F_s, v_str.

}  // namespace rcs_ident_cli
