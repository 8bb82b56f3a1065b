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
    explicit Workspace(const Plant& p)
        : data(p.model().make_data()),
          e(p.dof()),
          ed(p.dof()),
          a(p.dof()),
          h(p.dof()),
          tmp(p.dof()),
          N(p.dof(), p.dof()) {}
    std::unique_ptr<ModelData> data;  ///< the nominal model's
    Vec e, ed, a, h, tmp;
    Mat N;
  };
  /// Kp, Kd: n x n symmetric positive definite.
  ComputedTorque(std::shared_ptr<const Plant> nominal, Mat Kp, Mat Kd);
  std::string type() const override { return "computed_torque"; }
  int dof() const override { return plant_->dof(); }
  std::unique_ptr<ControllerWorkspace> make_workspace() const override { return std::make_unique<Workspace>(*plant_); }
  void compute(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws,
               VecRef u) const override;
  ControllerTraits traits() const override;
  /// u and its exact derivatives over a box (the nominal model's interval extension):
  /// du/dq_k = R^-1 (dN[e_k] a + dh[e_k] - N Kp e_k), du/dqd_k = R^-1 (dh[e_k] - N Kd e_k).
  bool input_jacobian_interval(const IVec& qr, const IVec& qrd, const IVec& qrdd, const IVec& e, const IVec& ed,
                               IVec& u, IMat& du_de, IMat& du_ded) const override;
  const Mat& Kp() const { return Kp_; }
  const Mat& Kd() const { return Kd_; }

 private:
  std::shared_ptr<const Plant> plant_;
  Mat Kp_, Kd_;
};

}  // namespace contrail
