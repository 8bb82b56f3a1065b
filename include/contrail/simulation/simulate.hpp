#pragma once
/// @file
/// Closed-loop simulation of the true plant (5) under a controller tracking a
/// reference. The plant is integrated by fixed-step RK4 or by the adaptive
/// embedded Dormand-Prince 5(4) method (rtol/atol, dense output); the
/// controller is evaluated continuously (inside every right-hand side) or as
/// sampled-data with zero-order hold at a given rate. Output is delivered on a
/// uniform grid to an Observer, so nothing per-sample needs to be stored.

#include <atomic>
#include <functional>
#include <string>

#include "contrail/controllers/controller.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/references/reference.hpp"

namespace contrail {

enum class IntegratorKind {
  kRk4,       ///< classical Runge-Kutta, fixed step `dt`
  kDopri5,    ///< Dormand-Prince 5(4), adaptive (rtol, atol), 4th-order dense output
  kCvodeBdf,  ///< SUNDIALS CVODE, variable-order BDF (stiff), adaptive (rtol, atol)
};
IntegratorKind parse_integrator(const std::string& name);  ///< "rk4" | "dopri5" | "cvode_bdf"
std::string to_string(IntegratorKind kind);

/// How a run ended.
enum class RunStatus {
  kOk,             ///< reached the horizon
  kDiverged,       ///< NaN/Inf or a state beyond `state_bound`
  kInertiaNotSpd,  ///< the true plant's inertia lost positive definiteness
  kStepUnderflow,  ///< the adaptive step fell below its floor (tolerance unattainable)
  kMaxSteps,       ///< more than `max_steps` steps
  kInterrupted,    ///< cancelled from outside (signal)
};
std::string to_string(RunStatus status);

struct SimulationOptions {
  double t0 = 0.0;
  double horizon = 10.0;  ///< simulated time [s], > 0
  /// Default: CVODE's BDF, the fastest at the requested accuracy on the
  /// paper's stiff loop (fast mode near -2000 1/s), measured in
  /// bench/RESULTS.md: 6.5x faster than Dormand-Prince for CBR at rtol 1e-8.
  IntegratorKind integrator = IntegratorKind::kCvodeBdf;
  double dt = 1e-4;  ///< RK4 step [s]
  double rtol = 1e-8, atol = 1e-10;
  double h_max = 0.0;         ///< largest adaptive step [s]; 0: no limit
  double output_dt = 1e-3;    ///< output grid spacing [s]
  double control_rate = 0.0;  ///< sampled-data rate [Hz] (zero-order hold); 0: continuous
  double state_bound = 1e6;   ///< |q_i|, |qd_i| beyond this: diverged
  long max_steps = 100'000'000;
  /// Called now and then with the fraction of the horizon done (may be empty).
  std::function<void(double)> progress;
  /// When set and true, the run stops with status kInterrupted.
  const std::atomic<bool>* cancel = nullptr;
};

/// Throws a usage Error naming the offending option.
void validate(const SimulationOptions& o);

/// One output sample on the uniform grid.
struct Sample {
  double t;
  CVecRef q, qd, qr, qrd, qrdd, u;
};

class Observer {
 public:
  virtual ~Observer() = default;
  virtual void on_sample(const Sample& s) = 0;
};

struct SimulationStats {
  long steps = 0;           ///< accepted integrator steps
  long rejected_steps = 0;  ///< rejected adaptive steps
  long rhs_evaluations = 0;
  long controller_evaluations = 0;
  long output_samples = 0;
  double wall_time_s = 0.0;
};

struct SimulationResult {
  RunStatus status = RunStatus::kOk;
  double t_end = 0.0;   ///< time reached (the failure time if not kOk)
  std::string message;  ///< one line, empty when kOk
  SimulationStats stats;
  bool ok() const { return status == RunStatus::kOk; }
};

/// Runs the closed loop from (q0, qd0) at options.t0 over options.horizon.
/// Not thread-safe per TruePlant/Reference object (they may hold expressions);
/// the controller is only called through its const interface with a private
/// workspace, so one controller may serve simultaneous runs.
SimulationResult simulate(const TruePlant& plant, const Reference& ref, const Controller& controller, CVecRef q0,
                          CVecRef qd0, const SimulationOptions& options, Observer& observer);

}  // namespace contrail
