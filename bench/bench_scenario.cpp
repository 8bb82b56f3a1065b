// The whole paper scenario (spec 9): 10 s of the uncertain cart-pendulum under
// CBR direct (J = P = 400 I, eps = 4, N_g = 10 Euler), with Dormand-Prince at
// rtol 1e-8 / atol 1e-10 and with RK4 at dt = 0.1 ms; with a no-op observer
// and with the MetricsAccumulator (default contraction stride) to show its cost.

#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "contrail/analysis/metrics.hpp"
#include "contrail/controllers/cbr.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "contrail/simulation/simulate.hpp"

namespace {

using namespace contrail;

class NullObserver final : public Observer {
 public:
  void on_sample(const Sample& s) override { benchmark::DoNotOptimize(s.t); }
};

struct Scenario {
  std::shared_ptr<const Model> model = std::make_shared<CartPendulum>();
  std::shared_ptr<const Plant> nominal;
  TruePlant truth;
  SinusoidReference ref;
  CbrDirect ctrl;
  Vec q0, qd0;

  static Vec v2(double a, double b) {
    Vec v(2);
    v << a, b;
    return v;
  }
  static std::shared_ptr<const Plant> make_nominal(const std::shared_ptr<const Model>& m) {
    Vec th(4);
    th << 10.0, 1.0, 1.0, 9.8;
    return std::make_shared<Plant>(m, th);
  }
  static ParameterSchedule true_params() {
    std::vector<ParameterSource> s(4);
    s[0].value = 11.0;
    s[1].value = 1.1;
    s[2].value = 0.9;
    s[3].expr = Expression("9.8 + sin(t)", {"t"}, "true_plant.g");
    return ParameterSchedule(s);
  }
  Scenario()
      : nominal(make_nominal(model)),
        truth(model, Mat::Identity(2, 2), true_params()),
        ref(v2(0.0, 1.5), v2(1.0, 0.0), v2(0.0, -1.0), v2(1.0, 1.0)),
        ctrl(nominal, 400.0 * Mat::Identity(2, 2), 400.0 * Mat::Identity(2, 2), 4.0, {10, GeodesicRule::kEuler}),
        q0(v2(2.0, 1.0)),
        qd0(v2(0.1, 0.1)) {}
};

SimulationOptions options(bool dopri) {
  SimulationOptions o;
  o.horizon = 10.0;
  o.output_dt = 1e-3;
  if (dopri) {
    o.integrator = IntegratorKind::kDopri5;
    o.rtol = 1e-8;
    o.atol = 1e-10;
  } else {
    o.integrator = IntegratorKind::kRk4;
    o.dt = 1e-4;
  }
  return o;
}

void run(benchmark::State& state, bool dopri, bool metrics) {
  Scenario sc;
  const SimulationOptions o = options(dopri);
  SimulationResult res;
  for (auto _ : state) {
    if (metrics) {
      ClosedLoop loop(sc.truth, sc.ref, sc.ctrl);
      MetricsAccumulator acc(2, o.t0, o.horizon, MetricsOptions{}, &loop);
      res = simulate(sc.truth, sc.ref, sc.ctrl, sc.q0, sc.qd0, o, acc);
      benchmark::DoNotOptimize(acc.result().rms_error.data());
    } else {
      NullObserver obs;
      res = simulate(sc.truth, sc.ref, sc.ctrl, sc.q0, sc.qd0, o, obs);
    }
    if (!res.ok()) state.SkipWithError(res.message.c_str());
  }
  state.counters["steps"] = static_cast<double>(res.stats.steps);
  state.counters["rejected"] = static_cast<double>(res.stats.rejected_steps);
  state.counters["rhs_evals"] = static_cast<double>(res.stats.rhs_evaluations);
  state.counters["ctrl_evals"] = static_cast<double>(res.stats.controller_evaluations);
}

void BM_PaperScenarioDopri5(benchmark::State& s) { run(s, true, false); }
void BM_PaperScenarioDopri5Metrics(benchmark::State& s) { run(s, true, true); }
void BM_PaperScenarioRk4(benchmark::State& s) { run(s, false, false); }
void BM_PaperScenarioRk4Metrics(benchmark::State& s) { run(s, false, true); }

BENCHMARK(BM_PaperScenarioDopri5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperScenarioDopri5Metrics)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperScenarioRk4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperScenarioRk4Metrics)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
