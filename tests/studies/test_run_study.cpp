// The run study on a Problem built in C++ (no scenario file): typed results,
// progress and cancel callbacks.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <vector>

#include "contrail/studies/run.hpp"
#include "problem_fixture.hpp"

namespace contrail {
namespace {

TEST(RunStudy, RunsEveryControllerOfAPlainProblem) {
  const Problem p = testing::paper_problem(2.0);
  const std::vector<ControllerRun> runs = run_problem(p, RunStudyOptions{});
  ASSERT_EQ(runs.size(), 2u);
  for (std::size_t c = 0; c < runs.size(); ++c) {
    const ControllerRun& r = runs[c];
    EXPECT_TRUE(r.ok()) << r.summary.result.message;
    EXPECT_EQ(r.summary.controller, p.controllers[c].name);
    EXPECT_EQ(r.summary.type, p.controllers[c].type);
    EXPECT_EQ(r.summary.scenario, "paper_in_code");
    EXPECT_DOUBLE_EQ(r.summary.result.t_end, 2.0);
    // 2 s at 0.01 s: 201 output rows of 1 + 7 n values.
    ASSERT_TRUE(r.trajectory);
    EXPECT_EQ(r.trajectory->rows(), 201u);
    // The recorded error column is q - qr: at t = 0, e_1 = 2 - sin 0.
    EXPECT_DOUBLE_EQ(r.trajectory->at(0, 9), 2.0);
    // Both controllers more than halve the initial error |e_1(0)| = 2 over
    // [1, 2] s (CBR's slow closed-loop mode decays at about 0.9/s).
    EXPECT_LT(r.summary.metrics.max_abs_error.maxCoeff(), 1.0) << r.summary.controller;
    // Assumption 2 along the run: the paper's ratio stays near 1.1.
    EXPECT_GT(r.summary.min_inertia_ratio, 0.9);
    EXPECT_LT(r.summary.max_inertia_ratio, 1.3);
  }
  EXPECT_DOUBLE_EQ(runs[0].summary.eps, 4.0);  // from traits(), not the C++ type
  EXPECT_TRUE(std::isnan(runs[1].summary.eps));
}

TEST(RunStudy, WithoutRecordingKeepsOnlyTheMetrics) {
  const Problem p = testing::paper_problem(1.0);
  RunStudyOptions o;
  o.record = false;
  const ControllerRun quiet = run_controller(p, p.controllers[0], o);
  const ControllerRun full = run_controller(p, p.controllers[0], RunStudyOptions{});
  EXPECT_EQ(quiet.trajectory->rows(), 0u);
  EXPECT_TRUE(quiet.inertia.empty());
  // The metrics do not depend on what is recorded.
  EXPECT_EQ(quiet.summary.metrics.rms_error, full.summary.metrics.rms_error);
  EXPECT_EQ(quiet.summary.metrics.peak_abs_input, full.summary.metrics.peak_abs_input);
}

TEST(RunStudy, AStreamedTrajectoryComesInBlocksHoldingTheRowsAKeptOneHas) {
  // 1 s at 0.01 s: 101 rows, in blocks of 16 (six full, then the five left
  // from the final flush), each block holding the kept trajectory's rows.
  const Problem p = testing::paper_problem(1.0);
  const ControllerRun kept = run_controller(p, p.controllers[0], RunStudyOptions{});
  ASSERT_TRUE(kept.trajectory);
  ASSERT_EQ(kept.trajectory->rows(), 101u);
  RunStudyOptions o;
  o.trajectory_block_rows = 16;
  std::vector<std::size_t> firsts, sizes;
  std::vector<double> values;
  o.trajectory_sink = [&](const TrajectoryRecorder& block) {
    firsts.push_back(block.first_row());
    sizes.push_back(block.rows());
    EXPECT_EQ(block.columns(), kept.trajectory->columns());
    values.insert(values.end(), block.data().begin(), block.data().end());
  };
  const ControllerRun streamed = run_controller(p, p.controllers[0], o);
  EXPECT_FALSE(streamed.trajectory);  // handed on, not kept
  EXPECT_EQ(firsts, (std::vector<std::size_t>{0, 16, 32, 48, 64, 80, 96}));
  EXPECT_EQ(sizes, (std::vector<std::size_t>{16, 16, 16, 16, 16, 16, 5}));
  const auto& all = kept.trajectory->data();
  EXPECT_TRUE(std::equal(values.begin(), values.end(), all.begin(), all.end()));
  // Recording does not change the run: the same metrics and inertia samples.
  EXPECT_EQ(streamed.summary.metrics.rms_error, kept.summary.metrics.rms_error);
  EXPECT_EQ(streamed.inertia.size(), kept.inertia.size());

  // Rows a multiple of the block: the final flush hands on an empty block.
  o.trajectory_block_rows = 101;
  firsts.clear();
  sizes.clear();
  values.clear();
  (void)run_controller(p, p.controllers[0], o);
  EXPECT_EQ(firsts, (std::vector<std::size_t>{0, 101}));
  EXPECT_EQ(sizes, (std::vector<std::size_t>{101, 0}));

  // What the sink throws ends the run with that error.
  o.trajectory_sink = [](const TrajectoryRecorder&) { throw std::runtime_error("disk full"); };
  EXPECT_THROW((void)run_controller(p, p.controllers[0], o), std::runtime_error);
}

TEST(RunStudy, ProgressIsReportedAndEndsWithTheStatusLine) {
  const Problem p = testing::paper_problem(1.0);
  RunStudyOptions o;
  std::vector<double> fractions;
  std::vector<std::string> messages;
  o.control.progress = [&](const StudyProgress& s) {
    EXPECT_EQ(s.study, "run");
    EXPECT_EQ(s.item, "cbr");
    if (s.message.empty()) {
      fractions.push_back(s.fraction);
    } else {
      messages.emplace_back(s.message);
    }
  };
  const ControllerRun r = run_controller(p, p.controllers[0], o);
  ASSERT_TRUE(r.ok());
  ASSERT_GT(fractions.size(), 10u);  // about every 1% of the horizon
  for (std::size_t k = 1; k < fractions.size(); ++k) EXPECT_GE(fractions[k], fractions[k - 1]);
  EXPECT_LE(fractions.back(), 1.0);
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_EQ(messages[0], run_status_line(r));
  EXPECT_EQ(messages[0].rfind("cbr: ok, 1 s simulated in ", 0), 0u) << messages[0];
}

TEST(RunStudy, CancelStopsTheRunAsInterrupted) {
  const Problem p = testing::paper_problem(5.0);
  RunStudyOptions o;
  std::atomic<int> polls{0};
  o.control.cancel = [&] { return ++polls > 50; };  // after 50 steps
  const ControllerRun r = run_controller(p, p.controllers[1], o);
  EXPECT_EQ(r.summary.result.status, RunStatus::kInterrupted);
  EXPECT_LT(r.summary.result.t_end, 5.0);
  EXPECT_NE(run_status_line(r).find("interrupted at t = "), std::string::npos) << run_status_line(r);
}

TEST(RunStudy, CompleteUncertaintyFillsUndeclaredParametersWithNominalValues) {
  Problem p = testing::paper_problem(1.0);
  p.uncertainty = {{"l", 0.8, 1.0}};
  const std::vector<ParameterRange> all = p.complete_uncertainty();
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all[0].name, "M");
  EXPECT_EQ(all[0].lo, 10.0);
  EXPECT_EQ(all[0].hi, 10.0);
  EXPECT_EQ(all[2].name, "l");
  EXPECT_TRUE(all[2].is_range());
  const auto ranged = p.ranged_parameters();
  ASSERT_EQ(ranged.size(), 1u);
  EXPECT_EQ(ranged[0].first, 2);  // l is theta[2]
  EXPECT_EQ(p.find_controller("ct"), &p.controllers[1]);
  EXPECT_EQ(p.find_controller("nope"), nullptr);
}

}  // namespace
}  // namespace contrail
