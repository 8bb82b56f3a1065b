#include "contrail/io/progress.hpp"

#include <chrono>
#include <cstdio>
#include <iomanip>
#include <memory>
#include <ostream>
#include <string>

namespace contrail {

namespace {

using Clock = std::chrono::steady_clock;

std::function<bool()> poll(const std::atomic<bool>* cancel) {
  if (!cancel) return {};
  return [cancel] { return cancel->load(std::memory_order_relaxed); };
}

}  // namespace

StudyControl run_progress(std::ostream* log, bool live, double t0, double horizon, const std::atomic<bool>* cancel) {
  StudyControl c;
  c.cancel = poll(cancel);
  if (!log) return c;
  struct State {
    Clock::time_point last_print{};
    bool shown = false;
  };
  auto st = std::make_shared<State>();
  c.progress = [log, live, t0, horizon, st](const StudyProgress& p) {
    if (!p.message.empty()) {
      if (st->shown) *log << "\r" << std::string(p.item.size() + 24, ' ') << "\r";
      st->shown = false;
      *log << p.message << "\n" << std::flush;
      return;
    }
    if (!live) return;
    const auto now = Clock::now();
    if (p.elapsed_s < 1.0 || now - st->last_print < std::chrono::milliseconds(200)) return;
    st->last_print = now;
    st->shown = true;
    char buf[128];
    std::snprintf(buf, sizeof buf, "\r%.*s: %3.0f%% (t = %.3g s)   ", static_cast<int>(p.item.size()), p.item.data(),
                  100.0 * p.fraction, t0 + p.fraction * horizon);
    *log << buf << std::flush;
  };
  return c;
}

StudyControl sample_progress(std::ostream* log, bool tty, const std::atomic<bool>* cancel) {
  StudyControl c;
  c.cancel = poll(cancel);
  if (!log) return c;
  auto last_print = std::make_shared<Clock::time_point>(Clock::now());
  c.progress = [log, tty, last_print](const StudyProgress& p) {
    const auto now = Clock::now();
    const bool last = p.done == p.total;
    if (!(now - *last_print > std::chrono::milliseconds(tty ? 200 : 5000) || last)) return;
    *last_print = now;
    const double rate = p.elapsed_s > 0 ? static_cast<double>(p.done) / p.elapsed_s : 0.0;
    const int bar =
        static_cast<int>(30.0 * static_cast<double>(p.done) / static_cast<double>(std::max<long>(1, p.total)));
    *log << (tty ? "\r" : "") << "[" << std::string(static_cast<std::size_t>(bar), '=')
         << std::string(static_cast<std::size_t>(30 - bar), ' ') << "] " << p.done << "/" << p.total << " samples, "
         << std::fixed << std::setprecision(1) << rate << " samples/s, ETA " << std::setprecision(0)
         << (rate > 0 ? static_cast<double>(p.total - p.done) / rate : 0.0) << " s" << std::defaultfloat
         << (tty ? (last ? "\n" : "   ") : "\n") << std::flush;
  };
  return c;
}

StudyControl message_progress(std::ostream* log, const std::atomic<bool>* cancel) {
  StudyControl c;
  c.cancel = poll(cancel);
  if (!log) return c;
  c.progress = [log](const StudyProgress& p) {
    if (!p.message.empty()) *log << p.message << "\n" << std::flush;
  };
  return c;
}

}  // namespace contrail
