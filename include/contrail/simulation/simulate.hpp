#pragma once
/// @file
/// Closed-loop simulation of the true plant (5) under a controller tracking a
/// reference. The plant is integrated by fixed-step RK4 or by the adaptive
/// embedded Dormand-Prince 5(4) method (rtol/atol, dense output); the
/// controller is evaluated continuously (inside every right-hand side) or as
/// sampled-data with zero-order hold at a given rate. Output is delivered on a
/// uniform grid to an Observer, so nothing per-sample needs to be stored.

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

/// Where a continuous loop's input u at an output sample comes from. The
/// state there is the integrator's dense output (an interpolant between its
/// steps), so no RHS evaluation was made at it.
enum class OutputInput {
  /// The controller, called at the sample's (interpolated) state: one call per
  /// output sample.
  kController,
  /// The integrator's own values: the interpolant's derivative gives qdd, and
  /// u is the input under which the true plant has that acceleration,
  /// R^-1 (N^ qdd + h^ + F^) (TruePlant::input). No controller call; the
  /// interpolant is the one the state comes from, so u is consistent with it
  /// to the integrator's accuracy (see docs/scenario-format.md).
  kDynamics,
};
OutputInput parse_output_input(const std::string& name);  ///< "controller" | "dynamics"
std::string to_string(OutputInput kind);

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
  /// The input at output samples of a continuous loop (a sampled loop records
  /// the held input). The initial sample always calls the controller (unless
  /// state_only).
  OutputInput output_input = OutputInput::kDynamics;
  /// Deliver the state alone at the output samples: Sample::t, q and qd, with
  /// qr, qrd, qrdd and u empty (size 0), so that neither the reference nor the
  /// input is evaluated there. That is the work of an ODE solver's dense output
  /// on a grid (SciPy's solve_ivp with t_eval): the like-for-like measure of
  /// the simulation alone (bench/bench_scenario.cpp, bench/compare_scipy.sh),
  /// and the cheapest way to get a trajectory for an observer of the state.
  /// The integration is the same, so the states are bitwise those of a run
  /// without it. Not a scenario key (a run, a study and the CLI record the
  /// input and the error); an engine plant (simulation/engine.hpp) ignores it.
  bool state_only = false;
  double state_bound = 1e6;  ///< |q_i|, |qd_i| beyond this: diverged
  long max_steps = 100'000'000;
  /// Called now and then with the fraction of the horizon done (may be empty).
  std::function<void(double)> progress;
  /// Polled after every step when set; true stops the run with status
  /// kInterrupted (a study's cancel callback, studies/control.hpp).
  std::function<bool()> cancel;
};

/// The most output rows one run may have: 2^53, up to which a row's index is
/// exact as a double (grid times are t0 + k output_dt).
inline constexpr double kMaxOutputRows = 9007199254740992.0;
/// A run ends once it is within kEndTolerance x max(1, |t0 + horizon|) of its end.
inline constexpr double kEndTolerance = 1e-12;
/// Time steps (output_dt, the RK4 step, h_max, the control period) must be at
/// least kStepResolution x max(1, |t0|, |t0 + horizon|): well above the spacing of
/// doubles there, so that t + step > t along the whole run.
inline constexpr double kStepResolution = 1e-14;

/// Throws a usage Error naming the offending option ("simulation.KEY: ..."):
/// a value out of its range, a horizon too short to resolve at t0, an output
/// grid with more than kMaxOutputRows rows or a spacing below the resolution,
/// more RK4 steps (horizon / dt) or adaptive steps of at most h_max than
/// max_steps. Each message says which key to change.
void validate(const SimulationOptions& o);

/// Rows of the uniform output grid: t0, t0 + output_dt, ... up to the horizon,
/// plus the horizon itself when it is not on the grid. A double: for options
/// not yet validated it may exceed any integer type.
double output_rows(const SimulationOptions& o);
/// The key a message about the size of the output grid names:
/// "simulation.output_dt" or "simulation.horizon", whichever is further (as a
/// ratio) from its default.
std::string output_grid_key(const SimulationOptions& o);

/// One output sample on the uniform grid: views of the simulation's vectors,
/// valid during Observer::on_sample only. With SimulationOptions::state_only
/// only t, q and qd are set (the other vectors are empty).
struct Sample {
  double t;
  CVecMap q, qd, qr, qrd, qrdd;
  CVecMap u;  ///< the commanded input (the controller's)
  /// The input the plant applied (n values) where it may differ from u
  /// (TruePlant::input_may_saturate: input limits, actuator ranges); nullptr: u itself.
  const double* u_applied = nullptr;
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

/// What a run on an external engine (simulation/engine.hpp) adds.
struct EngineRunStats {
  double timestep = 0.0;          ///< the engine's step [s]
  long steps = 0;                 ///< engine steps taken
  long saturated_steps = 0;       ///< steps with an actuator at its control or force limit
  double saturated_time_s = 0.0;  ///< saturated_steps x timestep
  /// The largest ratio |commanded| / limit over the actuators with a limit and
  /// the run (0: none has one; above 1: the input was clipped).
  double max_demand_ratio = 0.0;
  long limit_steps = 0;  ///< steps with a joint-limit constraint active
};

struct SimulationResult {
  RunStatus status = RunStatus::kOk;
  double t_end = 0.0;   ///< time reached (the failure time if not kOk)
  std::string message;  ///< one line, empty when kOk
  SimulationStats stats;
  /// The engine that integrated the plant ("mujoco"), empty for contrail's
  /// own integrators; engine_description: its file, step and integrator.
  std::string engine, engine_description;
  EngineRunStats engine_stats;  ///< when `engine` is set
  bool ok() const { return status == RunStatus::kOk; }
};

/// Runs the closed loop from (q0, qd0) at options.t0 over options.horizon.
/// Not thread-safe per TruePlant/Reference object (they may hold expressions);
/// the controller is only called through its const interface with a private
/// workspace, so one controller may serve simultaneous runs.
SimulationResult simulate(const TruePlant& plant, const Reference& ref, const Controller& controller, CVecRef q0,
                          CVecRef qd0, const SimulationOptions& options, Observer& observer);

}  // namespace contrail
