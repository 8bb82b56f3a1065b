#include "contrail/studies/tune.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <new>
#include <stdexcept>

#include "contrail/core/error.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "contrail/studies/run.hpp"
#include "studies/nlopt_library.hpp"
#include "studies/workers.hpp"

namespace contrail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// log10 of the error given to a point where a run failed (the optimisers
/// need finite values): above any error a finished run can report here.
constexpr double kFailedLogObjective = 12.0;

using Clock = std::chrono::steady_clock;

double round_significant(double x, int digits) {
  if (x == 0.0 || !std::isfinite(x)) return x;
  const double scale = std::pow(10.0, digits - 1 - static_cast<int>(std::floor(std::log10(std::abs(x)))));
  return std::round(x * scale) / scale;
}

/// What stops a search from inside an NLopt callback.
struct StopSearch {
  std::string reason;
};

class Search {
 public:
  Search(const Problem& p, const std::vector<TuneParameter>& params, const TuneControllerFactory& factory,
         const TuneStudyOptions& o, const StudyControl& control)
      : params_(params), factory_(factory), o_(o), control_(control), start_(Clock::now()) {
    plants_ = tune_plants(p, o);
  }

  /// The gains at unit-box point z (integers rounded).
  std::vector<double> values(const double* z) const {
    std::vector<double> v(params_.size());
    for (std::size_t i = 0; i < params_.size(); ++i) {
      const TuneParameter& q = params_[i];
      const double t = std::clamp(z[i], 0.0, 1.0);
      double x = q.log_scale ? q.lo * std::pow(q.hi / q.lo, t) : q.lo + (q.hi - q.lo) * t;
      // Integers rounded; others kept to 10 significant digits, far below the
      // local stage's resolution (xtol), so that a point mapped to the unit
      // box and back is the same point (the cache finds it) and tuned.yaml
      // reads 400, not 399.99999999999994.
      x = q.integer ? std::round(x) : round_significant(x, 10);
      v[i] = std::clamp(x, q.lo, q.hi);
    }
    return v;
  }
  /// The unit-box point of gains v.
  std::vector<double> unit(const std::vector<double>& v) const {
    std::vector<double> z(params_.size());
    for (std::size_t i = 0; i < params_.size(); ++i) {
      const TuneParameter& q = params_[i];
      const double x = std::clamp(v[i], q.lo, q.hi);
      z[i] =
          q.hi > q.lo ? (q.log_scale ? std::log(x / q.lo) / std::log(q.hi / q.lo) : (x - q.lo) / (q.hi - q.lo)) : 0.0;
    }
    return z;
  }

  /// Evaluates gains v (from the cache when seen before) and records it in
  /// the history under `stage` when `record`.
  const TuneEvaluation& evaluate(const std::vector<double>& v, const std::string& stage, bool record = true) {
    auto it = cache_.find(v);
    if (it == cache_.end()) {
      if (control_.cancelled()) throw StopSearch{"interrupted"};
      if (!res_.history.empty() && elapsed() > o_.budget_s) throw StopSearch{"time budget"};
      Entry e;
      std::shared_ptr<const Controller> built;
      try {
        built = factory_(v);
      } catch (const Error& err) {
        e.eval.failed = static_cast<long>(plants_.size());
        e.eval.failure = err.what();
      }
      if (built) {
        StudyControl inner;
        inner.cancel = control_.cancel;
        e.eval = evaluate_tune_point(plants_, o_.controller, built, o_, &e.runs, inner);
        res_.closed_loop_runs += static_cast<long>(plants_.size());
        if (control_.cancelled()) throw StopSearch{"interrupted"};
      }
      e.eval.values = v;
      it = cache_.emplace(v, std::move(e)).first;
    }
    if (!record) return it->second.eval;
    TuneEvaluation rec = it->second.eval;
    rec.cached = it->second.recorded;
    it->second.recorded = true;
    rec.index = static_cast<long>(res_.history.size());
    rec.stage = stage;
    rec.elapsed_s = elapsed();
    res_.history.push_back(rec);
    if (better(rec, best_)) best_ = rec;
    report(rec);
    return it->second.eval;
  }

  const std::vector<TunePlantRun>& runs_of(const std::vector<double>& v) const { return cache_.at(v).runs; }

  /// The penalised objective of the global stage: log10 F when feasible,
  /// plus 10 per unit of log(input ratio) over 1 and kFailedLogObjective per
  /// failed run's share otherwise.
  static double merit(const TuneEvaluation& e, std::size_t plants) {
    double m = std::isfinite(e.objective) && e.objective > 0 ? std::log10(e.objective) : kFailedLogObjective;
    if (e.input_ratio > 1.0) m += 10.0 * std::log(e.input_ratio);
    if (e.failed > 0) m = kFailedLogObjective + 10.0 * static_cast<double>(e.failed) / static_cast<double>(plants);
    return m;
  }
  /// Feasible beats infeasible; among feasible, lower F; among infeasible, lower merit.
  bool better(const TuneEvaluation& a, const TuneEvaluation& b) const {
    if (b.values.empty()) return true;
    if (a.feasible != b.feasible) return a.feasible;
    if (a.feasible) return a.objective < b.objective;
    return merit(a, plants_.size()) < merit(b, plants_.size());
  }

  double elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  void report(const TuneEvaluation& e) {
    StudyProgress pr;
    pr.study = "tune";
    pr.item = o_.controller;
    pr.done = static_cast<long>(res_.history.size());
    pr.total = o_.max_evaluations;
    pr.fraction = std::min(1.0, static_cast<double>(pr.done) / static_cast<double>(o_.max_evaluations));
    pr.elapsed_s = e.elapsed_s;
    std::string msg = "evaluation " + std::to_string(pr.done) + " (" + e.stage +
                      "): F = " + (std::isfinite(e.objective) ? message_number(e.objective) : std::string("inf")) +
                      (e.feasible ? "" : " (infeasible)") + "; best " +
                      (std::isfinite(best_.objective) ? message_number(best_.objective) : std::string("inf")) +
                      (best_.feasible ? "" : " (infeasible)");
    pr.message = msg;
    control_.report(pr);
  }

  TuneResult run();

 private:
  struct Entry {
    TuneEvaluation eval;
    std::vector<TunePlantRun> runs;
    bool recorded = false;
  };
  struct Callback {
    Search* s;
    std::string stage;
  };

  static double global_objective(unsigned, const double* z, double*, void* data) {
    auto* cb = static_cast<Callback*>(data);
    return cb->s->guard([&] {
      const TuneEvaluation& e = cb->s->evaluate(cb->s->values(z), cb->stage);
      return merit(e, cb->s->plants_.size());
    });
  }
  static double local_objective(unsigned, const double* z, double*, void* data) {
    auto* cb = static_cast<Callback*>(data);
    return cb->s->guard([&] {
      const TuneEvaluation& e = cb->s->evaluate(cb->s->values(z), cb->stage);
      return e.failed > 0 || !std::isfinite(e.objective) || !(e.objective > 0) ? kFailedLogObjective
                                                                               : std::log10(e.objective);
    });
  }
  static double local_constraint(unsigned, const double* z, double*, void* data) {
    auto* cb = static_cast<Callback*>(data);
    return cb->s->guard([&] {
      const TuneEvaluation& e = cb->s->evaluate(cb->s->values(z), cb->stage, /*record=*/false);
      if (e.failed > 0) return 10.0;
      return e.input_ratio > 0.0 ? std::log(e.input_ratio) : -1.0;
    });
  }
  /// Runs f; a stop or an error stops the search in progress (NLopt's forced
  /// stop, recorded in stop_ or failure_) and returns what NLopt's C++ wrapper
  /// returned there, +infinity.
  template <class F>
  double guard(F&& f) {
    try {
      return f();
    } catch (const StopSearch& s) {
      stop_ = s.reason;
    } catch (...) {
      failure_ = std::current_exception();
    }
    forced_ = true;
    nlopt_->nlopt_force_stop(active_);
    return HUGE_VAL;
  }
  /// One NLopt search over the unit box (NLopt's C interface, what its C++
  /// wrapper calls: the same algorithms and settings). `setup` sets the rest.
  class Optimizer {
   public:
    Optimizer(const detail::NloptLibrary& f, nlopt_algorithm a, std::size_t d)
        : f_(f), o_(f.nlopt_create(a, static_cast<unsigned>(d))) {
      if (o_ == nullptr) throw std::bad_alloc();
      const std::vector<double> lo(d, 0.0), hi(d, 1.0);
      check(f_.nlopt_set_lower_bounds(o_, lo.data()));
      check(f_.nlopt_set_upper_bounds(o_, hi.data()));
    }
    ~Optimizer() { f_.nlopt_destroy(o_); }
    Optimizer(const Optimizer&) = delete;
    Optimizer& operator=(const Optimizer&) = delete;
    nlopt_opt get() const { return o_; }
    /// A setter's result: an error stops the tune with NLopt's message (one line).
    void check(nlopt_result r) const {
      if (r == NLOPT_OUT_OF_MEMORY) throw std::bad_alloc();
      if (r < 0)
        throw Error(ErrorKind::kNumerical,
                    std::string("tune: NLopt refused the search: ") + message("nlopt invalid argument"));
    }
    std::string message(const char* fallback) const {
      const char* m = f_.nlopt_get_errmsg(o_);
      return m ? m : fallback;
    }

   private:
    const detail::NloptLibrary& f_;
    nlopt_opt o_;
  };
  /// Runs one NLopt search; false when it was stopped (budget, cancel, error).
  bool optimize(Optimizer& opt, std::vector<double>& z) {
    double f = 0.0;
    active_ = opt.get();
    forced_ = false;
    nlopt_result r = nlopt_->nlopt_optimize(opt.get(), z.data(), &f);
    if (forced_) r = NLOPT_FORCED_STOP;
    switch (r) {
      case NLOPT_FORCED_STOP:
        if (failure_) std::rethrow_exception(failure_);
        if (!stop_.empty()) return false;
        break;
      case NLOPT_ROUNDOFF_LIMITED:  // the local stage reached the resolution of the objective: a normal end
        break;
      case NLOPT_INVALID_ARGS:
        throw Error(ErrorKind::kNumerical, "tune: NLopt refused the search: " + opt.message("nlopt invalid argument"));
      case NLOPT_OUT_OF_MEMORY:
        throw std::bad_alloc();
      case NLOPT_FAILURE:  // NLopt's generic failure: the stage ends, the search goes on
        if (failure_) std::rethrow_exception(failure_);
        break;
      default:
        break;
    }
    return true;
  }

  const std::vector<TuneParameter>& params_;
  const TuneControllerFactory& factory_;
  const TuneStudyOptions& o_;
  const StudyControl& control_;
  const Clock::time_point start_;
  std::vector<Problem> plants_;
  std::map<std::vector<double>, Entry> cache_;
  TuneResult res_;
  TuneEvaluation best_;
  std::string stop_;
  std::exception_ptr failure_;
  const detail::NloptLibrary* nlopt_ = nullptr;  ///< loaded by run()
  nlopt_opt active_ = nullptr;                   ///< the search in progress
  bool forced_ = false;                          ///< guard() stopped it
};

TuneResult Search::run() {
  const char* why = nullptr;
  nlopt_ = detail::nlopt_library(&why);
  if (nlopt_ == nullptr) throw Error(ErrorKind::kUsage, std::string("tune: ") + why);
  const std::size_t d = params_.size();
  res_.parameters = params_;
  std::vector<double> v0(d);
  for (std::size_t i = 0; i < d; ++i) v0[i] = params_[i].initial;
  bool go = true;
  try {
    evaluate(v0, "initial");
  } catch (const StopSearch& s) {
    stop_ = s.reason;
    go = false;
  }
  // Global stage: DIRECT-L (deterministic) on the penalised objective.
  const long global = std::max<long>(0, static_cast<long>(std::floor(o_.global_fraction * o_.max_evaluations)) - 1);
  if (go && global > 0) {
    Optimizer opt(*nlopt_, NLOPT_GN_DIRECT_L, d);
    Callback cb{this, "global"};
    opt.check(nlopt_->nlopt_set_min_objective(opt.get(), global_objective, &cb));
    opt.check(nlopt_->nlopt_set_maxeval(opt.get(), static_cast<int>(global)));
    std::vector<double> z(d, 0.5);
    go = optimize(opt, z);
  }
  // Local stage: COBYLA from the best distinct points so far (each start at
  // least 0.1 from the others in some unit-box coordinate), the input limit a
  // constraint.
  if (go) {
    std::vector<const TuneEvaluation*> order;
    for (const auto& e : res_.history) order.push_back(&e);
    std::stable_sort(order.begin(), order.end(),
                     [&](const TuneEvaluation* a, const TuneEvaluation* b) { return better(*a, *b); });
    std::vector<std::vector<double>> starts;
    for (const TuneEvaluation* e : order) {
      if (static_cast<int>(starts.size()) >= o_.starts) break;
      if (e->failed > 0 && !starts.empty()) continue;
      const std::vector<double> z = unit(e->values);
      bool distinct = true;
      for (const auto& s : starts) {
        double dist = 0.0;
        for (std::size_t i = 0; i < d; ++i) dist = std::max(dist, std::abs(s[i] - z[i]));
        if (dist < 0.1) distinct = false;
      }
      if (distinct) starts.push_back(z);
    }
    const bool limited = o_.input_limit.size() > 0;
    for (std::size_t k = 0; k < starts.size() && go; ++k) {
      const long left = o_.max_evaluations - static_cast<long>(res_.history.size());
      const long share = left / static_cast<long>(starts.size() - k);
      if (share < 2) break;
      Optimizer opt(*nlopt_, NLOPT_LN_COBYLA, d);
      Callback cb{this, "local " + std::to_string(k + 1)};
      opt.check(nlopt_->nlopt_set_min_objective(opt.get(), local_objective, &cb));
      if (limited) opt.check(nlopt_->nlopt_add_inequality_constraint(opt.get(), local_constraint, &cb, 0.0));
      opt.check(nlopt_->nlopt_set_maxeval(opt.get(), static_cast<int>(share)));
      opt.check(nlopt_->nlopt_set_initial_step1(opt.get(), o_.local_step));
      opt.check(nlopt_->nlopt_set_xtol_abs1(opt.get(), o_.xtol));
      std::vector<double> z = starts[k];
      go = optimize(opt, z);
    }
  }
  res_.stopped = !stop_.empty()                                                 ? stop_
                 : static_cast<long>(res_.history.size()) >= o_.max_evaluations ? "evaluation budget"
                                                                                : "converged";
  res_.deterministic = stop_ != "time budget";
  res_.evaluations = static_cast<long>(res_.history.size());
  if (!res_.history.empty()) {
    res_.initial = res_.history.front();
    res_.initial_runs = runs_of(res_.initial.values);
    res_.best = best_;
    res_.best_runs = runs_of(best_.values);
  }
  res_.wall_time_s = elapsed();
  return std::move(res_);
}

}  // namespace

void validate(const TuneStudyOptions& o, const Problem& p, const std::vector<TuneParameter>& params) {
  const int n = p.model->dof();
  if (p.find_controller(o.controller) == nullptr) {
    std::string names;
    for (const auto& c : p.controllers) names += (names.empty() ? "" : ", ") + c.name;
    throw_usage("tune: no controller named '" + o.controller + "' (the scenario has: " + names + ")");
  }
  if (o.samples < 1) throw_usage("tune: --samples must be >= 1 (got " + std::to_string(o.samples) + ")");
  if (o.threads < 1) throw_usage("tune: --threads must be >= 1 (got " + std::to_string(o.threads) + ")");
  if (o.max_evaluations < 1)
    throw_usage("tune: --evaluations must be >= 1 (got " + std::to_string(o.max_evaluations) + ")");
  if (!(o.budget_s > 0.0)) throw_usage("tune: --budget must be > 0 seconds");
  if (!(o.global_fraction >= 0.0) || !(o.global_fraction < 1.0)) throw_usage("tune: global_fraction must be in [0, 1)");
  if (o.starts < 1) throw_usage("tune: --starts must be >= 1");
  if (!(o.local_step > 0.0) || !(o.xtol > 0.0)) throw_usage("tune: local_step and xtol must be > 0");
  if (p.ranged_parameters().empty())
    throw_usage(
        "tune: the scenario declares no uncertain parameter with a range lo < hi (add an uncertainty "
        "section: the tuner draws its plants from it)");
  if (o.input_limit.size() != 0) {
    if (o.input_limit.size() != n)
      throw_usage("tune: --input-limit: expected " + std::to_string(n) + " values (one per input), got " +
                  std::to_string(o.input_limit.size()));
    for (Eigen::Index i = 0; i < n; ++i)
      if (!(o.input_limit[i] > 0.0))
        throw_usage("tune: --input-limit: entry " + std::to_string(i + 1) + " must be > 0 (got " +
                    message_number(o.input_limit[i]) + ")");
  }
  if (o.weights.size() != 0) {
    if (o.weights.size() != n)
      throw_usage("tune: --weights: expected " + std::to_string(n) + " values, got " +
                  std::to_string(o.weights.size()));
    for (Eigen::Index i = 0; i < n; ++i)
      if (!(o.weights[i] >= 0.0) || !std::isfinite(o.weights[i]))
        throw_usage("tune: --weights: entry " + std::to_string(i + 1) + " must be finite and >= 0");
    if (!(o.weights.sum() > 0.0)) throw_usage("tune: --weights: at least one weight must be > 0");
  }
  if (params.empty()) throw_usage("tune: nothing to tune (no gain selected)");
  for (const auto& q : params) {
    if (!(q.lo <= q.hi) || !std::isfinite(q.lo) || !std::isfinite(q.hi))
      throw_usage("tune: " + q.name + ": bounds must be finite with lo <= hi (got " + message_number(q.lo) + ":" +
                  message_number(q.hi) + ")");
    if (q.log_scale && !(q.lo > 0.0))
      throw_usage("tune: " + q.name + ": a logarithmic search needs lo > 0 (got " + message_number(q.lo) + ")");
    if (!(q.initial >= q.lo && q.initial <= q.hi))
      throw_usage("tune: " + q.name + ": the starting value " + message_number(q.initial) + " is outside [" +
                  message_number(q.lo) + ", " + message_number(q.hi) + "]");
  }
}

std::vector<Problem> tune_plants(const Problem& p, const TuneStudyOptions& o) {
  MonteCarloStudyOptions mc;
  mc.samples = o.samples;
  mc.seed = o.seed;
  std::vector<Problem> plants;
  for (long k = 0; k < o.samples; ++k) {
    Problem pk = sample_problem(p, draw_sample(p, mc, k));
    pk.metrics.contraction_stride = 0;
    pk.metrics.synthesize_metric = false;
    plants.push_back(std::move(pk));
  }
  return plants;
}

TuneEvaluation evaluate_tune_point(const std::vector<Problem>& plants, const std::string& controller,
                                   const std::shared_ptr<const Controller>& built, const TuneStudyOptions& o,
                                   std::vector<TunePlantRun>* runs_out, const StudyControl& control) {
  const std::size_t K = plants.size();
  std::vector<TunePlantRun> runs(K);
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::exception_ptr failure;
  auto worker = [&](int) {
    try {
      for (;;) {
        const std::size_t k = next.fetch_add(1);
        if (k >= K) return;
        const Problem& pk = plants[k];
        const ControllerSpec* base = pk.find_controller(controller);
        ControllerSpec spec{base->name, base->type, built};
        RunStudyOptions ro;
        ro.record = false;
        ro.control.cancel = control.cancel;
        const ControllerRun run = run_controller(pk, spec, ro);
        TunePlantRun& r = runs[k];
        r.index = static_cast<long>(k);
        r.status = run.summary.result.status;
        r.t_end = run.summary.result.t_end;
        const Metrics& m = run.summary.metrics;
        r.rms_error = m.rms_error;
        r.peak_abs_input = m.peak_abs_input;
        r.saturated_time = m.saturated_time;
        if (r.ok() && m.rms_error.size() > 0) {
          double s = 0.0;
          for (Eigen::Index i = 0; i < m.rms_error.size(); ++i)
            s += (o.weights.size() ? o.weights[i] : 1.0) * m.rms_error[i] * m.rms_error[i];
          r.error = std::sqrt(s);
        }
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
      next = K;
    }
  };
  const int threads = std::max(1, std::min<int>(o.threads, static_cast<int>(K)));
  detail::run_workers(threads, worker);
  if (failure) std::rethrow_exception(failure);

  TuneEvaluation e;
  e.objective = -kInf;
  for (const TunePlantRun& r : runs) {
    if (!r.ok() || !std::isfinite(r.error)) {
      if (e.failed++ == 0)
        e.failure = "plant " + std::to_string(r.index) + ": " + to_string(r.status) +
                    " at t = " + message_number(r.t_end) + " s";
      continue;
    }
    if (r.error > e.objective) {
      e.objective = r.error;
      e.worst_plant = r.index;
    }
    for (Eigen::Index i = 0; i < o.input_limit.size() && i < r.peak_abs_input.size(); ++i)
      if (std::isfinite(o.input_limit[i]))
        e.input_ratio = std::max(e.input_ratio, r.peak_abs_input[i] / o.input_limit[i]);
  }
  if (e.failed > 0) {
    e.objective = kInf;
    e.worst_plant = -1;
  }
  e.feasible = e.failed == 0 && e.input_ratio <= 1.0;
  if (runs_out) *runs_out = std::move(runs);
  return e;
}

TuneResult run_tune_study(const Problem& p, const std::vector<TuneParameter>& params,
                          const TuneControllerFactory& factory, const TuneStudyOptions& o,
                          const StudyControl& control) {
  validate(o, p, params);
  Search s(p, params, factory, o, control);
  return s.run();
}

}  // namespace contrail
