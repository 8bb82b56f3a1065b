#pragma once
/// @file
/// The closed loop as a function of the error state x = [e; ed]:
///     xdot = F(t, x) = [ed; FD^(t, qr + e, qrd + ed, u(t, x)) - qrdd]
/// (the true plant's error dynamics under the controller, docs/method.md §10.2), its
/// Jacobian Acl = dF/dx and the contraction rate in a flat metric M.

#include <Eigen/Cholesky>
#include <memory>

#include "contrail/controllers/controller.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/references/reference.hpp"

namespace contrail {

/// Contraction rate of xdot = A x in the flat metric M (2n x 2n SPD; empty:
/// identity): beta = -lambda_max(M^-1/2 (A' M + M A) M^-1/2), so that
/// d/dt (dx' M dx) <= -beta dx' M dx (docs/method.md §10.2, Definition 1 of the paper).
double contraction_rate(CMatRef A, CMatRef M);

/// contraction_rate() and discrete_contraction_rate() for many matrices in
/// one metric M (2n x 2n SPD): M^-1/2 is computed once.
class MetricRate {
 public:
  explicit MetricRate(CMatRef M);
  double continuous(CMatRef A) const;            ///< = contraction_rate(A, M)
  double discrete(CMatRef Phi, double h) const;  ///< = discrete_contraction_rate(Phi, M, h)
  double of(CMatRef A, double period) const { return period > 0.0 ? discrete(A, period) : continuous(A); }

 private:
  Mat M_, Mih_;
};

/// Spectral abscissa max Re lambda(A): metric-free. If A v = lambda v, then
/// v^* (A' M + M A) v = 2 Re(lambda) v^* M v for every M > 0, so no constant
/// metric gives a rate above -2 max Re lambda(A) at that point (a necessary
/// condition for contraction, not a sufficient one).
double spectral_abscissa(CMatRef A);
/// Spectral radius max |lambda(Phi)| of a one-period map.
double spectral_radius(CMatRef Phi);
/// Rate of the one-period map dx+ = Phi dx in the metric M (empty: identity)
/// over the period h > 0, in the units of contraction_rate():
///     beta_d = -ln(lambda_max(M^-1/2 Phi' M Phi M^-1/2)) / h,
/// so that dx+' M dx+ <= exp(-beta_d h) dx' M dx (docs/method.md §10.2). The
/// metric-free bound is -2 ln(spectral_radius(Phi)) / h.
double discrete_contraction_rate(CMatRef Phi, CMatRef M, double h);

/// Evaluates F and its Jacobian. Holds its own workspaces (the controller's
/// and the true plant's, with its model data): one per thread.
class ClosedLoop {
 public:
  ClosedLoop(const TruePlant& plant, const Reference& ref, const Controller& controller);
  /// The same, borrowing `controller_ws` (made by controller.make_workspace()
  /// and outliving this loop) instead of making one: for many short-lived
  /// loops on one thread (a workspace can be costly to make, e.g. LBR's copy of
  /// the uncertainty set compiles its expressions).
  ClosedLoop(const TruePlant& plant, const Reference& ref, const Controller& controller,
             ControllerWorkspace& controller_ws);
  int dof() const { return n_; }
  /// xdot = F(t, x). Returns false if the true plant's inertia is not SPD.
  bool error_rhs(double t, CVecRef x, VecRef xdot);
  /// Acl = dF/dx, exact where the controller allows: the controller's
  /// Controller::input_jacobian (exact forward mode through the geodesic
  /// integral for CBR) and the true plant's exact model derivatives,
  ///   Acl = [[0, I], [dFD^/dq + N^^-1 R du/dq, dFD^/dqd + N^^-1 R du/dqd]],
  /// with dFD^/dq[v] = -N^^-1 (dN^[v] a + dh^[v] + dF/dq v), a = FD^(t, q, qd, u).
  /// Disturbance derivatives are central differences (user expressions).
  bool jacobian(double t, CVecRef x, MatRef A);
  /// The true plant's part at fixed u: dFD^/dq, dFD^/dqd (exact model
  /// derivatives, disturbances by central differences) and B = N^^-1 R.
  bool plant_jacobian(double t, CVecRef q, CVecRef qd, CVecRef u, MatRef dfd_dq, MatRef dfd_dqd, MatRef B);
  /// Acl = dF/dx by central differences with relative step `rel_step`
  /// (a cross-check of jacobian(), valid for every controller).
  bool jacobian_fd(double t, CVecRef x, MatRef A, double rel_step = 1e-6);
  /// The one-period transition of the sampled-data loop linearised at the
  /// sampling instant t (zero-order hold over h > 0, docs/method.md §10.2):
  /// with Ap = [[0, I], [dFD^/dq, dFD^/dqd]], Bp = [0; N^^-1 R] and
  /// K = [du/dq, du/dqd] frozen at (t, x), the held input u_k + K dx_k gives
  ///     Phi = exp(Ap h) + (integral_0^h exp(Ap s) ds) Bp K,
  /// computed as one exponential of [[Ap, Bp K], [0, 0]] h. Returns false where
  /// the Jacobian cannot be evaluated.
  bool sampled_transition(double t, CVecRef x, double h, MatRef Phi);
  long controller_evaluations() const { return controller_evals_; }

 private:
  ClosedLoop(const TruePlant& plant, const Reference& ref, const Controller& controller,
             std::unique_ptr<ControllerWorkspace> own, ControllerWorkspace* borrowed);
  const TruePlant& plant_;
  const Reference& ref_;
  const Controller& ctrl_;
  int n_;
  TruePlantWorkspace pws_;                        // with the true plant's model data, for every model evaluation here
  std::unique_ptr<ControllerWorkspace> own_cws_;  // empty when borrowed
  ControllerWorkspace* cws_;
  Vec qr_, qrd_, qrdd_, q_, qd_, u_, qdd_, xp_, xm_, fp_, fm_;
  /// u, du/dq, du/dqd and the plant's dFD^/dq, dFD^/dqd, N^^-1 R at (t, x):
  /// the linearisation jacobian() and sampled_transition() assemble.
  bool linearise(double t, CVecRef x);
  Mat du_dq_, du_dqd_, dFdq_, dFdqd_, B_;
  // plant_jacobian's scratch (sized once: the linearisation does not allocate without disturbances)
  Mat pj_N_, pj_L_, pj_dN_;  // pj_L_: N^'s small_cholesky factor (n <= detail::kSmallDof)
  Vec pj_h_, pj_dh_, pj_ek_, pj_zero_, pj_ua_, pj_a_, pj_col_;
  Eigen::LLT<Mat> pj_llt_;
  long controller_evals_ = 0;
};

}  // namespace contrail
