#pragma once
/// @file
/// Eigenvalues of a general real 4 x 4 matrix: the closed-loop Jacobians and
/// one-period transitions of two degrees of freedom (the paper's cart with a
/// pendulum), whose spectral abscissa or radius every contraction point of a
/// run reports (about a thousand a simulation). Eigen's general solver
/// (Hessenberg reduction and a real Schur form, with loops of run-time
/// length and block bookkeeping) takes 1.45 us a matrix here; this one, the
/// same method on 16 numbers in fixed-size loops, 0.77 us (bench_synthesis,
/// BM_Real4Eigenvalues). What is left is the latency of each step's three
/// square roots and divisions, about six steps a matrix.
///
/// The method: the matrix is scaled by a power of two (exact) so that its
/// largest entry is in [1/2, 1); two Householder reflections bring it to
/// upper Hessenberg form; then implicit double-shift (Francis) QR steps, each
/// a chase of 3 x 3 reflections down the active block, until the
/// subdiagonal entries fall below a unit of round-off of their neighbours.
/// A deflated 1 x 1 block is a real eigenvalue; a 2 x 2 block gives a real
/// pair (by the cancellation-free formula) or a complex conjugate pair. No
/// Schur vectors are formed. Every step is an orthogonal similarity, so the
/// eigenvalues are exact for a matrix within a few units of round-off of A
/// in norm, as Eigen's are: each is within 16 kappa eps ||A||_F of an
/// extended-precision reference (kappa its condition number), the bound
/// Eigen's solver meets too (tests/core/test_real4_eigen.cpp; the worst of
/// 20 000 random matrices is 12.1 such units here and 8.6 for Eigen's).
/// Not bit for bit Eigen's. Internal to the library.

#include <Eigen/Core>
#include <cmath>
#include <limits>

namespace contrail::detail {

namespace real4 {

/// The eigenvalues of the 2 x 2 block [a b; c d], into (re0, im0), (re1, im1).
inline void two_by_two(double a, double b, double c, double d, double& re0, double& im0, double& re1, double& im1) {
  const double p = 0.5 * (a - d);
  const double q = p * p + b * c;
  if (q >= 0.0) {
    // Real: d + z and d - bc / z with z = p + sign(p) sqrt(q), so that
    // neither root is a difference of nearly equal numbers.
    const double z = p + std::copysign(std::sqrt(q), p);
    re0 = d + z;
    re1 = z != 0.0 ? d - (b / z) * c : d;
    im0 = im1 = 0.0;
  } else {
    re0 = re1 = d + p;
    im0 = std::sqrt(-q);
    im1 = -im0;
  }
}

/// The reflection I - beta v v^T that maps (x, y, z) onto the first axis,
/// v unnormalised (v^T v = -2 alpha v[0], so beta = -1 / (alpha v[0]): one
/// division); beta = 0 (the identity) when (y, z) is zero.
inline void reflector(double x, double y, double z, double v[3], double& beta) {
  v[0] = 1.0;
  v[1] = v[2] = 0.0;
  beta = 0.0;
  const double tail = y * y + z * z;
  if (tail == 0.0) return;
  const double alpha = -std::copysign(std::sqrt(x * x + tail), x);
  v[0] = x - alpha;  // |x| + |alpha|: no cancellation
  v[1] = y;
  v[2] = z;
  beta = -1.0 / (alpha * v[0]);
}

/// H <- P H P with P the reflection of size N on rows and columns k..k+N-1.
/// Every row and column is updated (fixed-length loops, unrolled): outside
/// the active block this changes only entries that are zero (and stay zero)
/// or that no later step reads, so the block's arithmetic is the same.
template <int N>
inline void reflect(double (&h)[4][4], int k, const double v[3], double beta) {
  for (int j = 0; j < 4; ++j) {
    double d = 0.0;
    for (int r = 0; r < N; ++r) d += v[r] * h[k + r][j];
    d *= beta;
    for (int r = 0; r < N; ++r) h[k + r][j] -= d * v[r];
  }
  for (int i = 0; i < 4; ++i) {
    double d = 0.0;
    for (int r = 0; r < N; ++r) d += h[i][k + r] * v[r];
    d *= beta;
    for (int r = 0; r < N; ++r) h[i][k + r] -= d * v[r];
  }
}

}  // namespace real4

/// The eigenvalues of `A`: real parts into `re`, imaginary parts into `im`
/// (a complex pair as +/- adjacent entries), in no particular order.
/// Returns false when A holds a NaN or an infinity, or when the eigenvalues
/// take more than 160 QR steps in all (Eigen's limit: 40 a row; a defective
/// matrix, whose steps converge only linearly, takes a few tens, others a
/// handful), the cases where Eigen's solver reports info() != Success; the
/// caller then falls back to Eigen.
inline bool real4_eigenvalues(const Eigen::Matrix4d& A, Eigen::Vector4d& re, Eigen::Vector4d& im) {
  double big = 0.0;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const double a = std::abs(A(i, j));
      if (!(a <= std::numeric_limits<double>::max())) return false;  // a NaN or an infinity
      big = a > big ? a : big;
    }
  re.setZero();
  im.setZero();
  if (big == 0.0) return true;
  int e = 0;
  std::frexp(big, &e);
  const double down = std::ldexp(1.0, -e), up = std::ldexp(1.0, e);  // exact scalings
  double h[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) h[i][j] = A(i, j) * down;

  // Hessenberg form: reflections on rows and columns 1..3, then 2..3.
  {
    double v[3], beta;
    real4::reflector(h[1][0], h[2][0], h[3][0], v, beta);
    if (beta != 0.0) real4::reflect<3>(h, 1, v, beta);
    h[2][0] = h[3][0] = 0.0;  // zero by construction
    real4::reflector(h[2][1], h[3][1], 0.0, v, beta);
    if (beta != 0.0) real4::reflect<2>(h, 2, v, beta);
    h[3][1] = 0.0;
  }

  // Francis steps on the active block [lo, hi] until it deflates.
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  constexpr int kMaxSteps = 160;  // in all, as Eigen allows (40 a row)
  int hi = 3, steps = 0, total = 0;
  while (hi >= 0) {
    int lo = hi;
    for (; lo > 0; --lo) {
      const double around = std::abs(h[lo - 1][lo - 1]) + std::abs(h[lo][lo]);
      if (std::abs(h[lo][lo - 1]) <= kEps * (around != 0.0 ? around : 1.0)) {
        h[lo][lo - 1] = 0.0;
        break;
      }
    }
    if (lo == hi) {
      re[hi] = h[hi][hi];
      im[hi] = 0.0;
      hi -= 1;
      steps = 0;
      continue;
    }
    if (lo == hi - 1) {
      real4::two_by_two(h[lo][lo], h[lo][hi], h[hi][lo], h[hi][hi], re[lo], im[lo], re[hi], im[hi]);
      hi -= 2;
      steps = 0;
      continue;
    }
    if (++total > kMaxSteps) return false;
    ++steps;
    // The two shifts, as their sum s and product t: the trailing 2 x 2
    // block's eigenvalues, or every tenth step an ad hoc pair that breaks a
    // cycle (the exceptional shift of the classical algorithm).
    double s, t;
    if (steps % 10 == 0) {
      const double w = std::abs(h[hi][hi - 1]) + std::abs(h[hi - 1][hi - 2]);
      const double c = h[hi][hi] + 0.75 * w;
      s = 2.0 * c;
      t = c * c + 0.4375 * w * w;
    } else {
      s = h[hi - 1][hi - 1] + h[hi][hi];
      t = h[hi - 1][hi - 1] * h[hi][hi] - h[hi - 1][hi] * h[hi][hi - 1];
    }
    // The first column of H^2 - s H + t I on the block, then the bulge chase.
    double x = h[lo][lo] * h[lo][lo] + h[lo][lo + 1] * h[lo + 1][lo] - s * h[lo][lo] + t;
    double y = h[lo + 1][lo] * (h[lo][lo] + h[lo + 1][lo + 1] - s);
    double z = h[lo + 1][lo] * h[lo + 2][lo + 1];
    for (int k = lo; k <= hi - 1; ++k) {
      double v[3], beta;
      if (k < hi - 1) {
        real4::reflector(x, y, z, v, beta);
        if (beta != 0.0) real4::reflect<3>(h, k, v, beta);
        if (k > lo) h[k + 1][k - 1] = h[k + 2][k - 1] = 0.0;  // the bulge, chased on
        x = h[k + 1][k];
        y = h[k + 2][k];
        z = k < hi - 2 ? h[k + 3][k] : 0.0;
      } else {  // the last reflection is 2 x 2
        real4::reflector(x, y, 0.0, v, beta);
        if (beta != 0.0) real4::reflect<2>(h, k, v, beta);
        if (k > lo) h[k + 1][k - 1] = 0.0;
      }
    }
  }
  re *= up;
  im *= up;
  return true;
}

}  // namespace contrail::detail
