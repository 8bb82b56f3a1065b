#include "contrail/studies/montecarlo.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>

#include "contrail/core/error.hpp"
#include "contrail/studies/random.hpp"
#include "contrail/studies/run.hpp"
#include "studies/workers.hpp"

namespace contrail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Observer collecting one run's e(t) at the envelope's grid.
class EnvelopeProbe final : public Observer {
 public:
  explicit EnvelopeProbe(const ErrorEnvelope& shape) : env_(shape) {}
  void on_sample(const Sample& s) override {
    while (k_ < env_.t.size() && env_.t[k_] < s.t - 1e-9) ++k_;
    if (k_ < env_.t.size() && std::abs(env_.t[k_] - s.t) < 1e-9) {
      const Vec e = s.q - s.qr;
      env_.lo[k_] = env_.lo[k_].cwiseMin(e);
      env_.hi[k_] = env_.hi[k_].cwiseMax(e);
    }
  }
  const ErrorEnvelope& envelope() const { return env_; }

 private:
  ErrorEnvelope env_;
  std::size_t k_ = 0;
};

}  // namespace

std::string to_string(Distribution d) { return d == Distribution::kUniform ? "uniform" : "truncated_normal"; }

void ErrorEnvelope::init(double t0, double horizon, int n) {
  const long k = static_cast<long>(std::floor(horizon / 0.01 + 1e-9));
  for (long i = 0; i <= k; ++i) t.push_back(t0 + 0.01 * static_cast<double>(i));
  lo.assign(t.size(), Vec::Constant(n, std::numeric_limits<double>::infinity()));
  hi.assign(t.size(), Vec::Constant(n, -std::numeric_limits<double>::infinity()));
}

void ErrorEnvelope::merge(const ErrorEnvelope& o) {
  for (std::size_t k = 0; k < t.size(); ++k) {
    lo[k] = lo[k].cwiseMin(o.lo[k]);
    hi[k] = hi[k].cwiseMax(o.hi[k]);
  }
}

std::vector<std::string> sample_metric_columns(int n) {
  std::vector<std::string> c;
  for (const char* m : {"rms_error", "max_abs_error", "peak_abs_input", "total_variation_input"})
    for (int i = 1; i <= n; ++i) c.push_back(std::string(m) + "_" + std::to_string(i));
  for (const char* m : {"settling_time", "control_energy", "max_spectral_abscissa", "contraction_rate"})
    c.emplace_back(m);
  for (int i = 1; i <= n; ++i) c.push_back("saturated_time_" + std::to_string(i));
  return c;
}

std::vector<double> sample_metric_values(const Metrics& m, int n) {
  std::vector<double> v;
  for (const Vec* x : {&m.rms_error, &m.max_abs_error, &m.peak_abs_input, &m.total_variation_input})
    for (int i = 0; i < n; ++i) v.push_back(x->size() > i ? (*x)[i] : kNaN);
  v.push_back(m.settling_time);
  v.push_back(m.control_energy);
  v.push_back(m.contraction.max_spectral_abscissa);
  v.push_back(m.contraction.rate);
  for (int i = 0; i < n; ++i) v.push_back(m.saturated_time.size() > i ? m.saturated_time[i] : kNaN);
  return v;
}

void validate(const MonteCarloStudyOptions& o, const Problem& p) {
  const int n = p.model->dof();
  if (o.samples < 1) throw_usage("montecarlo: samples must be >= 1 (got " + std::to_string(o.samples) + ")");
  if (o.threads < 1) throw_usage("montecarlo: threads must be >= 1 (got " + std::to_string(o.threads) + ")");
  if (p.ranged_parameters().empty())
    throw_usage("montecarlo: the problem declares no uncertain parameter with a range lo < hi");
  if (o.first < 0 || o.first >= o.samples)
    throw_usage("montecarlo: first must be in [0, " + std::to_string(o.samples - 1) + "] (got " +
                std::to_string(o.first) + ")");
  for (const Vec* v : {&o.q0_spread, &o.dq0_spread})
    if (v->size() != 0 && v->size() != n)
      throw_usage("montecarlo: initial-state spread: expected " + std::to_string(n) + " values");
  if (o.distribution == Distribution::kTruncatedNormal && !(o.sigma_fraction > 0.0))
    throw_usage("montecarlo: sigma_fraction must be > 0");
}

SampleDraw draw_sample(const Problem& p, const MonteCarloStudyOptions& o, long index) {
  SampleDraw d;
  d.index = index;
  d.state = stream_state(o.seed, static_cast<std::uint64_t>(index));
  RandomStream rng(d.state);
  d.theta = p.true_plant_prototype->schedule().at(p.simulation.t0);
  for (const auto& u : p.uncertainty)  // declared constants: their declared value (see sample_problem)
    if (!u.fn && !u.is_range()) d.theta[p.model->parameter_index(u.name)] = u.lo;
  for (const auto& [i, u] : p.ranged_parameters()) {
    double v;
    if (o.distribution == Distribution::kUniform) {
      v = u->lo + (u->hi - u->lo) * rng.uniform();
    } else {
      const double mid = 0.5 * (u->lo + u->hi), sd = o.sigma_fraction * (u->hi - u->lo);
      do {
        v = mid + sd * rng.normal();
      } while (v < u->lo || v > u->hi);  // truncation by rejection (same stream: deterministic)
    }
    d.theta[i] = v;
  }
  d.q0 = p.q0;
  d.dq0 = p.dq0;
  for (Eigen::Index i = 0; i < o.q0_spread.size(); ++i) d.q0[i] += o.q0_spread[i] * (2.0 * rng.uniform() - 1.0);
  for (Eigen::Index i = 0; i < o.dq0_spread.size(); ++i) d.dq0[i] += o.dq0_spread[i] * (2.0 * rng.uniform() - 1.0);
  return d;
}

Problem sample_problem(const Problem& p, const SampleDraw& d) {
  Problem out = p;
  const TruePlant& proto = *p.true_plant_prototype;
  std::vector<ParameterSource> src = proto.schedule().sources();
  // The declared set says what the plants are: ranged parameters take the
  // draw, declared constants and functions of t their declared value
  // (undeclared ones stay the true plant's).
  for (const auto& u : p.uncertainty) {
    const int i = p.model->parameter_index(u.name);
    ParameterSource& s = src[static_cast<std::size_t>(i)];
    if (u.fn) {
      s.fn = u.fn;
    } else {
      s.fn = nullptr;
      s.value = u.is_range() ? d.theta[i] : u.lo;
    }
  }
  std::vector<std::unique_ptr<Disturbance>> dist;
  for (const auto& x : proto.disturbances()) dist.push_back(x->clone());
  auto plant = std::make_shared<TruePlant>(proto.model_ptr(), proto.R(), ParameterSchedule(std::move(src)),
                                           std::move(dist), proto.engine());
  plant->set_input_limits(proto.input_limits(), proto.input_rate_limits());
  out.true_plant_prototype = plant;
  out.q0 = d.q0;
  out.dq0 = d.dq0;
  return out;
}

MonteCarloResult run_montecarlo_study(const Problem& p, const MonteCarloStudyOptions& o, SampleSink& sink,
                                      const StudyControl& control) {
  validate(o, p);
  const int n = p.model->dof();
  const std::size_t controllers = p.controllers.size();
  MonteCarloResult res;
  res.first = o.first;
  res.last = o.count < 0 ? o.samples : std::min(o.samples, o.first + o.count);
  res.requested = res.last - res.first;
  ErrorEnvelope shape;
  if (o.envelope) shape.init(p.simulation.t0, p.simulation.horizon, n);

  std::mutex mu;
  std::map<long, SampleResult> pending;
  long next_deliver = o.first;
  std::atomic<long> next_index{o.first};
  std::vector<std::vector<ErrorEnvelope>> envelopes(static_cast<std::size_t>(o.threads),
                                                    std::vector<ErrorEnvelope>(controllers, shape));
  const auto start = std::chrono::steady_clock::now();
  std::exception_ptr failure;
  // One metric per controller for every sample's contraction_rate (comparable
  // across samples): the problem's metrics.metric, else the one synthesised
  // along the problem's own run (the true plant as declared).
  std::vector<Mat> metrics_of(controllers);
  if (p.metrics.contraction_stride > 0 && p.metrics.metric.size() == 0 && p.metrics.synthesize_metric) {
    for (std::size_t c = 0; c < controllers; ++c) {
      if (control.cancelled()) break;
      RunStudyOptions ro;
      ro.record = false;
      ro.control.cancel = control.cancel;
      metrics_of[c] = run_controller(p, p.controllers[c], ro).summary.metrics.contraction.metric;
    }
    res.metrics = metrics_of;
  }

  auto worker = [&](int tid) {
    try {
      for (;;) {
        if (control.cancelled()) return;
        const long k = next_index.fetch_add(1);
        if (k >= res.last) return;
        SampleResult r;
        r.draw = draw_sample(p, o, k);
        const Problem pk = sample_problem(p, r.draw);
        for (std::size_t c = 0; c < controllers; ++c) {
          RunStudyOptions ro;
          ro.record = false;
          ro.control.cancel = control.cancel;
          ro.contraction_metric = metrics_of[c];
          EnvelopeProbe probe(shape);
          const ControllerRun run = run_controller(pk, pk.controllers[c], ro, o.envelope ? &probe : nullptr);
          if (run.summary.result.status == RunStatus::kInterrupted) return;  // not a result: dropped
          SampleRun sr;
          sr.status = run.summary.result.status;
          sr.t_end = run.summary.result.t_end;
          sr.metrics = sample_metric_values(run.summary.metrics, n);
          if (sr.ok() && o.envelope) envelopes[static_cast<std::size_t>(tid)][c].merge(probe.envelope());
          r.runs.push_back(std::move(sr));
        }
        std::lock_guard<std::mutex> lock(mu);
        if (failure) return;
        pending.emplace(k, std::move(r));
        // Deliver every finished sample whose predecessors are all delivered.
        const long before = res.completed;
        for (auto it = pending.find(next_deliver); it != pending.end(); it = pending.find(next_deliver)) {
          sink.on_sample(it->second);
          pending.erase(it);
          ++next_deliver;
          ++res.completed;
        }
        if (res.completed == before) continue;  // waiting for an earlier sample
        StudyProgress prog;
        prog.study = "montecarlo";
        prog.done = res.completed;
        prog.total = res.requested;
        prog.fraction = static_cast<double>(res.completed) / static_cast<double>(std::max<long>(1, res.requested));
        prog.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        control.report(prog);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
      next_index = res.last;  // the others stop after their current sample
    }
  };
  detail::run_workers(o.threads, worker);
  if (failure) std::rethrow_exception(failure);

  res.partial = res.completed < res.requested;
  if (o.envelope) {
    res.envelopes.assign(controllers, shape);
    for (const auto& per_thread : envelopes)
      for (std::size_t c = 0; c < controllers; ++c) res.envelopes[c].merge(per_thread[c]);
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace contrail
