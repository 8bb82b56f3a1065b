#pragma once
/// @file
/// Contraction certificates (docs/method.md §10) for a scenario's controllers:
///
/// 1. The paper's conditions along a simulated run: the largest eigenvalue of
///    the matrix of (17) (Theorem 1, metric M, rate beta) or of (22)
///    (Theorem 2, the controller's W and beta), with the Schur-complement
///    form S22 - S12' S11^-1 S12 the paper states (valid when S11 < 0).
/// 2. The closed loop's own rate beta(t) = -lambda_max(M^-1/2 (Acl' M + M Acl) M^-1/2)
///    along the run, Acl the exact Jacobian of the true plant's error
///    dynamics under the controller (ClosedLoop::jacobian).
/// 3. Assumptions 1 and 2 (||N^|| <= xi, 1/eps <= ||N^|| / ||N|| <= eps)
///    along the run and over the sampled region below.
/// 4. A region check: error states in a box around the reference, times the
///    declared uncertainty set, times time over one period of the reference;
///    the worst rate, where, and the sample count. Sampled, not proven.
/// 5. Metric synthesis over those samples (synthesize_metric, DSDP) and the
///    error tube it implies for a bounded disturbance.
///
/// The study (app layer: it reads scenarios and writes files); the conditions'
/// mathematics is contraction/conditions.hpp (synthesis layer).

#include <limits>
#include <string>
#include <vector>

#include "contrail/contraction/conditions.hpp"
#include "contrail/contraction/synthesis.hpp"
#include "contrail/core/types.hpp"

namespace contrail {

struct Scenario;
struct OutputEstimate;  // io/output.hpp

struct CertifyOptions {
  /// Flat metric of the closed-loop rate and the region check (2n x 2n SPD);
  /// empty: identity.
  Mat metric;
  /// Metric M and rate beta of condition (17) for direct CBR controllers
  /// (the dual ones use their own W and beta, (22)). Empty: identity.
  Mat paper_metric;
  double paper_beta = 1.0;
  /// Region check: samples, seed, half-widths of the error box (n each; the
  /// region is e in [-e_box, e_box], ed in [-de_box, de_box]).
  int samples = 10000;
  unsigned long long seed = 1;
  Vec e_box, de_box;  ///< empty: 0.5 each
  /// Time window of the region [t0, t0 + period]; NaN: one period of a
  /// sinusoidal reference (2 pi / min omega), else the horizon.
  double period = std::numeric_limits<double>::quiet_NaN();
  /// Along-run evaluation every `stride` output samples.
  int stride = 10;
  /// Bound on the disturbance's effect on the error dynamics, for the tube
  /// radius; NaN: not reported.
  double disturbance_bound = std::numeric_limits<double>::quiet_NaN();
  /// Assumption 1's xi to check against; NaN: only the largest norm found is reported.
  double xi = std::numeric_limits<double>::quiet_NaN();
  bool synthesize = true;
  MetricSynthesisOptions synthesis;
};

/// Throws a usage Error naming the key (certify.<key>) for invalid options
/// (metric not SPD or of the wrong size, beta <= 0, samples < 1, negative box).
void validate(const CertifyOptions& o, int n);

/// What certify_scenario(scenario, options, DIR) would write: per controller
/// the along-run data (every options.stride-th of the output_rows() samples:
/// t and beta(t); t, lambda_max and the Schur form) and its figures, and
/// certificate.json (no file per region sample). See io/output.hpp.
OutputEstimate estimate_certificate_output(const Scenario& scenario, const CertifyOptions& options);

/// Writes DIR/certificate.json and DIR/figures (certificate_condition, certificate_rate)
/// for every controller of the scenario; returns the JSON text. Refuses (usage
/// Error, before anything is written) an estimate_certificate_output() over
/// scenario.max_output_bytes or the free space.
std::string certify_scenario(const Scenario& scenario, const CertifyOptions& options, const std::string& out_dir);

}  // namespace contrail
