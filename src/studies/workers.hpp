#pragma once
/// @file
/// The studies' worker threads (internal to src/studies): `worker(t)` for
/// t = 0 .. threads - 1, each on a thread of its own, joined before the call
/// returns; with one thread (or fewer) the worker runs on the caller's thread.
/// The workers share their work through the caller's atomic counter and catch
/// their own exceptions (a thread must not throw).

#include <thread>
#include <vector>

namespace contrail::detail {

template <class Worker>
void run_workers(int threads, Worker&& worker) {
  if (threads <= 1) {
    worker(0);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) pool.emplace_back([&worker, t] { worker(t); });
  for (auto& th : pool) th.join();
}

}  // namespace contrail::detail
