// Numbers as text (core/format.hpp): format_double_to computes the shortest
// digits itself for the common range and must write exactly what
// std::to_chars(first, last, v) writes, character for character, for every
// double: random bit patterns (every exponent), the trajectory files' range,
// exact dyadic values (where rounding ties happen), decade boundaries (where
// the exponent estimate can be one off) and the special values.
#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <string_view>

#include "contrail/core/format.hpp"

namespace contrail {
namespace {

std::string reference(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string ours(double v) {
  char buf[kMaxDoubleChars + 8];
  char* end = format_double_to(buf, v);
  EXPECT_LE(end - buf, 24);  // the longest text; the rest of the room is scratch
  return std::string(buf, end);
}

// Counts mismatches and reports the first few (a loop of EXPECT_EQ would print thousands).
class Comparer {
 public:
  void check(double v) {
    ++checked_;
    const std::string a = ours(v);
    const std::string b = reference(v);
    if (a != b) {
      if (++mismatches_ <= 5)
        ADD_FAILURE() << "bits 0x" << std::hex << std::bit_cast<std::uint64_t>(v) << ": ours '" << a
                      << "', std::to_chars '" << b << "'";
    }
  }
  ~Comparer() { EXPECT_EQ(mismatches_, 0) << "of " << checked_ << " values"; }

 private:
  long checked_ = 0;
  long mismatches_ = 0;
};

TEST(FormatDouble, SpecialValuesAndSigns) {
  EXPECT_EQ(ours(0.0), "0");
  EXPECT_EQ(ours(-0.0), "-0");
  EXPECT_EQ(ours(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(ours(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(ours(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(ours(0.1), "0.1");
  EXPECT_EQ(ours(-2.5), "-2.5");
  EXPECT_EQ(ours(1e-7), "1e-07");
  EXPECT_EQ(ours(123456.0), "123456");
  EXPECT_EQ(ours(1.5e15), "1.5e+15");
  EXPECT_EQ(ours(0.001), "0.001");
  EXPECT_EQ(ours(0.0009999998333333417), "0.0009999998333333417");
  EXPECT_EQ(ours(-23088.366241012558), "-23088.366241012558");
  Comparer cmp;
  for (double v : {std::numeric_limits<double>::max(), std::numeric_limits<double>::min(),
                   std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::epsilon(), 1.0, 2.0, 0.5,
                   1e16, 1e-6, 4503599627370495.5, 4503599627370497.0, 9007199254740991.0})
    for (double s : {1.0, -1.0}) cmp.check(s * v);
}

TEST(FormatDouble, MatchesToCharsOnRandomBitPatterns) {
  std::mt19937_64 rng(20261215);
  Comparer cmp;
  for (int i = 0; i < 400000; ++i) {
    const double v = std::bit_cast<double>(rng());
    if (!std::isnan(v)) cmp.check(v);
  }
}

TEST(FormatDouble, MatchesToCharsOnTheTrajectoryRange) {
  // Log-uniform magnitudes over [1e-8, 1e17], both signs: the exact path's range and its edges.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> log_mag(-8.0, 17.0);
  Comparer cmp;
  for (int i = 0; i < 400000; ++i) {
    const double v = std::pow(10.0, log_mag(rng));
    cmp.check((rng() & 1) != 0 ? v : -v);
  }
}

TEST(FormatDouble, MatchesToCharsOnShortAndDyadicValues) {
  Comparer cmp;
  // Short decimals (the output grid's times, round parameters): k 10^-j.
  for (int j = 0; j <= 20; ++j)
    for (int k = 1; k <= 3000; ++k) cmp.check(k / std::pow(10.0, j));
  // Exact dyadic values m 2^-t: their scaled values are integers or exact
  // halves, where the nearest-digit rounding meets its ties.
  std::mt19937_64 rng(11);
  for (int t = 1; t <= 80; ++t)
    for (int i = 0; i < 2000; ++i) {
      const auto m = static_cast<double>(rng() >> (11 + rng() % 40));
      cmp.check(std::ldexp(m, -t));
    }
}

TEST(FormatDouble, MatchesToCharsAtDecadeAndBinadeBoundaries) {
  // Around every power of ten and of two in range, where the decimal exponent
  // estimate and the interval's shape change.
  Comparer cmp;
  for (int e = -12; e <= 18; ++e) {
    double v = std::pow(10.0, e);
    double lo = v, hi = v;
    for (int i = 0; i < 200; ++i) {
      cmp.check(lo);
      cmp.check(hi);
      lo = std::nextafter(lo, 0.0);
      hi = std::nextafter(hi, 1e300);
    }
  }
  for (int e = -40; e <= 60; ++e) {
    double lo = std::ldexp(1.0, e), hi = lo;
    for (int i = 0; i < 50; ++i) {
      cmp.check(lo);
      cmp.check(hi);
      lo = std::nextafter(lo, 0.0);
      hi = std::nextafter(hi, 1e300);
    }
  }
}

TEST(FormatDouble, MatchesToCharsOnEveryBinaryExponentOfTheExactPath) {
  // The decimal scale depends on the binary exponent alone (the spacing
  // 10^k 2^e must land in [1, 10)): every exponent around the exact path's
  // range, with the extreme significands (the narrowest and widest rounding
  // intervals of the binade) and random ones.
  std::mt19937_64 rng(5);
  Comparer cmp;
  constexpr std::uint64_t kLow = std::uint64_t{1} << 52;
  for (int e = -140; e <= 10; ++e) {
    for (std::uint64_t m : {kLow + 1, kLow + 2, kLow + 3, 2 * kLow - 1, 2 * kLow - 2, 2 * kLow - 3})
      cmp.check(std::ldexp(static_cast<double>(m), e));
    for (int i = 0; i < 2000; ++i) cmp.check(std::ldexp(static_cast<double>(kLow | (rng() >> 12)), e));
  }
}

TEST(FormatDouble, ReadsBackExactly) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> log_mag(-300.0, 300.0);
  for (int i = 0; i < 20000; ++i) {
    const double v = std::pow(10.0, log_mag(rng)) * ((rng() & 1) != 0 ? 1 : -1);
    const std::string s = format_double(v);
    double back = 0.0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), back);
    ASSERT_EQ(r.ec, std::errc{}) << s;
    ASSERT_EQ(back, v) << s;
  }
  std::string appended = "x=";
  append_double(appended, 0.25);
  EXPECT_EQ(appended, "x=0.25");
}

}  // namespace
}  // namespace contrail
