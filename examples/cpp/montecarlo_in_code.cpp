// A Monte Carlo study from code: the paper's cart-pendulum under CBR, 200
// plants drawn from M in [10, 12], l in [0.8, 1.0], on 2 threads, the
// steady-state error's worst case and mean printed. Uses contrail::studies
// (and the core below it) only: the problem is C++ objects, no scenario file,
// no YAML; the results arrive one sample at a time through a SampleSink.
#include <cmath>
#include <contrail/controllers/cbr.hpp>
#include <contrail/models/builtin.hpp>
#include <contrail/studies/montecarlo.hpp>
#include <cstdio>

using namespace contrail;

int main() {
  Problem p;
  p.name = "cart_pendulum_in_code";
  p.model = std::make_shared<CartPendulum>();                          // model A (docs/method.md §3.1)
  p.nominal = std::make_shared<Plant>(p.model, Vec{{10, 1, 1, 9.8}});  // M, m, l, g; R = I
  std::vector<ParameterSource> truth(4);
  truth[0].value = 11.0;
  truth[1].value = 1.1;
  truth[2].value = 0.9;
  truth[3].fn = [](double t) { return 9.8 + std::sin(t); };
  p.true_plant_prototype = std::make_shared<TruePlant>(p.model, Mat::Identity(2, 2), ParameterSchedule(truth));
  p.uncertainty = {{"M", 10, 12}, {"l", 0.8, 1.0}};  // what the study draws
  p.reference_prototype = std::make_shared<SinusoidReference>(Vec{{0, 1.5}}, Vec{{1, 0}}, Vec{{0, -1}}, Vec{{1, 1}});
  p.q0 = Vec{{2, 1}};
  p.dq0 = Vec{{0.1, 0.1}};
  p.simulation.horizon = 10.0;
  p.simulation.output_dt = 0.01;
  p.controllers.push_back({"cbr", "cbr_direct",
                           std::make_shared<CbrDirect>(p.nominal, 400 * Mat::Identity(2, 2), 400 * Mat::Identity(2, 2),
                                                       /*eps=*/4.0)});  // Theorem 1, integrated along (24)

  // max_abs_error_1 and _2 are columns 2 and 3 of sample_metric_columns(2).
  struct Worst final : SampleSink {
    double worst = 0.0, sum = 0.0;
    long worst_index = -1, ok = 0;
    void on_sample(const SampleResult& s) override {
      const SampleRun& r = s.runs[0];
      if (!r.ok()) return;
      const double e = std::max(r.metrics[2], r.metrics[3]);
      ++ok;
      sum += e;
      if (e > worst) worst = e, worst_index = s.draw.index;
    }
  } sink;
  MonteCarloStudyOptions o;
  o.samples = 200;
  o.threads = 2;
  o.envelope = false;
  const MonteCarloResult r = run_montecarlo_study(p, o, sink);
  std::printf("%ld of %ld samples ok; steady-state max |e_i|: mean %.4g, worst %.4g (sample %ld, M = %.4g, l = %.4g)\n",
              sink.ok, r.completed, sink.sum / static_cast<double>(sink.ok), sink.worst, sink.worst_index,
              draw_sample(p, o, sink.worst_index).theta[0], draw_sample(p, o, sink.worst_index).theta[2]);
  return sink.ok == r.completed ? 0 : 1;
}
