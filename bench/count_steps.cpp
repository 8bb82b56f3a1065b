// A fixed number of control steps (or exact closed-loop Jacobians), for
// instruction counts under callgrind: unlike timings they do not depend on the
// machine's load. Instructions per step = (I(3 k) - I(k)) / (2 k), which
// removes the start-up (loading, the scenario, workspaces). bench/RESULTS.md.
//
//   valgrind --tool=callgrind --callgrind-out-file=/dev/null build/bench/count_steps MODE K
//
// MODE: cbr_euler, cbr_midpoint, cbr_rk4, cbr_dual, cbr_linear, computed_torque
// (model A with bench_control's gains and state), linearN (CbrDirect, N_g = 10
// Euler, on LinearModel(N)), jacobian (ClosedLoop::jacobian of the paper
// scenario's CBR controller, docs/method.md §10.2).

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/computed_torque.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/simulation/closed_loop.hpp"

namespace {

using namespace contrail;

double jacobians(int k) {
  const Scenario sc = load_scenario_string(default_scenario_yaml(), "<built-in>");
  const TruePlant plant = sc.make_true_plant();
  const auto ref = sc.make_reference();
  ClosedLoop loop(plant, *ref, *sc.controllers[0].controller);
  Mat A(4, 4);
  Vec x = Vec::Constant(4, 0.3);
  double sum = 0.0;
  for (int i = 0; i < k; ++i) {
    x[0] += 1e-6;
    loop.jacobian(0.01 * i, x, A);
    sum += A(2, 0);
  }
  return sum;
}

/// Runs k control steps of MODE; false for an unknown MODE.
bool steps(const std::string& mode, int k, double& sum) {
  std::shared_ptr<const Plant> plant;
  std::unique_ptr<Controller> c;
  int n = 2;
  if (mode.rfind("linear", 0) == 0) {
    n = std::atoi(mode.c_str() + 6);
    if (n < 1) return false;
    Vec th(3 * n);
    for (int i = 0; i < n; ++i) {
      th[i] = 1.0 + 0.1 * i;
      th[n + i] = 0.1;
      th[2 * n + i] = 4.0;
    }
    plant = std::make_shared<Plant>(std::make_shared<LinearModel>(n), th);
    const Mat J = 400.0 * Mat::Identity(n, n);
    c = std::make_unique<CbrDirect>(plant, J, J, 4.0, GeodesicOptions{10, GeodesicRule::kEuler});
  } else {
    Vec theta(4);
    theta << 10.0, 1.0, 1.0, 9.8;
    plant = std::make_shared<Plant>(std::make_shared<CartPendulum>(), theta);
    const Mat J = 400.0 * Mat::Identity(2, 2);
    if (mode == "cbr_euler")
      c = std::make_unique<CbrDirect>(plant, J, J, 4.0, GeodesicOptions{10, GeodesicRule::kEuler});
    if (mode == "cbr_midpoint")
      c = std::make_unique<CbrDirect>(plant, J, J, 4.0, GeodesicOptions{10, GeodesicRule::kMidpoint});
    if (mode == "cbr_rk4") c = std::make_unique<CbrDirect>(plant, J, J, 4.0, GeodesicOptions{10, GeodesicRule::kRk4});
    if (mode == "cbr_dual")
      c = std::make_unique<CbrDual>(plant, DualMetric{1.0, -0.5, 1.0}, 1.0, J, 4.0,
                                    GeodesicOptions{10, GeodesicRule::kEuler});
    if (mode == "cbr_linear") c = std::make_unique<CbrLinear>(plant, J, J, Mat::Zero(2, 2), 4.0);
    if (mode == "computed_torque")
      c = std::make_unique<ComputedTorque>(plant, 25.0 * Mat::Identity(2, 2), 10.0 * Mat::Identity(2, 2));
  }
  if (!c) return false;
  auto ws = c->make_workspace();
  // Model A: bench_control's state (the paper's reference at t = 0, e = [2, 0.5]).
  Vec qr = Vec::Zero(n), qrd = Vec::Constant(n, 1.0), qrdd = Vec::Constant(n, 0.5), q = Vec::Constant(n, 1.0),
      qd = Vec::Constant(n, 0.1), u(n);
  if (n == 2 && mode.rfind("linear", 0) != 0) {
    qr << 0.0, 0.5;
    qrd << 1.0, 0.0;
    qrdd << 0.0, 1.0;
    q << 2.0, 1.0;
  }
  const ReferenceSample ref{qr, qrd, qrdd};
  double d = 1e-6;
  sum = 0.0;
  for (int i = 0; i < k; ++i) {
    q[0] += d;  // vary the state slightly per step, as bench_control does
    qd[n - 1] -= d;
    d = -d;
    c->compute(0.0, q, qd, ref, *ws, u);
    sum += u[0];
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: count_steps MODE K (see the file comment)\n");
    return 2;
  }
  const std::string mode = argv[1];
  const int k = std::atoi(argv[2]);
  double sum = 0.0;
  if (mode == "jacobian") {
    sum = jacobians(k);
  } else if (!steps(mode, k, sum)) {
    std::fprintf(stderr, "count_steps: unknown mode '%s'\n", argv[1]);
    return 2;
  }
  std::printf("%.17g\n", sum);
  return 0;
}
