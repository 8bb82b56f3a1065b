#pragma once
/// @file
/// A dense primal-dual interior-point solver for small block-diagonal
/// semidefinite programs: the working-set LMI problems of the metric
/// synthesis (contraction/synthesis.cpp), a few m x m blocks (m = 2n <= 16)
/// and p + 1 = m (m + 1) / 2 + 1 variables.
///
/// Why our own. DSDP (the general solver the synthesis falls back to) spends
/// about 4 ms on one such problem of four 4 x 4 blocks (38 iterations of about
/// 0.8 M instructions each, mostly its generic data structures and Lanczos step
/// lengths), and it keeps process-wide state, so the solves of different
/// threads queue on one mutex. At this size the whole problem fits in a few
/// kilobytes: an iteration here is a handful of 4 x 4 products and an 11 x 11
/// Cholesky factorisation.
///
/// Problem, in DSDP's convention (so the synthesis reads both solvers alike):
///
///     (D)  maximise b'y  subject to  S_j = C_j - sum_k y_k A_jk >= 0, every block j,
///     (P)  minimise sum_j <C_j, X_j>  subject to  sum_j <A_jk, X_j> = b_k, X_j >= 0.
///
/// Method. The infeasible primal-dual path-following method with the HKM
/// search direction (Helmberg-Rendl-Vanderbei-Wolkowicz, Kojima-Shindoh-Hara,
/// Monteiro) and Mehrotra's predictor-corrector: from X_j = xi I, S_j = eta I,
/// y = 0, each iteration solves the Schur system
///     sum_l H_kl dy_l = r_k,   H_kl = sum_j tr(A_jk X_j A_jl S_j^-1),
/// once for the affine (sigma = 0) and once for the centred corrected step,
/// with step lengths from the smallest eigenvalue of L^-1 dX L^-T (X = L L').
/// It stops at a relative duality gap and infeasibilities below the
/// tolerances, or, when asked, as soon as the current y is dual feasible with
/// b'y >= stop_at (a feasibility question needs no more).

#include <limits>
#include <vector>

#include "contrail/core/types.hpp"

namespace contrail::detail {

/// (D)/(P) above; every matrix symmetric. A[j][k] is the coefficient of y_k in
/// block j (zero matrices allowed).
struct SmallSdp {
  std::vector<Mat> C;
  std::vector<std::vector<Mat>> A;
  Vec b;
};

struct SmallSdpOptions {
  /// Optimal: the relative gap |pobj - dobj| / (1 + |pobj| + |dobj|) is below
  /// gap_tolerance with pobj and dobj of one sign (so the optimum's sign is
  /// known), or below sign_gap_tolerance whatever the signs. The coarse
  /// tolerance keeps the point well inside the optimal face when that face is
  /// flat (a margin t ~ 1e-5 that many metrics nearly attain): pushing the gap
  /// further moves M towards the condition bound for a gain in t of 1e-6.
  double gap_tolerance = 1e-6;
  double sign_gap_tolerance = 1e-10;
  double feasibility_tolerance = 1e-9;  ///< ||rp|| / (1 + ||b||) and max_j ||R_j|| / (1 + ||C_j||) (Frobenius)
  int max_iterations = 80;
  /// Stop as soon as y is dual feasible (C_j - sum y_k A_jk >= 0 by Cholesky)
  /// with b'y >= stop_at.
  double stop_at = std::numeric_limits<double>::infinity();
};

struct SmallSdpResult {
  enum class Status {
    kOptimal,        ///< gap and infeasibilities below the tolerances
    kStopAt,         ///< a dual feasible y with b'y >= stop_at
    kMaxIterations,  ///< the iteration limit
    kNumerical,      ///< a Schur matrix or a slack that could not be factorised, or a vanishing step
  } status = Status::kNumerical;
  Vec y;
  std::vector<Mat> X;    ///< the primal matrices, one per block
  double pobj = 0.0;     ///< sum_j <C_j, X_j>
  double dobj = 0.0;     ///< b'y
  double pinfeas = 0.0;  ///< max_k |b_k - sum_j <A_jk, X_j>|
  double dinfeas = 0.0;  ///< max_j ||C_j - sum_k y_k A_jk - S_j||_F
  int iterations = 0;
};

/// Solves (D)/(P). Throws nothing: a failure is a status.
SmallSdpResult solve_small_sdp(const SmallSdp& problem, const SmallSdpOptions& options = {});

}  // namespace contrail::detail
