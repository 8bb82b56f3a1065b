#pragma once
/// @file
/// How a caller follows and stops a study: a progress callback and a cancel
/// callback, both optional. The studies print nothing; a command-line tool
/// turns progress into a progress bar (io/progress.hpp), a notebook into a
/// widget, a service into log lines.

#include <functional>
#include <string_view>

namespace contrail {

/// One progress report. `fraction` is in [0, 1]; `done`/`total` count the
/// study's items (samples, runs, bisection steps) when it has them (else 0).
struct StudyProgress {
  std::string_view study;  ///< "run", "montecarlo", "rate", "certify", "reproduce"
  std::string_view item;   ///< what is being worked on: a controller's name, or empty
  double fraction = 0.0;
  long done = 0, total = 0;
  double elapsed_s = 0.0;    ///< wall time since the study started
  std::string_view message;  ///< a finished step, in words ("cbr: ok, 20 s simulated ..."), or empty
};

/// Callbacks of a study. Both may be empty. They are called from the thread
/// running the study; a study with worker threads serialises its progress
/// calls but may poll `cancel` from any worker (it must be thread-safe then).
struct StudyControl {
  std::function<void(const StudyProgress&)> progress;
  /// Polled between simulation steps and between items; true stops the study:
  /// runs end with status interrupted, a Monte Carlo study is partial.
  std::function<bool()> cancel;

  bool cancelled() const { return cancel && cancel(); }
  void report(const StudyProgress& p) const {
    if (progress) progress(p);
  }
};

}  // namespace contrail
