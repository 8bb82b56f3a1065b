// Numbers as text (issue 17): contrail's format_double_to against the
// std::to_chars it must match, on the values a run's trajectory.csv holds.
//
//   build/bench/bench_format --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// The inputs are the paper scenario's kind of numbers: the 1 ms grid's times,
// and states, errors and inputs of magnitudes 1e-5 to 1e5 with 16-17 digits.
#include <benchmark/benchmark.h>

#include <charconv>
#include <cmath>
#include <random>
#include <vector>

#include "contrail/core/format.hpp"

namespace {

std::vector<double> trajectory_like_values() {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> log_mag(-5.0, 5.0);
  std::vector<double> v(15000);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i % 15 == 0) {
      v[i] = static_cast<double>(i / 15) * 1e-3;  // the output grid's time
    } else {
      const double x = std::pow(10.0, log_mag(rng));
      v[i] = (rng() & 1) != 0 ? x : -x;
    }
  }
  return v;
}

void BM_FormatDouble(benchmark::State& state) {
  const auto values = trajectory_like_values();
  std::vector<char> buf(values.size() * contrail::kMaxDoubleChars);
  for (auto _ : state) {
    char* p = buf.data();
    for (double x : values) p = contrail::format_double_to(p, x);
    benchmark::DoNotOptimize(p);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(values.size()));
}
BENCHMARK(BM_FormatDouble);

void BM_StdToChars(benchmark::State& state) {
  const auto values = trajectory_like_values();
  std::vector<char> buf(values.size() * contrail::kMaxDoubleChars);
  for (auto _ : state) {
    char* p = buf.data();
    for (double x : values) p = std::to_chars(p, p + contrail::kMaxDoubleChars, x).ptr;
    benchmark::DoNotOptimize(p);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(values.size()));
}
BENCHMARK(BM_StdToChars);

}  // namespace

BENCHMARK_MAIN();
