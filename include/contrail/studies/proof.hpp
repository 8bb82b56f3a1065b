#pragma once
/// @file
/// Proof of contraction over a certificate's region (docs/method.md §10.8):
/// where the sampled certificate (studies/certify.hpp) found a metric M in
/// which every sample contracts, branch and bound over boxes of
/// (time, e, ed, uncertain parameters) tries to show that every point of the
/// region does, at a rate beta:
///
///     Acl' M + M Acl + beta M <= 0   for every Acl in the box's enclosure.
///
/// Each box's Acl is enclosed by the interval extension of the closed loop
/// (simulation/interval_closed_loop.hpp), and interval_metric_test() checks
/// Q = A' M + M A + beta M <= 0 over the whole enclosure. A box that fails is
/// halved along the dimension that widens the enclosure most and both halves
/// are tried, until every box passed (`proven`), a box's centre violates the
/// rate (`refuted`: the sampled claim is false there at this beta), or the
/// time budget ran out (`open`, with the boxes left).

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "contrail/core/interval.hpp"
#include "contrail/core/types.hpp"
#include "contrail/studies/control.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail {

struct CertifyOptions;

/// Settings of prove_contraction().
struct ProofOptions {
  bool enabled = false;    ///< certify: attempt the proof (certify --prove, certify.prove)
  double budget_s = 60.0;  ///< wall-clock budget of one controller's proof [s]
  /// The rate beta to prove; NaN: rate_fraction times the sampled certified
  /// rate (a proof of the sampled minimum itself cannot succeed: it is attained).
  double rate = std::numeric_limits<double>::quiet_NaN();
  /// In (0, 1]. The default trades rate for region: on the paper's example a
  /// tenth proves a region 3.5 times larger within 60 s than a half does
  /// (docs/method.md §10.8); below it the gain is small.
  double rate_fraction = 0.1;
  int threads = 0;            ///< worker threads; 0: the hardware's
  int max_listed_boxes = 16;  ///< open boxes listed in the result (the largest)
  int max_depth = 64;         ///< a box halved this often is left open, not split
};

/// One box of the proof: the time interval, the error box, the true
/// plant's parameters over it, and how often the region was halved to get it.
struct ProofBox {
  Interval t;
  IVec e, de, theta;
  int depth = 0;
};

/// A point of the region (the centre of a box).
struct ProofPoint {
  double t = 0.0;
  Vec e, de, theta;
};

struct ProofResult {
  /// "proven" (every box passed), "open" (the budget ran out, or boxes were
  /// too small to split: see open_boxes), "refuted" (a box's centre has a
  /// rate below beta: counterexample), "unsupported" (a part of the closed
  /// loop has no interval extension: message) or "not_attempted" (message:
  /// why, e.g. no sampled certificate to prove).
  std::string status = "not_attempted";
  std::string message;
  double beta = std::numeric_limits<double>::quiet_NaN();  ///< the rate proved (or tried)
  Mat metric;                                              ///< M
  long boxes_evaluated = 0, boxes_proven = 0, boxes_open = 0;
  /// Fraction of the region's volume (in its own coordinates) in proven boxes.
  double proven_fraction = 0.0;
  int max_depth = 0;
  double wall_time_s = 0.0, budget_s = 0.0;
  int threads = 0;
  std::vector<ProofBox> open_boxes;  ///< the largest open boxes, at most max_listed_boxes
  std::optional<ProofPoint> counterexample;
  double counterexample_rate = std::numeric_limits<double>::quiet_NaN();  ///< the rate in M there
  bool proven() const { return status == "proven"; }
};

/// Tries to prove that the metric M (2n x 2n SPD) contracts the closed loop
/// of `spec` at rate beta over the region of certify_controller() with the
/// same options (time window, error box times region_scale, parameter box
/// scaled by min(region_scale, 1) when scale_parameters): the true plant's
/// declared parameters over the declared set, the others as the true plant
/// has them over the time window. Uses options.proof for the budget and threads.
ProofResult prove_contraction(const Problem& problem, const ControllerSpec& spec, const CertifyOptions& options,
                              const Mat& M, double beta, const StudyControl& control = {});

/// The box test: true when Q = A' M + M A + beta M is certainly negative
/// definite for every A in the interval matrix A. The 8 widest entries of A
/// are enumerated at their 2^8 vertices (Q is affine in A, lambda_max convex:
/// its maximum over their box is at a vertex), the others bounded by the
/// spectral radius of their radius matrix |M| Ar + Ar' |M|; each vertex is
/// tested by Cholesky with a margin for rounding. `worst` (optional; slower):
/// the largest eigenvalue over the vertices, shifted by that bound.
bool interval_metric_test(const IMat& A, const Mat& M, double beta, double* worst = nullptr);

}  // namespace contrail
