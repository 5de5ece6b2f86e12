// Numbers from the command line, shared by the host tools (rcs-sim, rcs-ident):
// the whole string is the number, or a one-line UsageError that names the
// option and the value (empty, trailing junk, out of range, not finite).
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace rcs {

// A bad command line: what() is the one-line message (the tool prefixes its
// name and exits with its usage code).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A finite double (strtod syntax: 1.5, -2e-3, 0x1p-3).
inline double parse_double(const std::string& opt, const std::string& s) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw UsageError(opt + ": '" + s + "' is not a finite number");
  return v;
}

// A decimal integer in [lo, hi].
inline long parse_long(const std::string& opt, const std::string& s, long lo, long hi) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || errno == ERANGE || v < lo || v > hi)
    throw UsageError(opt + ": '" + s + "' must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "]");
  return v;
}

}  // namespace rcs
