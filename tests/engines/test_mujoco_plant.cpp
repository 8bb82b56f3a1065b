// MuJoCo as the true plant (engines/mujoco.hpp, plant.engine: mujoco).
//
// The cross-check: with MuJoCo's extras off, MuJoCo's RK4 and contrail's RK4
// integrate the same equations with the same discretisation. contrail's
// sampled-data loop at control_rate = 1 / dt holds the input over each RK4
// step, as MuJoCo holds ctrl / qfrc_applied over mj_step, and both evaluate
// the dynamics at the same four stages. The two trajectories then differ only
// by the rounding of two implementations of N(q) and h(q, qd) (~1e-15
// relative per evaluation: the inertias reach MuJoCo already diagonalised in
// double precision, so its own approximate diagonalisation plays no part),
// propagated through a contracting loop. The bound is 1e-6 over 2 s at
// a 0.1 ms step; the discretisations being identical, the bound this test
// defends is rounding's: 1e-10 (measured: 6e-15 to 6e-14 on the four robots,
// printed), which a modelling difference of any size (a lost term, a wrong
// frame: 1e-3 relative or more in N) exceeds by orders of magnitude.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "contrail/engines/mujoco.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/io/urdf.hpp"
#include "contrail/simulation/engine.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "support/cli.hpp"
#include "support/robots.hpp"

namespace contrail {
namespace {

namespace fs = std::filesystem;

/// The states of a run, sample by sample.
struct StateRecorder final : Observer {
  std::vector<double> t;
  std::vector<Vec> q, qd, u, ua;
  void on_sample(const Sample& s) override {
    t.push_back(s.t);
    q.emplace_back(s.q);
    qd.emplace_back(s.qd);
    u.emplace_back(s.u);
    ua.emplace_back(s.u_applied ? Vec(Eigen::Map<const Vec>(s.u_applied, s.u.size())) : Vec(s.u));
  }
};

/// The largest state difference between two runs on the same grid.
double max_state_difference(const StateRecorder& a, const StateRecorder& b) {
  EXPECT_EQ(a.t.size(), b.t.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(a.t.size(), b.t.size()); ++k) {
    EXPECT_NEAR(a.t[k], b.t[k], 1e-12);
    worst = std::max({worst, (a.q[k] - b.q[k]).cwiseAbs().maxCoeff(), (a.qd[k] - b.qd[k]).cwiseAbs().maxCoeff()});
  }
  return worst;
}

std::string source(const std::string& relative) { return std::string(CONTRAIL_SOURCE_DIR) + "/" + relative; }

/// A scenario of `urdf` tracking a sinusoid about q = 0.3 with computed
/// torque (Kp 100, Kd 20) for `horizon` s; `plant` is the plant section's body.
std::string scenario_text(const std::string& urdf, int n, const std::string& plant, double horizon = 2.0,
                          const std::string& extra_model = "") {
  std::ostringstream y;
  y << "name: mujoco_check\nmodel: {type: urdf, file: " << urdf << extra_model << "}\n";
  if (!plant.empty()) y << "plant: " << plant << "\n";
  y << "reference: {type: sinusoid, offset: 0.3, sin: 0.2, omega: 1.5}\n";
  y << "initial_state: {q: [";
  for (int i = 0; i < n; ++i) y << (i ? ", " : "") << 0.25;
  y << "]}\n";
  y << "simulation: {horizon: " << horizon
    << ", integrator: rk4, dt: 1.0e-4, control_rate: 1.0e4, output_dt: 1.0e-2}\n"
       "metrics: {contraction_stride: 0}\n"
       "controllers:\n  - {name: ct, type: computed_torque, Kp: 100, Kd: 20}\n";
  return y.str();
}

int dof_of(const std::string& urdf) { return load_urdf_model(urdf)->dof(); }

/// contrail's own plant with the same parameters, R and disturbances.
TruePlant without_engine(const TruePlant& p) {
  std::vector<std::unique_ptr<Disturbance>> dist;
  for (const auto& d : p.disturbances()) dist.push_back(d->clone());
  return TruePlant(p.model_ptr(), p.R(), p.schedule(), std::move(dist));
}

void run(const Problem& s, const TruePlant& plant, StateRecorder& out, SimulationResult* result = nullptr) {
  const auto ref = s.make_reference();
  const SimulationResult r = simulate(plant, *ref, *s.controllers.at(0).controller, s.q0, s.dq0, s.simulation, out);
  ASSERT_TRUE(r.ok()) << r.message;
  if (result) *result = r;
}

class MujocoPlantOnEveryRobot : public ::testing::TestWithParam<std::string> {};

TEST_P(MujocoPlantOnEveryRobot, SameTrajectoryAsContrailsPlantWithTheExtrasOff) {
  const std::string urdf = GetParam();
  const int n = dof_of(urdf);
  const Scenario s = load_scenario_string(scenario_text(urdf, n, "{engine: mujoco, extras: false}"), "<test>");
  const TruePlant mujoco = s.make_true_plant();
  ASSERT_TRUE(mujoco.engine());
  EXPECT_EQ(mujoco.engine()->name(), "mujoco");
  StateRecorder a, b;
  SimulationResult ra;
  run(s, mujoco, a, &ra);
  run(s, without_engine(mujoco), b);
  EXPECT_EQ(ra.engine, "mujoco");
  EXPECT_EQ(ra.stats.steps, 20000);
  EXPECT_EQ(ra.engine_stats.saturated_steps, 0);
  ASSERT_EQ(a.t.size(), 201u);
  const double diff = max_state_difference(a, b);
  std::printf("%s: max |state difference| MuJoCo - contrail over 2 s = %.3g\n", fs::path(urdf).stem().c_str(), diff);
  EXPECT_LT(diff, 1e-10);
  // The same held inputs: the controller saw the same states.
  for (std::size_t k = 0; k < a.u.size(); ++k)
    EXPECT_LT((a.u[k] - b.u[k]).cwiseAbs().maxCoeff(), 1e-3 + 1e-6 * b.u[k].norm());
  // The run moved: a test of two resting arms would prove nothing.
  EXPECT_GT((a.q.back() - a.q.front()).norm(), 1e-2);
}

INSTANTIATE_TEST_SUITE_P(Robots, MujocoPlantOnEveryRobot, ::testing::ValuesIn(testing::shipped_robots()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return fs::path(info.param).stem().string();
                         });

TEST(MujocoPlant, PayloadAndPlantParametersMapOntoTheBodies) {
  // The payload (a point mass on a link behind a fixed joint) and a changed
  // link mass: both are the true plant's parameters, which MuJoCo's bodies take.
  const std::string urdf = source("robots/iiwa14.urdf");
  const std::string plant =
      "{engine: mujoco, extras: false, parameters: {payload.mass: 3, links.iiwa_link_4.mass: 3.5, "
      "links.iiwa_link_5.com.y: 0.03}}";
  const Scenario s = load_scenario_string(
      scenario_text(urdf, 7, plant, 1.0, ", payload: {link: iiwa_link_ee, mass: 0, com: [0.01, 0, 0.05]}"), "<test>");
  const TruePlant mujoco = s.make_true_plant();
  StateRecorder a, b;
  run(s, mujoco, a);
  run(s, without_engine(mujoco), b);
  EXPECT_LT(max_state_difference(a, b), 1e-7);
  // Without the payload in the MuJoCo model the runs differ: the mapping matters.
  Vec theta = mujoco.schedule().at(0.0);
  theta[s.model->parameter_index("payload.mass")] = 0.0;
  const TruePlant light(mujoco.model_ptr(), mujoco.R(), ParameterSchedule::constant(theta), {}, mujoco.engine());
  StateRecorder c;
  run(s, light, c);
  EXPECT_GT(max_state_difference(a, c), 1e-4);
}

TEST(MujocoPlant, MonteCarloDrawsReachTheEngine) {
  const std::string urdf = source("robots/two_link_arm.urdf");
  Scenario s = load_scenario_string(
      scenario_text(urdf, 2, "{engine: mujoco, extras: false}", 0.5) + "uncertainty: {links.link2.mass: [0.5, 2]}\n",
      "<test>");
  MonteCarloStudyOptions o;
  o.samples = 2;
  o.seed = 7;
  const SampleDraw d = draw_sample(s, o, 1);
  const Problem p = sample_problem(s, d);
  const TruePlant plant = p.make_true_plant();
  ASSERT_TRUE(plant.engine());
  StateRecorder a, b;
  run(p, plant, a);
  run(p, without_engine(plant), b);
  EXPECT_LT(max_state_difference(a, b), 1e-8);
}

TEST(MujocoPlant, DampingIsTheViscousFrictionOfContrailsPlant) {
  // MuJoCo's joint damping enters qfrc_passive at every RK4 stage, as
  // contrail's friction disturbance F = b qd enters each right-hand side: the
  // same equations, so the runs agree to rounding.
  const fs::path dir = contrail::testing::make_scratch("contrail_mujoco_damping_");
  std::ifstream in(source("robots/two_link_arm.urdf"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // <dynamics damping> is read by MuJoCo's URDF importer; contrail's loader ignores it.
  for (const char* joint : {"joint1", "joint2"}) {
    const std::string tag = "<joint name=\"" + std::string(joint) + "\"";
    const auto at = text.find(tag);
    ASSERT_NE(at, std::string::npos) << joint;
    const auto end = text.find("</joint>", at);
    text.insert(end, "<dynamics damping=\"0.7\"/>");
  }
  const std::string file = (dir / "damped.urdf").string();
  std::ofstream(file) << text;
  const std::string urdf = source("robots/two_link_arm.urdf");
  const Scenario m = load_scenario_string(scenario_text(urdf, 2, "{engine: mujoco, file: " + file + "}"), "<test>");
  const Scenario c = load_scenario_string(
      scenario_text(urdf, 2, "{disturbance: {type: friction, viscous: 0.7, coulomb: 0}}"), "<test>");
  StateRecorder a, b, free;
  run(m, m.make_true_plant(), a);
  run(c, c.make_true_plant(), b);
  EXPECT_LT(max_state_difference(a, b), 1e-7);
  run(c, without_engine(m.make_true_plant()), free);
  EXPECT_GT(max_state_difference(a, free), 1e-5);  // and the damping did something
  fs::remove_all(dir);
}

/// A one-joint arm as MJCF: a 1 kg point-like bob at 0.5 m on a hinge about
/// y, with a motor whose ctrlrange is +-limit, and joint limits when given.
std::string pendulum_mjcf(double limit, const std::string& range = "") {
  std::ostringstream x;
  x << "<mujoco model=\"pendulum\">\n <compiler angle=\"radian\"/>\n <worldbody>\n  <body name=\"arm\">\n"
    << "   <joint name=\"hinge\" type=\"hinge\" axis=\"0 1 0\""
    << (range.empty() ? "" : " limited=\"true\" range=\"" + range + "\"")
    << "/>\n   <inertial pos=\"0.5 0 0\" mass=\"1\" diaginertia=\"0.001 0.001 0.001\"/>\n  </body>\n </worldbody>\n"
    << " <actuator>\n  <motor name=\"m\" joint=\"hinge\" gear=\"2\" ctrllimited=\"true\" ctrlrange=\"" << -limit / 2
    << " " << limit / 2 << "\"/>\n </actuator>\n</mujoco>\n";
  return x.str();
}

std::string pendulum_urdf() {
  return "<robot name=\"pendulum\"><link name=\"base\"/>"
         "<link name=\"arm\"><inertial><origin xyz=\"0.5 0 0\"/><mass value=\"1\"/>"
         "<inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.001\"/></inertial></link>"
         "<joint name=\"hinge\" type=\"continuous\"><parent link=\"base\"/><child link=\"arm\"/>"
         "<axis xyz=\"0 1 0\"/></joint></robot>";
}

struct PendulumFiles {
  fs::path dir;
  std::string urdf, mjcf;
  PendulumFiles(double limit, const std::string& range = "") {
    // Per process (make_scratch): tests that ctest runs side by side build the same pendulums.
    dir = contrail::testing::make_scratch("contrail_pendulum_" + std::to_string(static_cast<int>(limit * 10)) + range +
                                          "_");
    urdf = (dir / "pendulum.urdf").string();
    mjcf = (dir / "pendulum.xml").string();
    std::ofstream(urdf) << pendulum_urdf();
    std::ofstream(mjcf) << pendulum_mjcf(limit, range);
  }
  ~PendulumFiles() { fs::remove_all(dir); }
};

std::string pendulum_scenario(const PendulumFiles& f, const std::string& plant_extra, const std::string& reference) {
  return "model: {type: urdf, file: " + f.urdf + "}\nplant: {engine: mujoco, file: " + f.mjcf + plant_extra +
         "}\nreference: " + reference +
         "\ninitial_state: {q: [0]}\nsimulation: {horizon: 2, dt: 1.0e-3, output_dt: 1.0e-2}\n"
         "metrics: {contraction_stride: 0}\n"
         "controllers:\n  - {name: ct, type: computed_torque, Kp: 100, Kd: 20}\n";
}

TEST(MujocoPlant, ActuatorRangeSaturatesTheInput) {
  // Holding the arm horizontal (q = 0, bob at 0.5 m) needs m g l = 4.9 N m.
  const std::string hold = "{type: sinusoid, offset: 0, sin: 0, omega: 1}";
  PendulumFiles strong(20.0), weak(3.0);
  StateRecorder a, b;
  SimulationResult ra, rb;
  const Scenario s = load_scenario_string(pendulum_scenario(strong, "", hold), "<test>");
  const Scenario w = load_scenario_string(pendulum_scenario(weak, "", hold), "<test>");
  run(s, s.make_true_plant(), a, &ra);
  run(w, w.make_true_plant(), b, &rb);
  EXPECT_EQ(ra.engine_stats.saturated_steps, 0);
  EXPECT_LT(ra.engine_stats.max_demand_ratio, 1.0);
  EXPECT_LT(std::abs(a.q.back()[0]), 1e-3);                               // held
  EXPECT_GT(rb.engine_stats.saturated_steps, rb.engine_stats.steps / 2);  // 4.9 > 3 from the start
  EXPECT_GT(rb.engine_stats.max_demand_ratio, 4.9 / 3.0 - 1e-3);
  EXPECT_GT(std::abs(b.q.back()[0]), 0.3);  // it sags under gravity
  // And extras: false removes the range: the weak motor holds the arm too.
  const Scenario x = load_scenario_string(pendulum_scenario(weak, ", extras: false", hold), "<test>");
  StateRecorder c;
  SimulationResult rc;
  run(x, x.make_true_plant(), c, &rc);
  EXPECT_EQ(rc.engine_stats.saturated_steps, 0);
  EXPECT_LT(std::abs(c.q.back()[0]), 1e-3);
}

TEST(MujocoPlant, TheAppliedInputIsRecordedUnderEitherLimit) {
  const std::string hold = "{type: sinusoid, offset: 0, sin: 0, omega: 1}";
  // The motor's ctrlrange (3 N m) and, on a strong motor, the plant's own
  // input_limits (3 N m): the same plant, the same run.
  PendulumFiles weak(3.0), strong(20.0);
  const Scenario w = load_scenario_string(pendulum_scenario(weak, "", hold), "<test>");
  const Scenario p = load_scenario_string(pendulum_scenario(strong, ", input_limits: [3]", hold), "<test>");
  StateRecorder a, b;
  run(w, w.make_true_plant(), a);
  run(p, p.make_true_plant(), b);
  ASSERT_EQ(a.t.size(), b.t.size());
  double commanded = 0.0;
  for (std::size_t k = 0; k < a.t.size(); ++k) {
    EXPECT_LE(std::abs(a.ua[k][0]), 3.0 + 1e-12);
    EXPECT_LE(std::abs(b.ua[k][0]), 3.0 + 1e-12);
    EXPECT_NEAR(a.q[k][0], b.q[k][0], 1e-12);
    commanded = std::max(commanded, std::abs(a.u[k][0]));
  }
  EXPECT_GT(commanded, 4.0);  // the command asked for more than either limit gives
}

TEST(MujocoPlant, JointLimitsStopTheJoint) {
  // The reference swings to +-1 rad; the file limits the hinge to [-0.5, 0.5].
  PendulumFiles f(200.0, "-0.5 0.5");
  const Scenario s =
      load_scenario_string(pendulum_scenario(f, "", "{type: sinusoid, offset: 0, sin: 1, omega: 2}"), "<test>");
  StateRecorder a;
  SimulationResult r;
  run(s, s.make_true_plant(), a, &r);
  double top = 0.0;
  for (const auto& q : a.q) top = std::max(top, std::abs(q[0]));
  EXPECT_GT(top, 0.45);
  EXPECT_LT(top, 0.55);  // MuJoCo's limits are soft: a small penetration
  EXPECT_GT(r.engine_stats.limit_steps, 0);
}

TEST(MujocoPlant, MismatchedFilesAreLocatedErrors) {
  PendulumFiles f(20.0);
  const std::string hold = "{type: sinusoid, offset: 0, sin: 0, omega: 1}";
  auto message = [&](const std::string& mjcf) {
    std::ofstream(f.mjcf) << mjcf;
    try {
      load_scenario_string(pendulum_scenario(f, "", hold), "<test>");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string good = pendulum_mjcf(20.0);
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  std::string other = good;  // the joint renamed, with its motor
  for (const std::string key : {"name=", "joint="})
    other.replace(other.find(key + "\"hinge\""), key.size() + 7, key + "\"elbow\"");
  const std::string renamed = message(other);
  EXPECT_NE(renamed.find("joint 'hinge' of the model is not a joint"), std::string::npos) << renamed;
  EXPECT_NE(message(replaced("type=\"hinge\"", "type=\"slide\"")).find("joint 'hinge' is revolute in the model"),
            std::string::npos);
  const std::string axis = message(replaced("axis=\"0 1 0\"", "axis=\"0 0 1\""));
  EXPECT_NE(axis.find("differs from the model's at joint 'hinge'"), std::string::npos) << axis;
  EXPECT_NE(axis.find("plant.file"), std::string::npos) << axis;
  EXPECT_NE(message("<mujoco><worldbody><body name=\"arm\">").find("MuJoCo cannot load it"), std::string::npos);
  std::ofstream(f.mjcf) << good;
  // The output grid must be a whole number of MuJoCo steps.
  try {
    load_scenario_string(pendulum_scenario(f, ", timestep: 4.0e-3", hold), "<test>");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.output_dt"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace contrail
