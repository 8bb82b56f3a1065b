#pragma once
/// @file
/// Eigenvalues of a symmetric 4 x 4 matrix by cyclic Jacobi rotations: the
/// closed-loop matrices of two degrees of freedom (the paper's cart with a
/// pendulum, and every 4 x 4 block of the metric synthesis) are this size,
/// and their contraction rates, synthesis checks and interior-point steps
/// solve millions of these. Eigen's general solver (Householder
/// tridiagonalisation, then implicit QR steps with loops of run-time length)
/// spends more on its bookkeeping than on the 4 x 4 arithmetic; the rotations
/// here are straight-line code on 10 numbers in registers.
///
/// Accuracy: each rotation is orthogonal, so the computed eigenvalues are
/// those of a matrix within a few units of round-off of S (in norm), as for
/// any backward-stable solver (Jacobi's method is, if anything, the more
/// accurate one on graded matrices); the sweeps stop when the off-diagonal
/// part is below a tenth of a unit of round-off of ||S||_F. The results agree with
/// Eigen's to a few ulps of ||S|| (tests/core/test_sym4_eigen.cpp), not bit
/// for bit. Internal to the library.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

namespace contrail::detail {

/// The eigenvalues of the symmetric `S` (its lower triangle is read),
/// ascending, into `ev`. Returns false (and NaNs) when S holds a NaN or an
/// infinity, or, which no finite matrix has been seen to need, when 16 sweeps
/// do not converge (Jacobi's convergence is quadratic: 3 to 5 sweeps in
/// practice): the cases where Eigen's solver reports info() != Success.
inline bool sym4_eigenvalues(const Eigen::Matrix4d& S, Eigen::Vector4d& ev) {
  double a00 = S(0, 0), a11 = S(1, 1), a22 = S(2, 2), a33 = S(3, 3);
  double a10 = S(1, 0), a20 = S(2, 0), a30 = S(3, 0), a21 = S(2, 1), a31 = S(3, 1), a32 = S(3, 2);
  double big = 0.0;
  for (const double v : {a00, a11, a22, a33, a10, a20, a30, a21, a31, a32}) big = std::max(big, std::abs(v));
  if (!(big <= std::numeric_limits<double>::max())) {  // a NaN or an infinity
    ev.setConstant(std::numeric_limits<double>::quiet_NaN());
    return false;
  }
  // Far from 1 in size, the matrix is scaled by a power of two (exactly), so
  // that the squares below neither overflow nor underflow.
  int e = 0;
  if (big != 0.0 && (big > 0x1p400 || big < 0x1p-400)) {
    std::frexp(big, &e);
    for (double* v : {&a00, &a11, &a22, &a33, &a10, &a20, &a30, &a21, &a31, &a32}) *v = std::ldexp(*v, -e);
  }
  const double frob2 = a00 * a00 + a11 * a11 + a22 * a22 + a33 * a33 +
                       2.0 * (a10 * a10 + a20 * a20 + a30 * a30 + a21 * a21 + a31 * a31 + a32 * a32);
  constexpr double eps = std::numeric_limits<double>::epsilon();
  const double tiny = 0.01 * eps * eps * frob2;  // (a tenth of an ulp of ||S||_F)^2
  // Rotations whose entry is below this are skipped: together they stay
  // below the stopping threshold, and the rotation formula's squares of
  // what is left are far from underflow.
  const double skip = tiny / 8.0;
  // The rotation (t = tan, c = cos, s = sin) that zeroes apq in the plane
  // (p, q): with d = aqq - app, e = sgn(d) 2 apq and r = sqrt(d^2 + e^2),
  // t is the smaller root of t^2 + 2 (d / 2 apq) t - 1 = 0, t = e / (|d| + r),
  // and 1 + t^2 = 2 r / (|d| + r): c and s follow from one more square root,
  // with no cancellation anywhere.
  struct Rot {
    double t = 0.0, c = 1.0, s = 0.0;
  };
  auto angle = [skip](double app, double aqq, double apq) {
    Rot g;
    if (apq * apq <= skip) return g;
    const double d = aqq - app, e = (d < 0.0 ? -2.0 : 2.0) * apq;  // sgn(d) 2 apq
    const double r = std::sqrt(d * d + e * e), w = std::abs(d) + r;
    const double inv_q = 1.0 / std::sqrt(2.0 * r * w);
    g.t = e / w;
    g.c = w * inv_q;
    g.s = e * inv_q;
    return g;
  };
  // Two rotations in disjoint planes (p, q) and (r, s) at once (they
  // commute, and neither changes the other's 2 x 2 block): the diagonal
  // blocks become diagonal, and the cross block X = rows p, q x columns r, s
  // becomes G_pq' X G_rs. The two chains of square roots and divisions are
  // independent, so the processor runs them side by side.
  auto step = [&angle](double& app, double& aqq, double& apq, double& arr, double& ass, double& ars, double& xpr,
                       double& xps, double& xqr, double& xqs) {
    const Rot g = angle(app, aqq, apq), h = angle(arr, ass, ars);
    app -= g.t * apq;
    aqq += g.t * apq;
    if (g.t != 0.0) apq = 0.0;
    arr -= h.t * ars;
    ass += h.t * ars;
    if (h.t != 0.0) ars = 0.0;
    // Rows p, q: p' = c p - s q, q' = s p + c q; then columns r, s alike.
    const double pr = g.c * xpr - g.s * xqr, qr = g.s * xpr + g.c * xqr;
    const double ps = g.c * xps - g.s * xqs, qs = g.s * xps + g.c * xqs;
    xpr = h.c * pr - h.s * ps;
    xps = h.s * pr + h.c * ps;
    xqr = h.c * qr - h.s * qs;
    xqs = h.s * qr + h.c * qs;
  };
  bool converged = false;
  for (int sweep = 0; sweep < 16; ++sweep) {
    const double off = a10 * a10 + a20 * a20 + a30 * a30 + a21 * a21 + a31 * a31 + a32 * a32;
    if (off <= tiny) {
      converged = true;
      break;
    }
    // The round-robin order: {(0,1), (2,3)}, {(0,2), (1,3)}, {(0,3), (1,2)}.
    step(a00, a11, a10, a22, a33, a32, a20, a30, a21, a31);
    step(a00, a22, a20, a11, a33, a31, a10, a30, a21, a32);
    step(a00, a33, a30, a11, a22, a21, a10, a20, a31, a32);
  }
  if (!converged) {
    ev.setConstant(std::numeric_limits<double>::quiet_NaN());
    return false;
  }
  double d0 = a00, d1 = a11, d2 = a22, d3 = a33;
  // A sorting network of 5 compare-exchanges.
  auto cx = [](double& x, double& y) {
    const double lo = std::min(x, y), hi = std::max(x, y);
    x = lo;
    y = hi;
  };
  cx(d0, d1);
  cx(d2, d3);
  cx(d0, d2);
  cx(d1, d3);
  cx(d1, d2);
  ev << d0, d1, d2, d3;
  if (e != 0) ev = ev.unaryExpr([e](double v) { return std::ldexp(v, e); });
  return true;
}

/// The largest eigenvalue of the symmetric `S` (lower triangle read); NaN
/// where sym4_eigenvalues fails.
inline double sym4_max_eigenvalue(const Eigen::Matrix4d& S) {
  Eigen::Vector4d ev;
  sym4_eigenvalues(S, ev);
  return ev(3);
}

}  // namespace contrail::detail
