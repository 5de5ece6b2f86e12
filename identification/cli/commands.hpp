// rcs-ident's command line: the subcommands' shared argument parsing and the
// subcommands that live outside main.cpp.
#pragma once

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "rcs/parse_number.hpp"

namespace rcs_ident_cli {

using rcs::UsageError;

struct Args {
  std::map<std::string, std::string> kv;
  bool has(const std::string& k) const { return kv.count(k) != 0; }
  std::string get(const std::string& k, const std::string& def = "") const {
    auto it = kv.find(k);
    return it == kv.end() ? def : it->second;
  }
  std::string need(const std::string& k) const {
    if (!has(k)) throw UsageError(k + " is required");
    return get(k);
  }
};

// The options from argv[first] on: with_value take a value (--opt V or
// --opt=V), flags none; anything else is a UsageError.
Args parse(int argc, char** argv, int first, const std::vector<std::string>& with_value,
           const std::vector<std::string>& flags);

double seconds_since(std::chrono::steady_clock::time_point t0);

// rcs-ident excite and rcs-ident synth (generate.cpp).
int cmd_excite(int argc, char** argv);
int cmd_synth(int argc, char** argv);

}  // namespace rcs_ident_cli
