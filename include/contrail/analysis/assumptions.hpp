#pragma once
/// @file
/// Assumptions 1 and 2 of the paper along a run: the true inertia's norm
/// ||N^(q(t))|| (Assumption 1 bounds it by xi) and the ratio
/// ||N^(q(t))|| / ||N(q(t))|| that Assumption 2 bounds by [1/eps, eps]
/// (spectral norms; N and N^ are SPD, so the norm is the largest eigenvalue).
/// The ratio along the run is the paper's Fig. 6.

#include <memory>
#include <vector>

#include "contrail/models/plant.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/simulation/simulate.hpp"

namespace contrail {

/// Spectral norm of a symmetric matrix (largest |eigenvalue|).
double symmetric_norm(CMatRef A);

struct InertiaRatioSample {
  double t, true_norm, nominal_norm, ratio;
};

/// Records the inertia norms every `stride` output samples.
class InertiaRatioRecorder final : public Observer {
 public:
  /// `plant` must outlive the recorder and is only used from this thread.
  InertiaRatioRecorder(const TruePlant& plant, const Plant& nominal, int stride = 10);
  void on_sample(const Sample& s) override;
  /// Room for the samples of `samples` output samples (one per stride), so
  /// that the list is allocated once: its doublings touched twice the memory,
  /// and fresh pages are slow on virtual machines.
  void reserve(std::size_t samples);
  const std::vector<InertiaRatioSample>& samples() const { return samples_; }
  double max_ratio() const { return max_ratio_; }
  double min_ratio() const { return min_ratio_; }
  double max_true_norm() const { return max_true_norm_; }

 private:
  const TruePlant& plant_;
  const Plant& nominal_;
  int stride_;
  long index_ = 0;
  std::unique_ptr<ModelData> true_data_, nominal_data_;  // made once, for the true and the nominal model
  Vec theta_, h_, zero_;
  Mat N_;
  std::vector<InertiaRatioSample> samples_;
  double max_ratio_ = 0.0, min_ratio_ = std::numeric_limits<double>::infinity(), max_true_norm_ = 0.0;
};

}  // namespace contrail
