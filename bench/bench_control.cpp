// One control step of each controller on model A (the paper's cart-pendulum)
// at a state away from the reference, with the paper's gains. The state is
// perturbed slightly every iteration so nothing can be hoisted or cached.

#include <benchmark/benchmark.h>

#include <memory>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/computed_torque.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/models/builtin.hpp"

namespace {

using namespace contrail;

std::shared_ptr<const Plant> paper_plant() {
  Vec theta(4);
  theta << 10.0, 1.0, 1.0, 9.8;
  return std::make_shared<Plant>(std::make_shared<CartPendulum>(), theta);
}

/// Calls `step(q, qd, ref, ws)` once per iteration at the paper's reference at
/// t = 0 and its initial state (e = [2, 1.5]), the state varied slightly per
/// iteration.
template <class Step>
void at_paper_point(benchmark::State& state, const Controller& c, Step&& step) {
  auto ws = c.make_workspace();
  Vec qr(2), qrd(2), qrdd(2), q(2), qd(2);
  qr << 0.0, 0.5;
  qrd << 1.0, 0.0;
  qrdd << 0.0, 1.0;
  q << 2.0, 1.0;
  qd << 0.1, 0.1;
  const ReferenceSample ref{qr, qrd, qrdd};
  double d = 1e-6;
  for (auto _ : state) {
    q[0] += d;
    qd[1] -= d;
    d = -d;
    step(q, qd, ref, *ws);
    benchmark::ClobberMemory();
  }
}

void run_steps(benchmark::State& state, const Controller& c) {
  Vec u(2);
  at_paper_point(state, c, [&](const Vec& q, const Vec& qd, const ReferenceSample& ref, ControllerWorkspace& ws) {
    c.compute(0.0, q, qd, ref, ws, u);
    benchmark::DoNotOptimize(u.data());
  });
}

const Mat kJ = 400.0 * Mat::Identity(2, 2);

void BM_CbrDirectEuler10(benchmark::State& s) {
  const CbrDirect c(paper_plant(), kJ, kJ, 4.0, {10, GeodesicRule::kEuler});
  run_steps(s, c);
}
void BM_CbrDirectMidpoint10(benchmark::State& s) {
  const CbrDirect c(paper_plant(), kJ, kJ, 4.0, {10, GeodesicRule::kMidpoint});
  run_steps(s, c);
}
void BM_CbrDirectRk4_10(benchmark::State& s) {
  const CbrDirect c(paper_plant(), kJ, kJ, 4.0, {10, GeodesicRule::kRk4});
  run_steps(s, c);
}
void BM_CbrDualEuler10(benchmark::State& s) {
  const CbrDual c(paper_plant(), DualMetric{1.0, -0.5, 1.0}, 1.0, 400.0 * Mat::Identity(2, 2), 4.0,
                  {10, GeodesicRule::kEuler});
  run_steps(s, c);
}
void BM_CbrLinear(benchmark::State& s) {
  const CbrLinear c(paper_plant(), kJ, kJ, Mat::Zero(2, 2), 4.0);
  run_steps(s, c);
}
void BM_ComputedTorque(benchmark::State& s) {
  const ComputedTorque c(paper_plant(), 25.0 * Mat::Identity(2, 2), 10.0 * Mat::Identity(2, 2));
  run_steps(s, c);
}

/// The paper scenario's own controllers (built-in default), LBR with its
/// automatic bound rho over the 4 vertices of the uncertainty set at t = 0.
void BM_PaperScenarioController(benchmark::State& s) {
  static const Scenario sc = load_scenario_string(default_scenario_yaml(), "<built-in>");
  run_steps(s, *sc.controllers[static_cast<std::size_t>(s.range(0))].controller);
  s.SetLabel(sc.controllers[static_cast<std::size_t>(s.range(0))].name);
}

/// The controller's part of the closed-loop Jacobian (the run's contraction
/// figures): u and du/dq, du/dqd of the paper scenario's controllers at the
/// same state (CBR: nested forward mode through the geodesic; LBR: forward
/// mode through the law and its vertex bound).
void BM_PaperScenarioInputJacobian(benchmark::State& state) {
  static const Scenario sc = load_scenario_string(default_scenario_yaml(), "<built-in>");
  const Controller& c = *sc.controllers[static_cast<std::size_t>(state.range(0))].controller;
  Vec u(2);
  Mat du_dq(2, 2), du_dqd(2, 2);
  at_paper_point(state, c, [&](const Vec& q, const Vec& qd, const ReferenceSample& ref, ControllerWorkspace& ws) {
    c.input_jacobian(0.0, q, qd, ref, ws, u, du_dq, du_dqd);
    benchmark::DoNotOptimize(du_dq.data());
  });
  state.SetLabel(sc.controllers[static_cast<std::size_t>(state.range(0))].name);
}

BENCHMARK(BM_PaperScenarioController)->Arg(0)->Arg(1);
BENCHMARK(BM_PaperScenarioInputJacobian)->Arg(0)->Arg(1);
BENCHMARK(BM_CbrDirectEuler10);
BENCHMARK(BM_CbrDirectMidpoint10);
BENCHMARK(BM_CbrDirectRk4_10);
BENCHMARK(BM_CbrDualEuler10);
BENCHMARK(BM_CbrLinear);
BENCHMARK(BM_ComputedTorque);

}  // namespace

BENCHMARK_MAIN();
