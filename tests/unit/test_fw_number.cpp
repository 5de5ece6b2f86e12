// The strtod-free number parser of the firmware (firmware/common/fw_number.c)
// as the MCU image builds it (FW_NO_STRTOD), against glibc's strtod: hex floats
// and short decimals bit for bit, the rest refused rather than rounded wrong.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

extern "C" {
#include "fw_number.h"
}

namespace {

bool parse(const char *s, double *v, const char **end = nullptr) {
  const char *e = nullptr;
  const int r = fw_parse_double(s, &e, v);
  if (end) *end = e;
  return r == 0;
}

uint64_t bits(double x) {
  uint64_t b;
  std::memcpy(&b, &x, 8);
  return b;
}

TEST(FwNumber, HexFloatsOfRandomDoublesAreExact) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 20000; ++i) {
    uint64_t b = rng();
    double x;
    std::memcpy(&x, &b, 8);
    if (!std::isfinite(x)) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%a", x);
    double y = 0;
    ASSERT_TRUE(parse(buf, &y)) << buf;
    ASSERT_EQ(bits(x), bits(y)) << buf;
  }
}

TEST(FwNumber, ShortDecimalsEqualStrtodBitForBit) {
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> digits(1, 15), exp10(-22, 22), point(0, 16);
  for (int i = 0; i < 50000; ++i) {
    char buf[64];
    const int n = digits(rng);
    std::string m;
    for (int k = 0; k < n; ++k) m += char('0' + rng() % 10);
    const int p = point(rng) % (n + 1);
    std::string s = (rng() % 2 ? "-" : "") + m.substr(0, p) + "." + m.substr(p);
    // m[:p].m[p:] e E is the integer m times 10^(E - (n - p)): that power in [-22, 22]
    std::snprintf(buf, sizeof buf, "%se%d", s.c_str(), exp10(rng) + (n - p));
    double y = 0;
    const double ref = std::strtod(buf, nullptr);
    ASSERT_TRUE(parse(buf, &y)) << buf;
    ASSERT_EQ(bits(ref), bits(y)) << buf;
  }
  for (const char *s : {"0", "-0", "1", "0.5", "75", "0.3554", "1e-3", ".25", "5.", "+2", "1.5707963267948"}) {
    double y = 0;
    ASSERT_TRUE(parse(s, &y)) << s;
    EXPECT_EQ(bits(std::strtod(s, nullptr)), bits(y)) << s;
  }
}

TEST(FwNumber, WhatIsNotExactWithoutStrtodIsRefused) {
  double y = 0;
  EXPECT_FALSE(parse("1.5707963267948966", &y));   // 17 digits: strtod's job
  EXPECT_FALSE(parse("1e300", &y));
  EXPECT_FALSE(parse("inf", &y));
  EXPECT_FALSE(parse("nan", &y));
  EXPECT_FALSE(parse("", &y));
  EXPECT_FALSE(parse("-", &y));
  EXPECT_FALSE(parse("1e", &y));
  EXPECT_FALSE(parse("0x", &y));
  EXPECT_FALSE(parse("0x1p99999", &y));
  const char *end = nullptr;
  ASSERT_TRUE(parse("2.5,3", &y, &end));           // stops at the first character after the number
  EXPECT_EQ(2.5, y);
  EXPECT_EQ(',', *end);
}

}  // namespace
