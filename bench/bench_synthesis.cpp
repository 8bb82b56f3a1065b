// Metric synthesis (contraction/synthesis.hpp) with the built-in small SDP
// solver first (DSDP as its fallback) against DSDP alone (dsdp_only), on a
// fixed set of random problems per size m (the closed-loop dimension 2n): a
// stable m x m matrix, shifted so that its spectral abscissa is between -0.2
// and -0.7, perturbed into 12 samples. Counters: SDP solves, DSDP's share, and
// the rate found (the same to the bisection tolerance for both solvers; the
// agreement itself is asserted by MetricSynthesis.TheBuiltInSolverAgreesWithDsdp).
// And the symmetric 4 x 4 eigenvalues under all of it (core/sym4_eigen.hpp:
// Jacobi rotations) against Eigen's fixed-size solver, on 1024 random
// matrices: the closed-loop rates, the synthesis checks and the interior-point
// steps of two degrees of freedom solve these.

#include <benchmark/benchmark.h>

#include <Eigen/Eigenvalues>
#include <random>
#include <vector>

#include "contrail/contraction/synthesis.hpp"
#include "core/real4_eigen.hpp"
#include "core/sym4_eigen.hpp"

namespace {

using namespace contrail;

std::vector<std::vector<Mat>> problems(int m) {
  std::mt19937 gen(static_cast<unsigned>(1000 + m));
  std::normal_distribution<double> nd;
  std::vector<std::vector<Mat>> out;
  for (int p = 0; p < 4; ++p) {
    Mat A0(m, m);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) A0(i, j) = nd(gen);
    Eigen::EigenSolver<Mat> es(A0, false);
    A0 -= (es.eigenvalues().real().maxCoeff() + 0.2 + 0.5 * std::abs(nd(gen))) * Mat::Identity(m, m);
    std::vector<Mat> A;
    for (int k = 0; k < 12; ++k) {
      Mat P(m, m);
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < m; ++j) P(i, j) = 0.1 * nd(gen);
      A.push_back(A0 + P);
    }
    out.push_back(std::move(A));
  }
  return out;
}

/// Args: m, solver (0: built-in first, 1: DSDP alone).
void BM_Synthesis(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  MetricSynthesisOptions o;
  o.dsdp_only = state.range(1) != 0;
  const auto set = problems(m);
  int calls = 0, dsdp = 0;
  double beta = 0.0;
  for (auto _ : state) {
    calls = dsdp = 0;
    beta = 0.0;
    for (const auto& A : set) {
      const MetricSynthesisResult r = synthesize_metric(A, o);
      calls += r.solver_calls;
      dsdp += r.dsdp_calls;
      beta += r.beta;
    }
    benchmark::DoNotOptimize(beta);
  }
  state.SetLabel(std::string(o.dsdp_only ? "DSDP alone" : "built-in, DSDP fallback") + ", " +
                 std::to_string(set.size()) + " problems");
  state.counters["solves"] = calls;
  state.counters["dsdp_solves"] = dsdp;
  state.counters["sum_beta"] = beta;
}

BENCHMARK(BM_Synthesis)
    ->ArgsProduct({{2, 4, 8, 12}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

std::vector<Eigen::Matrix4d> symmetric_4x4(int count) {
  std::mt19937 gen(4);
  std::normal_distribution<double> nd;
  std::vector<Eigen::Matrix4d> out(static_cast<std::size_t>(count));
  for (auto& s : out) {
    Eigen::Matrix4d a;
    for (int i = 0; i < 16; ++i) a.data()[i] = nd(gen);
    s = a + a.transpose();
  }
  return out;
}

/// Times `ours` (state.range(0) == 0) or `eigens` (1) over every matrix of
/// `set`, each returning a number that is summed (so nothing is optimised away).
template <class Ours, class Eigens>
void time_solvers(benchmark::State& state, const std::vector<Eigen::Matrix4d>& set, Ours ours, Eigens eigens,
                  const char* our_label, const char* eigen_label) {
  const bool eigen = state.range(0) != 0;
  double sum = 0.0;
  for (auto _ : state) {
    for (const auto& m : set) sum += eigen ? eigens(m) : ours(m);
    benchmark::DoNotOptimize(sum);
  }
  state.SetLabel(eigen ? eigen_label : our_label);
  state.SetItemsProcessed(state.iterations() * static_cast<long>(set.size()));
}

/// Arg: 0 Jacobi rotations (core/sym4_eigen.hpp), 1 Eigen's SelfAdjointEigenSolver<Matrix4d>.
void BM_Sym4Eigenvalues(benchmark::State& state) {
  time_solvers(
      state, symmetric_4x4(1024),
      [](const Eigen::Matrix4d& S) {
        Eigen::Vector4d ev;
        contrail::detail::sym4_eigenvalues(S, ev);
        return ev(3);
      },
      [](const Eigen::Matrix4d& S) {
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(S, Eigen::EigenvaluesOnly);
        return es.eigenvalues()(3);
      },
      "Jacobi rotations", "Eigen SelfAdjointEigenSolver");
}

BENCHMARK(BM_Sym4Eigenvalues)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// General 4 x 4 matrices, half Gaussian, half of a closed loop's shape
/// [0 I; -Kp -Kd] with perturbed gains (real and complex eigenvalue pairs).
std::vector<Eigen::Matrix4d> general_4x4(int count) {
  std::mt19937 gen(7);
  std::normal_distribution<double> nd;
  std::vector<Eigen::Matrix4d> out(static_cast<std::size_t>(count));
  for (std::size_t k = 0; k < out.size(); ++k) {
    Eigen::Matrix4d& a = out[k];
    if (k % 2 == 0) {
      for (int i = 0; i < 16; ++i) a.data()[i] = nd(gen);
    } else {
      a.setZero();
      a.topRightCorner<2, 2>().setIdentity();
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
          a(2 + i, j) = (i == j ? -40.0 : 0.0) + 5.0 * nd(gen);
          a(2 + i, 2 + j) = (i == j ? -12.0 : 0.0) + 2.0 * nd(gen);
        }
    }
  }
  return out;
}

/// Arg: 0 Hessenberg and Francis steps (core/real4_eigen.hpp), 1 Eigen's
/// EigenSolver<Matrix4d> without eigenvectors, as spectral_abscissa used it.
void BM_Real4Eigenvalues(benchmark::State& state) {
  time_solvers(
      state, general_4x4(1024),
      [](const Eigen::Matrix4d& A) {
        Eigen::Vector4d re = Eigen::Vector4d::Zero(), im;
        return contrail::detail::real4_eigenvalues(A, re, im) ? re.maxCoeff() : 0.0;
      },
      [](const Eigen::Matrix4d& A) {
        const Eigen::EigenSolver<Eigen::Matrix4d> es(A, false);
        return es.eigenvalues().real().maxCoeff();
      },
      "Hessenberg + Francis steps", "Eigen EigenSolver");
}

BENCHMARK(BM_Real4Eigenvalues)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
