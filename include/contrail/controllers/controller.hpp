#pragma once
/// @file
/// The controller interface: a const function of the measured state and the
/// reference, with all scratch in a caller-owned workspace. One controller
/// object serves any number of threads, each with its own workspace; the
/// control step does not allocate.

#include <memory>
#include <string>

#include "contrail/core/types.hpp"

namespace contrail {

/// Base of every controller's scratch storage.
struct ControllerWorkspace {
  virtual ~ControllerWorkspace() = default;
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

  /// Convenience (allocates a workspace and the result).
  Vec operator()(double t, CVecRef q, CVecRef qd, CVecRef qr, CVecRef qrd, CVecRef qrdd) const {
    auto ws = make_workspace();
    Vec u(dof());
    compute(t, q, qd, ReferenceSample{qr, qrd, qrdd}, *ws, u);
    return u;
  }
};

}  // namespace contrail
