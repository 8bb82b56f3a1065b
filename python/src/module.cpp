/// @file
/// The extension module contrail._contrail: scenarios, the run, Monte Carlo,
/// certify and rate studies, and the exceptions. The Pythonic layer on top
/// (results as numpy arrays, dicts and YAML strings as scenarios, progress
/// bars) is python/contrail/__init__.py.

#include <cstdint>
#include <memory>
#include <sstream>

#include "bindings.hpp"
#include "contrail/engines/mujoco.hpp"
#include "contrail/io/certificate.hpp"
#include "contrail/io/output.hpp"
#include "contrail/io/run.hpp"
#include "contrail/io/sweep.hpp"
#include "contrail/io/tune.hpp"
#include "contrail/studies/certify.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "contrail/studies/rate.hpp"
#include "contrail/studies/run.hpp"

#ifndef CONTRAIL_VERSION
#define CONTRAIL_VERSION "unknown"
#endif

namespace contrail::python {

namespace {

PyObject* g_error = nullptr;
PyObject* g_scenario_error = nullptr;
PyObject* g_numerical_error = nullptr;

/// A scenario and a reference of its own (references may hold callables that
/// are not thread-safe; the GIL serialises the calls on one object).
struct PyScenario {
  ScenarioPtr s;
  std::unique_ptr<Reference> reference;
  explicit PyScenario(Scenario sc)
      : s(std::make_shared<const Scenario>(std::move(sc))), reference(s->make_reference()) {}
  explicit PyScenario(ScenarioPtr p) : s(std::move(p)), reference(s->make_reference()) {}
};

/// The scenario with only the named controllers (in the given order), or all of them.
ScenarioPtr select_controllers(const ScenarioPtr& s, const std::optional<std::vector<std::string>>& names) {
  if (!names) return s;
  auto copy = std::make_shared<Scenario>(*s);
  copy->controllers.clear();
  for (const auto& name : *names) {
    copy->controllers.push_back(find_controller_or_throw(*s, name));
  }
  if (copy->controllers.empty()) throw Error(ErrorKind::kUsage, "controllers: give at least one controller name");
  return copy;
}

/// A numpy view of a recorded trajectory (T, 1 + 7n), keeping the recording alive.
py::array trajectory_array(std::shared_ptr<const TrajectoryRecorder> rec) {
  const auto rows = static_cast<py::ssize_t>(rec->rows());
  const auto cols = static_cast<py::ssize_t>(rec->columns());
  const double* data = rec->data().data();
  auto* holder = new std::shared_ptr<const TrajectoryRecorder>(std::move(rec));
  py::capsule owner(holder, [](void* p) { delete static_cast<std::shared_ptr<const TrajectoryRecorder>*>(p); });
  py::array a(py::dtype::of<double>(), {rows, cols},
              {static_cast<py::ssize_t>(sizeof(double)) * cols, static_cast<py::ssize_t>(sizeof(double))}, data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::dict run_to_dict(ControllerRun& run) {
  py::dict d;
  d["name"] = run.summary.controller;
  d["type"] = run.summary.type;
  d["status"] = to_string(run.summary.result.status);
  d["message"] = run.summary.result.message;
  d["t_end"] = run.summary.result.t_end;
  d["summary_json"] = summary_json(run.summary);
  d["coordinate_names"] = run.summary.coordinate_names;
  d["coordinate_units"] = run.summary.coordinate_units;
  if (run.trajectory) d["data"] = trajectory_array(run.trajectory);
  Mat inertia(static_cast<int>(run.inertia.size()), 3);
  for (std::size_t k = 0; k < run.inertia.size(); ++k) {
    const auto r = static_cast<int>(k);
    inertia(r, 0) = run.inertia[k].t;
    inertia(r, 1) = run.inertia[k].true_norm;
    inertia(r, 2) = run.inertia[k].nominal_norm;
  }
  d["inertia"] = inertia;
  return d;
}

/// Runs every controller of the scenario (threads at a time); the results in order.
std::vector<ControllerRun> run_controllers(const Scenario& s, int threads, const StudyControl& control) {
  const std::size_t count = s.controllers.size();
  std::size_t workers =
      threads > 0 ? static_cast<std::size_t>(threads) : std::max(1U, std::thread::hardware_concurrency());
  workers = std::max<std::size_t>(1, std::min(workers, count));
  std::vector<std::optional<ControllerRun>> runs(count);
  std::vector<std::exception_ptr> errors(count);
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  auto work = [&] {
    for (;;) {
      const std::size_t i = next++;
      if (i >= count) break;
      try {
        RunStudyOptions o;
        o.control.cancel = control.cancel;
        if (control.progress)
          o.control.progress = [&](const StudyProgress& p) {
            std::lock_guard<std::mutex> lock(mutex);
            control.progress(p);
          };
        runs[i] = run_controller(s, s.controllers[i], o);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  if (workers == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < workers; ++t) pool.emplace_back(work);
    for (auto& t : pool) t.join();
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  std::vector<ControllerRun> out;
  for (auto& r : runs) out.push_back(std::move(*r));
  return out;
}

/// Collects the Monte Carlo samples in memory, column by column.
class ColumnSink final : public SampleSink {
 public:
  ColumnSink(const Scenario& s, const MonteCarloStudyOptions& o)
      : ranged_(s.ranged_parameters()),
        n_(s.model->dof()),
        q0_(o.q0_spread.size() != 0),
        dq0_(o.dq0_spread.size() != 0),
        metrics_(sample_metric_columns(n_).size()) {
    params.resize(ranged_.size());
    if (q0_) q0.resize(static_cast<std::size_t>(n_));
    if (dq0_) dq0.resize(static_cast<std::size_t>(n_));
    metric.resize(metrics_);
  }
  void on_sample(const SampleResult& r) override {
    for (std::size_t c = 0; c < r.runs.size(); ++c) {
      const SampleRun& run = r.runs[c];
      index.push_back(r.draw.index);
      state.push_back(r.draw.state);
      controller.push_back(static_cast<int>(c));
      for (std::size_t k = 0; k < ranged_.size(); ++k) params[k].push_back(r.draw.theta[ranged_[k].first]);
      for (int i = 0; i < n_ && q0_; ++i) q0[static_cast<std::size_t>(i)].push_back(r.draw.q0[i]);
      for (int i = 0; i < n_ && dq0_; ++i) dq0[static_cast<std::size_t>(i)].push_back(r.draw.dq0[i]);
      status.push_back(to_string(run.status));
      t_end.push_back(run.t_end);
      for (std::size_t k = 0; k < metrics_; ++k)
        metric[k].push_back(run.ok() && k < run.metrics.size() ? run.metrics[k]
                                                               : std::numeric_limits<double>::quiet_NaN());
    }
  }
  std::vector<long> index;
  std::vector<std::uint64_t> state;
  std::vector<int> controller;
  std::vector<std::vector<double>> params, q0, dq0, metric;
  std::vector<std::string> status;
  std::vector<double> t_end;

 private:
  std::vector<std::pair<int, const ParameterRange*>> ranged_;
  int n_;
  bool q0_, dq0_;
  std::size_t metrics_;
};

template <class T>
py::array_t<T> to_numpy(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

struct MonteCarloOutput {
  std::unique_ptr<ColumnSink> sink;
  MonteCarloResult result;
};

Vec optional_vec(const std::optional<Vec>& v) { return v ? *v : Vec(); }

}  // namespace

py::dict to_dict(const ProgressEvent& e) {
  py::dict d;
  d["study"] = e.study;
  d["item"] = e.item;
  d["fraction"] = e.fraction;
  d["done"] = e.done;
  d["total"] = e.total;
  d["elapsed_s"] = e.elapsed_s;
  d["message"] = e.message;
  return d;
}

}  // namespace contrail::python

using namespace contrail;
using namespace contrail::python;

PYBIND11_MODULE(_contrail, m) {
  m.doc() = "contrail's C++ core (use the package contrail, not this module).";
  m.attr("__version__") = CONTRAIL_VERSION;

  g_error = PyErr_NewExceptionWithDoc("contrail.Error", "Base of contrail's errors (a one-line message).",
                                      PyExc_RuntimeError, nullptr);
  py::tuple scenario_bases = py::make_tuple(py::handle(g_error), py::handle(PyExc_ValueError));
  g_scenario_error = PyErr_NewExceptionWithDoc(
      "contrail.ScenarioError",
      "Bad input: a scenario (file, YAML text, dict or override), an option, an array of the wrong shape. The "
      "message is the CLI's, located as FILE:LINE:COL: key.path: what (expected).",
      scenario_bases.ptr(), nullptr);
  py::tuple numerical_bases = py::make_tuple(py::handle(g_error), py::handle(PyExc_ArithmeticError));
  g_numerical_error = PyErr_NewExceptionWithDoc(
      "contrail.NumericalError", "A numerical procedure failed (an inertia not positive definite, a synthesis).",
      numerical_bases.ptr(), nullptr);
  m.attr("Error") = py::handle(g_error);
  m.attr("ScenarioError") = py::handle(g_scenario_error);
  m.attr("NumericalError") = py::handle(g_numerical_error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyObject* type = g_error;
      if (e.kind() == ErrorKind::kUsage || e.kind() == ErrorKind::kIo) type = g_scenario_error;
      if (e.kind() == ErrorKind::kNumerical) type = g_numerical_error;
      PyErr_SetString(type, e.what());
    }
  });

  bind_models(m);

  py::class_<PyScenario>(m, "Scenario",
                         "A loaded, validated scenario: nominal model (4), true plant (5), uncertainty set, "
                         "reference, initial state, simulation settings and controllers. Immutable; load one "
                         "with contrail.load_scenario.")
      .def_property_readonly("name", [](const PyScenario& p) { return p.s->name; })
      .def_property_readonly(
          "source", [](const PyScenario& p) { return p.s->source; },
          "The file it came from, or '<built-in>' / '<string>'.")
      .def_property_readonly(
          "yaml", [](const PyScenario& p) { return p.s->yaml; },
          "The effective YAML text (with the overrides applied).")
      .def_property_readonly("dof", [](const PyScenario& p) { return p.s->model->dof(); })
      .def_property_readonly(
          "controllers",
          [](const PyScenario& p) {
            std::vector<std::string> names;
            for (const auto& c : p.s->controllers) names.push_back(c.name);
            return names;
          },
          "Names of the controllers, in order.")
      .def_property_readonly(
          "t0", [](const PyScenario& p) { return p.s->simulation.t0; }, "Start time [s].")
      .def_property_readonly(
          "horizon", [](const PyScenario& p) { return p.s->simulation.horizon; }, "Simulated duration [s].")
      .def_property_readonly(
          "q0", [](const PyScenario& p) { return Vec(p.s->q0); }, "Initial position.")
      .def_property_readonly(
          "dq0", [](const PyScenario& p) { return Vec(p.s->dq0); }, "Initial velocity.")
      .def_property_readonly(
          "uncertainty",
          [](const PyScenario& p) {
            py::list l;
            for (const auto& u : p.s->uncertainty) {
              py::dict d;
              d["name"] = u.name;
              d["lo"] = u.lo;
              d["hi"] = u.hi;
              d["expression"] = u.expression;
              d["range"] = u.is_range();
              l.append(d);
            }
            return l;
          },
          "The declared uncertainty set: per parameter name, lo, hi, and the expression of a function of t.")
      .def_property_readonly(
          "model", [](const PyScenario& p) { return make_model(p.s); }, "The nominal model (contrail.Model).")
      .def(
          "controller", [](const PyScenario& p, const std::string& name) { return make_controller(p.s, name); },
          py::arg("name"), "A new contrail.Controller (with its own workspace) for the controller named `name`.")
      .def(
          "true_plant", [](const PyScenario& p) { return make_true_plant(p.s); },
          "A fresh copy of the true plant (contrail.TruePlant).")
      .def(
          "reference",
          [](PyScenario& p, double t) {
            const int n = p.s->model->dof();
            Vec qr(n), qrd(n), qrdd(n);
            p.reference->eval(t, qr, qrd, qrdd);
            return py::make_tuple(qr, qrd, qrdd);
          },
          py::arg("t"), "(qr, qrd, qrdd): the reference position, velocity and acceleration at time t [s].")
      .def("__repr__", [](const PyScenario& p) {
        return "<contrail.Scenario '" + p.s->name + "' from " + p.s->source + ", " + std::to_string(p.s->model->dof()) +
               " degrees of freedom, " + std::to_string(p.s->controllers.size()) + " controllers>";
      });

  m.def(
      "_load_file",
      [](const std::string& path, const std::vector<std::string>& overrides) {
        return PyScenario(load_scenario_file(path, overrides));
      },
      py::arg("path"), py::arg("overrides"));
  m.def(
      "_load_string",
      [](const std::string& yaml, const std::string& source, const std::vector<std::string>& overrides) {
        return PyScenario(load_scenario_string(yaml, source, overrides));
      },
      py::arg("yaml"), py::arg("source"), py::arg("overrides"));
  m.def("default_scenario_yaml", &default_scenario_yaml,
        "The built-in default scenario (the paper's example) as YAML text.");
  m.def("mujoco_version", &mujoco_version,
        "MuJoCo's version when this build has it (plant.engine: mujoco), else the empty string.");

  m.def(
      "_run",
      [](const PyScenario& p, std::optional<std::vector<std::string>> names, int threads, const std::string& out,
         bool figures, const py::object& progress) {
        const ScenarioPtr s = select_controllers(p.s, names);
        auto runs = run_interruptibly<std::vector<ControllerRun>>(
            [&](const StudyControl& control, const std::atomic<bool>& cancel) {
              if (out.empty()) return run_controllers(*s, threads, control);
              RunOptions o;
              o.cancel = &cancel;
              o.figures = figures;
              o.threads = threads;
              return run_scenario(*s, out, o).runs;
            },
            progress);
        py::list l;
        for (auto& r : runs) l.append(run_to_dict(r));
        return l;
      },
      py::arg("scenario"), py::arg("controllers"), py::arg("threads"), py::arg("out"), py::arg("figures"),
      py::arg("progress"));

  m.def(
      "_montecarlo",
      [](const PyScenario& p, long samples, std::uint64_t seed, int threads, const std::string& distribution,
         double sigma_fraction, std::optional<Vec> q0_spread, std::optional<Vec> dq0_spread, long first, long count,
         bool envelope, const py::object& progress) {
        const Scenario& s = *p.s;
        MonteCarloStudyOptions o;
        o.samples = samples;
        o.seed = seed;
        o.threads = threads;
        if (distribution == "uniform")
          o.distribution = Distribution::kUniform;
        else if (distribution == "truncated_normal")
          o.distribution = Distribution::kTruncatedNormal;
        else
          throw Error(ErrorKind::kUsage, "distribution: unknown distribution '" + distribution +
                                             "' (expected uniform or truncated_normal)");
        o.sigma_fraction = sigma_fraction;
        o.q0_spread = optional_vec(q0_spread);
        o.dq0_spread = optional_vec(dq0_spread);
        o.first = first;
        o.count = count;
        o.envelope = envelope;
        validate(o, s);
        auto out = run_interruptibly<MonteCarloOutput>(
            [&](const StudyControl& control, const std::atomic<bool>&) {
              MonteCarloOutput r;
              r.sink = std::make_unique<ColumnSink>(s, o);
              r.result = run_montecarlo_study(s, o, *r.sink, control);
              return r;
            },
            progress);
        const ColumnSink& k = *out.sink;
        const int n = s.model->dof();
        py::list columns;
        py::dict arrays;
        auto add = [&](const std::string& name, py::object value) {
          columns.append(name);
          arrays[py::str(name)] = std::move(value);
        };
        add("index", to_numpy(std::vector<std::int64_t>(k.index.begin(), k.index.end())));
        add("state", to_numpy(k.state));
        std::vector<std::string> names;
        for (int c : k.controller) names.push_back(s.controllers[static_cast<std::size_t>(c)].name);
        add("controller", py::cast(names));
        const auto ranged = s.ranged_parameters();
        for (std::size_t i = 0; i < ranged.size(); ++i) add(ranged[i].second->name, to_numpy(k.params[i]));
        for (std::size_t i = 0; i < k.q0.size(); ++i) add("q0_" + std::to_string(i + 1), to_numpy(k.q0[i]));
        for (std::size_t i = 0; i < k.dq0.size(); ++i) add("dq0_" + std::to_string(i + 1), to_numpy(k.dq0[i]));
        add("status", py::cast(k.status));
        add("t_end", to_numpy(k.t_end));
        const auto metric_names = sample_metric_columns(n);
        for (std::size_t i = 0; i < metric_names.size(); ++i) add(metric_names[i], to_numpy(k.metric[i]));
        py::dict d;
        d["columns"] = columns;
        d["arrays"] = arrays;
        d["metric_columns"] = metric_names;
        d["completed"] = out.result.completed;
        d["requested"] = out.result.requested;
        d["partial"] = out.result.partial;
        d["first"] = out.result.first;
        d["last"] = out.result.last;
        d["wall_time_s"] = out.result.wall_time_s;
        py::dict metrics, envelopes;
        for (std::size_t c = 0; c < s.controllers.size(); ++c) {
          const std::string& name = s.controllers[c].name;
          if (s.metrics.metric.size() != 0)
            metrics[py::str(name)] = s.metrics.metric;
          else if (c < out.result.metrics.size() && out.result.metrics[c].size() != 0)
            metrics[py::str(name)] = out.result.metrics[c];
          else
            metrics[py::str(name)] = py::none();
          if (c < out.result.envelopes.size()) {
            const ErrorEnvelope& e = out.result.envelopes[c];
            Mat lo(static_cast<int>(e.t.size()), n), hi(static_cast<int>(e.t.size()), n);
            for (std::size_t j = 0; j < e.t.size(); ++j) {
              lo.row(static_cast<int>(j)) = e.lo[j].transpose();
              hi.row(static_cast<int>(j)) = e.hi[j].transpose();
            }
            py::dict ed;
            ed["t"] = to_numpy(e.t);
            ed["lo"] = lo;
            ed["hi"] = hi;
            envelopes[py::str(name)] = ed;
          }
        }
        d["contraction_metrics"] = metrics;
        d["envelopes"] = envelopes;
        py::list ranges;
        for (const auto& [i, u] : ranged) ranges.append(py::make_tuple(u->name, u->lo, u->hi));
        d["parameters"] = ranges;
        return d;
      },
      py::arg("scenario"), py::arg("samples"), py::arg("seed"), py::arg("threads"), py::arg("distribution"),
      py::arg("sigma_fraction"), py::arg("q0_spread"), py::arg("dq0_spread"), py::arg("first"), py::arg("count"),
      py::arg("envelope"), py::arg("progress"));

  m.def(
      "_certify",
      [](const PyScenario& p, const std::string& out, std::optional<int> samples, std::optional<std::uint64_t> seed,
         bool find_region, double max_scale, bool prove, const py::object& progress) {
        Scenario s = *p.s;
        if (samples) s.certify.samples = *samples;
        if (seed) s.certify.seed = *seed;
        if (prove) s.certify.proof.enabled = true;
        RegionSearchOptions search;
        search.max_scale = max_scale;
        validate(s.certify, s.model->dof());
        return run_interruptibly<std::string>(
            [&](const StudyControl& control, const std::atomic<bool>&) {
              if (!out.empty()) return certify_scenario(s, s.certify, out, control, find_region ? &search : nullptr);
              const Certificate c = certify_problem(s, s.certify, control);
              if (!find_region) return certificate_json(c, {});
              const auto regions = find_certified_region(s, s.certify, search, control);
              return certificate_json(c, {}, &regions);
            },
            progress);
      },
      py::arg("scenario"), py::arg("out"), py::arg("samples"), py::arg("seed"), py::arg("find_region"),
      py::arg("max_scale"), py::arg("prove"), py::arg("progress"));

  m.def(
      "_tune",
      [](const PyScenario& p, const std::string& controller, long samples, std::uint64_t seed, int threads,
         const std::vector<double>& input_limit, const std::vector<double>& weights, long evaluations, double budget_s,
         int starts, const std::vector<std::string>& gains, const std::vector<std::string>& bounds,
         const std::string& out, bool figures, const py::object& progress) {
        TuneOptions o;
        o.controller = controller;
        o.samples = samples;
        o.seed = seed;
        o.threads = threads;
        o.input_limit = input_limit;
        o.weights = weights;
        o.evaluations = evaluations;
        o.budget_s = budget_s;
        o.starts = starts;
        o.gains = gains;
        o.bounds = bounds;
        o.figures = figures;
        const auto text = run_interruptibly<std::pair<std::string, std::string>>(
            [&](const StudyControl& control, const std::atomic<bool>&) {
              TuneOptions oc = o;
              oc.control = &control;
              const TuneReport r = out.empty() ? tune_scenario_in_memory(*p.s, oc) : tune_scenario(*p.s, oc, out);
              return std::make_pair(tune_json(*p.s, oc, r), r.tuned_yaml);
            },
            progress);
        return py::make_tuple(text.first, text.second);
      },
      py::arg("scenario"), py::arg("controller"), py::arg("samples"), py::arg("seed"), py::arg("threads"),
      py::arg("input_limit"), py::arg("weights"), py::arg("evaluations"), py::arg("budget_s"), py::arg("starts"),
      py::arg("gains"), py::arg("bounds"), py::arg("out"), py::arg("figures"), py::arg("progress"));

  m.def(
      "_sweep",
      [](const PyScenario& p, const std::vector<std::string>& grid, long samples, std::uint64_t seed, int threads,
         const std::string& out, bool resume, bool figures, const py::object& progress) {
        SweepOptions o;
        o.grid = grid;
        o.samples = samples;
        o.seed = seed;
        o.threads = threads;
        o.resume = resume;
        o.figures = figures;
        const SweepReport rep = run_interruptibly<SweepReport>(
            [&](const StudyControl&, const std::atomic<bool>& cancel) {
              SweepOptions oc = o;
              oc.cancel = &cancel;
              return sweep_scenario(*p.s, oc, out);
            },
            progress);
        return rep.result.partial;
      },
      py::arg("scenario"), py::arg("grid"), py::arg("samples"), py::arg("seed"), py::arg("threads"), py::arg("out"),
      py::arg("resume"), py::arg("figures"), py::arg("progress"));

  m.def(
      "_rate",
      [](const PyScenario& p, double tolerance, double min_rate, double max_rate, double relative_tol,
         const py::object& progress) {
        RateOptions o;
        o.tolerance = tolerance;
        o.min_rate = min_rate;
        o.max_rate = max_rate;
        o.relative_tol = relative_tol;
        const auto results = run_interruptibly<std::vector<RateResult>>(
            [&](const StudyControl& control, const std::atomic<bool>&) { return find_min_rates(*p.s, o, control); },
            progress);
        py::dict d;
        for (const auto& r : results) {
          py::dict x;
          x["found"] = r.found;
          x["rate"] = r.rate;
          x["failing_rate"] = r.failing_rate;
          x["tolerance"] = r.tolerance;
          x["continuous_error"] = r.continuous_error;
          x["evaluations"] = r.evaluations;
          x["failure"] = r.failure;
          d[py::str(r.controller)] = x;
        }
        return d;
      },
      py::arg("scenario"), py::arg("tolerance"), py::arg("min_rate"), py::arg("max_rate"), py::arg("relative_tol"),
      py::arg("progress"));
}
