#pragma once
/// @file
/// The interval extension of the closed-loop Jacobian (docs/method.md §10.8):
/// an interval matrix that contains Acl = dF/dx (simulation/closed_loop.hpp) at
/// every point of a box of (time, error state, true-plant parameters). It is
/// what a proof of contraction over a region evaluates: if every matrix of
/// the enclosure satisfies the metric condition, every point of the box does.
///
/// Each part is an interval extension of the same computation the simulator
/// runs (not of an idealised one): the reference over the time interval
/// (Reference::enclose), the controller's input and its exact derivatives
/// (Controller::input_jacobian_interval: CBR's geodesic sum as implemented,
/// with its quadrature), the true plant's model over the parameter box
/// (Model::eval_interval) and its disturbances (Disturbance::add_enclosure),
/// and the solve with the true inertia by interval Cholesky.

#include <memory>
#include <string>

#include "contrail/controllers/controller.hpp"
#include "contrail/core/interval.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/references/reference.hpp"

namespace contrail {

/// Solves N X = Y in place (Y: n x m) for every N in the symmetric interval
/// matrix N (n x n; its lower triangle is read) by interval Cholesky. Returns
/// false when a pivot is not certainly positive (N not certainly SPD over the box).
bool interval_spd_solve(IMat N, IMat& Y);

/// Why the closed loop of this plant, reference and controller has no
/// interval extension (one line naming the missing part), or empty when it has.
/// The reference and the disturbances are tried on a point (t0) interval.
std::string interval_extension_missing(const TruePlant& plant, const Reference& ref, const Controller& controller,
                                       double t0);

/// Encloses Acl over boxes. Not thread-safe (it holds the reference and the
/// disturbances it was given: make one per thread from clones).
class IntervalClosedLoop {
 public:
  /// `plant` gives the model, R and the disturbances; its parameter schedule is
  /// not used (the box gives theta).
  IntervalClosedLoop(const TruePlant& plant, const Reference& ref, const Controller& controller);
  int dof() const { return n_; }
  /// A (2n x 2n, resized) containing Acl(t, [e; ed]) with the true plant's
  /// parameters theta (p intervals), for every t in `t`, e in `e`, ed in `ed`,
  /// theta in `theta`. Returns false when some part cannot be enclosed on
  /// this box (the true or nominal inertia not certainly SPD, an unbounded
  /// enclosure, a part without interval extension).
  bool jacobian(Interval t, const IVec& e, const IVec& ed, const IVec& theta, IMat& A) const;

 private:
  const TruePlant& plant_;
  const Reference& ref_;
  const Controller& ctrl_;
  int n_;
};

}  // namespace contrail
