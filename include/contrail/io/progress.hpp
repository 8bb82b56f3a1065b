#pragma once
/// @file
/// Progress on a terminal or a log: the StudyControl (studies/control.hpp)
/// that the command-line tool hands to the studies. The studies print nothing
/// themselves.

#include <atomic>
#include <iosfwd>

#include "contrail/studies/control.hpp"

namespace contrail {

/// For runs: a finished run's line (StudyProgress::message) goes to `log`;
/// with `live`, a "NAME: 45% (t = 4.5 s)" line is rewritten with \r once a run
/// has taken a second, at most every 0.2 s (t = t0 + fraction * horizon).
/// `cancel` (may be null) is polled. `log` null: silent.
StudyControl run_progress(std::ostream* log, bool live, double t0, double horizon, const std::atomic<bool>* cancel);

/// For studies of many items (Monte Carlo): a bar "[====   ] 40/100 samples,
/// 12.3 samples/s, ETA 5 s", rewritten with \r every 0.2 s on a terminal
/// (`tty`), else a line every 5 s; always at the last item.
StudyControl sample_progress(std::ostream* log, bool tty, const std::atomic<bool>* cancel);

/// Messages only (StudyProgress::message, one line each): rate, reproduce.
StudyControl message_progress(std::ostream* log, const std::atomic<bool>* cancel = nullptr);

}  // namespace contrail
