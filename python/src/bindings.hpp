#pragma once
/// @file
/// Shared pieces of the Python extension contrail._contrail (python/): the
/// conversions of arrays, the exception types, and the runner that keeps long
/// calls interruptible (GIL released, Ctrl-C polled, progress delivered on
/// the interpreter's thread).

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "contrail/core/error.hpp"
#include "contrail/core/types.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/studies/control.hpp"

namespace contrail::python {

namespace py = pybind11;

/// C-contiguous float64 arrays (converted from any array-like, lists included).
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A loaded scenario, shared by every Python object made from it (models,
/// controllers and results keep it alive).
using ScenarioPtr = std::shared_ptr<const Scenario>;

/// The controller `name` of the scenario, or a usage Error (contrail.ScenarioError)
/// listing the names it has.
const ControllerSpec& find_controller_or_throw(const Scenario& s, const std::string& name);

/// One finished study step, or the latest progress, for the Python side.
struct ProgressEvent {
  std::string study, item, message;
  double fraction = 0.0, elapsed_s = 0.0;
  long done = 0, total = 0;
};
py::dict to_dict(const ProgressEvent& e);

/// Runs `work(control)` on a worker thread with the GIL released. The calling
/// (interpreter) thread wakes every 50 ms: it checks for signals (Ctrl-C sets
/// the study's cancel flag, the study stops at its next poll, and the
/// KeyboardInterrupt is raised once it has), and hands the progress reports to
/// `progress` (a callable taking a dict, or None). Exceptions of the work are
/// rethrown here (contrail::Error becomes contrail.ScenarioError and its kin).
/// `work` is called as work(control, cancel): the same flag as a StudyControl
/// and as the std::atomic<bool> that the writers of io/ take.
template <class R, class Work>
R run_interruptibly(Work&& work, const py::object& progress) {
  std::mutex mutex;
  std::condition_variable cv;
  bool finished = false;
  std::vector<ProgressEvent> pending;
  std::atomic<bool> cancel{false};
  StudyControl control;
  control.cancel = [&cancel] { return cancel.load(std::memory_order_relaxed); };
  if (!progress.is_none())
    control.progress = [&](const StudyProgress& p) {
      ProgressEvent e{
          std::string(p.study), std::string(p.item), std::string(p.message), p.fraction, p.elapsed_s, p.done, p.total};
      std::lock_guard<std::mutex> lock(mutex);
      // Keep every finished step; of the plain reports only the latest.
      if (!pending.empty() && pending.back().message.empty())
        pending.back() = std::move(e);
      else
        pending.push_back(std::move(e));
    };
  std::optional<R> result;
  std::exception_ptr error;
  std::optional<py::error_already_set> python_error;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        result.emplace(work(control, cancel));
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mutex);
      finished = true;
      cv.notify_all();
    });
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      const bool done = cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return finished; });
      std::vector<ProgressEvent> events;
      events.swap(pending);
      lock.unlock();
      {
        py::gil_scoped_acquire acquire;
        if (!python_error) {
          if (PyErr_CheckSignals() != 0) {
            python_error.emplace();  // KeyboardInterrupt (or what the handler raised)
            cancel = true;
          } else {
            try {
              for (const auto& e : events) progress(to_dict(e));
            } catch (py::error_already_set& e) {
              python_error.emplace(std::move(e));
              cancel = true;
            }
          }
        }
      }
      lock.lock();
      if (done) break;
    }
    lock.unlock();
    worker.join();
  }
  if (python_error) throw std::move(*python_error);
  if (error) std::rethrow_exception(error);
  return std::move(*result);
}

/// Registers Model, Controller, TruePlant (bind_models.cpp).
void bind_models(py::module_& m);

/// The nominal model of a scenario, the controller named `name`, a fresh true
/// plant: the Python objects (bind_models.cpp).
py::object make_model(const ScenarioPtr& scenario);
py::object make_controller(const ScenarioPtr& scenario, const std::string& name);
py::object make_true_plant(const ScenarioPtr& scenario);

}  // namespace contrail::python
