// One idea: track the paper's reference with the direct CBR controller, from
// code instead of a scenario file, and print the error every second.
// Uses the core layer only (contrail::core: models, references, controllers,
// simulation): no scenario file, no YAML, no expressions.
#include <cmath>
#include <contrail/controllers/cbr.hpp>
#include <contrail/models/builtin.hpp>
#include <contrail/models/plant.hpp>
#include <contrail/models/true_plant.hpp>
#include <contrail/references/reference.hpp>
#include <contrail/simulation/simulate.hpp>
#include <cstdio>

using namespace contrail;

int main() {
  auto model = std::make_shared<CartPendulum>();                        // model A (docs/method.md §3.1)
  auto nominal = std::make_shared<Plant>(model, Vec{{10, 1, 1, 9.8}});  // M, m, l, g; R = I
  CbrDirect cbr(nominal, 400 * Mat::Identity(2, 2), 400 * Mat::Identity(2, 2), /*eps=*/4.0,
                GeodesicOptions{10, GeodesicRule::kEuler});  // Theorem 1, integrated along (24)

  // The true plant: other masses and a time-varying gravity.
  std::vector<ParameterSource> truth(4);
  truth[0].value = 11.0;
  truth[1].value = 1.1;
  truth[2].value = 0.9;
  truth[3].fn = [](double t) { return 9.8 + std::sin(t); };  // any callable of t
  const TruePlant plant(model, Mat::Identity(2, 2), ParameterSchedule(truth));

  // qr = [sin t, 1.5 - cos t].
  const SinusoidReference ref(Vec{{0, 1.5}}, Vec{{1, 0}}, Vec{{0, -1}}, Vec{{1, 1}});

  struct Printer final : Observer {
    void on_sample(const Sample& s) override {
      if (std::abs(s.t - std::round(s.t)) < 1e-9)
        std::printf("t = %4.1f s   e = [% .3e, % .3e]   u = [% .3e, % .3e]\n", s.t, s.q[0] - s.qr[0], s.q[1] - s.qr[1],
                    s.u[0], s.u[1]);
    }
  } printer;
  const SimulationResult r = simulate(plant, ref, cbr, Vec{{2, 1}}, Vec{{0.1, 0.1}}, SimulationOptions{}, printer);
  std::printf("%s after %ld steps\n", to_string(r.status).c_str(), r.stats.steps);
  return r.ok() ? 0 : 3;
}
