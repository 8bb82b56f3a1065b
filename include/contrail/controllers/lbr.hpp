#pragma once
/// @file
/// LBR: the Lyapunov-based robust baseline the paper compares against
/// (its reference [31]), in the constraint-following form of docs/method.md §8,
/// with the servo constraint qd = qrd - lambda e:
///
///     beta_s = ed + lambda e,   b = qrdd - lambda ed
///     p1 = N(q) b + C(q, qd) qd + G(q)
///     p2 = -kappa N(q) P^-1 beta_s
///     mu = rho beta_s
///     gamma = 1 / ((1 + rho_E) ||mu||)  if ||mu|| > eps_h,  else 1 / ((1 + rho_E) eps_h)
///     p3 = -gamma rho N(q) P^-1 mu
///     u  = R^-1 (p1 + p2 + p3)
///
/// Ultimate bound (the property the tests check). With V = beta_s' P beta_s
/// and the true dynamics beta_s' = phi + N^^-1 (p2 + p3), where
/// phi = N^^-1 (p1 - h^ - F^) - b and rho >= ||P phi||, the rho_E condition
/// beta' P N^^-1 N P^-1 beta >= (1 + rho_E) ||beta||^2 gives
///     Vdot <= -2 kappa (1 + rho_E) ||beta_s||^2 + eps_h / 2
/// (outside ||mu|| <= eps_h the p3 term cancels 2 beta_s' P phi exactly;
/// inside, 2 ||mu|| - 2 ||mu||^2 / eps_h <= eps_h / 2). Hence Vdot < 0
/// whenever ||beta_s||^2 > r^2 = eps_h / (4 kappa (1 + rho_E)), the sublevel
/// set {V <= lambda_max(P) r^2} is entered in finite time and never left, and
///     limsup ||beta_s|| <= sqrt(lambda_max(P) / lambda_min(P)) * r.
/// See LbrController::ultimate_bound().

#include <Eigen/Cholesky>
#include <vector>

#include "contrail/controllers/controller.hpp"
#include "contrail/models/plant.hpp"
#include "contrail/models/uncertainty.hpp"

namespace contrail {

/// The uncertainty bound rho(t, q, qd) of docs/method.md §8.2.
struct LbrBound {
  /// Polynomial in ||qd||: rho = c0 + c1 ||qd|| + c2 ||qd||^2 + ... (used when !automatic).
  std::vector<double> coefficients{0.0};
  /// `auto`: rho = safety_factor * max over the vertices of the uncertainty
  /// set of ||P (N^_v^-1 (p1 - h^_v) - b)||, plus `disturbance` (a bound on
  /// ||P N^^-1 F^|| for the disturbances, 0 by default). The vertex maximum is
  /// exact when the bound is convex in the parameters and is otherwise an
  /// estimate, hence the safety factor (> 1).
  bool automatic = false;
  double safety_factor = 1.2;
  double disturbance = 0.0;
};

struct LbrGains {
  double lambda = 5.0;  ///< servo-constraint rate [1/s], > 0
  double kappa = 20.0;  ///< > 0
  Mat P;                ///< n x n SPD (empty: identity)
  double rho_E = -0.3;  ///< > -1, inertia-mismatch bound
  double eps_h = 0.05;  ///< > 0, switching width
};

class LbrController final : public Controller {
 public:
  /// The law's intermediate values over the scalar T (double: the control
  /// step; Dual: its derivative along one direction of (q, qd); DualN<4>:
  /// along all four directions of a two-degree-of-freedom plant), sized once.
  template <class T>
  struct Scratch {
    explicit Scratch(int n);
    Eigen::Matrix<T, Eigen::Dynamic, 1> q, qd, e, ed, beta, b, p1, h, hv, phi, mu, tv, Pt, u;
    Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> N, Nv;
  };
  struct Workspace final : ControllerWorkspace {
    Workspace(const Plant& plant, const UncertaintySet& set);
    std::unique_ptr<ModelData> data;  // the nominal model's (also at the set's vertices)
    Vec theta;                        // a vertex's parameters
    Vec qv, qdv, dq, dqd, hval, dh;   // input_jacobian: the point, the direction, the model's h and dh along it
    Mat Nval, dN;
    Scratch<double> plain;
    Scratch<Dual> dual;
    Scratch<DualN<4>> dual4;   ///< input_jacobian in one pass (vector mode)
    bool vector_mode = false;  ///< two degrees of freedom and the model has inertia_bias_dual4
    UncertaintySet set;        // a per-thread copy (it may hold expressions)
  };

  /// `set` is required when bound.automatic (usage Error otherwise).
  LbrController(std::shared_ptr<const Plant> nominal, LbrGains gains, LbrBound bound, UncertaintySet set = {});
  std::string type() const override { return "lbr"; }
  ControllerTraits traits() const override;
  int dof() const override { return plant_->dof(); }
  std::unique_ptr<ControllerWorkspace> make_workspace() const override;
  void compute(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws,
               VecRef u) const override;
  /// Exact du/dq, du/dqd: the law over dual numbers, one forward-mode pass
  /// per direction of (q, qd), the model's N and h with their exact
  /// directional derivatives (inertia_bias_jvp), at the nominal parameters
  /// and at each vertex of the set for rho. Where the law switches (the
  /// vertex of the maximum, ||mu|| = eps_h) it is the derivative of the
  /// branch taken at (q, qd). A two-degree-of-freedom model with
  /// inertia_bias_dual4 takes all four directions in one pass over DualN<4>
  /// (the same bits as the four passes, at about a third of the cost).
  bool input_jacobian(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws, VecRef u,
                      MatRef du_dq, MatRef du_dqd) const override;

  /// rho(t, q, qd) for the reference sample (evaluates p1 and b itself).
  double rho(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, Workspace& ws) const;
  /// The guaranteed ultimate bound on ||beta_s|| (see the file comment).
  double ultimate_bound() const;
  const LbrGains& gains() const { return g_; }
  const LbrBound& bound() const { return bound_; }

 private:
  /// The law over T (see Scratch) at s.q, s.qd (with their derivative along
  /// the direction for T = Dual): u, or with `rho_only` rho alone (returned).
  template <class T>
  T evaluate(double t, const ReferenceSample& ref, Workspace& w, Scratch<T>& s, T* u, bool rho_only = false) const;
  /// N and h over T at (s.q, s.qd) with parameters theta.
  template <class T>
  void model_eval(CVecRef theta, Workspace& w, Scratch<T>& s, Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>& N,
                  Eigen::Matrix<T, Eigen::Dynamic, 1>& h) const;
  std::shared_ptr<const Plant> plant_;
  LbrGains g_;
  LbrBound bound_;
  UncertaintySet set_;
  Mat Pinv_;
};

}  // namespace contrail
