// The Monte Carlo study on a C++ Problem: samples delivered in index order,
// results independent of the thread count and of how the index range is
// split, cancellation, progress.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <vector>

#include "contrail/core/error.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "problem_fixture.hpp"

namespace contrail {
namespace {

/// Keeps every delivered sample.
class Collect final : public SampleSink {
 public:
  void on_sample(const SampleResult& s) override { samples.push_back(s); }
  std::vector<SampleResult> samples;
};

/// Bit-identical (NaN equals NaN: a settling time may be missing).
bool identical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

Problem short_problem() {
  Problem p = testing::paper_problem(0.5);
  p.simulation.output_dt = 0.05;
  return p;
}

TEST(MonteCarloStudy, SamplesCountTheTimeTheirInputWasClipped) {
  // CBR's initial input (about 2e4 N on the cart) is clipped by a 500 N
  // limit; computed torque's stays under it. Without limits nothing is clipped.
  Problem p = short_problem();
  const auto cols = sample_metric_columns(2);
  const auto sat = static_cast<std::size_t>(std::find(cols.begin(), cols.end(), "saturated_time_1") - cols.begin());
  ASSERT_EQ(cols.size() - sat, 2u);  // the last two columns
  MonteCarloStudyOptions o;
  o.samples = 2;
  Collect free_run;
  run_montecarlo_study(p, o, free_run);
  for (const auto& s : free_run.samples)
    for (const auto& run : s.runs) {
      EXPECT_EQ(run.metrics[sat], 0.0);
      EXPECT_EQ(run.metrics[sat + 1], 0.0);
    }
  TruePlant limited = p.make_true_plant();
  limited.set_input_limits(Vec::Constant(2, 500.0), Vec());
  p.true_plant_prototype = std::make_shared<TruePlant>(std::move(limited));
  Collect clipped;
  run_montecarlo_study(p, o, clipped);
  for (const auto& s : clipped.samples) {
    ASSERT_TRUE(s.runs[0].ok());
    EXPECT_GT(s.runs[0].metrics[sat], 0.0);  // cbr
    EXPECT_LE(s.runs[0].metrics[sat], p.simulation.horizon);
  }
}

TEST(MonteCarloStudy, DeliversSamplesInIndexOrderWithEveryController) {
  const Problem p = short_problem();
  MonteCarloStudyOptions o;
  o.samples = 8;
  o.threads = 3;
  Collect sink;
  const MonteCarloResult r = run_montecarlo_study(p, o, sink);
  EXPECT_EQ(r.completed, 8);
  EXPECT_EQ(r.requested, 8);
  EXPECT_FALSE(r.partial);
  ASSERT_EQ(sink.samples.size(), 8u);
  for (std::size_t k = 0; k < sink.samples.size(); ++k) {
    const SampleResult& s = sink.samples[k];
    EXPECT_EQ(s.draw.index, static_cast<long>(k));
    ASSERT_EQ(s.runs.size(), 2u);
    for (const SampleRun& run : s.runs) {
      EXPECT_TRUE(run.ok());
      EXPECT_EQ(run.metrics.size(), sample_metric_columns(2).size());
    }
    // Drawn inside the declared ranges; the fixed and the time-varying
    // parameters keep their true-plant values.
    EXPECT_GE(s.draw.theta[0], 10.0);
    EXPECT_LE(s.draw.theta[0], 12.0);
    EXPECT_GE(s.draw.theta[2], 0.8);
    EXPECT_LE(s.draw.theta[2], 1.0);
    EXPECT_EQ(s.draw.theta[1], 1.1);
  }
  // The envelope brackets every finished run's error: e_1(0) = 2 exactly.
  ASSERT_EQ(r.envelopes.size(), 2u);
  EXPECT_DOUBLE_EQ(r.envelopes[0].lo[0][0], 2.0);
  EXPECT_DOUBLE_EQ(r.envelopes[0].hi[0][0], 2.0);
  EXPECT_EQ(r.envelopes[0].t.size(), 51u);  // every 10 ms over 0.5 s
}

TEST(MonteCarloStudy, ResultsDoNotDependOnThreadsOrOnSplitting) {
  const Problem p = short_problem();
  MonteCarloStudyOptions o;
  o.samples = 6;
  o.seed = 42;
  o.distribution = Distribution::kTruncatedNormal;
  o.q0_spread = testing::v2(0.1, 0.1);
  Collect one, three, head, tail;
  run_montecarlo_study(p, o, one);
  MonteCarloStudyOptions o3 = o;
  o3.threads = 3;
  run_montecarlo_study(p, o3, three);
  MonteCarloStudyOptions oa = o, ob = o;
  oa.count = 2;
  ob.first = 2;
  run_montecarlo_study(p, oa, head);
  run_montecarlo_study(p, ob, tail);
  ASSERT_EQ(one.samples.size(), 6u);
  ASSERT_EQ(three.samples.size(), 6u);
  ASSERT_EQ(head.samples.size() + tail.samples.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    const SampleResult& split = k < 2 ? head.samples[k] : tail.samples[k - 2];
    for (const SampleResult* other : std::vector<const SampleResult*>{&three.samples[k], &split}) {
      EXPECT_EQ(other->draw.state, one.samples[k].draw.state);
      EXPECT_EQ(other->draw.theta, one.samples[k].draw.theta);
      EXPECT_EQ(other->draw.q0, one.samples[k].draw.q0);
      for (std::size_t c = 0; c < 2; ++c)
        EXPECT_TRUE(identical(other->runs[c].metrics, one.samples[k].runs[c].metrics));
    }
    // A replay of sample k alone draws the same plant.
    EXPECT_EQ(draw_sample(p, o, static_cast<long>(k)).theta, one.samples[k].draw.theta);
  }
}

TEST(MonteCarloStudy, CancelGivesAPartialStudyOfWholeSamples) {
  const Problem p = short_problem();
  MonteCarloStudyOptions o;
  o.samples = 50;
  o.threads = 2;
  std::atomic<bool> stop{false};
  Collect sink;
  StudyControl control;
  control.cancel = [&] { return stop.load(); };
  std::vector<long> done;
  control.progress = [&](const StudyProgress& s) {
    done.push_back(s.done);
    EXPECT_EQ(s.total, 50);
    if (s.done >= 3) stop = true;
  };
  const MonteCarloResult r = run_montecarlo_study(p, o, sink, control);
  EXPECT_TRUE(r.partial);
  EXPECT_GE(r.completed, 3);
  EXPECT_LT(r.completed, 50);
  EXPECT_EQ(static_cast<long>(sink.samples.size()), r.completed);
  for (const SampleResult& s : sink.samples) EXPECT_EQ(s.runs.size(), 2u);  // no half sample
  for (std::size_t k = 1; k < done.size(); ++k) EXPECT_GT(done[k], done[k - 1]);
}

TEST(MonteCarloStudy, RefusesBadOptionsBeforeRunning) {
  const Problem p = short_problem();
  Collect sink;
  MonteCarloStudyOptions o;
  o.samples = 0;
  EXPECT_THROW(run_montecarlo_study(p, o, sink), Error);
  o = {};
  o.threads = 0;
  EXPECT_THROW(run_montecarlo_study(p, o, sink), Error);
  o = {};
  o.first = 100;
  EXPECT_THROW(run_montecarlo_study(p, o, sink), Error);
  o = {};
  o.dq0_spread = Vec::Ones(3);
  EXPECT_THROW(run_montecarlo_study(p, o, sink), Error);
  Problem fixed = p;
  fixed.uncertainty = {{"m", 1.1, 1.1}};
  EXPECT_THROW(run_montecarlo_study(fixed, MonteCarloStudyOptions{}, sink), Error);
  EXPECT_TRUE(sink.samples.empty());
}

TEST(MonteCarloStudy, AnExceptionInTheSinkReachesTheCaller) {
  class Throwing final : public SampleSink {
   public:
    void on_sample(const SampleResult&) override { throw Error(ErrorKind::kIo, "disk full"); }
  } sink;
  const Problem p = short_problem();
  MonteCarloStudyOptions o;
  o.samples = 4;
  o.threads = 2;
  EXPECT_THROW(run_montecarlo_study(p, o, sink), Error);
}

}  // namespace
}  // namespace contrail
