// The sweep study (studies/sweep.hpp): points run in any order on any number
// of threads give the same results; with samples, every point sees the same
// plants as the Monte Carlo study (common random numbers); the statistics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "contrail/controllers/cbr.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "contrail/studies/sweep.hpp"
#include "problem_fixture.hpp"

namespace contrail {
namespace {

/// The paper problem with CBR's eps replaced (a "grid" of one key).
Problem with_eps(double eps) {
  Problem p = testing::paper_problem(0.5);
  p.simulation.output_dt = 0.05;
  p.controllers[0].controller =
      std::make_shared<CbrDirect>(p.nominal, 400.0 * Mat::Identity(2, 2), 400.0 * Mat::Identity(2, 2), eps);
  return p;
}

bool identical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(SweepStudy, StatisticsInterpolateBetweenOrderStatisticsAndSkipNaN) {
  const SweepStats s = sweep_stats({4.0, 1.0, std::nan(""), 3.0, 2.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.p95, 3.0 + 0.85 * 1.0);  // position 0.95 * 3 = 2.85
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_TRUE(std::isnan(sweep_stats({std::nan("")}).mean));
}

TEST(SweepStudy, ResultsDoNotDependOnTheThreadCount) {
  const std::vector<Problem> points{with_eps(1.0), with_eps(4.0), with_eps(16.0)};
  SweepStudyOptions o;
  o.samples = 3;
  o.threads = 1;
  const SweepResult a = run_sweep_study(points, o);
  o.threads = 3;
  const SweepResult b = run_sweep_study(points, o);
  ASSERT_EQ(a.points.size(), 3u);
  EXPECT_EQ(a.items, 9);
  EXPECT_EQ(a.items_done, 9);
  EXPECT_FALSE(a.partial);
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t c = 0; c < 2; ++c) {
      EXPECT_TRUE(identical(a.points[i].cells[c].values, b.points[i].cells[c].values)) << i << " " << c;
      EXPECT_EQ(a.points[i].cells[c].ok, 3);
    }
  // eps changes CBR's error, and not computed torque's (the other controller).
  EXPECT_NE(a.points[0].cells[0].values[0], a.points[2].cells[0].values[0]);
  EXPECT_TRUE(identical(a.points[0].cells[1].values, a.points[2].cells[1].values));
}

TEST(SweepStudy, SamplesAreTheMonteCarloStudysPlants) {
  // Point 0 with 4 samples: its statistics are those of the Monte Carlo
  // study's 4 samples with the same seed (the same plants, the same runs).
  const Problem p = with_eps(4.0);
  SweepStudyOptions o;
  o.samples = 4;
  o.seed = 9;
  o.threads = 2;
  const SweepResult r = run_sweep_study({p}, o);
  struct Keep final : SampleSink {
    std::vector<SampleResult> s;
    void on_sample(const SampleResult& x) override { s.push_back(x); }
  } sink;
  MonteCarloStudyOptions mc;
  mc.samples = 4;
  mc.seed = 9;
  mc.envelope = false;
  Problem q = p;
  q.metrics.synthesize_metric = false;  // as the sweep's samples
  run_montecarlo_study(q, mc, sink);
  ASSERT_EQ(sink.s.size(), 4u);
  for (std::size_t c = 0; c < 2; ++c) {
    std::vector<double> rms1;
    for (const auto& s : sink.s) rms1.push_back(s.runs[c].metrics[0]);
    const SweepStats st = sweep_stats(rms1);
    EXPECT_EQ(r.points[0].cells[c].stats[0].mean, st.mean);
    EXPECT_EQ(r.points[0].cells[c].stats[0].max, st.max);
    EXPECT_EQ(r.points[0].cells[c].values[0], st.mean);
  }
}

TEST(SweepStudy, WithoutSamplesEachPointIsOneRunOnItsTruePlant) {
  SweepStudyOptions o;
  o.threads = 2;
  const SweepResult r = run_sweep_study({with_eps(2.0), with_eps(8.0)}, o);
  ASSERT_EQ(r.items, 2);
  for (const auto& pt : r.points) {
    ASSERT_EQ(pt.cells.size(), 2u);
    EXPECT_EQ(pt.cells[0].runs, 1);
    EXPECT_EQ(pt.cells[0].status, "ok");
    EXPECT_TRUE(pt.cells[0].stats.empty());
    EXPECT_EQ(pt.cells[0].values.size(), sample_metric_columns(2).size());
  }
}

TEST(SweepStudy, CompletedItemsAreTakenAsTheyAreAndOnlyTheRestRun) {
  const std::vector<Problem> points{with_eps(1.0), with_eps(4.0)};
  SweepStudyOptions o;
  o.samples = 2;
  o.threads = 2;
  std::vector<SweepItem> journal;
  o.on_item = [&](const SweepItem& it) { journal.push_back(it); };
  const SweepResult whole = run_sweep_study(points, o);
  ASSERT_EQ(journal.size(), 4u);  // every item reported once
  // Resume with items 0 and 3 done: only 1 and 2 run, and the result is the same.
  SweepStudyOptions r = o;
  for (const auto& it : journal)
    if (it.index == 0 || it.index == 3) r.completed.push_back(it);
  std::vector<long> ran;
  r.on_item = [&](const SweepItem& it) { ran.push_back(it.index); };
  const SweepResult resumed = run_sweep_study(points, r);
  std::sort(ran.begin(), ran.end());
  EXPECT_EQ(ran, (std::vector<long>{1, 2}));
  EXPECT_EQ(resumed.items_done, 4);
  for (std::size_t i = 0; i < 2; ++i)
    for (std::size_t c = 0; c < 2; ++c)
      EXPECT_TRUE(identical(whole.points[i].cells[c].values, resumed.points[i].cells[c].values));
  // An item of another sweep is refused.
  SweepStudyOptions bad = o;
  bad.completed = {journal[0]};
  bad.completed[0].index = 4;
  EXPECT_THROW(run_sweep_study(points, bad), Error);
}

TEST(SweepStudy, ValidatesItsPointsAndOptions) {
  SweepStudyOptions o;
  EXPECT_THROW(run_sweep_study({}, o), Error);
  Problem fewer = with_eps(1.0);
  fewer.controllers.pop_back();
  EXPECT_THROW(run_sweep_study({with_eps(1.0), fewer}, o), Error);
  o.threads = 0;
  EXPECT_THROW(run_sweep_study({with_eps(1.0)}, o), Error);
  o.threads = 1;
  o.samples = 2;
  Problem fixed = with_eps(1.0);
  fixed.uncertainty.clear();
  EXPECT_THROW(run_sweep_study({fixed}, o), Error);
}

}  // namespace
}  // namespace contrail
