/// @file
/// run_scenario: the run study on all controllers of a scenario, written atomically.

#include "contrail/io/run.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <thread>

#include "contrail/core/error.hpp"
#include "contrail/io/progress.hpp"
#include "contrail/plot/figures.hpp"

namespace contrail {

bool RunReport::all_ok() const {
  for (const auto& r : runs)
    if (!r.ok()) return false;
  return true;
}

int RunReport::exit_code() const { return all_ok() ? 0 : static_cast<int>(ErrorKind::kNumerical); }

void write_assumptions_csv(const std::string& path, const std::vector<InertiaRatioSample>& samples) {
  TextFileWriter out(path);
  out.put("t,true_inertia_norm,nominal_inertia_norm,ratio\n");
  for (const auto& s : samples) {
    for (double v : {s.t, s.true_norm, s.nominal_norm}) {
      out.put_double(v);
      out.put(',');
    }
    out.put_double(s.ratio);
    out.put('\n');
  }
  out.close();
}

OutputEstimate estimate_run_output(const Scenario& scenario, const RunOptions& options) {
  const SimulationOptions& o = scenario.simulation;
  const double n = scenario.model ? scenario.model->dof() : 1;
  const double runs = static_cast<double>(scenario.controllers.size());
  const double rows = output_rows(o);
  const double inertia_rows = std::ceil(rows / 10.0);  // assumptions.csv: every 10th output sample
  // u_applied_* too where the applied input may differ from the commanded one.
  const double groups =
      scenario.true_plant_prototype && scenario.true_plant_prototype->input_may_saturate() ? 8.0 : 7.0;
  double per_run = rows * (1.0 + groups * n) * kBytesPerNumber + 16.0 * (1.0 + groups * n)  // trajectory.csv
                   + inertia_rows * 4.0 * kBytesPerNumber + 64.0                            // assumptions.csv
                   + 8192.0;                                                                // summary.json
  double fixed = static_cast<double>(scenario.yaml.size());
  if (options.figures) {
    // Plot data: full resolution over the first 0.2 s, then about 3800 points
    // (plot/figures.cpp); the SVGs draw the same points: counted twice more.
    const double plotted = 0.2 / o.output_dt + 3802.0;
    per_run +=
        3.0 * (std::min(rows, plotted) * (1.0 + 4.0 * n) + std::min(inertia_rows, plotted) * 2.0) * kBytesPerNumber;
    fixed += 4.0 * 1024 * 1024 + runs * 1024.0 * (1.0 + n);  // PNGs, scripts, comparison.csv
  }
  OutputEstimate e;
  e.what = "a run of " + std::to_string(scenario.controllers.size()) + " controller" +
           (scenario.controllers.size() == 1 ? "" : "s");
  e.rows = runs * rows;
  e.bytes = runs * per_run + fixed;
  e.key = output_grid_key(o);
  e.location = scenario.location(e.key);
  e.remedy = e.key == "simulation.output_dt" ? "raise simulation.output_dt, shorten simulation.horizon"
                                             : "shorten simulation.horizon, raise simulation.output_dt";
  return e;
}

RunReport run_scenario(const Scenario& scenario, const std::string& out_dir, const RunOptions& options) {
  // Before anything is written (AtomicDirectory creates folders).
  if (options.threads < 0)
    throw Error(ErrorKind::kUsage, "run: threads must be >= 0 (got " + std::to_string(options.threads) + ")");
  check_output_size(estimate_run_output(scenario, options), out_dir, scenario.max_output_bytes);
  // The staging folder, the controllers' folders and their trajectory files
  // are made by this thread while the workers start and simulate (the
  // simulations need them only at their first block of rows): on this
  // project's VM the folders and files took 0.5 to 1.5 ms before the first
  // step (bench/RESULTS.md, session 24). `files_ready` says they are; an
  // error making them goes to every simulation waiting for them, and is the
  // study's error.
  std::optional<AtomicDirectory> dir;
  std::mutex files_m;
  std::condition_variable files_cv;
  bool files_ready = false;
  std::exception_ptr files_error;
  std::atomic<bool> files_failed{false};  // stops the simulations early (polled as a cancel)
  auto wait_files = [&] {
    std::unique_lock<std::mutex> lock(files_m);
    files_cv.wait(lock, [&] { return files_ready; });
    if (files_error) std::rethrow_exception(files_error);
  };
  RunReport report;
  const StudyControl control =
      run_progress(options.log, options.progress, scenario.simulation.t0, scenario.simulation.horizon, options.cancel);
  const std::size_t count = scenario.controllers.size();
  std::size_t threads = options.threads > 0 ? static_cast<std::size_t>(options.threads)
                                            : std::max(1U, std::thread::hardware_concurrency());
  threads = std::max<std::size_t>(1, threads);

  // The work items (a small task graph on `threads` workers): each
  // controller's simulation; after it, independently, its metric synthesis
  // and, with keep_trajectories, its trajectory.csv formatted in row chunks
  // (written in order as they come, at most `window` chunks formatted ahead of
  // the file, so memory stays bounded). Without keep_trajectories the
  // simulation formats and writes its rows itself, block by block as they
  // come. The controller's files are complete when its last item ends. The
  // per-run lines go to the log in the controllers' order, each as soon as it
  // and those before it are done. The files do not depend on `threads`.
  struct Job {
    std::optional<ControllerRun> run;
    RunStudyOptions study;
    std::string staged;
    std::unique_ptr<TextFileWriter> csv;
    std::size_t rows = 0, chunks = 0, dispatched = 0, flushed = 0;
    std::vector<std::string> text;   ///< formatted chunks not yet written
    std::vector<std::string> spare;  ///< written chunks' buffers, reused (fresh pages fault slowly on a VM)
    std::vector<char> ready;
    int pending = 0;  ///< items left after the simulation
    std::mutex m;
  };
  std::vector<Job> jobs(count);
  std::vector<std::optional<ControllerRun>> runs(count);
  std::vector<std::string> lines(count);
  std::vector<char> done(count, 0);
  std::vector<std::exception_ptr> errors(count);
  std::size_t released = 0;
  std::mutex mutex;  // lines, done, released, the log
  std::atomic<bool> failed{false};
  const std::size_t window = 2 * threads;
  constexpr std::size_t kChunkRows = 256;  // about 150 kB of text (n = 2): small enough to reuse heap memory

  std::deque<std::function<void()>> queue;
  std::mutex qm;
  std::condition_variable cv;
  std::size_t outstanding = 0;  // queued or running items
  auto push = [&](std::function<void()> item, bool urgent) {
    {
      std::lock_guard<std::mutex> lock(qm);
      ++outstanding;
      if (urgent)
        queue.push_front(std::move(item));
      else
        queue.push_back(std::move(item));
    }
    cv.notify_one();
  };

  auto finish = [&](std::size_t i) {
    std::lock_guard<std::mutex> lock(mutex);
    done[i] = 1;
    for (; released < count && done[released]; ++released)
      if (!lines[released].empty() && control.progress) {
        StudyProgress p;
        p.study = "run";
        p.item = scenario.controllers[released].name;
        p.fraction = 1.0;
        p.message = lines[released];
        control.progress(p);
      }
  };
  // Runs `body` for controller i; an error stops the study (the first one,
  // in the controllers' order, is rethrown below).
  auto guarded = [&](std::size_t i, auto&& body) {
    if (failed) return;
    try {
      body();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!errors[i]) errors[i] = std::current_exception();
      failed = true;
    }
  };
  // The last item of controller i writes its other files.
  auto item_done = [&](std::size_t i) {
    Job& job = jobs[i];
    {
      std::lock_guard<std::mutex> lock(job.m);
      if (--job.pending > 0) return;
    }
    guarded(i, [&] {
      if (job.csv) job.csv->close();
      job.csv.reset();
      write_summary_json(job.staged + "/summary.json", job.run->summary);
      write_assumptions_csv(job.staged + "/assumptions.csv", job.run->inertia);
      runs[i] = std::move(job.run);
    });
    finish(i);
  };
  std::function<void(std::size_t)> dispatch_chunks;  // job.m held
  auto format_chunk = [&](std::size_t i, std::size_t k) {
    Job& job = jobs[i];
    std::string text;
    {
      std::lock_guard<std::mutex> lock(job.m);
      if (!job.spare.empty()) {
        text = std::move(job.spare.back());
        job.spare.pop_back();
      }
    }
    text.clear();
    guarded(i, [&] {
      const std::size_t first = k * kChunkRows;
      append_trajectory_rows(text, *job.run->trajectory, first, std::min(job.rows, first + kChunkRows));
    });
    {
      std::lock_guard<std::mutex> lock(job.m);
      job.text[k] = std::move(text);
      job.ready[k] = 1;
      guarded(i, [&] {  // append every chunk whose predecessors are written
        for (; job.flushed < job.chunks && job.ready[job.flushed]; ++job.flushed) {
          job.csv->put(job.text[job.flushed]);
          job.spare.push_back(std::move(job.text[job.flushed]));
        }
      });
      dispatch_chunks(i);
    }
    item_done(i);
  };
  dispatch_chunks = [&](std::size_t i) {
    Job& job = jobs[i];
    for (; job.dispatched < job.chunks && job.dispatched < job.flushed + window; ++job.dispatched) {
      const std::size_t k = job.dispatched;
      push([&format_chunk, i, k] { format_chunk(i, k); }, false);
    }
  };
  // Without keep_trajectories: the simulation of controller i hands on a
  // block of rows, formatted and written on its thread, in order (nothing
  // else touches the file until the simulation is done). Handing blocks to an
  // idle worker instead was tried: in the scenarios measured the tail is a
  // metric synthesis, and no worker was idle while a simulation ran
  // (bench/RESULTS.md, session 22).
  auto stream_block = [&](std::size_t i, const TrajectoryRecorder& block) {
    Job& job = jobs[i];
    if (block.first_row() == 0) {
      wait_files();
      job.csv->put(TrajectoryRecorder::csv_header(block.dof(), block.has_applied()));
      job.csv->put('\n');
    }
    job.csv->put_rows(block.data().data(), block.rows(), static_cast<std::size_t>(block.columns()));
  };
  auto simulate_one = [&](std::size_t i) {
    Job& job = jobs[i];
    bool ran = false;
    guarded(i, [&] {
      const ControllerSpec& spec = scenario.controllers[i];
      RunStudyOptions& study = job.study;
      study.control.cancel = [&files_failed, user = control.cancel] {
        return files_failed.load(std::memory_order_relaxed) || (user && user());
      };
      study.defer_synthesis = true;
      if (control.progress)
        study.control.progress = [&, i](const StudyProgress& p) {
          std::lock_guard<std::mutex> lock(mutex);
          if (p.message.empty())
            control.progress(p);
          else
            lines[i] = p.message;  // released in order by finish()
        };
      if (!options.keep_trajectories)
        study.trajectory_sink = [&stream_block, i](const TrajectoryRecorder& block) { stream_block(i, block); };
      job.run = run_controller(scenario, spec, study);
      wait_files();  // (a run too short for a block of rows has not waited yet)
      if (options.keep_trajectories) {
        const TrajectoryRecorder& tr = *job.run->trajectory;
        job.csv->put(TrajectoryRecorder::csv_header(tr.dof(), tr.has_applied()));
        job.csv->put('\n');
        job.rows = tr.rows();
        job.chunks = (job.rows + kChunkRows - 1) / kChunkRows;
        job.text.resize(job.chunks);
        job.ready.assign(job.chunks, 0);
      }
      ran = true;
    });
    if (!ran) {
      finish(i);
      return;
    }
    std::lock_guard<std::mutex> lock(job.m);
    job.pending = 1 + static_cast<int>(job.chunks);
    push(
        [&, i] {
          guarded(i, [&] { finish_run_metric(*jobs[i].run, jobs[i].study); });
          item_done(i);
        },
        true);
    dispatch_chunks(i);
  };
  for (std::size_t i = 0; i < count; ++i) push([&simulate_one, i] { simulate_one(i); }, false);

  auto work = [&] {
    for (;;) {
      std::function<void()> item;
      {
        std::unique_lock<std::mutex> lock(qm);
        cv.wait(lock, [&] { return !queue.empty() || outstanding == 0; });
        if (queue.empty()) return;  // nothing queued or running: the study is done
        item = std::move(queue.front());
        queue.pop_front();
      }
      item();
      {
        std::lock_guard<std::mutex> lock(qm);
        if (--outstanding == 0) cv.notify_all();
      }
    }
  };
  auto make_files = [&] {
    try {
      dir.emplace(out_dir);
      for (std::size_t i = 0; i < count; ++i) {
        Job& job = jobs[i];
        job.staged = dir->path() + "/" + scenario.controllers[i].name;
        std::error_code ec;
        std::filesystem::create_directory(job.staged, ec);
        if (ec) throw Error(ErrorKind::kIo, "cannot create " + job.staged + ": " + ec.message());
        job.csv = std::make_unique<TextFileWriter>(job.staged + "/trajectory.csv");
      }
    } catch (...) {
      files_error = std::current_exception();
      files_failed = true;
    }
    {
      std::lock_guard<std::mutex> lock(files_m);
      files_ready = true;
    }
    files_cv.notify_all();
  };
  if (threads == 1) {
    make_files();
    if (files_error) std::rethrow_exception(files_error);
    work();
  } else {
    // (This thread as one of the workers, a thread fewer to start, was
    // slower: 1.073x over 41 interleaved rounds, bench/RESULTS.md, session 23.)
    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (std::size_t t = 0; t < threads; ++t) pool.emplace_back(work);
    make_files();  // does not throw: its error waits in files_error
    for (auto& t : pool) t.join();
  }
  if (files_error) std::rethrow_exception(files_error);  // as if nothing had started
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);  // the first controller's error, in order
  report.out_dir = dir->target();
  for (std::size_t i = 0; i < count; ++i) {
    report.dirs.push_back(dir->target() + "/" + scenario.controllers[i].name);
    report.runs.push_back(std::move(*runs[i]));
  }
  write_text_file(dir->path() + "/scenario.yaml", scenario.yaml);
  if (options.figures) {
    write_comparison_csv(dir->path());
    const FigureReport fig = render_figures(dir->path());
    if (options.log) {
      for (const auto& note : fig.notes) *options.log << "figures: " << note << "\n";
      if (fig.gnuplot) *options.log << "figures: " << fig.written.size() << " files in figures/\n";
    }
  }
  if (options.after_runs) options.after_runs(dir->path(), report);
  dir->commit();
  return report;
}

}  // namespace contrail
