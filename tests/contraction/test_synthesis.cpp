// Tests of constant contraction-metric synthesis (DSDP + bisection).

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <string>

#include "contrail/contraction/synthesis.hpp"
#include "contrail/core/error.hpp"
#include "contrail/simulation/closed_loop.hpp"

namespace contrail {
namespace {

double lambda_max_sym(const Mat& S) {
  Eigen::SelfAdjointEigenSolver<Mat> es(S, Eigen::EigenvaluesOnly);
  return es.eigenvalues().maxCoeff();
}

double spectral_rate(const Mat& A) {  // -2 max Re eig(A)
  Eigen::EigenSolver<Mat> es(A, false);
  return -2.0 * es.eigenvalues().real().maxCoeff();
}

/// Checks (M, beta) on the samples with our own Eigen code (not the result's
/// fields): M symmetric positive definite and A'M + MA + beta M <= tol.
void expect_certificate(const std::vector<Mat>& A, const MetricSynthesisResult& r, double rel_tol = 1e-8) {
  ASSERT_EQ(r.M.rows(), A.front().rows());
  ASSERT_EQ(r.M.cols(), A.front().rows());
  EXPECT_LT((r.M - r.M.transpose()).norm(), 1e-12 * r.M.norm());
  Eigen::SelfAdjointEigenSolver<Mat> es(r.M);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  double amax = 0.0, worst = -std::numeric_limits<double>::infinity();
  for (const Mat& a : A) {
    amax = std::max(amax, a.norm());
    worst = std::max(worst, lambda_max_sym(a.transpose() * r.M + r.M * a + r.beta * r.M));
  }
  const double tol = rel_tol * r.M.norm() * (2.0 * amax + std::abs(r.beta));
  EXPECT_LE(worst, tol) << "beta " << r.beta;
  // The reported independent check agrees with ours.
  EXPECT_NEAR(r.max_residual_eigenvalue, worst, 1e-9 * r.M.norm() * (2.0 * amax + std::abs(r.beta)));
  EXPECT_NEAR(r.condition_number, es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff(), 1e-9 * r.condition_number);
}

/// Real 4x4 with eigenvalues re1 +- im1 i, l3, l4, A = V D V^-1.
Mat make_matrix(const Mat& V, double re1, double im1, double l3, double l4) {
  Mat D = Mat::Zero(4, 4);
  D(0, 0) = re1;
  D(0, 1) = im1;
  D(1, 0) = -im1;
  D(1, 1) = re1;
  D(2, 2) = l3;
  D(3, 3) = l4;
  return V * D * V.inverse();
}

Mat random_basis(unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat V(4, 4);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) V(i, j) = (i == j ? 2.0 : 0.0) + u(gen);
  return V;
}

TEST(MetricSynthesis, SingleNonNormalSampleRecoversSpectralRate) {
  const Mat V = random_basis(7);
  const Mat A = make_matrix(V, -0.5, 2.0, -3.0, -1.5);
  const double beta_star = 1.0;  // -2 max Re eig
  ASSERT_NEAR(spectral_rate(A), beta_star, 1e-10);
  // A is not normal: the identity metric certifies much less than beta*.
  const double beta_identity = -lambda_max_sym(A + A.transpose());
  ASSERT_LT(beta_identity, beta_star - 0.5);
  // M = V^-T V^-1 achieves beta* exactly, with cond(M) = cond(V)^2.
  Eigen::JacobiSVD<Mat> svd(V);
  const double cond_needed = std::pow(svd.singularValues()(0) / svd.singularValues()(3), 2);
  ASSERT_LT(cond_needed, 1e3);

  MetricSynthesisOptions opts;
  const auto r = synthesize_metric({A}, opts);
  ASSERT_EQ(r.status, SynthesisStatus::kOk) << r.message;
  EXPECT_LE(r.beta, beta_star + 1e-9);
  EXPECT_GE(r.beta, beta_star - opts.beta_tolerance);
  EXPECT_NEAR(r.beta_spectral_bound, beta_star, 1e-10);
  EXPECT_GT(r.bisections, 0);
  EXPECT_GT(r.solver_calls, 0);
  EXPECT_LE(r.condition_number, opts.max_condition * (1 + 1e-6));
  EXPECT_GE(r.min_eigenvalue_M, 1.0 - 1e-6);  // the normalisation M >= I
  expect_certificate({A}, r);
  EXPECT_EQ(r.solver, "built-in interior point, DSDP 5.8 fallback");
  EXPECT_EQ(r.dsdp_calls, 0);  // a well-posed problem: the built-in solver decides every test
}

TEST(MetricSynthesis, ScaledSampleGivesScaledRate) {
  // Rates scale with the samples: 100 A has rate 100 beta*.
  const Mat A = 100.0 * make_matrix(random_basis(11), -1.0, 5.0, -2.0, -4.0);
  MetricSynthesisOptions opts;
  opts.beta_tolerance = 1e-3;
  const auto r = synthesize_metric({A}, opts);
  ASSERT_EQ(r.status, SynthesisStatus::kOk) << r.message;
  EXPECT_LE(r.beta, 200.0 + 1e-7);
  EXPECT_GE(r.beta, 200.0 - 1e-3);
  expect_certificate({A}, r);
}

TEST(MetricSynthesis, NormalSampleNeedsNoSolver) {
  // Symmetric A: M = I is optimal and beta_lo = beta_hi.
  Mat A = Mat::Zero(3, 3);
  A.diagonal() << -1.0, -2.0, -0.25;
  const auto r = synthesize_metric({A});
  ASSERT_EQ(r.status, SynthesisStatus::kOk) << r.message;
  EXPECT_NEAR(r.beta, 0.5, 1e-12);
  EXPECT_EQ(r.solver_calls, 0);
  EXPECT_TRUE(r.M.isApprox(Mat::Identity(3, 3)));
  expect_certificate({A}, r);
}

TEST(MetricSynthesis, ConditionBoundLimitsRateForStronglyNonNormalSample) {
  // Eigenvalues -1, -2, coupling 100: beta* = 2 needs an ill-conditioned M.
  // M = diag(1, q) gives A'M + MA + beta M = [[beta - 2, 100], [100, (beta - 4) q]],
  // feasible iff (2 - beta)(4 - beta) q >= 1e4: beta_diag(c) = 3 - sqrt(1 + 1e4 / c)
  // is achievable with cond(M) = c (a lower bound on the optimum).
  Mat A(2, 2);
  A << -1.0, 100.0, 0.0, -2.0;
  const double beta_identity = -lambda_max_sym(A + A.transpose());
  auto beta_diag = [](double c) { return 3.0 - std::sqrt(1.0 + 1e4 / c); };
  MetricSynthesisOptions opts;
  double previous = -std::numeric_limits<double>::infinity();
  for (double c : {100.0, 1e4, 1e8}) {
    opts.max_condition = c;
    const auto r = synthesize_metric({A}, opts);
    SCOPED_TRACE("max_condition " + std::to_string(c) + ": " + r.message);
    ASSERT_TRUE(r.status == SynthesisStatus::kOk || r.status == SynthesisStatus::kNotContracting);
    expect_certificate({A}, r);
    EXPECT_LE(r.condition_number, c * (1 + 1e-6));
    EXPECT_GE(r.beta, beta_diag(c) - opts.beta_tolerance);
    EXPECT_LE(r.beta, 2.0 + 1e-9);
    EXPECT_GT(r.beta, previous);  // a larger condition bound gives a better rate
    previous = r.beta;
    if (c == 100.0) {
      // Stable, but not certifiably contracting with cond(M) <= 100.
      EXPECT_LT(r.beta, 0.0);
      EXPECT_EQ(r.status, SynthesisStatus::kNotContracting);
    } else {
      EXPECT_EQ(r.status, SynthesisStatus::kOk);
    }
  }
  // max_condition = 1 leaves only M = I: the logarithmic-norm rate.
  opts.max_condition = 1.0;
  const auto r1 = synthesize_metric({A}, opts);
  EXPECT_EQ(r1.solver_calls, 0);
  EXPECT_NEAR(r1.beta, beta_identity, 1e-12);
  EXPECT_EQ(r1.status, SynthesisStatus::kNotContracting);  // the identity does not certify this A
}

TEST(MetricSynthesis, PolytopeRateIsAtMostTheWorstVertexRate) {
  const Mat V = random_basis(3);
  std::vector<Mat> A = {make_matrix(V, -0.8, 1.0, -2.0, -3.0), make_matrix(random_basis(4), -1.2, 3.0, -0.9, -2.5),
                        make_matrix(random_basis(5), -2.0, 0.5, -1.1, -4.0)};
  MetricSynthesisOptions opts;
  double min_single = std::numeric_limits<double>::infinity();
  for (const Mat& a : A) {
    const auto ri = synthesize_metric({a}, opts);
    ASSERT_EQ(ri.status, SynthesisStatus::kOk) << ri.message;
    expect_certificate({a}, ri);
    min_single = std::min(min_single, ri.beta);
  }
  const auto r = synthesize_metric(A, opts);
  ASSERT_TRUE(r.status == SynthesisStatus::kOk || r.status == SynthesisStatus::kNotContracting) << r.message;
  EXPECT_LE(r.beta, min_single + opts.beta_tolerance);
  expect_certificate(A, r);
  EXPECT_LE(r.working_set_size, 3);
}

TEST(MetricSynthesis, SharedEigenvectorsGiveExactCommonRate) {
  // A_i = V D_i V^-1 share the metric V^-T V^-1: the common optimum is the
  // worst vertex rate, -2 max_i max Re eig(A_i) = 2 * 0.7.
  const Mat V = random_basis(21);
  std::vector<Mat> A = {make_matrix(V, -0.7, 1.0, -2.0, -3.0), make_matrix(V, -1.5, 4.0, -0.9, -2.5),
                        make_matrix(V, -2.0, 0.5, -1.1, -0.8)};
  const auto r = synthesize_metric(A);
  ASSERT_EQ(r.status, SynthesisStatus::kOk) << r.message;
  EXPECT_NEAR(r.beta_spectral_bound, 1.4, 1e-10);
  EXPECT_LE(r.beta, 1.4 + 1e-9);
  EXPECT_GE(r.beta, 1.4 - 1e-4);
  expect_certificate(A, r);
}

TEST(MetricSynthesis, UnstableSamplesAreNeverCertifiedContracting) {
  const Mat V = random_basis(9);
  const Mat unstable = make_matrix(V, 0.3, 1.0, -2.0, -1.0);  // Re eig = +0.3
  const Mat stable = make_matrix(random_basis(10), -1.0, 1.0, -2.0, -1.0);
  const std::vector<Mat> A = {stable, unstable};
  const auto r = synthesize_metric(A);
  EXPECT_EQ(r.status, SynthesisStatus::kNotContracting) << r.message;
  EXPECT_EQ(to_string(r.status), "not_contracting");
  EXPECT_LE(r.beta, -0.6 + 1e-9);  // spectral bound of the unstable vertex
  EXPECT_LE(r.beta, 0.0);
  EXPECT_NEAR(r.beta_spectral_bound, -0.6, 1e-10);
  expect_certificate(A, r);  // still a valid (expanding-rate) metric
  EXPECT_NE(r.message.find("not contracting"), std::string::npos);

  // Asking for a positive rate is infeasible, with no metric returned.
  MetricSynthesisOptions want;
  want.min_beta = 0.1;
  const auto ri = synthesize_metric(A, want);
  EXPECT_EQ(ri.status, SynthesisStatus::kInfeasible) << ri.message;
  EXPECT_EQ(ri.M.size(), 0);
}

TEST(MetricSynthesis, MarginallyStableSampleIsNotContracting) {
  Mat A(2, 2);  // double integrator with damping on one state: eigenvalues 0, -1
  A << 0.0, 1.0, 0.0, -1.0;
  const auto r = synthesize_metric({A});
  EXPECT_EQ(r.status, SynthesisStatus::kNotContracting) << r.message;
  EXPECT_LE(r.beta, 1e-12);
  expect_certificate({A}, r);
}

TEST(MetricSynthesis, MinBetaBelowTheOptimumStillFindsTheOptimum) {
  const Mat A = make_matrix(random_basis(7), -0.5, 2.0, -3.0, -1.5);
  MetricSynthesisOptions opts;
  opts.min_beta = 0.5;
  const auto r = synthesize_metric({A}, opts);
  ASSERT_EQ(r.status, SynthesisStatus::kOk) << r.message;
  EXPECT_GE(r.beta, 1.0 - opts.beta_tolerance);
  expect_certificate({A}, r);
  opts.min_beta = 1.5;  // above the spectral bound
  EXPECT_EQ(synthesize_metric({A}, opts).status, SynthesisStatus::kInfeasible);
}

TEST(MetricSynthesis, BadInputThrows) {
  const Mat A = -Mat::Identity(4, 4);
  EXPECT_THROW(synthesize_metric({}), Error);
  EXPECT_THROW(synthesize_metric({Mat::Zero(4, 3)}), Error);
  EXPECT_THROW(synthesize_metric({A, -Mat::Identity(3, 3)}), Error);
  Mat bad = A;
  bad(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(synthesize_metric({A, bad}), Error);
  bad(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(synthesize_metric({bad}), Error);
  MetricSynthesisOptions o;
  o.max_condition = 0.5;
  EXPECT_THROW(synthesize_metric({A}, o), Error);
  o = {};
  o.beta_tolerance = 0.0;
  EXPECT_THROW(synthesize_metric({A}, o), Error);
  o = {};
  o.max_bisections = -1;
  EXPECT_THROW(synthesize_metric({A}, o), Error);
  o = {};
  o.min_beta = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(synthesize_metric({A}, o), Error);
  try {
    synthesize_metric({});
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUsage);
  }
}

TEST(MetricSynthesis, TubeRadius) {
  EXPECT_DOUBLE_EQ(error_tube_radius(4.0, 2.0, 0.5), 2.0 * 2.0 * 0.5 / 2.0);
  EXPECT_DOUBLE_EQ(error_tube_radius(1.0, 1.0, 0.0), 0.0);
  EXPECT_EQ(error_tube_radius(4.0, 0.0, 1.0), std::numeric_limits<double>::infinity());
  EXPECT_EQ(error_tube_radius(4.0, -1.0, 1.0), std::numeric_limits<double>::infinity());
  EXPECT_THROW(error_tube_radius(0.5, 1.0, 1.0), Error);
  EXPECT_THROW(error_tube_radius(2.0, 1.0, -1.0), Error);
  EXPECT_THROW(error_tube_radius(2.0, std::numeric_limits<double>::quiet_NaN(), 1.0), Error);
}

TEST(MetricSynthesis, TubeRadiusBoundsASimulatedError) {
  // de/dt = A e + w with |w| <= d, Euler-integrated with the worst-looking
  // constant and switching disturbances: |e| stays inside the tube.
  const Mat A = make_matrix(random_basis(13), -0.5, 2.0, -3.0, -1.5);
  const auto r = synthesize_metric({A});
  ASSERT_EQ(r.status, SynthesisStatus::kOk);
  const double d = 0.1;
  const double radius = error_tube_radius(r.condition_number, r.beta, d);
  std::mt19937 gen(1);
  std::normal_distribution<double> n01;
  double worst = 0.0;
  Vec e = Vec::Zero(4);
  const double dt = 1e-3;
  Vec w(4);
  for (int k = 0; k < 40000; ++k) {
    if (k % 500 == 0) {
      for (int i = 0; i < 4; ++i) w(i) = n01(gen);
      w *= d / w.norm();
    }
    e += dt * (A * e + w);
    worst = std::max(worst, e.norm());
  }
  EXPECT_LE(worst, radius);
}

/// Closed-loop error Jacobians of a 2-dof mechanical system around a PD-like
/// nominal, with bounded random perturbations: A_i = A0 + dA_i (4 x 4).
std::vector<Mat> perturbed_samples(std::size_t K, unsigned seed) {
  // A0 = [[0, I], [-Kp, -Kd]], Kp = [[4, 0.5], [0.3, 9]], Kd = [[3, 0.2], [0.1, 4]].
  Mat A0(4, 4);
  A0 << 0.0, 0.0, 1.0, 0.0,    //
      0.0, 0.0, 0.0, 1.0,      //
      -4.0, -0.5, -3.0, -0.2,  //
      -0.3, -9.0, -0.1, -4.0;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Mat> A(K, A0);
  for (auto& a : A)
    for (int i = 2; i < 4; ++i)
      for (int j = 0; j < 4; ++j) a(i, j) += 0.4 * u(gen);
  return A;
}

TEST(MetricSynthesis, LargeSampleSets) {
  for (std::size_t K : {std::size_t{1000}, std::size_t{10000}}) {
    const auto A = perturbed_samples(K, 42);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = synthesize_metric(A);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_EQ(r.status, SynthesisStatus::kOk) << r.message;
    expect_certificate(A, r);
    double min_spec = std::numeric_limits<double>::infinity();
    for (const Mat& a : A) min_spec = std::min(min_spec, spectral_rate(a));
    EXPECT_LE(r.beta, min_spec + 1e-9);
    std::cout << "[ timing   ] K = " << K << ": " << secs << " s, beta = " << r.beta << " (spectral bound "
              << r.beta_spectral_bound << "), cond = " << r.condition_number << ", " << r.bisections << " bisections, "
              << r.solver_calls << " SDP solves, working set " << r.working_set_size << ", max residual "
              << r.max_residual_eigenvalue << "\n";
    RecordProperty("seconds_K" + std::to_string(K), std::to_string(secs));
    EXPECT_LT(secs, 60.0);  // generous: the machine is shared; see the printed time
  }
}

TEST(MetricSynthesis, BracketStepsReachTheBisectionRateWithFewerSolves) {
  // The bracket steps (Dinkelbach lower end, dual-certificate upper end,
  // Newton test points) against plain bisection on the same samples: both
  // brackets are valid, so they overlap, and both are beta_tolerance wide.
  struct Case {
    std::string name;
    std::vector<Mat> A;
    double max_condition;
  };
  Mat coupled(2, 2);
  coupled << -1.0, 100.0, 0.0, -2.0;
  const std::vector<Case> cases = {
      {"single non-normal", {make_matrix(random_basis(7), -0.5, 2.0, -3.0, -1.5)}, 1e4},
      {"polytope",
       {make_matrix(random_basis(3), -0.8, 1.0, -2.0, -3.0), make_matrix(random_basis(4), -1.2, 3.0, -0.9, -2.5),
        make_matrix(random_basis(5), -2.0, 0.5, -1.1, -4.0)},
       1e4},
      {"not contracting",
       {make_matrix(random_basis(10), -1.0, 1.0, -2.0, -1.0), make_matrix(random_basis(9), 0.3, 1.0, -2.0, -1.0)},
       1e4},
      {"condition bound active", {coupled}, 1e4},
      {"needs cuts", perturbed_samples(400, 5), 1e4},
  };
  int plain_solves = 0, step_solves = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    MetricSynthesisOptions plain;
    plain.max_condition = c.max_condition;
    plain.bracket_steps = false;
    MetricSynthesisOptions steps = plain;
    steps.bracket_steps = true;
    const auto rp = synthesize_metric(c.A, plain);
    const auto rs = synthesize_metric(c.A, steps);
    ASSERT_TRUE(rp.status == SynthesisStatus::kOk || rp.status == SynthesisStatus::kNotContracting) << rp.message;
    ASSERT_EQ(rs.status, rp.status) << rs.message;
    expect_certificate(c.A, rp);
    expect_certificate(c.A, rs);
    EXPECT_LE(rs.condition_number, c.max_condition * (1 + 1e-6));
    EXPECT_LE(rs.beta_upper - rs.beta, steps.beta_tolerance);
    EXPECT_LE(rp.beta_upper - rp.beta, plain.beta_tolerance);
    // Overlapping brackets, up to the rate that the acceptance check's slack
    // admits: a residual up to feasibility_margin * lambda_max(M) * (2 max
    // ||A_i||_F + |beta|) with lambda_min(M) = 1, so a verified beta may
    // exceed the working-set optimum (which a sharp dual certificate bounds)
    // by up to that times cond(M) (2e-4 for the coupled 2 x 2 at cond 1e4),
    // plus 1e-7 for the solvers' resolution rejections.
    double a_max = 0.0;
    for (const Mat& a : c.A) a_max = std::max(a_max, a.norm());
    const double slack = plain.feasibility_margin * std::max(rp.condition_number, rs.condition_number) *
                             (2.0 * a_max + std::abs(rp.beta)) +
                         1e-7;
    EXPECT_LE(rs.beta, rp.beta_upper + slack);
    EXPECT_LE(rp.beta, rs.beta_upper + slack);
    EXPECT_NEAR(rs.beta, rp.beta, steps.beta_tolerance + slack);
    EXPECT_LE(rs.beta_upper, rs.beta_spectral_bound + 1e-12);
    EXPECT_LT(rs.max_residual_eigenvalue, 0.0);  // the Dinkelbach step stays a little below M's own rate
    if (c.name == "needs cuts") {
      EXPECT_GT(rs.working_set_size, 2);  // the two initial samples were not enough
    }
    std::cout << "[ steps    ] " << c.name << ": beta " << rs.beta << " / " << rp.beta << " (plain), " << rs.bisections
              << " / " << rp.bisections << " tests, " << rs.solver_calls << " / " << rp.solver_calls
              << " SDP solves, working set " << rs.working_set_size << " / " << rp.working_set_size << "\n";
    plain_solves += rp.solver_calls;
    step_solves += rs.solver_calls;
  }
  EXPECT_LT(2 * step_solves, plain_solves);
}

TEST(MetricSynthesis, TheBuiltInSolverAgreesWithDsdp) {
  // The same syntheses with every SDP solved by DSDP alone (dsdp_only): the
  // same status, rates within the bisection tolerance (plus the acceptance
  // check's slack, as above), and both results certified on all samples.
  Mat coupled(2, 2);
  coupled << -1.0, 100.0, 0.0, -2.0;
  const std::vector<std::pair<std::string, std::vector<Mat>>> cases = {
      {"polytope",
       {make_matrix(random_basis(3), -0.8, 1.0, -2.0, -3.0), make_matrix(random_basis(4), -1.2, 3.0, -0.9, -2.5),
        make_matrix(random_basis(5), -2.0, 0.5, -1.1, -4.0)}},
      {"not contracting",
       {make_matrix(random_basis(10), -1.0, 1.0, -2.0, -1.0), make_matrix(random_basis(9), 0.3, 1.0, -2.0, -1.0)}},
      {"condition bound active", {coupled}},
      {"needs cuts", perturbed_samples(400, 5)},
  };
  int own_calls = 0, dsdp_calls = 0;
  for (const auto& [name, A] : cases) {
    SCOPED_TRACE(name);
    MetricSynthesisOptions own;
    MetricSynthesisOptions dsdp = own;
    dsdp.dsdp_only = true;
    const auto ro = synthesize_metric(A, own);
    const auto rd = synthesize_metric(A, dsdp);
    ASSERT_TRUE(ro.status == SynthesisStatus::kOk || ro.status == SynthesisStatus::kNotContracting) << ro.message;
    ASSERT_EQ(rd.status, ro.status) << rd.message;
    // Every solve of the DSDP-only synthesis went to DSDP (loaded at run time, contraction/dsdp_library.hpp).
    EXPECT_GT(rd.dsdp_calls, 0);
    EXPECT_EQ(rd.dsdp_calls, rd.solver_calls);
    expect_certificate(A, ro);
    expect_certificate(A, rd);
    double a_max = 0.0;
    for (const Mat& a : A) a_max = std::max(a_max, a.norm());
    const double slack = own.feasibility_margin * std::max(ro.condition_number, rd.condition_number) *
                             (2.0 * a_max + std::abs(ro.beta)) +
                         1e-7;
    EXPECT_NEAR(ro.beta, rd.beta, own.beta_tolerance + slack);
    EXPECT_LE(ro.beta, rd.beta_upper + slack);
    EXPECT_LE(rd.beta, ro.beta_upper + slack);
    own_calls += ro.solver_calls;
    dsdp_calls += rd.solver_calls;
  }
  // The built-in solver decides (almost) every test itself: DSDP is a fallback.
  EXPECT_LE(own_calls, dsdp_calls + 4);
}

TEST(MetricSynthesis, BracketStepsNeverRejectAnAchievableRate) {
  // The upper end comes from DSDP's dual matrices: it must stay above every
  // rate a metric within the condition bound is known to achieve.
  Mat A(2, 2);
  A << -1.0, 100.0, 0.0, -2.0;
  for (double c : {100.0, 1e4, 1e8}) {
    MetricSynthesisOptions opts;
    opts.max_condition = c;
    const auto r = synthesize_metric({A}, opts);
    SCOPED_TRACE("max_condition " + std::to_string(c) + ": " + r.message);
    // M = diag(1, c) achieves 3 - sqrt(1 + 1e4 / c) (see ConditionBound... above).
    EXPECT_GE(r.beta_upper, 3.0 - std::sqrt(1.0 + 1e4 / c) - 1e-9);
    EXPECT_LE(r.beta, r.beta_upper);
  }
  // Shared eigenvectors: the common optimum 1.4 is achieved exactly.
  const Mat V = random_basis(21);
  const std::vector<Mat> S = {make_matrix(V, -0.7, 1.0, -2.0, -3.0), make_matrix(V, -1.5, 4.0, -0.9, -2.5),
                              make_matrix(V, -2.0, 0.5, -1.1, -0.8)};
  const auto r = synthesize_metric(S);
  ASSERT_EQ(r.status, SynthesisStatus::kOk) << r.message;
  EXPECT_GE(r.beta_upper, 1.4 - 1e-9);
  EXPECT_GE(r.beta, 1.4 - 1e-4);
  // A min_beta below the optimum starts there and still reaches it.
  MetricSynthesisOptions from;
  from.min_beta = 1.0;
  const auto rm = synthesize_metric(S, from);
  ASSERT_EQ(rm.status, SynthesisStatus::kOk) << rm.message;
  EXPECT_GE(rm.beta, 1.4 - 1e-4);
  EXPECT_GE(rm.beta_upper, 1.4 - 1e-9);
  expect_certificate(S, rm);
}

TEST(DiscreteMetricSynthesis, NormalMapsReachTheSpectralBound) {
  // Phi = diag(0.9, 0.5) is normal: M = I is optimal and the best rate is
  // -2 ln(0.9) / h, the discrete spectral bound.
  const double h = 0.01;
  const Mat Phi = Vec((Vec(2) << 0.9, 0.5).finished()).asDiagonal();
  const MetricSynthesisResult r = synthesize_discrete_metric({Phi}, h);
  ASSERT_EQ(r.status, SynthesisStatus::kOk) << r.message;
  const double bound = -2.0 * std::log(0.9) / h;
  EXPECT_NEAR(r.beta_spectral_bound, bound, 1e-12);
  EXPECT_NEAR(r.beta, bound, 1e-3 * bound);
  EXPECT_LE(r.beta, bound + 1e-9);
}

TEST(DiscreteMetricSynthesis, NonNormalMapsNeedAMetricAndGetOne) {
  // Stable but strongly non-normal maps: ||Phi|| > 1, so the identity says
  // "expanding", while rho = 0.8 < 1 and a metric contracts them. The Stein
  // inequality is checked independently of the Cayley transform used inside.
  const double h = 0.1;
  Mat P1(2, 2), P2(2, 2);
  P1 << 0.8, 3.0, 0.0, 0.7;
  P2 << 0.75, 2.5, 0.0, 0.72;
  const std::vector<Mat> maps{P1, P2};
  Eigen::SelfAdjointEigenSolver<Mat> e1(P1.transpose() * P1);
  ASSERT_GT(e1.eigenvalues().maxCoeff(), 1.0);  // the identity metric expands
  const MetricSynthesisResult r = synthesize_discrete_metric(maps, h);
  ASSERT_EQ(r.status, SynthesisStatus::kOk) << r.message;
  EXPECT_GT(r.beta, 0.0);
  EXPECT_LE(r.beta, r.beta_spectral_bound + 1e-9);
  EXPECT_NEAR(r.beta_spectral_bound, -2.0 * std::log(0.8) / h, 1e-9);
  for (const Mat& P : maps) {
    const Mat S = P.transpose() * r.M * P - std::exp(-r.beta * h) * r.M;
    Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (S + S.transpose()));
    EXPECT_LE(es.eigenvalues().maxCoeff(), 1e-9 * r.M.norm());
  }
  EXPECT_NEAR(std::min(discrete_contraction_rate(P1, r.M, h), discrete_contraction_rate(P2, r.M, h)), r.beta, 1e-9);
}

TEST(DiscreteMetricSynthesis, MapsWhoseProductExpandsShareNoMetric) {
  // Each map is stable (rho < 1), but P1 P2 has rho > 1: a common M with
  // P' M P < M for both would make the product contract too, so none exists
  // and the synthesis must say not contracting.
  Mat P1(2, 2), P2(2, 2);
  P1 << 0.8, 3.0, 0.0, 0.7;
  P2 << 0.7, 0.0, 2.0, 0.8;
  Eigen::EigenSolver<Mat> ep(P1 * P2, false);
  ASSERT_GT(ep.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  const MetricSynthesisResult r = synthesize_discrete_metric({P1, P2}, 0.1);
  EXPECT_EQ(r.status, SynthesisStatus::kNotContracting) << r.message;
  EXPECT_LE(r.beta, 0.0);
}

TEST(DiscreteMetricSynthesis, UnstableMapsAreNeverContracting) {
  Mat P(2, 2);
  P << 1.05, 0.1, 0.0, 0.5;
  const MetricSynthesisResult r = synthesize_discrete_metric({P}, 0.01);
  EXPECT_EQ(r.status, SynthesisStatus::kNotContracting) << r.message;
  EXPECT_LE(r.beta, 0.0);
  EXPECT_THROW(synthesize_discrete_metric({P}, 0.0), Error);
  EXPECT_THROW(synthesize_discrete_metric({}, 0.01), Error);
}

}  // namespace
}  // namespace contrail
