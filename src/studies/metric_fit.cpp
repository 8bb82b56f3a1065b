#include "contrail/studies/metric_fit.hpp"

#include <algorithm>
#include <cmath>

#include "contrail/core/error.hpp"
#include "contrail/simulation/closed_loop.hpp"

namespace contrail {

MetricFit fit_metric(const std::vector<Mat>& samples, const MetricFitOptions& o) {
  if (samples.empty()) throw_usage("fit_metric: no samples");
  const std::size_t K = samples.size();
  const bool sampled = o.period > 0.0;
  MetricFit fit;
  fit.max_spectral_abscissa = -std::numeric_limits<double>::infinity();
  const bool given = o.abscissas && o.abscissas->size() == K;
  for (std::size_t k = 0; k < K; ++k) {
    const double a = given     ? (*o.abscissas)[k]
                     : sampled ? std::log(spectral_radius(samples[k])) / o.period
                               : spectral_abscissa(samples[k]);
    if (a > fit.max_spectral_abscissa) fit.max_spectral_abscissa = a, fit.argmax_abscissa = k;
  }
  std::vector<char> in(K, 0);
  const std::size_t cap = static_cast<std::size_t>(std::max(2, o.max_samples));
  const std::size_t step = (K + cap - 1) / cap;
  for (std::size_t k = 0; k < K; k += step) in[k] = 1;
  in[K - 1] = 1;
  in[fit.argmax_abscissa] = 1;
  MetricSynthesisOptions opts = o.synthesis;
  if (o.relative_tolerance) {
    const double bound = -2.0 * fit.max_spectral_abscissa;
    opts.beta_tolerance = std::max(o.synthesis.beta_tolerance * std::abs(bound), 1e-9);
    // Start at half the bound: the bisection works at the rate's own scale.
    if (!sampled && bound > 0.0 && !std::isfinite(o.synthesis.min_beta)) opts.min_beta = 0.5 * bound;
  }
  std::vector<double> rates(K);
  for (int round = 0; round < 4; ++round) {
    std::vector<Mat> subset;
    for (std::size_t k = 0; k < K; ++k)
      if (in[k]) subset.push_back(samples[k]);
    fit.subset_size = static_cast<int>(subset.size());
    fit.rounds = round + 1;
    MetricSynthesisResult r =
        sampled ? synthesize_discrete_metric(subset, o.period, opts) : synthesize_metric(subset, opts);
    if (r.status == SynthesisStatus::kInfeasible && std::isfinite(opts.min_beta) &&
        !std::isfinite(o.synthesis.min_beta)) {  // half the bound was too much: from the identity metric's rate
      opts.min_beta = -std::numeric_limits<double>::infinity();
      r = synthesize_metric(subset, opts);
    }
    fit.synthesis = std::move(r);
    if (!fit.has_metric()) return fit;
    std::vector<std::size_t> violators;
    const MetricRate in_M(fit.synthesis.M);
    for (std::size_t k = 0; k < K; ++k) {
      rates[k] = in_M.of(samples[k], o.period);
      if (!in[k] && rates[k] < fit.synthesis.beta - opts.beta_tolerance) violators.push_back(k);
    }
    if (violators.empty()) break;
    std::sort(violators.begin(), violators.end(), [&](std::size_t a, std::size_t b) { return rates[a] < rates[b]; });
    for (std::size_t i = 0; i < std::min<std::size_t>(8, violators.size()); ++i) in[violators[i]] = 1;
  }
  fit.rates = std::move(rates);
  fit.min_rate = fit.rates[0];
  for (std::size_t k = 1; k < K; ++k)
    if (fit.rates[k] < fit.min_rate) fit.min_rate = fit.rates[k], fit.argmin = k;
  return fit;
}

}  // namespace contrail
