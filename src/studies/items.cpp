#include "studies/items.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <set>
#include <thread>

#include "studies/workers.hpp"

namespace contrail {

namespace {

using Clock = std::chrono::steady_clock;
using detail::ByteReader;
using detail::ByteWriter;

/// Message tags of a shared study (studies/distributed.hpp).
enum Tag : int {
  kRequest = 101,  ///< rank -> 0: int32 n, the items it can take
  kItems,          ///< 0 -> rank: the items handed out (int64 each); none: no more
  kResult,         ///< rank -> 0: int64 item, then the result's bytes
  kDone,           ///< rank -> 0: its part is over: double busy_s, int64 items run
  kFailure,        ///< rank -> 0: int32 exit code, string message
  kStop,           ///< 0 -> rank: stop now
};

/// How long rank 0 waits for the others to confirm a stop before it gives up
/// on leaving cleanly (the launcher then ends the job: StudyComm::abort).
constexpr auto kStopGrace = std::chrono::seconds(10);
/// The coordinator's and the servers' polling period while nothing happens:
/// from kPollMin, doubling up to kPollMax (a closed-loop run takes
/// milliseconds, and each rank holds an item in reserve per thread, so the
/// wait costs no throughput; polling faster would cost CPU).
constexpr auto kPollMin = std::chrono::microseconds(50);
constexpr auto kPollMax = std::chrono::microseconds(2000);

/// The next polling period: back to the shortest after activity, else twice as long.
std::chrono::microseconds next_poll(std::chrono::microseconds poll, bool activity) {
  return activity ? kPollMin : std::min(poll * 2, kPollMax);
}

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

ErrorKind kind_of(int code) {
  switch (code) {
    case 2:
      return ErrorKind::kUsage;
    case 3:
      return ErrorKind::kNumerical;
    case 4:
      return ErrorKind::kIo;
    default:
      return ErrorKind::kInternal;
  }
}

/// The exit code and message of an exception.
std::pair<int, std::string> describe(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const Error& x) {
    return {x.exit_code(), x.what()};
  } catch (const std::exception& x) {
    return {static_cast<int>(ErrorKind::kInternal), std::string("internal error: ") + x.what()};
  } catch (...) {
    return {static_cast<int>(ErrorKind::kInternal), "internal error: unknown exception"};
  }
}

/// State shared by the coordinator's threads.
struct Pool {
  Pool(const detail::ItemPlan& p, const StudyControl& c) : plan(p), control(c) {}
  const detail::ItemPlan& plan;
  const StudyControl& control;
  std::mutex mu;
  std::condition_variable cv;
  std::size_t cursor = 0;
  std::deque<long> requeued;  ///< items handed back by a rank that stopped
  long remote_outstanding = 0;
  bool stopping = false;
  std::exception_ptr failure;
  double busy_s = 0.0;
  long items_run = 0;

  /// The next item for a local thread or a request, under the lock.
  bool take(long* item) {
    if (!requeued.empty()) {
      *item = requeued.front();
      requeued.pop_front();
      return true;
    }
    if (cursor < plan.todo.size()) {
      *item = plan.todo[cursor++];
      return true;
    }
    return false;
  }
  void fail(std::exception_ptr e) {
    if (!failure) failure = std::move(e);
    stopping = true;
    cv.notify_all();
  }

  /// One of rank 0's worker threads.
  void work() {
    for (;;) {
      long item = 0;
      {
        std::unique_lock<std::mutex> lock(mu);
        for (;;) {
          if (stopping || control.cancelled()) return;
          if (take(&item)) break;
          if (remote_outstanding == 0) return;  // nothing can come back to run
          cv.wait_for(lock, std::chrono::milliseconds(20));
        }
      }
      std::string bytes;
      const auto t0 = Clock::now();
      bool ok = false;
      try {
        ok = plan.run(item, &bytes);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        fail(std::current_exception());
        return;
      }
      std::lock_guard<std::mutex> lock(mu);
      busy_s += seconds(Clock::now() - t0);
      ++items_run;
      if (!ok) {  // interrupted (a cancel): not a result; it stays to do
        requeued.push_front(item);
        continue;
      }
      if (failure) return;
      try {
        plan.complete(item, std::move(bytes));
      } catch (...) {
        fail(std::current_exception());
        return;
      }
    }
  }
};

StudyEffort coordinate(const detail::ItemPlan& plan, const StudyControl& control, StudyComm* comm) {
  Pool pool(plan, control);
  StudyEffort effort;
  effort.threads = plan.threads;
  const int size = comm ? comm->size() : 1;
  effort.ranks = size;
  if (size <= 1) {
    detail::run_workers(plan.threads, [&](int) { pool.work(); });
    if (pool.failure) std::rethrow_exception(pool.failure);
    effort.busy_s = pool.busy_s;
    effort.items_run = pool.items_run;
    return effort;
  }
  std::vector<std::thread> threads;
  threads.reserve(static_cast<std::size_t>(plan.threads));
  for (int t = 0; t < plan.threads; ++t) threads.emplace_back([&pool] { pool.work(); });
  std::vector<std::set<long>> held(static_cast<std::size_t>(size));
  std::vector<bool> done(static_cast<std::size_t>(size), false);
  int ranks_done = 1;  // rank 0's own part ends with its threads
  double remote_busy = 0.0;
  long remote_items = 0;
  bool stop_sent = false, clean = true;
  Clock::time_point stop_time;
  auto poll = kPollMin;
  try {
    for (;;) {
      bool activity = false;
      int source = 0, tag = 0;
      std::string bytes;
      while (comm->receive(&source, &tag, &bytes)) {
        activity = true;
        const auto r = static_cast<std::size_t>(source);
        ByteReader in(bytes);
        if (tag == kRequest) {
          const auto want = in.get<std::int32_t>();
          std::string reply;
          ByteWriter out(&reply);
          {
            std::lock_guard<std::mutex> lock(pool.mu);
            long item = 0;
            for (std::int32_t k = 0; k < want && !pool.stopping && !control.cancelled() && pool.take(&item); ++k) {
              out.put<std::int64_t>(item);
              held[r].insert(item);
              ++pool.remote_outstanding;
            }
          }
          comm->send(source, kItems, std::move(reply));
        } else if (tag == kResult) {
          const long item = static_cast<long>(in.get<std::int64_t>());
          std::string result = bytes.substr(sizeof(std::int64_t));
          std::lock_guard<std::mutex> lock(pool.mu);
          if (held[r].erase(item)) --pool.remote_outstanding;
          if (!pool.failure) {
            try {
              plan.complete(item, std::move(result));
            } catch (...) {
              pool.fail(std::current_exception());
            }
          }
        } else if (tag == kDone) {
          remote_busy += in.get<double>();
          remote_items += static_cast<long>(in.get<std::int64_t>());
          if (!done[r]) ++ranks_done;
          done[r] = true;
          std::lock_guard<std::mutex> lock(pool.mu);
          // A rank that stopped on its own hands its items back.
          for (long item : held[r]) pool.requeued.push_back(item);
          pool.remote_outstanding -= static_cast<long>(held[r].size());
          held[r].clear();
          pool.cv.notify_all();
        } else if (tag == kFailure) {
          const int code = in.get<std::int32_t>();
          const std::string message = in.get_string();
          std::lock_guard<std::mutex> lock(pool.mu);
          pool.fail(std::make_exception_ptr(Error(kind_of(code), "rank " + std::to_string(source) + ": " + message)));
        }
      }
      bool stopping = false;
      {
        std::lock_guard<std::mutex> lock(pool.mu);
        if (control.cancelled()) pool.stopping = true;
        stopping = pool.stopping;
      }
      if (stopping && !stop_sent) {
        for (int r = 1; r < size; ++r)
          if (!done[static_cast<std::size_t>(r)]) comm->send(r, kStop, std::string());
        stop_sent = true;
        stop_time = Clock::now();
        pool.cv.notify_all();
      }
      if (ranks_done == size) break;
      if (stop_sent && Clock::now() - stop_time > kStopGrace) {
        clean = false;
        break;
      }
      if (!activity) std::this_thread::sleep_for(poll);
      poll = next_poll(poll, activity);
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(pool.mu);
    pool.fail(std::current_exception());
    clean = false;
  }
  for (auto& t : threads) t.join();
  effort.busy_s = pool.busy_s + remote_busy;
  effort.items_run = pool.items_run + remote_items;
  if (clean) comm->set_phase(StudyComm::Phase::kDone);
  if (pool.failure) std::rethrow_exception(pool.failure);
  return effort;
}

/// A rank other than 0: runs the items rank 0 hands it.
StudyEffort serve(const detail::ItemPlan& plan, const StudyControl& control, StudyComm* comm) {
  std::mutex mu;
  std::condition_variable cv_work, cv_main;
  std::deque<long> queue;
  std::vector<std::pair<long, std::string>> outbox;
  int running = 0, live = plan.threads;
  bool no_more = false, stop = false;
  std::exception_ptr failure;
  double busy_s = 0.0;
  long items_run = 0;
  auto work = [&] {
    for (;;) {
      long item = 0;
      {
        std::unique_lock<std::mutex> lock(mu);
        for (;;) {
          if (stop || failure || control.cancelled() || (queue.empty() && no_more)) {
            --live;
            cv_main.notify_one();
            return;
          }
          if (!queue.empty()) {
            item = queue.front();
            queue.pop_front();
            ++running;
            break;
          }
          cv_work.wait_for(lock, std::chrono::milliseconds(20));
        }
      }
      std::string bytes;
      const auto t0 = Clock::now();
      bool ok = false;
      std::exception_ptr error;
      try {
        ok = plan.run(item, &bytes);
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mu);
      --running;
      busy_s += seconds(Clock::now() - t0);
      ++items_run;
      if (error && !failure) failure = error;
      if (ok && !error) outbox.emplace_back(item, std::move(bytes));
      cv_main.notify_one();
    }
  };
  std::vector<std::thread> threads;
  threads.reserve(static_cast<std::size_t>(plan.threads));
  for (int t = 0; t < plan.threads; ++t) threads.emplace_back(work);
  bool requested = false, failure_sent = false;
  const int target = 2 * plan.threads;  // items running or queued here: one in reserve per thread
  auto poll = kPollMin;
  try {
    for (;;) {
      int source = 0, tag = 0;
      std::string bytes;
      bool activity = false;
      while (comm->receive(&source, &tag, &bytes)) {
        activity = true;
        std::lock_guard<std::mutex> lock(mu);
        if (tag == kItems) {
          requested = false;
          ByteReader in(bytes);
          if (in.at_end()) no_more = true;
          while (!in.at_end()) queue.push_back(static_cast<long>(in.get<std::int64_t>()));
        } else if (tag == kStop) {
          stop = true;
        }
        cv_work.notify_all();
      }
      std::vector<std::pair<long, std::string>> ready;
      std::exception_ptr failed;
      int want = 0, alive = 0;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (control.cancelled()) stop = true;
        ready.swap(outbox);
        failed = failure;
        if (!no_more && !stop && !failure && !requested) want = target - static_cast<int>(queue.size()) - running;
        alive = live;
      }
      for (auto& [item, result] : ready) {
        std::string msg;
        ByteWriter(&msg).put<std::int64_t>(item);
        msg += result;
        comm->send(0, kResult, std::move(msg));
      }
      if (failed && !failure_sent) {
        const auto [code, message] = describe(failed);
        std::string msg;
        ByteWriter w(&msg);
        w.put<std::int32_t>(code);
        w.put_string(message);
        comm->send(0, kFailure, std::move(msg));
        failure_sent = true;
        std::lock_guard<std::mutex> lock(mu);
        stop = true;
        cv_work.notify_all();
      }
      if (want > 0) {
        std::string msg;
        ByteWriter(&msg).put<std::int32_t>(want);
        comm->send(0, kRequest, std::move(msg));
        requested = true;
      }
      if (alive == 0 && ready.empty() && !requested) {
        std::lock_guard<std::mutex> lock(mu);
        if (outbox.empty()) break;
      }
      activity = activity || !ready.empty() || want > 0;
      std::unique_lock<std::mutex> lock(mu);
      if (outbox.empty()) cv_main.wait_for(lock, poll);  // a finished item wakes it at once
      poll = next_poll(poll, activity);
    }
    std::string msg;
    ByteWriter w(&msg);
    w.put<double>(busy_s);
    w.put<std::int64_t>(items_run);
    comm->send(0, kDone, std::move(msg));
  } catch (...) {
    {
      std::lock_guard<std::mutex> lock(mu);
      stop = true;
      if (!failure) failure = std::current_exception();
    }
    cv_work.notify_all();
    for (auto& t : threads) t.join();
    throw;  // a transport failure: this rank cannot leave cleanly
  }
  for (auto& t : threads) t.join();
  comm->set_phase(StudyComm::Phase::kDone);
  if (failure) throw StudyAborted(kind_of(describe(failure).first));
  StudyEffort effort;
  effort.ranks = comm->size();
  effort.threads = plan.threads;
  effort.busy_s = busy_s;
  effort.items_run = items_run;
  return effort;
}

}  // namespace

std::string fingerprint_of(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void start_shared_study(StudyComm* comm, const std::string& fingerprint, const Error* local_error) {
  if (!comm || comm->size() <= 1) {
    if (local_error) throw *local_error;
    return;
  }
  if (comm->phase() != StudyComm::Phase::kIdle)
    throw Error(ErrorKind::kInternal, "a shared study was started twice on rank " + std::to_string(comm->rank()));
  std::string mine;
  ByteWriter w(&mine);
  w.put<std::uint8_t>(local_error ? 1 : 0);
  if (local_error) {
    w.put<std::int32_t>(local_error->exit_code());
    w.put_string(local_error->what());
  } else {
    w.put_string(fingerprint);
  }
  const std::vector<std::string> all = comm->gather(mine, 0);
  std::string verdict;
  if (comm->rank() == 0) {
    std::string first;
    for (std::size_t r = 0; r < all.size() && verdict.empty(); ++r) {
      ByteReader in(all[r]);
      const bool failed = in.get<std::uint8_t>() != 0;
      ByteWriter v(&verdict);
      if (failed) {
        const auto code = in.get<std::int32_t>();
        const std::string message = in.get_string();
        v.put<std::int32_t>(code);
        v.put_string(r == 0 ? message : "rank " + std::to_string(r) + ": " + message);
        continue;
      }
      const std::string fp = in.get_string();
      if (r == 0) {
        first = fp;
      } else if (fp != first) {
        v.put<std::int32_t>(static_cast<std::int32_t>(ErrorKind::kUsage));
        v.put_string("rank " + std::to_string(r) +
                     " would run another study than rank 0 (its scenario or options differ: give every rank the "
                     "same arguments, with the same files on every node)");
      }
    }
  }
  comm->broadcast(&verdict, 0);
  if (verdict.empty()) {
    comm->set_phase(StudyComm::Phase::kStudy);
    return;
  }
  // Every rank leaves: none waits for another.
  comm->set_phase(StudyComm::Phase::kDone);
  ByteReader in(verdict);
  const ErrorKind kind = kind_of(in.get<std::int32_t>());
  const std::string message = in.get_string();
  if (comm->rank() != 0) throw StudyAborted(kind);
  if (local_error) throw *local_error;
  throw Error(kind, message);
}

namespace detail {

StudyEffort run_items(const ItemPlan& plan, const StudyControl& control, StudyComm* comm) {
  const bool shared = comm && comm->size() > 1;
  if (shared && comm->phase() != StudyComm::Phase::kStudy)
    throw Error(ErrorKind::kInternal,
                "a shared study ran before start_shared_study on rank " + std::to_string(comm->rank()));
  if (plan.threads < 1) throw_usage("threads must be >= 1 (got " + std::to_string(plan.threads) + ")");
  if (shared && comm->rank() != 0) return serve(plan, control, comm);
  return coordinate(plan, control, shared ? comm : nullptr);
}

}  // namespace detail

}  // namespace contrail
