// The general 4 x 4 eigenvalues by Hessenberg reduction and Francis steps
// (src/core/real4_eigen.hpp) against an extended-precision reference (Eigen's
// EigenSolver in long double) and against matrices whose eigenvalues are
// known exactly. A nonsymmetric eigenvalue moves under a perturbation E of A
// by up to its condition number kappa = ||x|| ||y|| / |y^H x| (x, y its right
// and left eigenvectors) times ||E||, to first order; a backward-stable
// solver's E is a few units of round-off of ||A||. So each eigenvalue is held
// to 16 kappa eps ||A||_F, with kappa from the reference's eigenvectors, and
// Eigen's own double-precision solver is held to the same bound alongside,
// which shows that the bound is not loose for the new solver alone.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "contrail/simulation/closed_loop.hpp"
#include "core/real4_eigen.hpp"

namespace contrail {
namespace {

using M4 = Eigen::Matrix4d;
using V4 = Eigen::Vector4d;
using M4L = Eigen::Matrix<long double, 4, 4>;
using C = std::complex<double>;

constexpr double kEps = std::numeric_limits<double>::epsilon();

std::vector<C> ours(const M4& A) {
  V4 re, im;
  EXPECT_TRUE(detail::real4_eigenvalues(A, re, im)) << A;
  std::vector<C> v;
  for (int i = 0; i < 4; ++i) v.emplace_back(re[i], im[i]);
  return v;
}

std::vector<C> eigen_double(const M4& A) {
  const Eigen::EigenSolver<M4> es(A, false);
  std::vector<C> v;
  for (int i = 0; i < 4; ++i) v.push_back(es.eigenvalues()[i]);
  return v;
}

// The distance from each eigenvalue of `ref` to its partner in `got`,
// partners paired greedily by distance (each used once).
std::vector<double> paired_distances(const std::vector<C>& got, const std::vector<C>& ref) {
  std::vector<bool> used(got.size(), false);
  std::vector<double> out;
  for (const C& r : ref) {
    std::size_t best = 0;
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < got.size(); ++i)
      if (!used[i] && std::abs(got[i] - r) < d) d = std::abs(got[i] - r), best = i;
    used[best] = true;
    out.push_back(d);
  }
  return out;
}

double max_error(const std::vector<C>& got, const std::vector<C>& ref) {
  const auto d = paired_distances(got, ref);
  return *std::max_element(d.begin(), d.end());
}

// The largest error of `got` (paired greedily with the reference's
// eigenvalues) in units of kappa eps ||A||_F, each eigenvalue's own kappa.
double conditioned_error(const M4& A, const std::vector<C>& got) {
  using CL = std::complex<long double>;
  const Eigen::EigenSolver<M4L> es(A.cast<long double>(), true);
  const Eigen::Matrix<CL, 4, 4> V = es.eigenvectors();
  const Eigen::Matrix<CL, 4, 4> W = V.inverse();  // rows: the left eigenvectors, with W V = I
  const double unit = kEps * A.stableNorm();
  std::vector<C> ref;
  for (int i = 0; i < 4; ++i)
    ref.emplace_back(static_cast<double>(es.eigenvalues()[i].real()), static_cast<double>(es.eigenvalues()[i].imag()));
  const auto d = paired_distances(got, ref);
  double worst = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double kappa = static_cast<double>(V.col(i).norm() * W.row(i).norm());
    worst = std::max(worst, d[static_cast<std::size_t>(i)] / (kappa * unit));
  }
  return worst;
}

M4 random_orthogonal(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  M4 a;
  for (int i = 0; i < 16; ++i) a.data()[i] = g(rng);
  return Eigen::HouseholderQR<M4>(a).householderQ();
}

TEST(Real4Eigen, RandomMatricesOfEveryScaleMatchTheExtendedPrecisionReference) {
  std::mt19937_64 rng(20261216);
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> expo(-300, 300);
  int complex_pairs = 0;
  double worst = 0.0, worst_eigen = 0.0;
  for (int trial = 0; trial < 20000; ++trial) {
    M4 A;
    for (int i = 0; i < 16; ++i) A.data()[i] = g(rng);
    if (trial % 4 == 1) A = A.triangularView<Eigen::Upper>().toDenseMatrix() + 1e-3 * A;  // nearly triangular
    if (trial % 4 == 2) A.row(trial % 4).setZero();                                       // singular
    A *= std::ldexp(1.0, trial % 3 == 0 ? expo(rng) : 0);
    const auto got = ours(A);
    const double err = conditioned_error(A, got), eigen_err = conditioned_error(A, eigen_double(A));
    ASSERT_LE(err, 16.0) << "trial " << trial << " (Eigen's: " << eigen_err << ")\n" << A;
    ASSERT_LE(eigen_err, 16.0) << "trial " << trial << "\n" << A;
    worst = std::max(worst, err);
    worst_eigen = std::max(worst_eigen, eigen_err);
    for (const C& z : got) complex_pairs += z.imag() > 0.0;
  }
  EXPECT_GT(complex_pairs, 5000);  // the complex branch is exercised, not only the real one
  // Both solvers' worst is about ten of these units (ours 12.1, Eigen's 8.6 at this seed).
  RecordProperty("worst_conditioned_error", std::to_string(worst));
  RecordProperty("worst_conditioned_error_eigen", std::to_string(worst_eigen));
}

TEST(Real4Eigen, ClosedLoopsWithKnownEigenvaluesAreExact) {
  // Q diag-blocks Q^T with an orthogonal Q: real pairs and complex pairs of
  // known value, of the closed loops' kind (damped, a wide spread of rates).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-60.0, 5.0);
  for (int trial = 0; trial < 2000; ++trial) {
    M4 D = M4::Zero();
    std::vector<C> truth;
    for (int b = 0; b < 2; ++b) {
      const double a = u(rng), w = std::abs(u(rng)) * (trial % 3 == 0 ? 0.0 : 1.0), c = u(rng);
      const int i = 2 * b;
      if (w > 0.0 && (trial + b) % 2 == 0) {  // a +/- i w
        D(i, i) = a, D(i, i + 1) = w, D(i + 1, i) = -w, D(i + 1, i + 1) = a;
        truth.emplace_back(a, w), truth.emplace_back(a, -w);
      } else {  // two reals, coupled above the diagonal
        D(i, i) = a, D(i + 1, i + 1) = c, D(i, i + 1) = w;
        truth.emplace_back(a, 0.0), truth.emplace_back(c, 0.0);
      }
    }
    D(0, 2) = u(rng), D(1, 3) = u(rng);  // block upper triangular: the same eigenvalues
    const M4 Q = random_orthogonal(rng);
    const M4 A = Q * D * Q.transpose();
    // Against the reference of A as formed (rounded), to each eigenvalue's
    // conditioning; and against the exact eigenvalues of the construction,
    // loosely, which shows that the reference is the right one.
    EXPECT_LE(conditioned_error(A, ours(A)), 16.0) << "trial " << trial << "\n" << A;
    EXPECT_LE(max_error(ours(A), truth), 1e-10 * A.norm()) << "trial " << trial << "\n" << A;
  }
}

TEST(Real4Eigen, ExactCases) {
  V4 re, im;
  ASSERT_TRUE(detail::real4_eigenvalues(M4::Zero(), re, im));
  EXPECT_EQ(re, V4::Zero());
  EXPECT_EQ(im, V4::Zero());

  // Triangular: the diagonal, exactly (nothing to reduce or iterate).
  M4 T;
  T << 3, 1, 4, 1, 0, -5, 9, 2, 0, 0, 0.5, 6, 0, 0, 0, -2;
  ASSERT_TRUE(detail::real4_eigenvalues(T, re, im));
  std::vector<double> got(re.data(), re.data() + 4), want = {-5, -2, 0.5, 3};
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, want);
  EXPECT_EQ(im, V4::Zero());

  // Two rotations by 90 degrees: +/- i, twice (pure imaginary, a real part of zero).
  M4 R = M4::Zero();
  R(0, 1) = -1, R(1, 0) = 1, R(2, 3) = -2, R(3, 2) = 2;
  ASSERT_TRUE(detail::real4_eigenvalues(R, re, im));
  EXPECT_LE(re.cwiseAbs().maxCoeff(), 4 * kEps);
  std::vector<double> ims(im.data(), im.data() + 4);
  std::sort(ims.begin(), ims.end());
  const std::vector<double> want_im = {-2, -1, 1, 2};
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(ims[static_cast<std::size_t>(i)], want_im[static_cast<std::size_t>(i)], 8 * kEps);

  // The companion matrix of (x - 1)(x - 2)(x - 3)(x - 4): a Hessenberg matrix already.
  M4 P = M4::Zero();
  P(0, 0) = 10, P(0, 1) = -35, P(0, 2) = 50, P(0, 3) = -24;
  P(1, 0) = P(2, 1) = P(3, 2) = 1;
  const std::vector<C> roots = {1.0, 2.0, 3.0, 4.0};
  EXPECT_LE(max_error(ours(P), roots), 1e-11);  // a companion matrix's roots are ill-conditioned: Eigen gets 1e-12 here
  EXPECT_LE(max_error(eigen_double(P), roots), 1e-11);
}

TEST(Real4Eigen, ADefectiveEigenvalueSplitsNoMoreThanForAnyBackwardStableSolver) {
  // A Jordan block of size 4 (eigenvalue -3, multiplicity 4) under a random
  // orthogonal similarity: the eigenvalues split by up to eps^(1/4) ||A|| for
  // any backward-stable solver, and the spectral abscissa is -3 to that order.
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    M4 J = -3.0 * M4::Identity();
    J(0, 1) = J(1, 2) = J(2, 3) = 1.0;
    const M4 Q = random_orthogonal(rng);
    const M4 A = Q * J * Q.transpose();
    const std::vector<C> truth(4, C(-3.0, 0.0));
    const double bound = 4.0 * std::pow(kEps * A.norm(), 0.25) * std::pow(A.norm(), 0.75);
    EXPECT_LE(max_error(ours(A), truth), bound) << A;
    EXPECT_LE(max_error(eigen_double(A), truth), bound) << A;  // the same bound holds for Eigen's
    EXPECT_NEAR(spectral_abscissa(A), -3.0, bound);
  }
}

TEST(Real4Eigen, NotFiniteIsDeclined) {
  V4 re, im;
  M4 A = M4::Identity();
  A(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(detail::real4_eigenvalues(A, re, im));
  A(2, 1) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(detail::real4_eigenvalues(A, re, im));
}

TEST(Real4Eigen, SpectralAbscissaAndRadiusOfTheLibraryUseItAndAgreeWithEigen) {
  // The public functions (simulation/closed_loop.hpp) on 4 x 4 matrices:
  // the same values as Eigen's solver to the eigenvalues' conditioning.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 2000; ++trial) {
    M4 A;
    for (int i = 0; i < 16; ++i) A.data()[i] = g(rng);
    const Eigen::EigenSolver<M4L> es(A.cast<long double>(), true);
    const long double a = es.eigenvalues().real().maxCoeff();
    const long double r = es.eigenvalues().cwiseAbs().maxCoeff();
    const Eigen::Matrix<std::complex<long double>, 4, 4> V = es.eigenvectors(), W = V.inverse();
    double kappa = 0.0;
    for (int i = 0; i < 4; ++i) kappa = std::max(kappa, static_cast<double>(V.col(i).norm() * W.row(i).norm()));
    const double tol = 16.0 * kappa * kEps * A.stableNorm();
    EXPECT_NEAR(spectral_abscissa(A), static_cast<double>(a), tol) << A;
    EXPECT_NEAR(spectral_radius(A), static_cast<double>(r), tol) << A;
  }
}

}  // namespace
}  // namespace contrail
