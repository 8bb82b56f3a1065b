// The whole paper scenario (docs/method.md §11, the built-in default: 10 s of the
// uncertain cart-pendulum) per controller (CBR direct, LBR) and integrator
// (RK4 at dt = 0.1 ms, Dormand-Prince and CVODE BDF at rtol 1e-6 and 1e-8,
// atol = rtol / 100), with a no-op observer: the simulation alone. Counters:
// steps, evaluations, and the accuracy actually reached, err = max |e(t) -
// e_ref(t)| over t = 1, 2, 3, 5 s against Dormand-Prince at rtol 1e-12, so the
// integrators are compared at equal accuracy. A last case adds the run's
// metrics (exact closed-loop Jacobian every 10 ms) to show their cost. The
// cases with a last argument of 2 deliver the state alone on the output grid
// into one array (SimulationOptions::state_only): the work SciPy's solve_ivp
// does for t_eval, the like-for-like row of bench/compare_scipy.sh.

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "contrail/analysis/metrics.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "contrail/simulation/simulate.hpp"

namespace {

using namespace contrail;

/// Keeps e(t) at the check times 1, 2, 3, 5 s.
class Probe final : public Observer {
 public:
  void on_sample(const Sample& s) override {
    for (double tc : {1.0, 2.0, 3.0, 5.0})
      if (std::abs(s.t - tc) < 1e-9) e[tc] = s.q - s.qr;
  }
  std::map<double, Vec> e;
};

const Scenario& paper() {
  static const Scenario s = load_scenario_string(default_scenario_yaml(), "<built-in>");
  return s;
}

SimulationOptions options(int integrator, int rtol_exp) {
  SimulationOptions o = paper().simulation;
  o.integrator =
      integrator == 0 ? IntegratorKind::kRk4 : (integrator == 1 ? IntegratorKind::kDopri5 : IntegratorKind::kCvodeBdf);
  o.dt = 1e-4;
  o.rtol = std::pow(10.0, -rtol_exp);
  o.atol = o.rtol * 1e-2;
  return o;
}

Probe probe(int controller, const SimulationOptions& o) {
  const Scenario& sc = paper();
  const TruePlant plant = sc.make_true_plant();
  const auto ref = sc.make_reference();
  Probe p;
  simulate(plant, *ref, *sc.controllers[static_cast<std::size_t>(controller)].controller, sc.q0, sc.dq0, o, p);
  return p;
}

double accuracy(int controller, const SimulationOptions& o) {
  static std::map<int, Probe> refs;
  if (!refs.count(controller)) {
    SimulationOptions r = options(1, 12);
    refs[controller] = probe(controller, r);
  }
  SimulationOptions with_error = o;
  with_error.state_only = false;  // the same states; the probe reads the reference too
  const Probe got = probe(controller, with_error);
  double err = 0.0;
  for (const auto& [t, e] : refs[controller].e) err = std::max(err, (got.e.at(t) - e).cwiseAbs().maxCoeff());
  return err;
}

class NullObserver final : public Observer {
 public:
  void on_sample(const Sample& s) override { benchmark::DoNotOptimize(s.t); }
};

/// The state on the output grid, written into one array allocated for the run
/// (row k: t, q, qd): what SciPy's solve_ivp returns for t_eval, for the
/// like-for-like case.
class StateGrid final : public Observer {
 public:
  StateGrid(long rows, int n) : n_(n), data_(static_cast<std::size_t>(rows * (1 + 2 * n))) {}
  void on_sample(const Sample& s) override {
    double* p = data_.data() + static_cast<std::size_t>(row_++ * (1 + 2 * n_));
    *p++ = s.t;
    for (int i = 0; i < n_; ++i) *p++ = s.q[i];
    for (int i = 0; i < n_; ++i) *p++ = s.qd[i];
  }
  const double* data() const { return data_.data(); }

 private:
  int n_;
  long row_ = 0;
  std::vector<double> data_;
};

/// Args: controller (0 cbr, 1 lbr), integrator (0 rk4, 1 dopri5, 2 cvode_bdf), -log10 rtol, metrics (0/1),
/// the output samples (0: with the input from the integrator's values, dynamics; 1: the input from a
/// controller call each; 2: the state alone, SimulationOptions::state_only, into a StateGrid: the work
/// of SciPy's solve_ivp with t_eval, bench/compare_scipy.sh).
void BM_PaperScenario(benchmark::State& state) {
  const int controller = static_cast<int>(state.range(0));
  SimulationOptions o = options(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  const bool with_metrics = state.range(3) != 0;
  if (state.range(4) == 1) o.output_input = OutputInput::kController;
  o.state_only = state.range(4) == 2;
  const Scenario& sc = paper();
  const Controller& ctrl = *sc.controllers[static_cast<std::size_t>(controller)].controller;
  // The plant and the reference are built once, as bench/scipy_baseline.py
  // defines its functions before it times solve_ivp (both are immutable).
  const TruePlant plant = sc.make_true_plant();
  const auto ref = sc.make_reference();
  SimulationResult res;
  for (auto _ : state) {
    if (with_metrics) {
      ClosedLoop loop(plant, *ref, ctrl);
      MetricsAccumulator acc(2, o.t0, o.horizon, sc.metrics, &loop);
      res = simulate(plant, *ref, ctrl, sc.q0, sc.dq0, o, acc);
      benchmark::DoNotOptimize(acc.result().rms_error.data());
    } else if (o.state_only) {
      // A new array each time, as solve_ivp allocates its own.
      StateGrid grid(static_cast<long>(output_rows(o)), static_cast<int>(sc.q0.size()));
      res = simulate(plant, *ref, ctrl, sc.q0, sc.dq0, o, grid);
      benchmark::DoNotOptimize(grid.data());
    } else {
      NullObserver obs;
      res = simulate(plant, *ref, ctrl, sc.q0, sc.dq0, o, obs);
    }
    if (!res.ok()) state.SkipWithError(res.message.c_str());
  }
  state.SetLabel(sc.controllers[static_cast<std::size_t>(controller)].name + " " + to_string(o.integrator) +
                 (o.integrator == IntegratorKind::kRk4 ? " dt 1e-4" : " rtol 1e-" + std::to_string(state.range(2))) +
                 (with_metrics ? " +metrics" : "") +
                 (o.state_only ? std::string(" state only") : " u:" + to_string(o.output_input)));
  state.counters["steps"] = static_cast<double>(res.stats.steps);
  state.counters["rhs_evals"] = static_cast<double>(res.stats.rhs_evaluations);
  state.counters["ctrl_evals"] = static_cast<double>(res.stats.controller_evaluations);
  state.counters["err"] = accuracy(controller, o);
}

void Cases(benchmark::internal::Benchmark* b) {
  for (int c : {0, 1}) {
    b->Args({c, 0, 8, 0, 0});
    for (int integ : {1, 2})
      for (int r : {6, 8}) b->Args({c, integ, r, 0, 0});
    b->Args({c, 2, 8, 0, 1});  // u at the output samples from controller calls (simulation.output_input)
    b->Args({c, 2, 8, 0, 2});  // the state alone on the grid (SimulationOptions::state_only)
  }
  b->Args({0, 2, 8, 1, 0});
  b->Args({0, 1, 8, 1, 0});
}

BENCHMARK(BM_PaperScenario)->Apply(Cases)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
