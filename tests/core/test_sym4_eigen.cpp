// The symmetric 4 x 4 eigenvalues by Jacobi rotations (src/core/sym4_eigen.hpp)
// against an extended-precision reference (Eigen's solver in long double),
// on random matrices of every scale and on the hard cases: repeated and
// nearly repeated eigenvalues, graded and rank-one matrices, the overflow and
// underflow ends, NaN and infinity. The bound asserted, 8 units of round-off
// of ||S||_F on every eigenvalue, is that of a backward-stable solver (the
// error a perturbation of S of a few ulps of its norm makes); Eigen's own
// double-precision solver is held to the same bound alongside, so the test
// also shows that the bound is not loose for the new solver alone.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <random>

#include "core/sym4_eigen.hpp"

namespace contrail {
namespace {

using M4 = Eigen::Matrix4d;
using V4 = Eigen::Vector4d;
using M4L = Eigen::Matrix<long double, 4, 4>;

constexpr double kEps = std::numeric_limits<double>::epsilon();

V4 reference(const M4& S) {
  const Eigen::SelfAdjointEigenSolver<M4L> es(S.cast<long double>(), Eigen::EigenvaluesOnly);
  return es.eigenvalues().cast<double>();
}

// Every eigenvalue within `ulps` units of round-off of ||S||_F of the reference.
::testing::AssertionResult close_to_reference(const M4& S, const V4& ev, double ulps) {
  const V4 ref = reference(S);
  const double tol = ulps * kEps * S.stableNorm();  // no underflow or overflow at the range ends
  for (int i = 0; i < 4; ++i)
    if (!(std::abs(ev(i) - ref(i)) <= tol))
      return ::testing::AssertionFailure()
             << "eigenvalue " << i << ": " << ev(i) << " vs " << ref(i) << " (tolerance " << tol << ") of\n"
             << S;
  return ::testing::AssertionSuccess();
}

M4 random_orthogonal(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  M4 a;
  for (int i = 0; i < 16; ++i) a.data()[i] = g(rng);
  return Eigen::HouseholderQR<M4>(a).householderQ();
}

M4 with_eigenvalues(std::mt19937_64& rng, const V4& d) {
  const M4 q = random_orthogonal(rng);
  M4 s = q * d.asDiagonal() * q.transpose();
  return 0.5 * (s + s.transpose());
}

TEST(Sym4Eigen, RandomMatricesOfEveryScaleMatchTheExtendedPrecisionReference) {
  std::mt19937_64 rng(20261216);
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> scale_exp(-300, 300);
  for (int k = 0; k < 20000; ++k) {
    M4 a;
    for (int i = 0; i < 16; ++i) a.data()[i] = g(rng);
    const double scale = k % 4 == 0 ? std::ldexp(1.0, scale_exp(rng) * 3) : 1.0;
    const M4 S = scale * (a + a.transpose());
    V4 ev;
    ASSERT_TRUE(detail::sym4_eigenvalues(S, ev)) << S;
    ASSERT_TRUE(close_to_reference(S, ev, 8.0));
    ASSERT_TRUE(std::is_sorted(ev.data(), ev.data() + 4));
    ASSERT_EQ(detail::sym4_max_eigenvalue(S), ev(3));
    const Eigen::SelfAdjointEigenSolver<M4> eigen(S, Eigen::EigenvaluesOnly);
    ASSERT_TRUE(close_to_reference(S, eigen.eigenvalues(), 8.0));  // the bound is what Eigen's solver meets too
  }
}

TEST(Sym4Eigen, RepeatedClusteredAndGradedSpectraAreAccurate) {
  std::mt19937_64 rng(7);
  const V4 cases[] = {
      {1.0, 1.0, 1.0, 1.0},           // a multiple of the identity (after rotation: full)
      {1.0, 1.0, 1.0, 2.0},           // a triple eigenvalue
      {-3.0, 2.0, 2.0, 2.0 + 1e-13},  // the largest nearly double
      {1.0, 1.0 + 1e-15, 5.0, 5.0},   // two clusters
      {1e-8, 1e-3, 1.0, 1e8},         // graded
      {0.0, 0.0, 0.0, 4.0},           // rank one
      {-7.0, -5.0, -2.0, -1e-9},      // negative definite, the largest near zero
      {0.0, 0.0, 0.0, 0.0},           // zero
      {-1e6, 1e-6, 1e-6, 1e6},        // symmetric about zero
  };
  for (const V4& d : cases)
    for (int rep = 0; rep < 200; ++rep) {
      const M4 S = with_eigenvalues(rng, d);
      V4 ev;
      ASSERT_TRUE(detail::sym4_eigenvalues(S, ev));
      ASSERT_TRUE(close_to_reference(S, ev, 8.0)) << "spectrum " << d.transpose();
      // Orthogonal invariants: the trace and the Frobenius norm.
      EXPECT_NEAR(ev.sum(), S.trace(), 16.0 * kEps * S.norm());
      EXPECT_NEAR(ev.norm(), S.norm(), 16.0 * kEps * S.norm());
    }
}

TEST(Sym4Eigen, ExactCasesComeOutExactly) {
  // Already diagonal: no rotation, the diagonal sorted.
  M4 D = V4(3.0, -1.0, 2.5, 0.0).asDiagonal();
  V4 ev;
  ASSERT_TRUE(detail::sym4_eigenvalues(D, ev));
  EXPECT_EQ(ev, V4(-1.0, 0.0, 2.5, 3.0));
  // Two decoupled 2 x 2 blocks: [[2, 1], [1, 2]] has 1 and 3.
  M4 B = M4::Zero();
  B.topLeftCorner<2, 2>() << 2.0, 1.0, 1.0, 2.0;
  B(2, 2) = 3.0;
  B(3, 3) = -1.0;
  ASSERT_TRUE(detail::sym4_eigenvalues(B, ev));
  EXPECT_NEAR(ev(0), -1.0, 4 * kEps);
  EXPECT_NEAR(ev(1), 1.0, 4 * kEps);
  EXPECT_NEAR(ev(2), 3.0, 8 * kEps);
  EXPECT_NEAR(ev(3), 3.0, 8 * kEps);
  // Only the lower triangle is read.
  M4 L = B;
  L(0, 1) = 1e300;
  ASSERT_TRUE(detail::sym4_eigenvalues(L, ev));
  EXPECT_NEAR(ev(3), 3.0, 8 * kEps);
}

TEST(Sym4Eigen, TheEndsOfTheExponentRangeAreScaledNotOverflowed) {
  std::mt19937_64 rng(11);
  for (const double s : {1e-310, 1e-300, 1e-160, 1e160, 1e300, 1.7e308 / 8.0}) {
    const M4 S = with_eigenvalues(rng, V4(-1.0, 0.25, 0.5, 1.0)) * s;
    V4 ev;
    ASSERT_TRUE(detail::sym4_eigenvalues(S, ev)) << s;
    if (s >= 1e-300) {
      EXPECT_TRUE(close_to_reference(S, ev, 8.0)) << s;
    } else {
      // Subnormal entries keep 42 bits or more (1e-310 is about 2^-1030):
      // the matrix itself is only within about 1e-13 of the scaled one.
      EXPECT_NEAR(ev(3) / s, 1.0, 1e-10);
    }
  }
}

TEST(Sym4Eigen, NanAndInfinityFailWithNans) {
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    M4 S = M4::Identity();
    S(2, 1) = bad;
    V4 ev;
    EXPECT_FALSE(detail::sym4_eigenvalues(S, ev));
    EXPECT_TRUE(ev.array().isNaN().all());
    EXPECT_TRUE(std::isnan(detail::sym4_max_eigenvalue(S)));
  }
}

}  // namespace
}  // namespace contrail
