#include "contrail/studies/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "contrail/core/error.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "contrail/studies/run.hpp"
#include "studies/items.hpp"

namespace contrail {

namespace {

/// Linear interpolation between order statistics at fraction f of the sorted values.
double quantile(const std::vector<double>& sorted, double f) {
  const double pos = f * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

/// One (point, sample) item's runs: per controller its status and metrics.
struct ItemResult {
  bool done = false;
  std::vector<RunStatus> status;
  std::vector<std::vector<double>> metrics;
};

std::size_t metric_count(int n) { return sample_metric_columns(n).size(); }

}  // namespace

SweepStats sweep_stats(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  SweepStats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  s.median = quantile(v, 0.5);
  s.p95 = quantile(v, 0.95);
  s.max = v.back();
  return s;
}

void validate(const SweepStudyOptions& o, const std::vector<Problem>& points) {
  if (points.empty()) throw_usage("sweep: no points (give --grid KEY=VALUES)");
  if (o.threads < 1) throw_usage("sweep: --threads must be >= 1 (got " + std::to_string(o.threads) + ")");
  if (o.samples < 0) throw_usage("sweep: --samples must be >= 0 (got " + std::to_string(o.samples) + ")");
  const Problem& first = points.front();
  for (const Problem& p : points) {
    if (p.controllers.size() != first.controllers.size())
      throw_usage("sweep: every point must have the same controllers (a grid key changed their number)");
    for (std::size_t c = 0; c < p.controllers.size(); ++c)
      if (p.controllers[c].name != first.controllers[c].name)
        throw_usage("sweep: every point must have the same controllers (a grid key renamed '" +
                    first.controllers[c].name + "')");
    if (p.model->dof() != first.model->dof())
      throw_usage("sweep: every point must have the same degrees of freedom (a grid key changed the model)");
    if (o.samples > 0 && p.ranged_parameters().empty())
      throw_usage("sweep: --samples needs a declared uncertain parameter with a range lo < hi at every point");
  }
  const long items = static_cast<long>(points.size()) * std::max<long>(1, o.samples);
  for (const SweepItem& it : o.completed)
    if (it.index < 0 || it.index >= items || it.status.size() != first.controllers.size() ||
        it.metrics.size() != first.controllers.size() ||
        std::any_of(it.metrics.begin(), it.metrics.end(),
                    [&](const std::vector<double>& m) { return m.size() != metric_count(first.model->dof()); }))
      throw_usage("sweep: a completed item (" + std::to_string(it.index) +
                  ") does not belong to this sweep (resume a folder of the same study)");
}

SweepResult run_sweep_study(const std::vector<Problem>& points, const SweepStudyOptions& o,
                            const StudyControl& control) {
  validate(o, points);
  const auto start = std::chrono::steady_clock::now();
  const long P = static_cast<long>(points.size());
  const long K = std::max<long>(1, o.samples);
  const std::size_t C = points.front().controllers.size();
  const int n = points.front().model->dof();
  const std::size_t columns = metric_count(n);
  StudyComm* comm = o.comm && o.comm->size() > 1 ? o.comm : nullptr;
  SweepResult res;
  res.coordinator = !comm || comm->rank() == 0;
  res.items = P * K;
  // Per point: its finished items (until the last one is in, then reduced).
  std::vector<std::vector<ItemResult>> items(static_cast<std::size_t>(P));
  std::vector<long> in(static_cast<std::size_t>(P), 0);
  res.points.resize(static_cast<std::size_t>(P));
  for (long i = 0; i < P; ++i) res.points[static_cast<std::size_t>(i)].index = i;
  const auto reduce = [&](long i) {
    SweepPoint& pt = res.points[static_cast<std::size_t>(i)];
    std::vector<ItemResult>& its = items[static_cast<std::size_t>(i)];
    for (std::size_t c = 0; c < C; ++c) {
      SweepCell cell;
      cell.runs = K;
      std::vector<std::vector<double>> per_metric(columns);
      for (long k = 0; k < K; ++k) {
        const ItemResult& r = its[static_cast<std::size_t>(k)];
        const bool ok = r.status[c] == RunStatus::kOk;
        if (ok) ++cell.ok;
        if (cell.status.empty() && !ok) cell.status = to_string(r.status[c]);
        if (o.samples == 0) cell.values = r.metrics[c];
        if (ok)
          for (std::size_t m = 0; m < columns; ++m) per_metric[m].push_back(r.metrics[c][m]);
      }
      if (cell.status.empty()) cell.status = "ok";
      if (o.samples > 0) {
        for (std::size_t m = 0; m < columns; ++m) {
          cell.stats.push_back(sweep_stats(per_metric[m]));
          cell.values.push_back(cell.stats.back().mean);
        }
      }
      pt.cells.push_back(std::move(cell));
    }
    std::vector<ItemResult>().swap(its);
  };
  const auto store = [&](const SweepItem& it) {
    const long i = it.index / K;
    std::vector<ItemResult>& its = items[static_cast<std::size_t>(i)];
    if (its.empty()) its.resize(static_cast<std::size_t>(K));
    ItemResult& r = its[static_cast<std::size_t>(it.index % K)];
    if (r.done) return;
    r = {true, it.status, it.metrics};
    ++res.items_done;
    if (++in[static_cast<std::size_t>(i)] == K) reduce(i);
  };
  detail::ItemPlan plan;
  plan.threads = static_cast<int>(std::max<long>(1, o.threads));
  if (res.coordinator) {
    std::vector<bool> done(static_cast<std::size_t>(res.items), false);
    for (const SweepItem& it : o.completed) {
      done[static_cast<std::size_t>(it.index)] = true;
      store(it);
    }
    for (long i = 0; i < res.items; ++i)
      if (!done[static_cast<std::size_t>(i)]) plan.todo.push_back(i);
    plan.threads = static_cast<int>(std::min<long>(plan.threads, std::max<std::size_t>(1, plan.todo.size())));
  }
  MonteCarloStudyOptions mc;
  mc.samples = K;
  mc.seed = o.seed;
  plan.run = [&](long item, std::string* bytes) {
    const Problem& point = points[static_cast<std::size_t>(item / K)];
    const long k = item % K;
    Problem sampled;
    const Problem* p = &point;
    if (o.samples > 0) {
      sampled = sample_problem(point, draw_sample(point, mc, k));
      // A metric per sample would be an SDP per run: samples report the
      // metric-free figures (and the rate in metrics.metric, if given).
      sampled.metrics.synthesize_metric = false;
      p = &sampled;
    }
    detail::ByteWriter w(bytes);
    for (std::size_t c = 0; c < C; ++c) {
      RunStudyOptions ro;
      ro.record = false;
      ro.control.cancel = control.cancel;
      const ControllerRun run = run_controller(*p, p->controllers[c], ro);
      if (run.summary.result.status == RunStatus::kInterrupted) return false;  // not a result
      w.put<std::int32_t>(static_cast<std::int32_t>(run.summary.result.status));
      w.put_doubles(sample_metric_values(run.summary.metrics, n));
    }
    return true;
  };
  plan.complete = [&](long item, std::string&& bytes) {
    detail::ByteReader rd(bytes);
    SweepItem it;
    it.index = item;
    for (std::size_t c = 0; c < C; ++c) {
      it.status.push_back(static_cast<RunStatus>(rd.get<std::int32_t>()));
      it.metrics.push_back(rd.get_doubles());
    }
    if (o.on_item) o.on_item(it);
    store(it);
    StudyProgress pr;
    pr.study = "sweep";
    pr.done = res.items_done;
    pr.total = res.items;
    pr.fraction = static_cast<double>(pr.done) / static_cast<double>(pr.total);
    pr.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    control.report(pr);
  };
  res.effort = detail::run_items(plan, control, comm);
  if (!res.coordinator) res.points.clear();
  res.partial = res.coordinator && res.items_done < res.items;
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace contrail
