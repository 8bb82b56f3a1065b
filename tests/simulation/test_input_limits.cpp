// Actuator limits of the true plant (TruePlant::set_input_limits):
// |u_i| <= U_i applied exactly, in continuous and sampled-data loops, and
// |du_i| <= R_i Ts between samples.
//
// The cross-check: a plant that clips is the same system as a plant that does
// not, driven by a controller that clips its own output. The two runs evaluate
// the same numbers in the same order, so their states agree bit for bit.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "contrail/controllers/computed_torque.hpp"
#include "contrail/core/error.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "contrail/simulation/simulate.hpp"
#include "support/paper.hpp"

namespace contrail {
namespace {

using testing::vec;

struct Recorder final : Observer {
  std::vector<double> t;
  std::vector<Vec> q, qd, u, ua;
  bool has_applied = true;
  void on_sample(const Sample& s) override {
    t.push_back(s.t);
    q.emplace_back(s.q);
    qd.emplace_back(s.qd);
    u.emplace_back(s.u);
    has_applied = has_applied && s.u_applied != nullptr;
    ua.emplace_back(s.u_applied ? Vec(Eigen::Map<const Vec>(s.u_applied, s.u.size())) : Vec(s.u));
  }
};

/// Another controller's output clipped to +-limits (the independent path).
class Clipped final : public Controller {
 public:
  Clipped(std::shared_ptr<const Controller> inner, Vec limits) : inner_(std::move(inner)), limits_(std::move(limits)) {}
  std::string type() const override { return "clipped"; }
  ControllerTraits traits() const override { return inner_->traits(); }
  int dof() const override { return inner_->dof(); }
  std::unique_ptr<ControllerWorkspace> make_workspace() const override { return inner_->make_workspace(); }
  void compute(double t, CVecRef q, CVecRef qd, const ReferenceSample& r, ControllerWorkspace& ws,
               VecRef u) const override {
    inner_->compute(t, q, qd, r, ws, u);
    u = u.cwiseMax(-limits_).cwiseMin(limits_);
  }

 private:
  std::shared_ptr<const Controller> inner_;
  Vec limits_;
};

struct LimitCase {
  std::shared_ptr<const Model> model = std::make_shared<CartPendulum>();
  Vec theta = vec({10.0, 1.0, 1.0, 9.8});
  std::shared_ptr<const Plant> plant = std::make_shared<Plant>(model, theta);
  SinusoidReference ref{vec({0.0, 1.5}), vec({1.0, 0.0}), vec({0.0, -1.0}), vec({1.0, 1.0})};
  std::shared_ptr<const Controller> ctrl =
      std::make_shared<ComputedTorque>(plant, 100.0 * Mat::Identity(2, 2), 20.0 * Mat::Identity(2, 2));
  Vec q0 = vec({0.5, 1.0}), qd0 = vec({0.0, 0.0});
  SimulationOptions opts;
  LimitCase() {
    opts.horizon = 3.0;
    opts.integrator = IntegratorKind::kDopri5;
    opts.rtol = 1e-9;
    opts.atol = 1e-11;
    opts.output_dt = 1e-2;
    opts.output_input = OutputInput::kController;
  }
  TruePlant truth(const Vec& limits = Vec(), const Vec& rates = Vec()) const {
    TruePlant p(model, plant->R(), ParameterSchedule::constant(theta));
    p.set_input_limits(limits, rates);
    return p;
  }
  Recorder run(const TruePlant& p, const Controller& c, SimulationResult* out = nullptr) const {
    Recorder r;
    const SimulationResult res = simulate(p, ref, c, q0, qd0, opts, r);
    EXPECT_TRUE(res.ok()) << res.message;
    if (out) *out = res;
    return r;
  }
};

double max_abs(const std::vector<Vec>& v, int i) {
  double m = 0.0;
  for (const auto& x : v) m = std::max(m, std::abs(x[i]));
  return m;
}

TEST(InputLimits, ClippingPlantEqualsClippingControllerInContinuousTime) {
  LimitCase s;
  const Vec L = vec({30.0, 8.0});
  const Recorder a = s.run(s.truth(L), *s.ctrl);
  const Recorder b = s.run(s.truth(), Clipped(s.ctrl, L));
  ASSERT_EQ(a.t.size(), b.t.size());
  ASSERT_TRUE(a.has_applied);
  for (std::size_t k = 0; k < a.t.size(); ++k) {
    EXPECT_EQ(a.q[k], b.q[k]) << "t = " << a.t[k];
    EXPECT_EQ(a.qd[k], b.qd[k]) << "t = " << a.t[k];
    EXPECT_EQ(a.ua[k], b.u[k]) << "t = " << a.t[k];  // the applied input is the clipped command
  }
  // The limits were active (the command went beyond them) and never exceeded.
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(max_abs(a.u, i), 1.5 * L[i]) << i;
    EXPECT_LE(max_abs(a.ua, i), L[i]) << i;
    EXPECT_EQ(max_abs(a.ua, i), L[i]) << i;
  }
  // And they changed the run.
  const Recorder free = s.run(s.truth(), *s.ctrl);
  EXPECT_GT((free.q.back() - a.q.back()).norm() + (free.q[20] - a.q[20]).norm(), 1e-3);
}

TEST(InputLimits, LooseLimitsChangeNothing) {
  LimitCase s;
  const Vec L = Vec::Constant(2, 1e12);
  const Recorder a = s.run(s.truth(L), *s.ctrl);
  const Recorder b = s.run(s.truth(), *s.ctrl);
  ASSERT_EQ(a.t.size(), b.t.size());
  EXPECT_FALSE(b.has_applied);  // no limits: no separate applied input
  for (std::size_t k = 0; k < a.t.size(); ++k) {
    EXPECT_EQ(a.q[k], b.q[k]);
    EXPECT_EQ(a.u[k], b.u[k]);
    EXPECT_EQ(a.ua[k], a.u[k]);
  }
  // .inf is "no limit" too.
  const Recorder c = s.run(s.truth(Vec::Constant(2, std::numeric_limits<double>::infinity())), *s.ctrl);
  EXPECT_EQ(c.q.back(), b.q.back());
}

TEST(InputLimits, SampledLoopClipsTheHeldInputExactly) {
  LimitCase s;
  s.opts.integrator = IntegratorKind::kRk4;
  s.opts.dt = 1e-3;
  s.opts.control_rate = 100.0;
  const Vec L = vec({30.0, 8.0});
  const Recorder a = s.run(s.truth(L), *s.ctrl);
  const Recorder b = s.run(s.truth(), Clipped(s.ctrl, L));
  for (std::size_t k = 0; k < a.t.size(); ++k) {
    EXPECT_EQ(a.q[k], b.q[k]);
    EXPECT_EQ(a.ua[k], b.u[k]);
  }
  EXPECT_GT(max_abs(a.u, 0), L[0]);
}

TEST(InputLimits, RateLimitBoundsTheStepOfTheHeldInput) {
  LimitCase s;
  s.opts.integrator = IntegratorKind::kRk4;
  s.opts.dt = 1e-3;
  s.opts.control_rate = 100.0;
  s.opts.output_dt = 1e-2;  // one output sample per control sample
  const double Ts = 1.0 / s.opts.control_rate;
  const Vec R = vec({200.0, 50.0});  // N/s, N m/s
  const Recorder a = s.run(s.truth(Vec(), R), *s.ctrl);
  ASSERT_TRUE(a.has_applied);
  double biggest_command_step = 0.0;
  for (std::size_t k = 1; k < a.t.size(); ++k)
    for (int i = 0; i < 2; ++i) {
      EXPECT_LE(std::abs(a.ua[k][i] - a.ua[k - 1][i]), R[i] * Ts * (1 + 1e-12)) << "t = " << a.t[k] << ", i = " << i;
      biggest_command_step = std::max(biggest_command_step, std::abs(a.u[k][i] - a.u[k - 1][i]) / (R[i] * Ts));
    }
  EXPECT_GT(biggest_command_step, 2.0);  // the command moved faster: the limit was active
  EXPECT_EQ(a.ua[0], a.u[0]);            // the first sample is the command itself
  // A rate limit no input reaches changes nothing.
  const Recorder b = s.run(s.truth(Vec(), Vec::Constant(2, 1e15)), *s.ctrl);
  const Recorder c = s.run(s.truth(), *s.ctrl);
  EXPECT_EQ(b.q.back(), c.q.back());
}

TEST(InputLimits, RateLimitNeedsASampledLoop) {
  LimitCase s;
  Recorder r;
  try {
    simulate(s.truth(Vec(), vec({1.0, 1.0})), s.ref, *s.ctrl, s.q0, s.qd0, s.opts, r);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("plant.input_rate_limits: needs a sampled-data loop"), std::string::npos)
        << e.what();
  }
  TruePlant p = s.truth();
  EXPECT_THROW(p.set_input_limits(vec({1.0, -2.0}), Vec()), Error);
  EXPECT_THROW(p.set_input_limits(vec({1.0}), Vec()), Error);
}

TEST(InputLimits, JacobianOfAClippedLoopIsThePlantsAlone) {
  // Where an input is clipped it does not move with the state: the exact
  // Jacobian drops the controller's rows there, as central differences of
  // the clipped loop see.
  LimitCase s;
  const TruePlant p = s.truth(vec({30.0, 8.0}));
  ClosedLoop loop(p, s.ref, *s.ctrl);
  Vec x(4);
  x << 0.5, 1.0, 0.0, 0.0;  // a large error: both inputs beyond their limits
  Mat A(4, 4), Afd(4, 4);
  ASSERT_TRUE(loop.jacobian(0.0, x, A));
  ASSERT_TRUE(loop.jacobian_fd(0.0, x, Afd));
  EXPECT_LT((A - Afd).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + A.cwiseAbs().maxCoeff())) << A << "\n\n" << Afd;
  // Unclipped, the controller's gains are in it: a different matrix.
  const TruePlant free = s.truth();
  ClosedLoop unclipped(free, s.ref, *s.ctrl);
  Mat B(4, 4);
  ASSERT_TRUE(unclipped.jacobian(0.0, x, B));
  EXPECT_GT((A - B).cwiseAbs().maxCoeff(), 1.0);
}

}  // namespace
}  // namespace contrail
