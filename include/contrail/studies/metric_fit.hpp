#pragma once
/// @file
/// A constant metric fitted to many closed-loop matrices, with the rate of
/// every one of them recomputed in it (docs/method.md §10.2). The studies use
/// it for the run's own metric, the certificate's metric and the metrics of
/// the paper's conditions (17) and (22).
///
/// The synthesis (synthesize_metric, or synthesize_discrete_metric for the
/// one-period maps of a sampled loop) sees an evenly thinned subset of at most
/// `max_samples` matrices plus the one with the largest spectral abscissa;
/// then the rate of EVERY matrix is recomputed in the metric with Eigen, the
/// worst violators join the subset and the synthesis is repeated (at most
/// four rounds). The reported rate is the minimum over all matrices, never
/// the synthesis's own number, so thinning can only make it conservative.

#include <limits>
#include <vector>

#include "contrail/contraction/synthesis.hpp"

namespace contrail {

struct MetricFitOptions {
  MetricSynthesisOptions synthesis;
  /// Most matrices the synthesis sees at once. >= 2.
  int max_samples = 256;
  /// When true, synthesis.beta_tolerance is relative to |spectral bound| and
  /// the bisection starts at half the bound when that is positive.
  bool relative_tolerance = false;
  /// > 0: the matrices are one-period maps of a loop sampled with this period [s].
  double period = 0.0;
  /// Optional, one per matrix: their spectral abscissas (max Re lambda, or
  /// ln(rho) / period for maps), already computed by the caller.
  const std::vector<double>* abscissas = nullptr;
};

struct MetricFit {
  MetricSynthesisResult synthesis;  ///< the last round's synthesis (on the subset)
  std::vector<double> rates;        ///< every matrix's rate in synthesis.M (empty without a metric)
  double min_rate = std::numeric_limits<double>::quiet_NaN();
  std::size_t argmin = 0;
  /// max over the matrices of max Re lambda (continuous) or ln(rho) / period (sampled).
  double max_spectral_abscissa = std::numeric_limits<double>::quiet_NaN();
  std::size_t argmax_abscissa = 0;
  int subset_size = 0;
  int rounds = 0;
  bool has_metric() const { return synthesis.M.size() != 0; }
};

/// Fits a metric to `samples` (see the file comment). Throws like synthesize_metric.
MetricFit fit_metric(const std::vector<Mat>& samples, const MetricFitOptions& options);

}  // namespace contrail
