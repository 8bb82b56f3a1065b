// The studies' one random-number policy (studies/random.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "contrail/studies/random.hpp"

namespace contrail {
namespace {

TEST(Random, SplitMix64MatchesThePublishedGenerator) {
  // The reference generator (Steele, Lea and Flood; Vigna's splitmix64.c)
  // started from state 0 returns 0xe220a8397b1dcdaf, then 0x6e789e6aa1b965f4:
  // our mixer of x is its output for state x, so these are mix(0), mix(golden).
  EXPECT_EQ(splitmix64(0), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(splitmix64(0x9e3779b97f4a7c15ULL), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(stream_state(7, 3), splitmix64(7 ^ splitmix64(3)));
  EXPECT_NE(stream_state(7, 3), stream_state(7, 4));
  EXPECT_NE(stream_state(7, 3), stream_state(8, 3));
}

TEST(Random, UniformAndNormalHaveTheirMoments) {
  RandomStream r(stream_state(1, 0));
  constexpr int kN = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0, lo = 1, hi = 0;
  for (int k = 0; k < kN; ++k) {
    const double u = r.uniform(), z = r.normal();
    su += u;
    su2 += u * u;
    sn += z;
    sn2 += z * z;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LT(hi, 1.0);
  // Means within 5 standard errors (sd 1/sqrt(12) and 1), variances within 2%.
  EXPECT_NEAR(su / kN, 0.5, 5.0 * std::sqrt(1.0 / 12.0 / kN));
  EXPECT_NEAR(su2 / kN - 0.25, 1.0 / 12.0, 0.02 / 12.0);
  EXPECT_NEAR(sn / kN, 0.0, 5.0 / std::sqrt(static_cast<double>(kN)));
  EXPECT_NEAR(sn2 / kN, 1.0, 0.02);
}

TEST(Random, AStreamIsDeterministic) {
  RandomStream a(123), b(123), c(124);
  for (int k = 0; k < 10; ++k) {
    const double x = a.uniform();
    EXPECT_EQ(x, b.uniform());
    EXPECT_NE(x, c.uniform());
  }
}

}  // namespace
}  // namespace contrail
