// Output writers: CSV header and round-trip numbers, summary.json fields and
// NaN -> null, atomic output folders, run_scenario.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "contrail/core/error.hpp"
#include "contrail/io/output.hpp"
#include "contrail/io/run.hpp"
#include "contrail/io/scenario.hpp"
#include "support/text.hpp"

namespace contrail {
namespace {

namespace fs = std::filesystem;

const std::string kSrc = CONTRAIL_SOURCE_DIR;

/// A fresh, empty folder for one test.
fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("contrail_test_output_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// Entries of `dir` whose name contains `part`.
int count_with(const fs::path& dir, const std::string& part) {
  int k = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(part) != std::string::npos) ++k;
  return k;
}

TEST(Output, CsvHeaderIsExact) {
  EXPECT_EQ(TrajectoryRecorder::csv_header(2), "t,q_1,q_2,dq_1,dq_2,qr_1,qr_2,dqr_1,dqr_2,e_1,e_2,de_1,de_2,u_1,u_2");
  EXPECT_EQ(TrajectoryRecorder::csv_header(1), "t,q_1,dq_1,qr_1,dqr_1,e_1,de_1,u_1");
}

TEST(Output, FormatDoubleRoundTrips) {
  for (double v : {0.1, 1.0 / 3.0, -2.5e-300, 9.8, 1e22, 0.0}) EXPECT_EQ(std::stod(format_double(v)), v);
  EXPECT_EQ(format_double(2.0), "2");
}

TEST(Output, RecorderWritesErrorColumns) {
  TrajectoryRecorder rec(2);
  Vec q(2), qd(2), qr(2), qrd(2), qrdd(2), u(2);
  q << 1.0, 2.0;
  qd << 0.5, 0.25;
  qr << 0.1, 0.2;
  qrd << 0.0, 1.0;
  qrdd.setZero();
  u << 3.0, 1.0 / 3.0;
  rec.on_sample(Sample{0.5, view(q), view(qd), view(qr), view(qrd), view(qrdd), view(u)});
  ASSERT_EQ(rec.rows(), 1u);
  EXPECT_EQ(rec.at(0, 9), 1.0 - 0.1);    // e_1
  EXPECT_EQ(rec.at(0, 12), 0.25 - 1.0);  // de_2
  const fs::path dir = scratch("csv");
  write_trajectory_csv((dir / "t.csv").string(), rec);
  std::ifstream in(dir / "t.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_EQ(header, TrajectoryRecorder::csv_header(2));
  EXPECT_EQ(row, "0.5,1,2,0.5,0.25,0.1,0.2,0,1,0.9,1.8,0.5,-0.75,3,0.3333333333333333");
}

TEST(Output, SummaryJsonHasTheFieldsAndNullForNaN) {
  RunSummary s;
  s.scenario = "sc";
  s.controller = "cbr";
  s.type = "cbr_direct";
  s.result.status = RunStatus::kDiverged;
  s.result.t_end = 1.5;
  s.result.message = "state beyond bound";
  s.result.stats.steps = 42;
  s.metrics.rms_error = Vec::Constant(2, std::numeric_limits<double>::quiet_NaN());
  s.metrics.max_abs_error = Vec::Zero(2);
  s.metrics.peak_abs_input = Vec::Ones(2);
  s.metrics.total_variation_input = Vec::Ones(2);
  const std::string text = summary_json(s);
  EXPECT_EQ(text.find("nan"), std::string::npos) << text;
  EXPECT_EQ(text.find("NaN"), std::string::npos) << text;
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["scenario"], "sc");
  EXPECT_EQ(j["controller"], "cbr");
  EXPECT_EQ(j["type"], "cbr_direct");
  EXPECT_EQ(j["status"], to_string(RunStatus::kDiverged));
  EXPECT_EQ(j["t_end"], 1.5);
  EXPECT_EQ(j["message"], "state beyond bound");
  for (const char* k : {"rms_error", "max_abs_error", "settling_time", "peak_abs_input", "total_variation_input",
                        "control_energy", "t_a", "settling_tolerance"})
    EXPECT_TRUE(j["metrics"].contains(k)) << k;
  EXPECT_TRUE(j["metrics"]["rms_error"][0].is_null());
  EXPECT_TRUE(j["metrics"]["settling_time"].is_null());
  for (const char* k : {"steps", "rejected_steps", "rhs_evaluations", "controller_evaluations", "output_samples"})
    EXPECT_TRUE(j["stats"].contains(k)) << k;
  EXPECT_EQ(j["stats"]["steps"], 42);
  EXPECT_EQ(j["integrator"]["method"], "cvode_bdf");  // the default integrator
  EXPECT_TRUE(j.contains("wall_time_s"));
}

TEST(Output, AtomicDirectoryCommitReplacesAndCleansUp) {
  const fs::path root = scratch("atomic");
  const std::string target = (root / "out").string();
  fs::create_directories(target);
  std::ofstream(root / "out" / "stale.txt") << "old";
  {
    AtomicDirectory dir(target);
    EXPECT_TRUE(fs::exists(dir.path()));
    write_text_file(dir.path() + "/new.txt", "new");
    EXPECT_TRUE(fs::exists(root / "out" / "stale.txt"));  // untouched until commit
    dir.commit();
  }
  EXPECT_TRUE(fs::exists(root / "out" / "new.txt"));
  EXPECT_FALSE(fs::exists(root / "out" / "stale.txt"));
  EXPECT_EQ(count_with(root, ".tmp-"), 0);
  EXPECT_EQ(count_with(root, ".old-"), 0);
  {
    AtomicDirectory dir((root / "never").string());
    write_text_file(dir.path() + "/x.txt", "x");
  }  // no commit: nothing appears
  EXPECT_FALSE(fs::exists(root / "never"));
  EXPECT_EQ(count_with(root, ".tmp-"), 0);
}

TEST(Output, RunScenarioWritesEveryControllerAtomically) {
  const fs::path root = scratch("run");
  const Scenario s =
      load_scenario_file(kSrc + "/examples/two_link_arm.yaml", {"simulation.horizon=1", "simulation.output_dt=0.01"});
  RunOptions opt;
  std::string staged_seen;
  opt.after_runs = [&](const std::string& staging, const RunReport& r) {
    staged_seen = staging;
    EXPECT_EQ(r.runs.size(), 2u);
    write_text_file(staging + "/comparison.csv", "x\n");
  };
  const RunReport report = run_scenario(s, (root / "res").string(), opt);
  EXPECT_TRUE(report.all_ok());
  EXPECT_EQ(report.exit_code(), 0);
  EXPECT_NE(staged_seen.find("res.tmp-"), std::string::npos);
  for (const char* c : {"cbr", "computed_torque"}) {
    EXPECT_TRUE(fs::exists(root / "res" / c / "trajectory.csv")) << c;
    EXPECT_TRUE(fs::exists(root / "res" / c / "summary.json")) << c;
  }
  EXPECT_TRUE(fs::exists(root / "res" / "comparison.csv"));
  EXPECT_TRUE(fs::exists(root / "res" / "scenario.yaml"));
  EXPECT_EQ(count_with(root, ".tmp-"), 0);
  ASSERT_EQ(report.runs[0].trajectory->rows(), 101u);

  // A failure in the hook leaves neither the folder nor its staging copy.
  opt.after_runs = [](const std::string&, const RunReport&) { throw Error(ErrorKind::kIo, "disk full"); };
  EXPECT_THROW(run_scenario(s, (root / "failed").string(), opt), Error);
  EXPECT_FALSE(fs::exists(root / "failed"));
  EXPECT_EQ(count_with(root, ".tmp-"), 0);
}

TEST(Output, RunScenarioIntoAFolderThatCannotBeMadeIsAnIoErrorAndWritesNothing) {
  // The folders and files are made while the simulations start
  // (io/run.cpp): their failure is still the study's one error, on one
  // thread and on several, with nothing written. The parent of the output
  // folder is a regular file, so the staging folder cannot be made. The
  // paper scenario's 10 001 rows a run would take a while: the simulations
  // stop at their first block of rows or earlier (the failure is polled as a
  // cancel), so the call returns promptly, and without a deadlock.
  const fs::path root = scratch("unmakeable");
  std::ofstream(root / "file") << "not a folder";
  const Scenario paper = load_scenario_string(default_scenario_yaml(), "<built-in>", {});
  const Scenario arm =
      load_scenario_file(kSrc + "/examples/two_link_arm.yaml", {"simulation.horizon=1", "simulation.output_dt=0.01"});
  for (const Scenario* s : {&paper, &arm})
    for (const int threads : {1, 2}) {
      RunOptions opt;
      opt.threads = threads;
      try {
        run_scenario(*s, (root / "file" / "res").string(), opt);
        ADD_FAILURE() << "no error, " << threads << " threads";
      } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::kIo) << e.what();
        EXPECT_NE(std::string(e.what()).find("cannot create"), std::string::npos) << e.what();
      }
      std::vector<std::string> left;
      for (const auto& entry : fs::directory_iterator(root)) left.push_back(entry.path().filename().string());
      EXPECT_EQ(left, std::vector<std::string>{"file"}) << threads << " threads";
    }
  std::ifstream in(root / "file");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "not a folder");
}

using contrail::testing::line_col;

TEST(Output, BytesForMessagesAndFreeSpace) {
  EXPECT_EQ(format_bytes(2147483648.0), "2 GiB");
  EXPECT_EQ(format_bytes(1536.0), "1.5 KiB");
  EXPECT_EQ(format_bytes(100.0), "100 bytes");
  EXPECT_EQ(message_number(9.1e12), "9.1e12");
  EXPECT_EQ(message_number(20002.0), "20002");
  EXPECT_EQ(message_number(1e-12), "1e-12");
  const fs::path root = scratch("space");
  const double here = available_bytes(root.string());
  EXPECT_GT(here, 0.0);
  EXPECT_TRUE(std::isfinite(here));
  // A folder not created yet: the file system of its nearest existing parent.
  EXPECT_GT(available_bytes((root / "not" / "yet").string()), 0.0);
  EXPECT_FALSE(fs::exists(root / "not"));
}

/// Bytes in all files under `dir`.
double bytes_under(const fs::path& dir) {
  double b = 0.0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) b += static_cast<double>(e.file_size());
  return b;
}

TEST(Output, RunEstimateBoundsWhatARunWrites) {
  const fs::path root = scratch("estimate");
  const Scenario s = load_scenario_file(kSrc + "/examples/paper_cart_pendulum.yaml", {"simulation.horizon=2"});
  for (const bool figures : {false, true}) {
    RunOptions opt;
    opt.figures = figures;
    const OutputEstimate e = estimate_run_output(s, opt);
    EXPECT_EQ(e.rows, 2.0 * 2001.0);  // trajectory rows of the two controllers
    const fs::path out = root / (figures ? "with" : "without");
    run_scenario(s, out.string(), opt);
    const double actual = bytes_under(out);
    EXPECT_GE(e.bytes, actual) << figures;
    if (!figures) {
      EXPECT_LE(e.bytes, 3.0 * actual);
    }
  }
}

TEST(Output, RunOverTheLimitIsRefusedBeforeAnythingIsWritten) {
  const fs::path root = scratch("limit");
  const std::string out = (root / "nested" / "results").string();
  const auto message = [&](const Scenario& s) {
    try {
      run_scenario(s, out, RunOptions{});
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kUsage);
      return std::string(e.what());
    }
    ADD_FAILURE() << "no error";
    return std::string();
  };
  // The paper run (about 8 MB) against a limit of 1e6 bytes: located at the file's horizon.
  std::string m =
      message(load_scenario_string(default_scenario_yaml(), "<built-in>", {"simulation.max_output_bytes=1e6"}));
  const std::string at = line_col(default_scenario_yaml(), "  horizon: 10", 11);
  EXPECT_EQ(
      m.rfind("<built-in>:" + at + ": simulation.horizon: a run of 2 controllers would write about 20002 rows (", 0),
      0u)
      << m;
  EXPECT_NE(m.find(" bytes) to " + out +
                   ", over the limit of 977 KiB (shorten simulation.horizon, raise simulation.output_dt, or raise "
                   "simulation.max_output_bytes)"),
            std::string::npos)
      << m;
  // Once 6.9 GB written before it was stopped.
  m = message(load_scenario_file(kSrc + "/examples/paper_cart_pendulum.yaml", {"simulation.output_dt=1e-12"}));
  EXPECT_EQ(m.rfind("--set simulation.output_dt: simulation.output_dt: a run of 2 controllers would write about 2e13 "
                    "rows (8.03e15 bytes) to " +
                        out +
                        ", over the limit of 2 GiB (raise simulation.output_dt, shorten simulation.horizon, or "
                        "raise simulation.max_output_bytes)",
                    0),
            0u)
      << m;
  // Under a raised limit, the free space of the file system still bounds it.
  const Scenario vast =
      load_scenario_file(kSrc + "/examples/paper_cart_pendulum.yaml",
                         {"simulation.horizon=1000", "simulation.output_dt=1e-8", "simulation.max_output_bytes=1e300"});
  if (estimate_run_output(vast, RunOptions{}).bytes > available_bytes(out)) {
    m = message(vast);
    EXPECT_NE(m.find("free on its file system (raise simulation.output_dt, shorten simulation.horizon, or free some "
                     "space)"),
              std::string::npos)
        << m;
  }
  EXPECT_FALSE(fs::exists(root / "nested"));
  EXPECT_EQ(count_with(root, ".tmp-"), 0);
}

TEST(Output, DivergedRunIsRecordedNotThrown) {
  const fs::path root = scratch("diverged");
  const Scenario s = load_scenario_file(kSrc + "/examples/paper_cart_pendulum.yaml",
                                        {"simulation.state_bound=1.5", "simulation.horizon=2"});
  const RunReport report = run_scenario(s, (root / "res").string(), RunOptions{});
  EXPECT_FALSE(report.all_ok());
  EXPECT_EQ(report.exit_code(), 3);
  std::ifstream in(root / "res" / "cbr" / "summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["status"], to_string(report.runs[0].summary.result.status));
  EXPECT_NE(j["status"], "ok");
}

TEST(Output, LargeCsvIsWrittenInChunksAndReadsBack) {
  // Over TextFileWriter::kChunk bytes: several flushes; every number round-trips.
  TrajectoryRecorder rec(1);
  Vec q(1), qd(1), qr(1), qrd(1), qrdd(1), u(1);
  for (int k = 0; k < 20000; ++k) {
    q << std::sin(0.001 * k) / 3.0;
    qd << -std::exp(-1e-4 * k);
    qr << 1e-300 * k;
    qrd << 1e300 / (k + 1);
    qrdd.setZero();
    u << (k % 7 == 0 ? std::numeric_limits<double>::quiet_NaN() : 1.0 / (k + 3));
    rec.on_sample(Sample{0.001 * k, view(q), view(qd), view(qr), view(qrd), view(qrdd), view(u)});
  }
  const fs::path dir = scratch("bigcsv");
  write_trajectory_csv((dir / "t.csv").string(), rec);
  ASSERT_GT(fs::file_size(dir / "t.csv"), 2 * TextFileWriter::kChunk);
  std::ifstream in(dir / "t.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, TrajectoryRecorder::csv_header(1));
  std::size_t row = 0;
  while (std::getline(in, line)) {
    std::size_t col = 0, at = 0;
    for (;;) {
      const std::size_t end = std::min(line.find(',', at), line.size());
      const std::string cell = line.substr(at, end - at);
      const double want = rec.at(row, static_cast<int>(col));
      if (std::isnan(want))
        EXPECT_EQ(cell, "nan");
      else
        EXPECT_EQ(std::stod(cell), want) << row << "," << col;
      ++col;
      if (end == line.size()) break;
      at = end + 1;
    }
    ASSERT_EQ(col, 8u);
    ++row;
  }
  EXPECT_EQ(row, rec.rows());
}

TEST(Output, RowsFormattedInTheChunkBufferAreTheBytesOfTheStringPath) {
  // TextFileWriter::put_rows formats in place; put(append_trajectory_rows)
  // formats into a string first. Rows of 3, 15 and 83 numbers (the widest the
  // buffer's spare room holds without growing) and of 120 (past it), in
  // blocks of odd sizes, so that rows straddle the chunks (TextFileWriter::kChunk).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> mag(-30.0, 30.0);
  for (const std::size_t c : {3u, 15u, 83u, 120u}) {
    // About 1 MB of text or more: rows cross several chunks.
    const std::size_t rows = std::max<std::size_t>(3000, 1'000'000 / (18 * c));
    std::vector<double> data(c * rows);
    for (double& v : data) v = std::ldexp(1.0 + 0.3 * mag(rng), static_cast<int>(mag(rng)));
    const fs::path dir = scratch("putrows" + std::to_string(c));
    {
      TextFileWriter a((dir / "in_place.csv").string()), b((dir / "string.csv").string());
      std::size_t r = 0, block = 1;
      while (r < rows) {
        const std::size_t k = std::min<std::size_t>(block, rows - r);
        a.put_rows(data.data() + r * c, k, c);
        std::string text;
        append_trajectory_rows(text, data.data() + r * c, k, c);
        b.put(text);
        r += k;
        block = block * 3 % 509 + 1;
      }
      a.close();
      b.close();
    }
    ASSERT_GT(fs::file_size(dir / "in_place.csv"), 2 * TextFileWriter::kChunk) << c;
    std::ifstream fa(dir / "in_place.csv", std::ios::binary), fb(dir / "string.csv", std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(fa)), {}), sb((std::istreambuf_iterator<char>(fb)), {});
    EXPECT_TRUE(sa == sb) << c << " columns: the files differ";
  }
}

TEST(Output, UnwritableFileIsAnIoError) {
  try {
    write_text_file("/nonexistent-dir/x.csv", "x");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
    EXPECT_NE(std::string(e.what()).find("cannot write /nonexistent-dir/x.csv"), std::string::npos);
  }
}

TEST(Output, RunScenarioOnThreadsWritesTheSameFiles) {
  // One thread per controller or one for all, the trajectories kept in the
  // report or written by the simulations as they come (the CLI's way):
  // byte-identical outputs, and the per-run lines in the controllers' order.
  // 1001 rows: blocks of 256 and a partial one.
  const fs::path root = scratch("threads");
  const Scenario s =
      load_scenario_file(kSrc + "/examples/two_link_arm.yaml", {"simulation.horizon=1", "simulation.output_dt=0.001"});
  std::vector<std::string> logs, names;
  for (const bool keep : {true, false})
    for (int threads : {1, 2}) {
      RunOptions opt;
      opt.figures = false;
      opt.threads = threads;
      opt.keep_trajectories = keep;
      std::ostringstream log;
      opt.log = &log;
      const std::string name = std::to_string(threads) + (keep ? "kept" : "streamed");
      const RunReport r = run_scenario(s, (root / name).string(), opt);
      ASSERT_EQ(r.runs.size(), 2u);
      EXPECT_EQ(r.runs[0].summary.controller, s.controllers[0].name);
      for (const auto& run : r.runs) {
        EXPECT_EQ(static_cast<bool>(run.trajectory), keep);
        if (keep) {
          EXPECT_EQ(run.trajectory->rows(), 1001u);
        }
      }
      logs.push_back(log.str());
      names.push_back(name);
    }
  const auto read = [](const fs::path& f) {
    std::ifstream in(f);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  for (const auto& c : s.controllers)
    for (const char* f : {"trajectory.csv", "assumptions.csv"}) {
      const std::string ta = read(root / names[0] / c.name / f);
      EXPECT_FALSE(ta.empty());
      if (std::string(f) == "trajectory.csv") {
        EXPECT_EQ(std::count(ta.begin(), ta.end(), '\n'), 1002);
      }
      for (std::size_t k = 1; k < names.size(); ++k)
        EXPECT_EQ(ta, read(root / names[k] / c.name / f)) << names[k] << ": " << c.name << "/" << f;
    }
  // "cbr: ok, ..." then "computed_torque: ok, ..." in both logs.
  for (const auto& log : logs) {
    const auto first = log.find(s.controllers[0].name + ": "), second = log.find(s.controllers[1].name + ": ");
    ASSERT_NE(first, std::string::npos) << log;
    ASSERT_NE(second, std::string::npos) << log;
    EXPECT_LT(first, second) << log;
  }
  RunOptions bad;
  bad.threads = -1;
  EXPECT_THROW(run_scenario(s, (root / "bad").string(), bad), Error);
  EXPECT_FALSE(fs::exists(root / "bad"));
}

}  // namespace
}  // namespace contrail
