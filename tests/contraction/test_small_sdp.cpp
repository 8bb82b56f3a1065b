// The small dense SDP solver of the metric synthesis (src/contraction/small_sdp.hpp)
// on problems with known optima: smallest eigenvalues, the Lovasz theta of the
// five-cycle (sqrt 5), the early stop at a dual bound, and problems without an
// optimum.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "contraction/small_sdp.hpp"

namespace contrail {
namespace {

using detail::SmallSdp;
using detail::SmallSdpOptions;
using detail::SmallSdpResult;
using detail::solve_small_sdp;

Mat random_symmetric(int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d;
  Mat A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = d(gen);
  return 0.5 * (A + A.transpose());
}

double lambda_min(const Mat& S) {
  Eigen::SelfAdjointEigenSolver<Mat> es(S, Eigen::EigenvaluesOnly);
  return es.eigenvalues()(0);
}

/// max t s.t. C_j - t I >= 0 for every block: t* = min_j lambda_min(C_j).
SmallSdp eigenvalue_problem(const std::vector<Mat>& C) {
  SmallSdp p;
  p.C = C;
  for (const Mat& c : C) p.A.push_back({Mat::Identity(c.rows(), c.cols())});
  p.b = Vec::Ones(1);
  return p;
}

TEST(SmallSdp, FindsTheSmallestEigenvalueOverSeveralBlocks) {
  const std::vector<Mat> C = {random_symmetric(3, 1), random_symmetric(4, 2), random_symmetric(2, 3)};
  const double expected = std::min({lambda_min(C[0]), lambda_min(C[1]), lambda_min(C[2])});
  SmallSdpOptions o;
  o.gap_tolerance = o.sign_gap_tolerance = 1e-10;
  const SmallSdpResult r = solve_small_sdp(eigenvalue_problem(C), o);
  ASSERT_EQ(r.status, SmallSdpResult::Status::kOptimal) << r.iterations << " iterations";
  EXPECT_NEAR(r.dobj, expected, 1e-8);
  EXPECT_NEAR(r.pobj, expected, 1e-8);
  EXPECT_LT(r.iterations, 40);
  // The primal: PSD blocks with total trace 1 (the constraint sum_j tr X_j = 1),
  // concentrated on the block that attains the minimum.
  double trace = 0.0;
  for (const Mat& X : r.X) {
    EXPECT_GT(lambda_min(X), -1e-9);
    trace += X.trace();
  }
  EXPECT_NEAR(trace, 1.0, 1e-8);
  // Complementarity: <C_j - t I, X_j> = 0 on every block.
  for (std::size_t j = 0; j < C.size(); ++j) {
    const Mat S = C[j] - r.y[0] * Mat::Identity(C[j].rows(), C[j].cols());
    EXPECT_NEAR((S.array() * r.X[j].array()).sum(), 0.0, 1e-8);
  }
}

TEST(SmallSdp, LovaszThetaOfTheFiveCycleIsSqrtFive) {
  // theta(C5) = max <J, X> s.t. tr X = 1, X_ij = 0 on the edges, X >= 0; as
  // (P) here: min <-J, X> with A_0 = I (b_0 = 1) and A_e = e_i e_j' + e_j e_i'
  // (b_e = 0). The optimum is -sqrt(5) (Lovasz 1979).
  const int n = 5;
  SmallSdp p;
  p.C = {-Mat::Ones(n, n)};
  p.A.resize(1);
  p.A[0].push_back(Mat::Identity(n, n));
  for (int i = 0; i < n; ++i) {
    Mat E = Mat::Zero(n, n);
    E(i, (i + 1) % n) = E((i + 1) % n, i) = 1.0;
    p.A[0].push_back(E);
  }
  p.b = Vec::Zero(n + 1);
  p.b[0] = 1.0;
  SmallSdpOptions o;
  o.gap_tolerance = o.sign_gap_tolerance = 1e-10;
  const SmallSdpResult r = solve_small_sdp(p, o);
  ASSERT_EQ(r.status, SmallSdpResult::Status::kOptimal);
  EXPECT_NEAR(r.pobj, -std::sqrt(5.0), 1e-8);
  EXPECT_NEAR(r.dobj, -std::sqrt(5.0), 1e-8);
  EXPECT_LT(r.pinfeas, 1e-8);
  // The primal point is feasible: unit trace, zero on the edges.
  EXPECT_NEAR(r.X[0].trace(), 1.0, 1e-8);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(r.X[0](i, (i + 1) % n), 0.0, 1e-8);
}

TEST(SmallSdp, TheDefaultGapStopsOnceTheOptimumsSignIsKnown) {
  // t* = lambda_min(C) > 0 far from zero: the coarse gap (1e-6) is enough;
  // with t* near zero the fine gap decides the sign.
  Mat C = random_symmetric(4, 7);
  C += (1.0 - lambda_min(C)) * Mat::Identity(4, 4);  // lambda_min = 1
  const SmallSdpResult coarse = solve_small_sdp(eigenvalue_problem({C}));
  ASSERT_EQ(coarse.status, SmallSdpResult::Status::kOptimal);
  EXPECT_NEAR(coarse.dobj, 1.0, 1e-5);
  EXPECT_LE(coarse.dobj, 1.0 + 1e-12);  // a dual feasible point: never above the optimum
  // t* = +-1e-9: it iterates until both objectives (pobj >= t* >= dobj up to
  // the residuals) have the sign of t*, so a caller can decide it.
  for (const double t : {1e-9, -1e-9}) {
    SCOPED_TRACE(t);
    const Mat Z = C - (1.0 - t) * Mat::Identity(4, 4);
    const SmallSdpResult r = solve_small_sdp(eigenvalue_problem({Z}));
    ASSERT_EQ(r.status, SmallSdpResult::Status::kOptimal);
    EXPECT_GT(r.dobj * t, 0.0);
    EXPECT_GT(r.pobj * t, 0.0);
    EXPECT_LE(r.dobj, t + 1e-15);
    EXPECT_GE(r.pobj, t - 1e-15);
    EXPECT_GT(r.iterations, coarse.iterations);
  }
}

TEST(SmallSdp, StopsAtTheRequestedDualBoundWithAFeasiblePoint) {
  const Mat C = random_symmetric(4, 11);
  const double t_star = lambda_min(C);
  SmallSdpOptions o;
  o.stop_at = t_star - 0.5;
  const SmallSdpResult early = solve_small_sdp(eigenvalue_problem({C}), o);
  ASSERT_EQ(early.status, SmallSdpResult::Status::kStopAt);
  EXPECT_GE(early.dobj, o.stop_at);
  EXPECT_LE(early.dobj, t_star + 1e-12);
  // y is dual feasible: C - y I is positive definite.
  Eigen::LLT<Mat> llt(C - early.y[0] * Mat::Identity(4, 4));
  EXPECT_EQ(llt.info(), Eigen::Success);
  const SmallSdpResult full = solve_small_sdp(eigenvalue_problem({C}));
  EXPECT_LT(early.iterations, full.iterations);
}

TEST(SmallSdp, ReportsProblemsWithoutAnOptimum) {
  // Unbounded: max y s.t. I + y I >= 0.
  SmallSdp unbounded;
  unbounded.C = {Mat::Identity(2, 2)};
  unbounded.A = {{-Mat::Identity(2, 2)}};
  unbounded.b = Vec::Ones(1);
  SmallSdpOptions o;
  o.max_iterations = 60;
  const SmallSdpResult u = solve_small_sdp(unbounded, o);
  EXPECT_NE(u.status, SmallSdpResult::Status::kOptimal);
  EXPECT_NE(u.status, SmallSdpResult::Status::kStopAt);
  // Dual infeasible: -I - 0 y >= 0 has no solution (and the Schur matrix is singular).
  SmallSdp infeasible;
  infeasible.C = {-Mat::Identity(2, 2)};
  infeasible.A = {{Mat::Zero(2, 2)}};
  infeasible.b = Vec::Ones(1);
  const SmallSdpResult f = solve_small_sdp(infeasible, o);
  EXPECT_NE(f.status, SmallSdpResult::Status::kOptimal);
  EXPECT_NE(f.status, SmallSdpResult::Status::kStopAt);
  // Malformed input is a status, not a crash.
  EXPECT_EQ(solve_small_sdp(SmallSdp{}).status, SmallSdpResult::Status::kNumerical);
}

}  // namespace
}  // namespace contrail
