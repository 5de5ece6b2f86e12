// rcs::parse_double / rcs::parse_long against values written out by hand: the
// whole string is the number; anything else is one line naming option and value.
#include <gtest/gtest.h>

#include <string>

#include "rcs/parse_number.hpp"

namespace {

std::string double_error(const std::string& s) {
  try {
    rcs::parse_double("--x", s);
  } catch (const rcs::UsageError& e) {
    return e.what();
  }
  return "";
}

std::string long_error(const std::string& s, long lo, long hi) {
  try {
    rcs::parse_long("--n", s, lo, hi);
  } catch (const rcs::UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(ParseNumber, DoublesAsWritten) {
  EXPECT_EQ(rcs::parse_double("--x", "1.5"), 1.5);
  EXPECT_EQ(rcs::parse_double("--x", "-2e-3"), -0.002);
  EXPECT_EQ(rcs::parse_double("--x", "0x1p-3"), 0.125);
  EXPECT_EQ(rcs::parse_double("--x", "  7"), 7.0);  // strtod skips leading blanks
}

TEST(ParseNumber, BadDoublesAreOneLine) {
  for (const char* s : {"", "1.5x", "1,5", "abc", "nan", "inf", "-inf", "1e400", "1e-400", "7 "})
    EXPECT_EQ(double_error(s), std::string("--x: '") + s + "' is not a finite number") << s;
}

TEST(ParseNumber, LongsInRange) {
  EXPECT_EQ(rcs::parse_long("--n", "0", 0, 10), 0);
  EXPECT_EQ(rcs::parse_long("--n", "10", 0, 10), 10);
  EXPECT_EQ(rcs::parse_long("--n", "-3", -5, 5), -3);
  EXPECT_EQ(rcs::parse_long("--n", "9223372036854775807", 0, 0x7fffffffffffffffL), 0x7fffffffffffffffL);
}

TEST(ParseNumber, BadLongsAreOneLine) {
  const std::string range = "' must be an integer in [1, 1000]";
  for (const char* s : {"", "0", "1001", "2.5", "1e3", "12abc", "0x10", "99999999999999999999"})
    EXPECT_EQ(long_error(s, 1, 1000), std::string("--n: '") + s + range) << s;
}

}  // namespace
