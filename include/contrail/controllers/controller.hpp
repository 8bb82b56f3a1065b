#pragma once
/// @file
/// The controller interface: a const function of the measured state and the
/// reference, with all scratch in a caller-owned workspace. One controller
/// object serves any number of threads, each with its own workspace; the
/// control step does not allocate.

#include <limits>
#include <memory>
#include <string>
#include <typeinfo>
#include <vector>

#include "contrail/core/error.hpp"
#include "contrail/core/interval.hpp"
#include "contrail/core/types.hpp"

namespace contrail {

/// Base of every controller's scratch storage.
struct ControllerWorkspace {
  virtual ~ControllerWorkspace() = default;
};

/// The workspace `ws` as the controller's own type W. A workspace made by
/// another controller type is a programming error: it throws an internal
/// Error (one type comparison, no allocation) instead of reaching an
/// unchecked static_cast. Every controller's compute() goes through it.
template <class W>
W& workspace_cast(ControllerWorkspace& ws, const char* controller_type) {
  if (typeid(ws) != typeid(W)) [[unlikely]]
    throw Error(ErrorKind::kInternal, std::string(controller_type) + ": compute() was given a workspace made by " +
                                          "another controller type (use this controller's make_workspace())");
  return static_cast<W&>(ws);
}

/// Which of the paper's contraction conditions describe a controller's gain
/// (docs/method.md §10.1).
enum class PaperCondition {
  kNone,    ///< no condition of the paper (LBR, computed torque)
  kDirect,  ///< Theorem 1: (17), in a metric M and rate beta chosen by the analysis
  kDual,    ///< Theorem 2: (22), in the controller's own dual metric W and rate beta
  kLinear,  ///< Theorem 3: the constant gain (25)
};
/// "none" | "theorem1_17" | "theorem2_22" | "theorem3_25".
const char* to_string(PaperCondition c);

/// One named setting of a controller: a number or matrix (scalars are 1 x 1),
/// or a text (a rule or mode name; then `value` is empty).
struct ControllerParameter {
  std::string name;
  Mat value;
  std::string text;
};

/// What a controller is, in data: what the studies, the certificates and the
/// writers ask of it instead of recognising its C++ type.
struct ControllerTraits {
  std::string type;  ///< registry name, equal to Controller::type()
  /// Assumption 2's bound eps the gain was designed for ((16), (21), (25));
  /// NaN when the controller has none.
  double eps = std::numeric_limits<double>::quiet_NaN();
  PaperCondition condition = PaperCondition::kNone;
  /// True when u is the integral of K delta_x along the geodesic (24); then
  /// geodesic_steps (N_g) and geodesic_rule describe the quadrature.
  bool geodesic = false;
  int geodesic_steps = 0;
  std::string geodesic_rule;
  /// kDual: the dual metric W (2n x 2n) and the rate beta of (21)/(22).
  Mat dual_metric;
  double dual_beta = std::numeric_limits<double>::quiet_NaN();
  /// A guaranteed ultimate bound on the controller's own error measure, when
  /// it has one (LBR: on ||beta_s||, docs/method.md §8.3); NaN otherwise.
  double ultimate_bound = std::numeric_limits<double>::quiet_NaN();
  /// The gains and settings, in the scenario file's names.
  std::vector<ControllerParameter> parameters;

  /// The parameter `name`, or nullptr.
  const ControllerParameter* parameter(const std::string& name) const;
  /// The scalar parameter `name`; NaN when absent or not a scalar.
  double scalar(const std::string& name) const;
};

/// Reference sample at time t.
struct ReferenceSample {
  CVecRef qr, qrd, qrdd;
};

class Controller {
 public:
  virtual ~Controller() = default;
  /// Registry name of the controller type, e.g. "cbr_direct".
  virtual std::string type() const = 0;
  virtual int dof() const = 0;
  /// What the controller is: its eps, the paper condition that applies, its
  /// gains (see ControllerTraits). Not for the control loop (it allocates).
  virtual ControllerTraits traits() const = 0;
  /// The incremental gain K(x, u) (n x 2n) of (16), (21) or (25) at (q, qd)
  /// with input u, for controllers that have one (traits().condition !=
  /// kNone); returns false otherwise. Allocates; for analysis and tests.
  virtual bool incremental_gain(CVecRef q, CVecRef qd, CVecRef u, Mat& K) const;
  /// Preallocated scratch for compute(). Not shared between threads.
  virtual std::unique_ptr<ControllerWorkspace> make_workspace() const = 0;
  /// u(t, q, qd) for the reference sample `ref`. n-vectors throughout.
  virtual void compute(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws,
                       VecRef u) const = 0;

  /// u and its derivatives du/dq, du/dqd (n x n each) at (t, q, qd): the
  /// controller's part of the closed-loop Jacobian (docs/method.md §10.2). The default uses
  /// central differences of compute(); controllers override it with exact
  /// derivatives where they can. Returns false if u is not finite.
  virtual bool input_jacobian(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws,
                              VecRef u, MatRef du_dq, MatRef du_dqd) const;

  /// The interval extension of input_jacobian(), for proofs (docs/method.md
  /// §10.8): u and du/de = du/dq, du/ded = du/dqd (n x n) enclosed over every
  /// error e in `e`, ed in `ed` (q = qr + e, qd = qrd + ed) and every reference
  /// value in qr x qrd x qrdd (boxes, n each; the outputs are resized). A
  /// controller may not depend on t otherwise. Allocates. Returns false when
  /// the controller has no interval extension (the default) or its enclosure
  /// failed on this box (e.g. the nominal inertia not certainly SPD).
  virtual bool input_jacobian_interval(const IVec& qr, const IVec& qrd, const IVec& qrdd, const IVec& e, const IVec& ed,
                                       IVec& u, IMat& du_de, IMat& du_ded) const;

  /// Convenience (allocates a workspace and the result).
  Vec operator()(double t, CVecRef q, CVecRef qd, CVecRef qr, CVecRef qrd, CVecRef qrdd) const {
    auto ws = make_workspace();
    Vec u(dof());
    compute(t, q, qd, ReferenceSample{qr, qrd, qrdd}, *ws, u);
    return u;
  }
};

}  // namespace contrail
