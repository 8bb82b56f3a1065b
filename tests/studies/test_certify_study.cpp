// The certify study on a C++ Problem: typed results, region samples drawn
// from per-sample streams (a larger study extends a smaller one), the
// reference's period as the time window.
#include <gtest/gtest.h>

#include <cmath>

#include "contrail/core/error.hpp"
#include "contrail/studies/certify.hpp"
#include "problem_fixture.hpp"

namespace contrail {
namespace {

Problem short_problem() {
  Problem p = testing::paper_problem(1.0);
  p.simulation.output_dt = 0.01;
  return p;
}

CertifyOptions small(int samples) {
  CertifyOptions o;
  o.samples = samples;
  o.synthesize = false;
  o.stride = 5;
  return o;
}

TEST(CertifyStudy, ReportsTheAlongRunConditionAndTheRegion) {
  const Problem p = short_problem();
  const Certificate c = certify_problem(p, small(40));
  ASSERT_EQ(c.controllers.size(), 2u);
  EXPECT_EQ(c.problem, "paper_in_code");
  // The window: one period of the reference (2 pi), capped at the horizon.
  EXPECT_DOUBLE_EQ(c.period, 1.0);
  const ControllerCertificate& cbr = c.controllers[0];
  EXPECT_EQ(cbr.run_status, RunStatus::kOk);
  EXPECT_EQ(cbr.t.size(), 21u);  // 101 output samples, every 5th
  EXPECT_EQ(cbr.rate.size(), cbr.t.size());
  ASSERT_TRUE(cbr.paper_condition);  // Theorem 1's (17)
  EXPECT_EQ(cbr.paper_condition->theorem, 1);
  EXPECT_EQ(cbr.condition.size(), cbr.t.size());
  EXPECT_TRUE(std::isfinite(cbr.paper_condition->max_lambda));
  EXPECT_EQ(cbr.region.samples, 40);
  EXPECT_EQ(cbr.region.failed_samples, 0);
  EXPECT_TRUE(std::isfinite(cbr.region.worst_rate));
  EXPECT_DOUBLE_EQ(cbr.assumptions.eps, 4.0);
  ASSERT_TRUE(cbr.assumptions.assumption2_holds);
  EXPECT_TRUE(*cbr.assumptions.assumption2_holds);  // the paper's ratio ~1.1 is inside [1/4, 4]
  EXPECT_FALSE(cbr.assumptions.assumption1_holds);  // no xi given
  EXPECT_FALSE(cbr.synthesis);
  // Computed torque has no paper condition.
  EXPECT_FALSE(c.controllers[1].paper_condition);
  EXPECT_TRUE(c.controllers[1].condition.empty());
}

TEST(CertifyStudy, ALargerRegionStudyExtendsASmallerOne) {
  // Sample k comes from stream (seed, k): the first 30 samples of a study of
  // 60 are the study of 30, so its worst rate can only be lower or equal.
  const Problem p = short_problem();
  const Certificate a = certify_problem(p, small(30));
  const Certificate b = certify_problem(p, small(60));
  const Certificate a2 = certify_problem(p, small(30));
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_LE(b.controllers[c].region.worst_rate, a.controllers[c].region.worst_rate);  // identity metric here
    EXPECT_GE(b.controllers[c].region.max_spectral_abscissa, a.controllers[c].region.max_spectral_abscissa);
    EXPECT_EQ(a2.controllers[c].region.worst_rate, a.controllers[c].region.worst_rate);
    EXPECT_EQ(a2.controllers[c].region.worst.theta, a.controllers[c].region.worst.theta);
    if (b.controllers[c].region.worst.index < 30) {
      EXPECT_EQ(b.controllers[c].region.worst_rate, a.controllers[c].region.worst_rate);
    }
  }
  CertifyOptions other = small(30);
  other.seed = 2;
  const Certificate d = certify_problem(p, other);
  EXPECT_NE(d.controllers[0].region.worst.theta, a.controllers[0].region.worst.theta);
}

TEST(CertifyStudy, RegionSamplesStayInTheDeclaredSetAndTheBox) {
  Problem p = short_problem();
  CertifyOptions o = small(50);
  o.e_box = testing::v2(0.1, 0.2);
  o.de_box = testing::v2(0.3, 0.4);
  const Certificate c = certify_problem(p, o);
  for (const auto& cc : c.controllers) {
    const RegionResult& r = cc.region;
    EXPECT_LE(std::abs(r.worst.e[0]), 0.1);
    EXPECT_LE(std::abs(r.worst.e[1]), 0.2);
    EXPECT_LE(std::abs(r.worst.de[0]), 0.3);
    EXPECT_LE(std::abs(r.worst.de[1]), 0.4);
    EXPECT_GE(r.worst.theta[0], 10.0);
    EXPECT_LE(r.worst.theta[0], 12.0);
    EXPECT_GE(r.worst.theta[2], 0.8);
    EXPECT_LE(r.worst.theta[2], 1.0);
    EXPECT_DOUBLE_EQ(r.worst.theta[3], 9.8 + std::sin(r.worst.t));  // g(t), the declared function
    EXPECT_GE(r.worst.t, 0.0);
    EXPECT_LE(r.worst.t, 1.0);
  }
}

TEST(CertifyStudy, RefusesInvalidOptions) {
  const Problem p = short_problem();
  CertifyOptions o = small(10);
  o.paper_beta = 0.0;
  EXPECT_THROW(certify_problem(p, o), Error);
  o = small(10);
  o.e_box = Vec::Ones(3);
  EXPECT_THROW(certify_problem(p, o), Error);
}

TEST(CertifyStudy, PeriodComesFromTheReference) {
  Problem p = short_problem();
  p.simulation.horizon = 20.0;
  EXPECT_DOUBLE_EQ(certificate_period(p, CertifyOptions{}), 2.0 * M_PI);
  CertifyOptions o;
  o.period = 3.0;
  EXPECT_DOUBLE_EQ(certificate_period(p, o), 3.0);
  p.reference_prototype = std::make_shared<PointToPointReference>(testing::v2(0, 0), testing::v2(1, 1), 0.0, 2.0);
  EXPECT_DOUBLE_EQ(certificate_period(p, CertifyOptions{}), 20.0);  // not periodic: the horizon
}

}  // namespace
}  // namespace contrail
