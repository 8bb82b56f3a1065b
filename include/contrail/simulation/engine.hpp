#pragma once
/// @file
/// A true plant integrated by an external physics engine (MuJoCo,
/// engines/mujoco.hpp) instead of contrail's own integrators: the check that
/// a mistake shared by contrail's controllers and contrail's plant cannot hide.
///
/// An engine is attached to a TruePlant (TruePlant::engine()); simulate()
/// then hands the run to it. The TruePlant keeps contrail's model of the same
/// plant (its parameters theta(t), R and disturbances): the engine takes
/// theta, R and the disturbance from it, and the analyses that need a model of
/// the plant (the closed-loop Jacobian and contraction rates, the inertia
/// ratios) evaluate contrail's model along the engine's trajectory. What the
/// engine adds beyond that model (joint damping, armature, friction loss,
/// joint limits, actuator limits) is therefore unmodelled dynamics, seen by the
/// trajectory and the metrics but not by the rates.
///
/// The loop is sampled-data: the engine steps with a fixed step and the
/// controller's input is held over each step (zero-order hold), or over
/// several steps at a slower simulation.control_rate.

#include <memory>
#include <string>

#include "contrail/simulation/simulate.hpp"

namespace contrail {

/// An external engine that integrates a true plant. Immutable once made and
/// shareable across threads: every run makes its own engine state.
class PlantEngine {
 public:
  virtual ~PlantEngine() = default;
  /// "mujoco".
  virtual std::string name() const = 0;
  /// What it integrates, for summaries and messages (the file, the step, the integrator).
  virtual std::string describe() const = 0;
  /// Throws a usage Error naming the key ("simulation.output_dt: ...") when
  /// the options do not fit the engine (e.g. an output grid or a control
  /// period that is not a multiple of the engine's step).
  virtual void validate(const SimulationOptions& options) const = 0;
  /// Whether the engine itself may clip the input (actuator ranges): the run
  /// then records the applied input beside the commanded one.
  virtual bool limits_input() const { return false; }
  /// Runs the closed loop with this engine as the true plant `plant` (whose
  /// parameters, R and disturbances it applies); same contract as
  /// simulate(), which calls it. The result's `engine` and `engine_stats`
  /// say what the engine adds.
  virtual SimulationResult simulate(const TruePlant& plant, const Reference& ref, const Controller& controller,
                                    CVecRef q0, CVecRef qd0, const SimulationOptions& options,
                                    Observer& observer) const = 0;
};

}  // namespace contrail
