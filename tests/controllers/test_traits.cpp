// Controllers describe themselves (ControllerTraits) instead of being
// recognised by their C++ type, and refuse a workspace made by another
// controller type.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/computed_torque.hpp"
#include "contrail/controllers/lbr.hpp"
#include "contrail/core/error.hpp"
#include "support/paper.hpp"

namespace contrail {
namespace {

using testing::PaperExample;
using testing::vec;

struct Battery {
  PaperExample p;
  std::vector<std::shared_ptr<const Controller>> all;
  Battery() {
    const Mat I = Mat::Identity(2, 2);
    all.push_back(std::make_shared<CbrDirect>(p.plant, 400 * I, 300 * I, 4.0, GeodesicOptions{7, GeodesicRule::kRk4}));
    all.push_back(std::make_shared<CbrDual>(p.plant, DualMetric{1.0, -0.5, 1.0}, 2.0, 50 * I, 3.0));
    all.push_back(std::make_shared<CbrLinear>(p.plant, 400 * I, 400 * I, Mat::Zero(2, 2), 2.5));
    all.push_back(std::make_shared<ComputedTorque>(p.plant, 100 * I, 20 * I));
    LbrGains g;
    g.lambda = 1.0;
    all.push_back(std::make_shared<LbrController>(p.plant, g, LbrBound{}));
  }
};

TEST(ControllerTraits, TypeEpsAndConditionDescribeEachController) {
  Battery b;
  struct Expect {
    double eps;
    PaperCondition condition;
    bool geodesic;
  };
  const std::vector<Expect> expect = {{4.0, PaperCondition::kDirect, true},
                                      {3.0, PaperCondition::kDual, true},
                                      {2.5, PaperCondition::kLinear, false},
                                      {NAN, PaperCondition::kNone, false},
                                      {NAN, PaperCondition::kNone, false}};
  for (std::size_t i = 0; i < b.all.size(); ++i) {
    const ControllerTraits t = b.all[i]->traits();
    SCOPED_TRACE(t.type);
    EXPECT_EQ(t.type, b.all[i]->type());
    if (std::isnan(expect[i].eps)) {
      EXPECT_TRUE(std::isnan(t.eps));
    } else {
      EXPECT_EQ(t.eps, expect[i].eps);
    }
    EXPECT_EQ(t.condition, expect[i].condition);
    EXPECT_EQ(t.geodesic, expect[i].geodesic);
    EXPECT_FALSE(t.parameters.empty());
  }
  const ControllerTraits direct = b.all[0]->traits();
  EXPECT_EQ(direct.geodesic_steps, 7);
  EXPECT_EQ(direct.geodesic_rule, "rk4");
  ASSERT_NE(direct.parameter("P"), nullptr);
  EXPECT_EQ(direct.parameter("P")->value, 300 * Mat::Identity(2, 2));
  EXPECT_EQ(direct.parameter("missing"), nullptr);
  EXPECT_TRUE(std::isnan(direct.scalar("P")));  // a matrix is not a scalar

  const ControllerTraits dual = b.all[1]->traits();
  EXPECT_EQ(dual.dual_beta, 2.0);
  EXPECT_EQ(dual.dual_metric, static_cast<const CbrDual&>(*b.all[1]).W_matrix());

  const ControllerTraits lbr = b.all[4]->traits();
  EXPECT_EQ(lbr.scalar("lambda"), 1.0);
  EXPECT_EQ(lbr.ultimate_bound, static_cast<const LbrController&>(*b.all[4]).ultimate_bound());
  EXPECT_GT(lbr.ultimate_bound, 0.0);
}

TEST(ControllerTraits, IncrementalGainIsTheGainOfTheTheorem) {
  Battery b;
  const Vec q = vec({0.3, 1.1}), qd = vec({-0.2, 0.4}), u = vec({5.0, -3.0});
  Mat K;
  ASSERT_TRUE(b.all[0]->incremental_gain(q, qd, u, K));
  EXPECT_EQ(K, static_cast<const CbrDirect&>(*b.all[0]).gain(q, qd, u));
  ASSERT_TRUE(b.all[1]->incremental_gain(q, qd, u, K));
  EXPECT_EQ(K, static_cast<const CbrDual&>(*b.all[1]).gain(q, qd, u));
  ASSERT_TRUE(b.all[2]->incremental_gain(q, qd, u, K));
  EXPECT_EQ(K, static_cast<const CbrLinear&>(*b.all[2]).gain(q));
  EXPECT_EQ(K.rows(), 2);
  EXPECT_EQ(K.cols(), 4);
  EXPECT_FALSE(b.all[3]->incremental_gain(q, qd, u, K));
  EXPECT_FALSE(b.all[4]->incremental_gain(q, qd, u, K));
}

TEST(ControllerWorkspace, AForeignWorkspaceIsRefused) {
  Battery b;
  const Vec q = vec({0.3, 1.1}), qd = vec({-0.2, 0.4});
  const Vec qr = vec({0.0, 0.5}), qrd = vec({1.0, 0.0}), qrdd = vec({0.0, 1.0});
  const ReferenceSample ref{qr, qrd, qrdd};
  Vec u(2);
  for (std::size_t i = 0; i < b.all.size(); ++i) {
    for (std::size_t j = 0; j < b.all.size(); ++j) {
      auto ws = b.all[j]->make_workspace();
      // CbrDirect and CbrDual share one workspace type (IncrementalController's).
      const bool same = i == j || (i < 2 && j < 2);
      SCOPED_TRACE(b.all[i]->type() + " with the workspace of " + b.all[j]->type());
      if (same) {
        EXPECT_NO_THROW(b.all[i]->compute(0.0, q, qd, ref, *ws, u));
        EXPECT_TRUE(u.allFinite());
      } else {
        try {
          b.all[i]->compute(0.0, q, qd, ref, *ws, u);
          ADD_FAILURE() << "no error";
        } catch (const Error& e) {
          EXPECT_EQ(e.kind(), ErrorKind::kInternal);
          EXPECT_NE(std::string(e.what()).find("workspace"), std::string::npos) << e.what();
        }
      }
    }
  }
}

}  // namespace
}  // namespace contrail
