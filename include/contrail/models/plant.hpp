#pragma once
/// @file
/// Plant: a Model with fixed parameter values and input matrix R, i.e. the
/// *nominal model* (4) that the controllers see. Immutable and thread-safe.

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <memory>

#include "contrail/models/model.hpp"

namespace contrail {

/// Checks that R is square n x n, finite and full rank (the system is fully
/// actuated only then, docs/method.md §2.1). Throws a usage Error mentioning `where`.
void check_input_matrix(CMatRef R, int n, const std::string& where);

class Plant {
 public:
  /// `theta` is validated against the model's parameter list, `R` must be
  /// n x n and full rank. Throws a usage Error otherwise.
  Plant(std::shared_ptr<const Model> model, Vec theta, Mat R);
  /// Same with R = I.
  Plant(std::shared_ptr<const Model> model, Vec theta);

  const Model& model() const { return *model_; }
  const std::shared_ptr<const Model>& model_ptr() const { return model_; }
  int dof() const { return n_; }
  const Vec& theta() const { return theta_; }
  const Mat& R() const { return R_; }
  const Mat& R_inv() const { return R_inv_; }
  /// True when R is exactly the identity (multiplications by R are skipped).
  bool R_is_identity() const { return R_identity_; }

  // Convenience evaluations (they allocate their results and a temporary
  // ModelData per call; hot paths use the Model interface with a data made
  // once by model().make_data() and preallocated storage instead).
  Mat N(CVecRef q) const;
  Mat C(CVecRef q, CVecRef qd) const;
  Vec G(CVecRef q) const;
  /// h(q, qd) = C(q, qd) qd + G(q).
  Vec h(CVecRef q, CVecRef qd) const;
  /// FD(q, qd, u) = N(q)^-1 (R u - h(q, qd)).
  Vec forward_dynamics(CVecRef q, CVecRef qd, CVecRef u) const;
  /// ID(q, qd, qdd) = R^-1 (N(q) qdd + h(q, qd)).
  Vec inverse_dynamics(CVecRef q, CVecRef qd, CVecRef qdd) const;
  /// Exact dFD/dq and dFD/dqd (n x n each) at fixed u, built column by column
  /// from directional derivatives: dFD[v] = -N^-1 (dN[v] FD + dh[v]).
  void forward_dynamics_derivatives(CVecRef q, CVecRef qd, CVecRef u, MatRef dfd_dq, MatRef dfd_dqd) const;
  /// Total energy 0.5 qd' N qd + V(q).
  double energy(CVecRef q, CVecRef qd) const;
  /// N(q) and h(q, qd) enclosed over the box q x qd (Model::eval_interval at
  /// this plant's theta; for proofs, docs/method.md §10.8). False when the
  /// model has no interval extension. The outputs are resized.
  bool enclose_inertia_bias(const IVec& q, const IVec& qd, IMat& N, IVec& h) const;
  /// ID(q, qd, qdd) = R^-1 (N(q) qdd + h(q, qd)) enclosed over the box q x qd x qdd.
  bool enclose_inverse_dynamics(const IVec& q, const IVec& qd, const IVec& qdd, IVec& u) const;

 private:
  std::shared_ptr<const Model> model_;
  int n_;
  Vec theta_;
  Mat R_, R_inv_;
  bool R_identity_;
};

}  // namespace contrail
