#pragma once
/// @file
/// The certify study (docs/method.md §10): contraction evidence for each
/// controller of a problem.
///
/// 1. The paper's conditions along a simulated run: the largest eigenvalue of
///    the matrix of (17) (Theorem 1, metric M, rate beta) or of (22)
///    (Theorem 2, the controller's W and beta), with the Schur-complement
///    form S22 - S12' S11^-1 S12 the paper states (valid when S11 < 0).
///    The metric is the user's (certify.paper_metric, with certify.beta) or,
///    by default, one synthesised for the controller's own gain: (17) is
///    Abar_K' M + M Abar_K + beta M <= 0 with Abar_K = Abar + Bbar K, an LMI
///    in M, so the best beta is found by fit_metric() over Abar_K at the run's
///    and the region's points. For (22) the controller's own W is used (the
///    best beta for it is the rate of Abar_K in the metric W^-1), and a W
///    synthesised the same way (on Abar_K') is reported beside it.
/// 2. The closed loop's own rate beta(t) = -lambda_max(M^-1/2 (Acl' M + M Acl) M^-1/2)
///    along the run, Acl the exact Jacobian of the true plant's error
///    dynamics under the controller (ClosedLoop::jacobian), in the metric M
///    of certify.metric or, by default, one synthesised over the region's
///    samples (fit_metric()); and the
///    metric-free spectral abscissa max Re lambda(Acl) (no metric does better).
/// 3. Assumptions 1 and 2 (||N^|| <= xi, 1/eps <= ||N^|| / ||N|| <= eps)
///    along the run and over the sampled region below.
/// 4. A region check: error states in a box around the reference (scaled by
///    region_scale), times the declared uncertainty set, times time over one
///    period of the reference; the worst rate in the metric and the largest
///    spectral abscissa, where, and the sample count. Sampled, not proven.
///    Sample k is drawn from the stream stream_state(seed, k) (studies/random.hpp).
/// 5. The error tube the metric implies for a bounded disturbance.
/// 6. With options.proof.enabled, the proof that the metric contracts the
///    whole region (prove_contraction(), studies/proof.hpp): the certificate
///    then says `proven` only when every box passed, else `sampled`.
/// find_certified_region() searches the largest region_scale at which a
/// metric certifies the controller (certify --find-region).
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
#include "contrail/studies/proof.hpp"

namespace contrail {

struct CertifyOptions {
  /// Flat metric of the closed-loop rate and the region check (2n x 2n SPD);
  /// empty: synthesised over the region's samples (the run is reported in it).
  Mat metric;
  /// Metric M and rate beta of condition (17) for direct CBR controllers.
  /// Empty: M synthesised for the controller's own gain, beta the best rate
  /// it gives (the dual ones use their own W, (22)).
  Mat paper_metric;
  double paper_beta = 1.0;  ///< with paper_metric only
  /// Region check: samples, seed, half-widths of the error box (n each; the
  /// region is e in [-s e_box, s e_box], ed in [-s de_box, s de_box] with s = region_scale).
  int samples = 10000;
  unsigned long long seed = 1;
  Vec e_box, de_box;          ///< empty: 0.5 each
  double region_scale = 1.0;  ///< s >= 0
  /// Also scale the declared parameter box about its centre by min(s, 1).
  bool scale_parameters = false;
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
  /// Synthesise the metrics left empty above (false: the identity is used).
  bool synthesize = true;
  MetricSynthesisOptions synthesis;
  /// Most matrices one synthesis sees at once (fit_metric()).
  int synthesis_samples = 256;
  /// Evaluate the paper's (17)/(22) (off in find_certified_region()'s steps:
  /// the search is about the closed loop's metric and region).
  bool paper_condition = true;
  /// The proof over the region (studies/proof.hpp), after a sampled
  /// certificate: off unless proof.enabled.
  ProofOptions proof;
};

/// Throws a usage Error naming the key (certify.<key>) for invalid options
/// (metric not SPD or of the wrong size, beta <= 0, samples < 1, negative box).
void validate(const CertifyOptions& o, int n);

/// The paper's condition (17) or (22) with one metric.
struct ConditionMetric {
  std::string source;  ///< "user", "synthesised", "controller" (22's own W) or "identity"
  Mat metric;          ///< M of (17) or W of (22)
  /// The largest beta for which the condition holds with this metric at every
  /// point of the run and of the region (NaN: no region point evaluated).
  double best_beta_along_run = std::numeric_limits<double>::quiet_NaN();
  double best_beta_region = std::numeric_limits<double>::quiet_NaN();
  bool holds_along_run() const { return best_beta_along_run > 0.0; }
  bool holds_over_region() const { return best_beta_region > 0.0; }
};

/// The paper's condition (17) or (22) along the run and over the region.
struct PaperConditionResult {
  int theorem = 1;                             ///< 1: (17), 2: (22)
  ConditionMetric used;                        ///< the metric of the series below
  std::optional<ConditionMetric> synthesised;  ///< (22): a W synthesised beside the controller's
  /// A metric synthesised on the run's points alone (its best_beta_along_run
  /// is the best rate with which the condition holds along the run).
  std::optional<ConditionMetric> along_run_metric;
  /// max Re lambda(Abar_K) along the run and over the region: no metric gives
  /// the condition a beta above -2 times these.
  double run_max_spectral_abscissa = std::numeric_limits<double>::quiet_NaN();
  double region_max_spectral_abscissa = std::numeric_limits<double>::quiet_NaN();
  double beta = 0.0;      ///< the rate of the series: the user's beta, else min(best betas), else (22)'s own
  Mat metric;             ///< = used.metric
  double max_lambda = 0;  ///< max over the run of lambda_max(S) at `beta`
  double first_nonnegative_time = std::numeric_limits<double>::quiet_NaN();
  /// max over the run of lambda_max(S22 - S12' S11^-1 S12), NaN where S11 is never negative definite.
  double schur_complement_max = std::numeric_limits<double>::quiet_NaN();
  const char* equation() const { return theorem == 1 ? "(17)" : "(22)"; }
};

/// A point of the region (error state, parameters, time).
struct RegionPointReport {
  long index = 0;
  double t = 0.0;
  Vec e, de, theta;
};

/// The sampled region check.
struct RegionResult {
  double scale = 1.0;  ///< region_scale
  long samples = 0;
  int failed_samples = 0;  ///< samples where the closed-loop Jacobian could not be evaluated
  double worst_rate = std::numeric_limits<double>::infinity();  ///< in the controller's metric
  RegionPointReport worst;
  /// max Re lambda(Acl) over the samples (metric-free), and where.
  double max_spectral_abscissa = -std::numeric_limits<double>::infinity();
  RegionPointReport abscissa_point;
  bool contracting() const { return failed_samples == 0 && worst_rate > 0.0; }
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
  MetricSynthesisResult result;  ///< fit_metric()'s last synthesis (on its subset)
  long samples = 0;              ///< matrices the metric was checked on (the region's)
  int subset_size = 0, rounds = 0;
  /// min over the region's matrices of the rate in the metric (the certified rate).
  double min_rate = std::numeric_limits<double>::quiet_NaN();
  /// With min_rate > 0: the tube radius (NaN without a disturbance bound).
  double tube_radius = std::numeric_limits<double>::quiet_NaN();
  double along_run_min_rate = std::numeric_limits<double>::quiet_NaN();
};

/// Everything certified about one controller.
struct ControllerCertificate {
  std::string controller, type;
  RunStatus run_status = RunStatus::kOk;
  std::string metric_source;  ///< "user", "synthesised" or "identity"
  Mat metric;                 ///< the metric of `rate` and of the region's worst_rate
  /// Along the run (every `stride` output samples): t, beta(t) in the
  /// metric, max Re lambda(Acl(t)), and for (17)/(22) lambda_max(S) and the Schur form.
  std::vector<double> t, rate, abscissa, condition, schur;
  double min_rate = std::numeric_limits<double>::quiet_NaN();
  double time_of_min = std::numeric_limits<double>::quiet_NaN();
  double max_spectral_abscissa = std::numeric_limits<double>::quiet_NaN();
  double time_of_max_abscissa = std::numeric_limits<double>::quiet_NaN();
  std::optional<PaperConditionResult> paper_condition;  ///< for Theorem 1 and 2 controllers
  RegionResult region;
  AssumptionsResult assumptions;
  std::optional<SynthesisReport> synthesis;  ///< when the metric was synthesised
  /// The proof over the region in `metric` (with options.proof.enabled).
  std::optional<ProofResult> proof;
  /// Certified (sampled): a metric in which every region sample contracts
  /// (the run is reported in the same metric but is not part of the region).
  bool certified() const { return region.contracting(); }
  /// "proven" (the proof passed every box), "sampled" (every sample
  /// contracts, not proven) or "none".
  const char* status() const { return proof && proof->proven() ? "proven" : certified() ? "sampled" : "none"; }
};

struct Certificate {
  std::string problem;  ///< the problem's name
  CertifyOptions options;
  Vec e_box, de_box;    ///< the error box used (before region_scale)
  double period = 0.0;  ///< the region's time window used
  std::vector<ControllerCertificate> controllers;
  bool all_sampled_regions_contracting = true;
  double wall_time_s = 0.0;
  /// The external engine of the true plant (PlantEngine::describe()), empty
  /// for contrail's own. The region check and the proof are of contrail's
  /// model of the plant either way: an engine's extras are not in them.
  std::string plant_engine;
};

/// The window of the region check: options.period, else the reference's
/// period capped at the horizon, else the horizon.
double certificate_period(const Problem& problem, const CertifyOptions& options);

/// Runs the study (validate() first). Progress: one report per controller.
Certificate certify_problem(const Problem& problem, const CertifyOptions& options, const StudyControl& control = {});

/// The certificate of one controller at options.region_scale.
ControllerCertificate certify_controller(const Problem& problem, const ControllerSpec& spec,
                                         const CertifyOptions& options, const StudyControl& control = {});

/// Settings of find_certified_region().
struct RegionSearchOptions {
  double max_scale = 8.0;   ///< largest scale tried (capped at 1 with scale_parameters)
  double tolerance = 0.02;  ///< stop when the bracket is narrower than this fraction of its top
  int max_steps = 16;       ///< certificates computed at most, per controller
  /// With options.proof.enabled: proofs attempted at most, per controller
  /// (each with the proof's budget), searching the largest proven scale.
  int max_proof_steps = 8;
};

struct RegionSearchStep {
  double scale = 0.0;
  bool certified = false;
  double rate = std::numeric_limits<double>::quiet_NaN();  ///< the certified (min) rate at this scale
};

/// The largest certified region of one controller.
struct RegionSearchResult {
  std::string controller;
  /// The largest scale certified (0 when none was, even the smallest tried).
  double scale = 0.0;
  /// The smallest scale that failed (NaN when max_scale passed).
  double failed_scale = std::numeric_limits<double>::quiet_NaN();
  /// At `scale`, without the paper's condition (empty when none was certified).
  std::optional<ControllerCertificate> certificate;
  std::vector<RegionSearchStep> steps;
  /// With options.proof.enabled: the largest scale proven (0: none), the
  /// smallest whose proof did not pass (NaN: `scale` itself was proven), the
  /// attempts (`certified` = proven, `rate` = the beta tried) and the
  /// certificate with its proof at proven_scale.
  double proven_scale = 0.0;
  double proof_failed_scale = std::numeric_limits<double>::quiet_NaN();
  std::vector<RegionSearchStep> proof_steps;
  std::optional<ControllerCertificate> proven_certificate;
};

/// Bisection on region_scale: 1 first, then doubling up to max_scale while
/// certified, else halving down to tolerance * max_scale... until the
/// bracket [certified, failed] is within `tolerance` (relative). The region
/// samples are the same unit draws at every scale (common random numbers).
/// With options.proof.enabled, then the largest proven scale at or below the
/// certified one: a proof (with the certificate's metric at that scale) at
/// the certified scale, halving while it fails, then bisection, at most
/// max_proof_steps proofs.
std::vector<RegionSearchResult> find_certified_region(const Problem& problem, const CertifyOptions& options,
                                                      const RegionSearchOptions& search = {},
                                                      const StudyControl& control = {});

}  // namespace contrail
