// Tests of the run metrics (docs/method.md §12) on synthetic sample streams with known answers,
// and of contraction_rate on hand-computed matrices.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "contrail/analysis/metrics.hpp"

namespace contrail {
namespace {

/// Feeds a uniform grid t_k = k dt, k = 0..K, of a 1- or 2-dof stream with
/// e(t) = q - qr given by `err` and u(t) by `inp` into `acc`.
void feed(MetricsAccumulator& acc, int n, double T, double dt, const std::function<Vec(double)>& err,
          const std::function<Vec(double)>& inp) {
  const long K = std::lround(T / dt);
  Vec q(n), zero = Vec::Zero(n), u(n);
  for (long k = 0; k <= K; ++k) {
    const double t = static_cast<double>(k) * dt;
    q = err(t);
    u = inp(t);
    acc.on_sample(Sample{t, view(q), view(zero), view(zero), view(zero), view(zero), view(u)});
  }
}

Vec one(double x) { return Vec::Constant(1, x); }

TEST(Metrics, RmsOfSineOverWholePeriods) {
  // e = A sin(2 pi t) on [t_a, T] = [2, 5]: three whole periods, RMS = A / sqrt(2).
  // The sample mean over N + 1 uniform points (both ends, where sin = 0)
  // equals A^2 / 2 * N / (N + 1) exactly, so allow 1/N relative.
  const double A = 0.3, T = 5.0, dt = 1e-3;
  MetricsOptions o;
  o.t_a = 2.0;
  MetricsAccumulator acc(1, 0.0, T, o);
  feed(
      acc, 1, T, dt, [&](double t) { return one(A * std::sin(2 * M_PI * t)); }, [](double) { return one(0.0); });
  const Metrics m = acc.result();
  const double N = 3.0 / dt;
  EXPECT_NEAR(m.rms_error[0], A / std::sqrt(2.0), A / std::sqrt(2.0) / N);
  EXPECT_DOUBLE_EQ(m.t_a, 2.0);
  EXPECT_EQ(m.samples, std::lround(T / dt) + 1);
}

TEST(Metrics, MaxAbsErrorOnlyInTheWindow) {
  // A spike of 5 before t_a must not count; in the window the peak of
  // -0.7 cos(pi t) is 0.7, attained on the grid at t = 3, 4, 5 (exact).
  const double T = 5.0, dt = 0.01;
  MetricsOptions o;  // t_a = T / 2 by default
  MetricsAccumulator acc(1, 0.0, T, o);
  feed(
      acc, 1, T, dt, [](double t) { return one(std::abs(t - 1.0) < 1e-9 ? 5.0 : -0.7 * std::cos(M_PI * t)); },
      [](double) { return one(0.0); });
  const Metrics m = acc.result();
  EXPECT_DOUBLE_EQ(m.t_a, 2.5);
  EXPECT_NEAR(m.max_abs_error[0], 0.7, 1e-15);
}

TEST(Metrics, SettlingTimeOfDecayingExponential) {
  // ||e||_inf = 2 exp(-t / 0.5) crosses tol = 1e-2 at t* = 0.5 ln(200) = 2.649;
  // the first grid point at which it stays below is within one step after t*.
  const double dt = 1e-3, tau = 0.5, tol = 1e-2;
  MetricsOptions o;
  o.settling_tolerance = tol;
  MetricsAccumulator acc(2, 0.0, 6.0, o);
  feed(
      acc, 2, 6.0, dt,
      [&](double t) {
        Vec e(2);
        e << 2.0 * std::exp(-t / tau), -std::exp(-t / tau);
        return e;
      },
      [](double) { return Vec::Zero(2).eval(); });
  const double tstar = tau * std::log(2.0 / tol);
  const Metrics m = acc.result();
  EXPECT_GE(m.settling_time, tstar - 1e-12);
  EXPECT_LE(m.settling_time, tstar + dt);
}

TEST(Metrics, SettlingTimeIsNanWhenNeverSettled) {
  MetricsAccumulator acc(1, 0.0, 1.0, MetricsOptions{});
  feed(
      acc, 1, 1.0, 0.01, [](double) { return one(1.0); }, [](double) { return one(0.0); });
  EXPECT_TRUE(std::isnan(acc.result().settling_time));
}

TEST(Metrics, TotalVariationOfKnownSignal) {
  // u = 2 sin(2 pi t) on the window [1, 4]: monotone between the extrema,
  // which lie on the grid (dt = 1/1000), so TV = 4 * 2 per period * 3 = 24
  // exactly up to rounding. A jump of 10 before t_a is excluded.
  const double T = 4.0, dt = 1e-3;
  MetricsOptions o;
  o.t_a = 1.0;
  MetricsAccumulator acc(1, 0.0, T, o);
  feed(
      acc, 1, T, dt, [](double) { return one(0.0); },
      [](double t) { return one(t < 0.5 ? 10.0 : 2.0 * std::sin(2 * M_PI * t)); });
  const Metrics m = acc.result();
  EXPECT_NEAR(m.total_variation_input[0], 24.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.peak_abs_input[0], 10.0);
}

TEST(Metrics, ControlEnergyOfConstantInput) {
  // u = [3, 4]: ||u||^2 = 25, integral over [0, 2] = 50 (trapezoid exact).
  MetricsAccumulator acc(2, 0.0, 2.0, MetricsOptions{});
  feed(
      acc, 2, 2.0, 0.01, [](double) { return Vec::Zero(2).eval(); },
      [](double) {
        Vec u(2);
        u << 3.0, 4.0;
        return u;
      });
  EXPECT_NEAR(acc.result().control_energy, 50.0, 1e-11);
  EXPECT_EQ(acc.result().contraction.evaluations, 0);  // no ClosedLoop given
  EXPECT_TRUE(std::isnan(acc.result().contraction.max_spectral_abscissa));
  EXPECT_TRUE(std::isnan(acc.result().contraction.rate));
}

TEST(ContractionRate, DiagonalMatrix) {
  // A + A' = diag(-2, -6): beta = -lambda_max = 2.
  Mat A(2, 2);
  A << -1.0, 0.0, 0.0, -3.0;
  EXPECT_NEAR(contraction_rate(A, Mat()), 2.0, 1e-14);
}

TEST(ContractionRate, WithAndWithoutMetric) {
  Mat A(2, 2);
  A << -1.0, 2.0, 0.0, -3.0;
  // Identity: A + A' = [[-2, 2], [2, -6]], eigenvalues -4 +- 2 sqrt(2).
  EXPECT_NEAR(contraction_rate(A, Mat()), 4.0 - 2.0 * std::sqrt(2.0), 1e-14);
  // M = diag(1, 4): A'M + MA = [[-2, 2], [2, -24]]; M^-1/2 (.) M^-1/2 =
  // [[-2, 1], [1, -6]], eigenvalues -4 +- sqrt(5): beta = 4 - sqrt(5).
  Mat M(2, 2);
  M << 1.0, 0.0, 0.0, 4.0;
  EXPECT_NEAR(contraction_rate(A, M), 4.0 - std::sqrt(5.0), 1e-14);
}

}  // namespace
}  // namespace contrail
