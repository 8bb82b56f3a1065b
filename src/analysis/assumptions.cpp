#include "contrail/analysis/assumptions.hpp"

#include <Eigen/Eigenvalues>
#include <limits>

namespace contrail {

double symmetric_norm(CMatRef A) {
  if (A.rows() == 2) {
    // Closed form for 2 x 2: eigenvalues m +- sqrt(d^2 + b^2).
    const double m = 0.5 * (A(0, 0) + A(1, 1)), d = 0.5 * (A(0, 0) - A(1, 1)), b = 0.5 * (A(0, 1) + A(1, 0));
    const double r = std::sqrt(d * d + b * b);
    return std::max(std::abs(m + r), std::abs(m - r));
  }
  Eigen::SelfAdjointEigenSolver<Mat> es(A, Eigen::EigenvaluesOnly);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

InertiaRatioRecorder::InertiaRatioRecorder(const TruePlant& plant, const Plant& nominal, int stride)
    : plant_(plant),
      nominal_(nominal),
      stride_(std::max(1, stride)),
      true_data_(plant.model().make_data()),
      nominal_data_(nominal.model().make_data()),
      theta_(plant.schedule().size()),
      h_(plant.dof()),
      zero_(Vec::Zero(plant.dof())),
      N_(plant.dof(), plant.dof()) {}

void InertiaRatioRecorder::on_sample(const Sample& s) {
  if (index_++ % stride_ != 0) return;
  plant_.schedule().eval(s.t, theta_);
  plant_.model().inertia_bias(*true_data_, theta_, s.q, zero_, N_, h_);
  const double nt = symmetric_norm(N_);
  nominal_.model().inertia_bias(*nominal_data_, nominal_.theta(), s.q, zero_, N_, h_);
  const double nn = symmetric_norm(N_);
  const double ratio = nt / nn;
  samples_.push_back({s.t, nt, nn, ratio});
  max_ratio_ = std::max(max_ratio_, ratio);
  min_ratio_ = std::min(min_ratio_, ratio);
  max_true_norm_ = std::max(max_true_norm_, nt);
}

void InertiaRatioRecorder::reserve(std::size_t samples) {
  samples_.reserve(samples / static_cast<std::size_t>(stride_) + 1);
}

}  // namespace contrail
