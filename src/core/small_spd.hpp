#pragma once
/// @file
/// Cholesky factor and solves for the small SPD matrices of the plant (the
/// inertia N, n x n) and of the proofs' definiteness tests: plain loops, no
/// allocation. Up to kSmallDof degrees of freedom they cost less than Eigen's
/// dynamic-size kernels, whose set-up is more than the 2 x 2 work itself
/// (bench/RESULTS.md). Internal to the library.

#include <cmath>

#include "contrail/core/types.hpp"

namespace contrail::detail {

/// Up to this many degrees of freedom the plant's linear algebra is these loops.
inline constexpr Eigen::Index kSmallDof = 8;

/// N = L L' in place (L in the lower triangle; the upper one is left alone),
/// with Eigen's LLT's rule: a pivot <= 0 fails, NaN passes through; with
/// `nan_fails`, a NaN pivot fails too (a proof's "certainly definite").
inline bool small_cholesky(MatRef N, bool nan_fails = false) {
  const Eigen::Index n = N.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    double d = N(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= N(j, k) * N(j, k);
    if (nan_fails ? !(d > 0.0) : d <= 0.0) return false;
    N(j, j) = std::sqrt(d);
    for (Eigen::Index i = j + 1; i < n; ++i) {
      double sij = N(i, j);
      for (Eigen::Index k = 0; k < j; ++k) sij -= N(i, k) * N(j, k);
      N(i, j) = sij / N(j, j);
    }
  }
  return true;
}

/// x = (L L')^-1 x in place, L from small_cholesky.
inline void small_cholesky_solve(CMatRef L, VecRef x) {
  const Eigen::Index n = x.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index k = 0; k < i; ++k) x[i] -= L(i, k) * x[k];
    x[i] /= L(i, i);
  }
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    for (Eigen::Index k = i + 1; k < n; ++k) x[i] -= L(k, i) * x[k];
    x[i] /= L(i, i);
  }
}

}  // namespace contrail::detail
