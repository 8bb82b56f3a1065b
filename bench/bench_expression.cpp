// Scenario expressions: contrail's own evaluator (contrail/expr/expression.hpp)
// against muParser's bytecode on the same sources, one evaluation each.
// The paper scenario's g(t) = 9.8 + sin(t) is evaluated at every right-hand side
// and output sample of `contrail run`.
//
//   build/bench/bench_expression --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>
#include <muParser.h>

#include <numbers>
#include <string>
#include <vector>

#include "contrail/expr/expression.hpp"

namespace {

const std::vector<std::string> kSources = {
    "9.8 + sin(t)",                                       // the paper scenario's g(t)
    "1.5 * (1 + 0.05 * sin(3 * t)) - 0.2 * t^2",          // a parameter schedule
    "(t > 1 ? 0.5 : 0) * sin(2 * pi * t) + exp(-t) * 3",  // a switched disturbance
};

void BM_Contrail(benchmark::State& state) {
  const contrail::Expression e(kSources[static_cast<std::size_t>(state.range(0))], {"t"}, "bench");
  double t = 0.0, sum = 0.0;
  for (auto _ : state) {
    sum += e(t);
    t += 1e-3;
    benchmark::DoNotOptimize(sum);
  }
  state.SetLabel(kSources[static_cast<std::size_t>(state.range(0))]);
}

void BM_MuParser(benchmark::State& state) {
  double t = 0.0, sum = 0.0;
  mu::Parser p;
  p.DefineConst("pi", std::numbers::pi);
  p.DefineConst("e", std::numbers::e);
  p.DefineVar("t", &t);
  p.SetExpr(kSources[static_cast<std::size_t>(state.range(0))]);
  (void)p.Eval();
  for (auto _ : state) {
    sum += p.Eval();
    t += 1e-3;
    benchmark::DoNotOptimize(sum);
  }
  state.SetLabel(kSources[static_cast<std::size_t>(state.range(0))]);
}

BENCHMARK(BM_Contrail)->DenseRange(0, 2);
BENCHMARK(BM_MuParser)->DenseRange(0, 2);

}  // namespace

BENCHMARK_MAIN();
