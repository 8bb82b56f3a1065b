#pragma once
/// @file
/// Computed torque (docs/method.md §9), the baseline users know:
///     u = R^-1 ( N(q) (qrdd - Kd ed - Kp e) + h(q, qd) ).

#include "contrail/controllers/controller.hpp"
#include "contrail/models/plant.hpp"

namespace contrail {

class ComputedTorque final : public Controller {
 public:
  struct Workspace final : ControllerWorkspace {
    explicit Workspace(int n) : e(n), ed(n), a(n), h(n), tmp(n), N(n, n) {}
    Vec e, ed, a, h, tmp;
    Mat N;
  };
  /// Kp, Kd: n x n symmetric positive definite.
  ComputedTorque(std::shared_ptr<const Plant> nominal, Mat Kp, Mat Kd);
  std::string type() const override { return "computed_torque"; }
  int dof() const override { return plant_->dof(); }
  std::unique_ptr<ControllerWorkspace> make_workspace() const override { return std::make_unique<Workspace>(dof()); }
  void compute(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws,
               VecRef u) const override;
  ControllerTraits traits() const override;
  const Mat& Kp() const { return Kp_; }
  const Mat& Kd() const { return Kd_; }

 private:
  std::shared_ptr<const Plant> plant_;
  Mat Kp_, Kd_;
};

}  // namespace contrail
