// The stiff integrator (SUNDIALS CVODE, BDF): agreement with Dormand-Prince
// on the paper scenario at the requested tolerance, sampled-data segments,
// and failure statuses.
#include <gtest/gtest.h>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/computed_torque.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/simulation/simulate.hpp"
#include "support/paper.hpp"

namespace contrail {
namespace {

class Record final : public Observer {
 public:
  void on_sample(const Sample& s) override {
    t.push_back(s.t);
    e.push_back(s.q - s.qr);
    u.push_back(s.u);
  }
  std::vector<double> t;
  std::vector<Vec> e, u;
};

struct PaperLoop : testing::PaperExample {
  std::shared_ptr<Plant> nominal = plant;
  CbrDirect cbr{nominal, 400 * Mat::Identity(2, 2), 400 * Mat::Identity(2, 2), 4.0};
};

Record run(const PaperLoop& p, IntegratorKind kind, double rtol, double rate = 0.0, double horizon = 5.0,
           double output_dt = 1e-3) {
  const TruePlant plant = p.true_plant();
  SimulationOptions o;
  o.integrator = kind;
  o.rtol = rtol;
  o.atol = rtol * 1e-2;
  o.horizon = horizon;
  o.control_rate = rate;
  o.output_dt = output_dt;
  Record rec;
  const auto r = simulate(plant, p.ref, p.cbr, p.q0, p.dq0, o, rec);
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_GT(r.stats.steps, 0);
  return rec;
}

TEST(Cvode, AgreesWithDormandPrinceOnThePaperScenario) {
  PaperLoop p;
  // Reference: Dormand-Prince at a tolerance 1000x tighter than the one tested.
  const Record ref = run(p, IntegratorKind::kDopri5, 1e-11);
  for (double rtol : {1e-6, 1e-8}) {
    const Record bdf = run(p, IntegratorKind::kCvodeBdf, rtol);
    ASSERT_EQ(bdf.t.size(), ref.t.size());
    // The errors are O(1) at t = 0 and ~1e-2 at 5 s: global error of a
    // tolerance-controlled method is a small multiple of rtol times the scale
    // of the solution (here <= 2); 100 * rtol leaves room for accumulation.
    for (double tc : {1.0, 2.0, 3.0, 5.0}) {
      const auto k = static_cast<std::size_t>(std::llround(tc / 1e-3));
      EXPECT_NEAR(bdf.t[k], tc, 1e-12);
      EXPECT_LT((bdf.e[k] - ref.e[k]).norm(), 100 * rtol) << "t = " << tc << ", rtol = " << rtol;
    }
  }
}

TEST(Cvode, SampledDataHoldsTheInputBetweenSamples) {
  PaperLoop p;
  // 2.5 kHz keeps the sampled loop stable (its fast mode is near -2000 1/s);
  // with a 0.1 ms output grid the input may change only every 4 samples.
  const Record bdf = run(p, IntegratorKind::kCvodeBdf, 1e-8, 2500.0, 0.5, 1e-4);
  const Record dp = run(p, IntegratorKind::kDopri5, 1e-10, 2500.0, 0.5, 1e-4);
  ASSERT_EQ(bdf.t.size(), dp.t.size());
  for (std::size_t k = 1; k < bdf.t.size(); ++k) {
    if (k % 4 != 0) {
      EXPECT_EQ((bdf.u[k] - bdf.u[k - 1]).norm(), 0.0) << "t = " << bdf.t[k];
    }
    // Both restart at every sample instant, and each restart can leave a
    // local error of about rtol (error scale ~1): over the 1250 segments of
    // this run that accumulates to at most 1250 * 1e-8 = 1.25e-5.
    EXPECT_LT((bdf.e[k] - dp.e[k]).norm(), 1.25e-5) << "t = " << bdf.t[k];
  }
}

TEST(Cvode, ReportsAnInertiaThatLosesPositiveDefiniteness) {
  auto model = std::make_shared<LinearModel>(1);
  auto nominal = std::make_shared<Plant>(model, (Vec(3) << 1, 0, 1).finished());
  std::vector<ParameterSource> src(3);
  src[0].fn = Expression("1 - t", {"t"}, "m1");  // mass reaches zero at t = 1
  src[1].value = 0.0;
  src[2].value = 1.0;
  TruePlant plant(model, Mat::Identity(1, 1), ParameterSchedule(src));
  ComputedTorque ct(nominal, Mat::Identity(1, 1), Mat::Identity(1, 1));
  SinusoidReference ref((Vec(1) << 0).finished(), (Vec(1) << 1).finished(), (Vec(1) << 0).finished(),
                        (Vec(1) << 1).finished());
  SimulationOptions o;
  o.integrator = IntegratorKind::kCvodeBdf;
  o.horizon = 3.0;
  Record rec;
  const auto r = simulate(plant, ref, ct, (Vec(1) << 0).finished(), (Vec(1) << 0).finished(), o, rec);
  EXPECT_NE(r.status, RunStatus::kOk);
  EXPECT_LT(r.t_end, 1.0 + 1e-6);
  EXPECT_GT(r.t_end, 0.9);
  for (const auto& e : rec.e) EXPECT_TRUE(e.allFinite());
}

}  // namespace
}  // namespace contrail
