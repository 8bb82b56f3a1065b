#include "contrail/studies/montecarlo.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>

#include "contrail/core/error.hpp"
#include "contrail/studies/random.hpp"
#include "contrail/studies/run.hpp"
#include "studies/items.hpp"
#include "studies/workers.hpp"

namespace contrail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Observer collecting one run's e(t) at the envelope's grid: trace[k n + i]
/// is e_i at grid time k (NaN where the run did not reach it).
class EnvelopeProbe final : public Observer {
 public:
  EnvelopeProbe(const std::vector<double>& grid, int n)
      : grid_(grid), n_(n), trace_(grid.size() * static_cast<std::size_t>(n), kNaN) {}
  void on_sample(const Sample& s) override {
    while (k_ < grid_.size() && grid_[k_] < s.t - 1e-9) ++k_;
    if (k_ < grid_.size() && std::abs(grid_[k_] - s.t) < 1e-9)
      for (int i = 0; i < n_; ++i)
        trace_[k_ * static_cast<std::size_t>(n_) + static_cast<std::size_t>(i)] = s.q[i] - s.qr[i];
  }
  const std::vector<double>& trace() const { return trace_; }

 private:
  const std::vector<double>& grid_;
  int n_;
  std::vector<double> trace_;
  std::size_t k_ = 0;
};

/// Merges one run's trace (EnvelopeProbe) into an envelope.
void merge_trace(ErrorEnvelope& env, const std::vector<double>& trace) {
  const std::size_t n = env.lo.empty() ? 0 : static_cast<std::size_t>(env.lo[0].size());
  for (std::size_t k = 0; k < env.t.size() && (k + 1) * n <= trace.size(); ++k)
    for (std::size_t i = 0; i < n; ++i) {
      const double e = trace[k * n + i];
      if (std::isnan(e)) continue;
      const auto ii = static_cast<Eigen::Index>(i);
      env.lo[k][ii] = std::min(env.lo[k][ii], e);
      env.hi[k][ii] = std::max(env.hi[k][ii], e);
    }
}

/// A finished sample as bytes (and back): the draw, then per controller the
/// status, t_end, metrics and (with the envelope) the error trace.
void write_sample(const SampleResult& r, const std::vector<std::vector<double>>& traces, std::string* out) {
  detail::ByteWriter w(out);
  w.put<std::int64_t>(r.draw.index);
  w.put<std::uint64_t>(r.draw.state);
  w.put_vec(r.draw.theta);
  w.put_vec(r.draw.q0);
  w.put_vec(r.draw.dq0);
  w.put<std::uint64_t>(r.runs.size());
  for (std::size_t c = 0; c < r.runs.size(); ++c) {
    w.put<std::int32_t>(static_cast<std::int32_t>(r.runs[c].status));
    w.put<double>(r.runs[c].t_end);
    w.put_doubles(r.runs[c].metrics);
    w.put_doubles(c < traces.size() ? traces[c] : std::vector<double>());
  }
}

SampleResult read_sample(const std::string& bytes, std::vector<std::vector<double>>* traces) {
  detail::ByteReader in(bytes);
  SampleResult r;
  r.draw.index = static_cast<long>(in.get<std::int64_t>());
  r.draw.state = in.get<std::uint64_t>();
  r.draw.theta = in.get_vec();
  r.draw.q0 = in.get_vec();
  r.draw.dq0 = in.get_vec();
  const auto runs = in.get<std::uint64_t>();
  traces->clear();
  for (std::uint64_t c = 0; c < runs; ++c) {
    SampleRun run;
    run.status = static_cast<RunStatus>(in.get<std::int32_t>());
    run.t_end = in.get<double>();
    run.metrics = in.get_doubles();
    traces->push_back(in.get_doubles());
    r.runs.push_back(std::move(run));
  }
  return r;
}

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
  StudyComm* comm = o.comm && o.comm->size() > 1 ? o.comm : nullptr;
  const bool coordinator = !comm || comm->rank() == 0;
  MonteCarloResult res;
  res.coordinator = coordinator;
  res.first = o.first;
  res.last = o.count < 0 ? o.samples : std::min(o.samples, o.first + o.count);
  res.requested = res.last - res.first;
  ErrorEnvelope shape;
  if (o.envelope) shape.init(p.simulation.t0, p.simulation.horizon, n);
  std::vector<ErrorEnvelope> envelopes(controllers, shape);
  if (o.envelope && !o.completed_envelopes.empty()) {
    if (o.completed_envelopes.size() != controllers)
      throw_usage("montecarlo: the completed samples' envelopes do not belong to this study");
    for (std::size_t c = 0; c < controllers; ++c) {
      if (o.completed_envelopes[c].t.size() != shape.t.size())
        throw_usage("montecarlo: the completed samples' envelopes do not belong to this study");
      envelopes[c].merge(o.completed_envelopes[c]);
    }
  }
  const auto start = std::chrono::steady_clock::now();
  // One metric per controller for every sample's contraction_rate (comparable
  // across samples): the problem's metrics.metric, else the one synthesised
  // along the problem's own run (the true plant as declared), by rank 0 and
  // sent to the others.
  std::vector<Mat> metrics_of(controllers);
  if (p.metrics.contraction_stride > 0 && p.metrics.metric.size() == 0 && p.metrics.synthesize_metric) {
    // Controller c's metric on rank c % ranks, each rank's on its threads;
    // then every rank gets all of them from rank 0.
    const int ranks = comm ? comm->size() : 1, rank = comm ? comm->rank() : 0;
    std::vector<std::size_t> mine;
    for (std::size_t c = static_cast<std::size_t>(rank); c < controllers; c += static_cast<std::size_t>(ranks))
      mine.push_back(c);
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex mu;
    detail::run_workers(
        static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(o.threads), mine.size())), [&](int) {
          for (std::size_t k = next++; k < mine.size() && !control.cancelled(); k = next++) {
            try {
              RunStudyOptions ro;
              ro.record = false;
              ro.control.cancel = control.cancel;
              metrics_of[mine[k]] = run_controller(p, p.controllers[mine[k]], ro).summary.metrics.contraction.metric;
            } catch (...) {
              std::lock_guard<std::mutex> lock(mu);
              if (!failure) failure = std::current_exception();
            }
          }
        });
    if (failure && !comm) std::rethrow_exception(failure);
    if (comm) {
      // A failure here is this rank's: it joins the exchange without a metric
      // (the study then reports the runs' own errors), so no rank waits for it.
      std::string bytes;
      for (std::size_t c : mine) {
        detail::ByteWriter w(&bytes);
        w.put<std::uint64_t>(c);
        w.put_mat(metrics_of[c]);
      }
      const std::vector<std::string> all = comm->gather(bytes, 0);
      std::string merged;
      if (coordinator) {
        for (const std::string& b : all) {
          detail::ByteReader in(b);
          while (!in.at_end()) {
            const auto c = in.get<std::uint64_t>();
            const Mat m = in.get_mat();
            if (c < controllers) metrics_of[c] = m;
          }
        }
        for (const Mat& m : metrics_of) detail::ByteWriter(&merged).put_mat(m);
      }
      comm->broadcast(&merged, 0);
      detail::ByteReader in(merged);
      for (Mat& m : metrics_of) m = in.get_mat();
      if (failure) std::rethrow_exception(failure);
    }
    if (coordinator) res.metrics = metrics_of;
  }

  // Samples finished before (a resume) wait in `pending` for their turn.
  std::map<long, SampleResult> pending;
  for (const SampleResult& r : o.completed) {
    if (r.draw.index < res.first || r.draw.index >= res.last || r.runs.size() != controllers)
      throw_usage("montecarlo: a completed sample (" + std::to_string(r.draw.index) +
                  ") does not belong to this study (resume a folder of the same study)");
    pending.emplace(r.draw.index, r);
  }
  long next_deliver = res.first;
  const auto deliver_ready = [&] {
    const long before = res.completed;
    for (auto it = pending.find(next_deliver); it != pending.end(); it = pending.find(next_deliver)) {
      sink.on_sample(it->second);
      pending.erase(it);
      ++next_deliver;
      ++res.completed;
    }
    if (res.completed == before) return;
    StudyProgress prog;
    prog.study = "montecarlo";
    prog.done = res.completed;
    prog.total = res.requested;
    prog.fraction = static_cast<double>(res.completed) / static_cast<double>(std::max<long>(1, res.requested));
    prog.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    control.report(prog);
  };
  detail::ItemPlan plan;
  plan.threads = o.threads;
  if (coordinator) {
    deliver_ready();
    for (long k = res.first; k < res.last; ++k)
      if (!pending.count(k) && k >= next_deliver) plan.todo.push_back(k);
  }
  plan.run = [&](long k, std::string* bytes) {
    SampleResult r;
    r.draw = draw_sample(p, o, k);
    const Problem pk = sample_problem(p, r.draw);
    std::vector<std::vector<double>> traces(controllers);
    for (std::size_t c = 0; c < controllers; ++c) {
      RunStudyOptions ro;
      ro.record = false;
      ro.control.cancel = control.cancel;
      ro.contraction_metric = metrics_of[c];
      EnvelopeProbe probe(shape.t, n);
      const ControllerRun run = run_controller(pk, pk.controllers[c], ro, o.envelope ? &probe : nullptr);
      if (run.summary.result.status == RunStatus::kInterrupted) return false;  // not a result: dropped
      SampleRun sr;
      sr.status = run.summary.result.status;
      sr.t_end = run.summary.result.t_end;
      sr.metrics = sample_metric_values(run.summary.metrics, n);
      if (sr.ok() && o.envelope) traces[c] = probe.trace();
      r.runs.push_back(std::move(sr));
    }
    write_sample(r, traces, bytes);
    return true;
  };
  std::vector<std::vector<double>> traces;
  plan.complete = [&](long, std::string&& bytes) {
    SampleResult r = read_sample(bytes, &traces);
    if (o.envelope)
      for (std::size_t c = 0; c < controllers && c < traces.size(); ++c)
        if (r.runs[c].ok()) merge_trace(envelopes[c], traces[c]);
    if (o.on_result) o.on_result(r, envelopes);
    const long k = r.draw.index;
    pending.emplace(k, std::move(r));
    deliver_ready();
  };
  res.effort = detail::run_items(plan, control, comm);

  res.partial = coordinator && res.completed < res.requested;
  if (o.envelope && coordinator) res.envelopes = std::move(envelopes);
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace contrail
