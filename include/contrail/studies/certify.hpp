#pragma once
/// @file
/// The certify study (docs/method.md §10): contraction evidence for each
/// controller of a problem.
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
///    Sample k is drawn from the stream stream_state(seed, k) (studies/random.hpp).
/// 5. Metric synthesis over those samples (synthesize_metric, DSDP) and the
///    error tube it implies for a bounded disturbance.
///
/// Returns a typed Certificate; io/certificate.hpp writes certificate.json and
/// the figures.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "contrail/contraction/conditions.hpp"
#include "contrail/contraction/synthesis.hpp"
#include "contrail/studies/control.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail {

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
  /// Time window of the region [t0, t0 + period]; NaN: the reference's
  /// period (Reference::period(), at most the horizon), else the horizon.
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

/// The paper's condition (17) or (22) along the run.
struct PaperConditionResult {
  int theorem = 1;        ///< 1: (17), 2: (22)
  Mat metric;             ///< M of (17), or the controller's W of (22)
  double beta = 0.0;      ///< the rate of the condition
  double max_lambda = 0;  ///< max over the run of lambda_max(S)
  double first_nonnegative_time = std::numeric_limits<double>::quiet_NaN();
  /// max over the run of lambda_max(S22 - S12' S11^-1 S12), NaN where S11 is never negative definite.
  double schur_complement_max = std::numeric_limits<double>::quiet_NaN();
  const char* equation() const { return theorem == 1 ? "(17)" : "(22)"; }
};

/// The sampled region check.
struct RegionResult {
  long samples = 0;
  int failed_samples = 0;  ///< samples where the closed-loop Jacobian could not be evaluated
  double worst_rate = std::numeric_limits<double>::infinity();
  long worst_index = 0;
  double worst_t = 0.0;
  Vec worst_e, worst_de, worst_theta;
  bool contracting() const { return worst_rate > 0.0; }
};

/// Assumptions 1 and 2 along the run and over the region's samples.
struct AssumptionsResult {
  double eps = std::numeric_limits<double>::quiet_NaN();
  double xi = std::numeric_limits<double>::quiet_NaN();
  double run_max_true_norm = 0, run_min_ratio = 0, run_max_ratio = 0;
  double sampled_max_true_norm = 0, sampled_min_ratio = 0, sampled_max_ratio = 0;
  long sampled = 0;
  std::optional<bool> assumption1_holds, assumption2_holds;  ///< empty without xi, eps
};

/// The metric synthesised over the region's samples.
struct SynthesisReport {
  MetricSynthesisResult result;
  long samples = 0;
  /// With a certificate: the tube radius (NaN without a disturbance bound)
  /// and the rate along the run in the synthesised metric.
  double tube_radius = std::numeric_limits<double>::quiet_NaN();
  double along_run_min_rate = std::numeric_limits<double>::quiet_NaN();
};

/// Everything certified about one controller.
struct ControllerCertificate {
  std::string controller, type;
  RunStatus run_status = RunStatus::kOk;
  /// Along the run (every `stride` output samples): t, beta(t) in the
  /// options' metric, and for (17)/(22) lambda_max(S) and the Schur form.
  std::vector<double> t, rate, condition, schur;
  double min_rate = std::numeric_limits<double>::quiet_NaN();
  double time_of_min = std::numeric_limits<double>::quiet_NaN();
  std::optional<PaperConditionResult> paper_condition;  ///< for Theorem 1 and 2 controllers
  RegionResult region;
  AssumptionsResult assumptions;
  std::optional<SynthesisReport> synthesis;  ///< with options.synthesize and at least one sample
};

struct Certificate {
  std::string problem;  ///< the problem's name
  CertifyOptions options;
  Mat metric, paper_metric;  ///< the metrics used (identity when the options leave them empty)
  Vec e_box, de_box;         ///< the error box used
  double period = 0.0;       ///< the region's time window used
  std::vector<ControllerCertificate> controllers;
  bool all_sampled_regions_contracting = true;
  double wall_time_s = 0.0;
};

/// The window of the region check: options.period, else the reference's
/// period capped at the horizon, else the horizon.
double certificate_period(const Problem& problem, const CertifyOptions& options);

/// Runs the study (validate() first). Progress: one report per controller.
Certificate certify_problem(const Problem& problem, const CertifyOptions& options, const StudyControl& control = {});

}  // namespace contrail
