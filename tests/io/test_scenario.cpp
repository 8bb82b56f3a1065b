// Scenario loading: examples, the built-in default, --set overrides, the
// controller registry and located errors for broken scenarios.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <sstream>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/lbr.hpp"
#include "contrail/core/error.hpp"
#include "contrail/io/config_reader.hpp"
#include "contrail/io/scenario.hpp"

namespace contrail {
namespace {

const std::string kSrc = CONTRAIL_SOURCE_DIR;
const std::string kPaper = kSrc + "/examples/paper_cart_pendulum.yaml";

/// Expects f() to throw a contrail::Error of `kind`; returns its message.
template <class F>
std::string error_of(F f, ErrorKind kind = ErrorKind::kUsage) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(static_cast<int>(e.kind()), static_cast<int>(kind)) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error thrown";
  return "";
}

TEST(Scenario, LoadsEveryExample) {
  for (const char* f : {"paper_cart_pendulum", "two_link_arm", "expression_reference"}) {
    SCOPED_TRACE(f);
    const Scenario s = load_scenario_file(kSrc + "/examples/" + f + ".yaml");
    EXPECT_EQ(s.name, f);
    EXPECT_FALSE(s.controllers.empty());
    EXPECT_EQ(s.q0.size(), s.model->dof());
    auto ref = s.make_reference();
    EXPECT_EQ(ref->dof(), s.model->dof());
    EXPECT_EQ(s.make_true_plant().dof(), s.model->dof());
  }
}

TEST(Scenario, BuiltInDefaultIsThePaperExampleFile) {
  EXPECT_EQ(default_scenario_yaml(), read_text_file(kPaper));
  const Scenario s = load_scenario_string(default_scenario_yaml(), "<built-in>");
  EXPECT_EQ(s.model->name(), "cart_pendulum");
  EXPECT_EQ(s.nominal_parameters, (Vec(4) << 10, 1, 1, 9.8).finished());
  EXPECT_EQ(s.q0, (Vec(2) << 2, 1).finished());
  EXPECT_EQ(s.dq0, (Vec(2) << 0.1, 0.1).finished());
  EXPECT_EQ(s.simulation.horizon, 10.0);
  EXPECT_EQ(s.simulation.integrator, IntegratorKind::kCvodeBdf);
  ASSERT_EQ(s.controllers.size(), 2u);  // CBR and the LBR baseline
  EXPECT_EQ(s.controllers[1].type, "lbr");
  const auto* lbr = dynamic_cast<const LbrController*>(s.controllers[1].controller.get());
  ASSERT_NE(lbr, nullptr);
  EXPECT_TRUE(lbr->bound().automatic);
  EXPECT_EQ(lbr->gains().lambda, 1.0);
  const auto* cbr = dynamic_cast<const CbrDirect*>(s.controllers[0].controller.get());
  ASSERT_NE(cbr, nullptr);
  EXPECT_TRUE(cbr->J().isApprox(400.0 * Mat::Identity(2, 2)));
  EXPECT_EQ(cbr->eps(), 4.0);
  EXPECT_EQ(cbr->geodesic().steps, 10);
  // True plant: g(t) = 9.8 + sin t.
  const TruePlant plant = s.make_true_plant();
  EXPECT_NEAR(plant.schedule().at(1.0)[3], 9.8 + std::sin(1.0), 1e-12);
  EXPECT_NEAR(plant.schedule().at(1.0)[0], 11.0, 1e-12);
  // Uncertainty set as declared.
  ASSERT_EQ(s.uncertainty.size(), 4u);
  EXPECT_EQ(s.uncertainty[0].name, "M");
  EXPECT_EQ(s.uncertainty[0].lo, 10.0);
  EXPECT_EQ(s.uncertainty[0].hi, 12.0);
  EXPECT_EQ(s.uncertainty[2].lo, 1.1);
  EXPECT_TRUE(s.uncertainty[3].expr.has_value());
  EXPECT_NEAR(s.uncertainty[3].lo, 8.8, 1e-3);
  EXPECT_NEAR(s.uncertainty[3].hi, 10.8, 1e-3);
  EXPECT_EQ(s.complete_uncertainty().size(), 4u);
  // The reference is the paper's: qr = [sin t, 1.5 - cos t].
  Vec qr(2), qrd(2), qrdd(2);
  s.make_reference()->eval(0.3, qr, qrd, qrdd);
  EXPECT_NEAR(qr[0], std::sin(0.3), 1e-14);
  EXPECT_NEAR(qr[1], 1.5 - std::cos(0.3), 1e-14);
}

TEST(Scenario, SetOverridesChangeTheController) {
  const Scenario s =
      load_scenario_file(kPaper, {"controllers.cbr.geodesic.steps=20", "controllers.cbr.geodesic.rule=rk4"});
  const auto* cbr = dynamic_cast<const CbrDirect*>(s.find_controller("cbr")->controller.get());
  ASSERT_NE(cbr, nullptr);
  EXPECT_EQ(cbr->geodesic().steps, 20);
  EXPECT_EQ(cbr->geodesic().rule, GeodesicRule::kRk4);
  EXPECT_NE(s.yaml.find("steps: 20"), std::string::npos);
}

TEST(Scenario, SetParsesValuesAsYamlAndSelectsByIndex) {
  const Scenario s = load_scenario_file(kPaper, {"controllers.cbr.J=[[400,0],[0,300]]", "controllers.0.eps=5"});
  const auto* cbr = dynamic_cast<const CbrDirect*>(s.controllers[0].controller.get());
  ASSERT_NE(cbr, nullptr);
  EXPECT_EQ(cbr->J()(1, 1), 300.0);
  EXPECT_EQ(cbr->eps(), 5.0);
}

TEST(Scenario, SetCreatesKeysAbsentFromTheFile) {
  const Scenario s = load_scenario_file(kPaper, {"simulation.control_rate=500", "metrics.t_a=2"});
  EXPECT_EQ(s.simulation.control_rate, 500.0);
  EXPECT_EQ(s.metrics.t_a, 2.0);
}

TEST(Scenario, SetUnknownPathFailsWithSuggestion) {
  const std::string m = error_of([] { load_scenario_file(kPaper, {"simulation.contol_rate=5"}); });
  EXPECT_NE(m.find("--set simulation.contol_rate"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'control_rate'"), std::string::npos) << m;
  // A list index too long for any list (found by the fuzzer: once an escaping std::out_of_range).
  EXPECT_NE(error_of([] { load_scenario_file(kPaper, {"controllers.99999999999999999999=1"}); }).find("out of range"),
            std::string::npos);
  const std::string m2 = error_of([] { load_scenario_file(kPaper, {"controllers.cbx.eps=5"}); });
  EXPECT_NE(m2.find("did you mean 'cbr'"), std::string::npos) << m2;
  const std::string m3 = error_of([] { load_scenario_file(kPaper, {"controllers.cbr.geodesic.step=5"}); });
  EXPECT_NE(m3.find("controllers.cbr.geodesic.step"), std::string::npos) << m3;
  error_of([] { load_scenario_file(kPaper, {"no_equals_sign"}); });
}

TEST(Scenario, ErrorsInOverriddenValuesAreLocatedAtTheSet) {
  const std::string m = error_of([] { load_scenario_file(kPaper, {"controllers.cbr.J=[[400,0],[0,-300]]"}); });
  EXPECT_EQ(m.rfind("--set controllers.cbr.J: controllers.cbr.J: is not positive definite", 0), 0u) << m;
}

TEST(Scenario, MissingFileIsAnIoError) {
  const std::string m = error_of([] { load_scenario_file("/nonexistent/x.yaml"); }, ErrorKind::kIo);
  EXPECT_NE(m.find("cannot open /nonexistent/x.yaml"), std::string::npos) << m;
}

TEST(Scenario, ExpressionReferenceMustBeConsistent) {
  const std::string m = error_of([] {
    load_scenario_file(kSrc + "/examples/expression_reference.yaml",
                       {"reference.dq=[\"0.5 * cos(t)\", \"0.6 * sin(2 * t)\"]"});
  });
  EXPECT_NE(m.find("reference.dq[1]"), std::string::npos) << m;
  EXPECT_NE(m.find("time derivative"), std::string::npos) << m;
}

TEST(Scenario, RegistryAcceptsNewControllerTypes) {
  register_controller_type(
      "test_pd",
      [](const YAML::Node& node, const ControllerBuildContext& ctx) -> std::shared_ptr<const Controller> {
        const double kp = ctx.reader->number_or(node, "kp", ctx.path, 1.0);
        if (!(kp > 0)) ctx.reader->fail(node["kp"], ctx.path + ".kp", "must be > 0");
        return std::make_shared<CbrDirect>(ctx.nominal, kp * Mat::Identity(2, 2), Mat::Identity(2, 2), 1.0);
      },
      {"kp"});
  const Scenario s = load_scenario_file(kPaper, {"controllers.cbr={name: x, type: test_pd, kp: 3}"});
  EXPECT_EQ(s.controllers[0].type, "test_pd");
  const std::string m =
      error_of([] { load_scenario_file(kPaper, {"controllers.cbr={name: x, type: test_pd, kq: 3}"}); });
  EXPECT_NE(m.find("did you mean 'kp'"), std::string::npos) << m;
}

TEST(Scenario, SyntaxErrorsAreLocated) {
  const std::string m = error_of([] { load_scenario_string("name: ok\nmodel: [a\n", "broken.yaml"); });
  EXPECT_EQ(m.rfind("broken.yaml:", 0), 0u) << m;
  EXPECT_NE(m.find("syntax error"), std::string::npos) << m;
}

/// One broken scenario: replace `find` (its first occurrence) by `replace` in
/// the paper file; the error must name `path` and the line of `find`.
struct Broken {
  const char* what;
  const char* find;
  const char* replace;
  const char* path;
};

class BrokenScenario : public ::testing::TestWithParam<Broken> {};

TEST_P(BrokenScenario, FailsWithLocatedUsageError) {
  const Broken& b = GetParam();
  std::string text = read_text_file(kPaper);
  const auto pos = text.find(b.find);
  ASSERT_NE(pos, std::string::npos) << b.find;
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
  text.replace(pos, std::strlen(b.find), b.replace);
  const std::string m = error_of([&] { load_scenario_string(text, "broken.yaml"); });
  EXPECT_EQ(m.find('\n'), std::string::npos) << "one line: " << m;
  EXPECT_EQ(m.rfind("broken.yaml:" + std::to_string(line) + ":", 0), 0u) << m;
  EXPECT_NE(m.find(b.path), std::string::npos) << m;
}

const Broken kBroken[] = {
    {"unknown_key", "  rtol: 1.0e-8", "  rtl: 1.0e-8", "simulation.rtl: unknown key 'rtl' (did you mean 'rtol'?)"},
    {"unknown_top_key", "initial_state:", "initial_stat:", "did you mean 'initial_state'"},
    {"wrong_type", "horizon: 10 ", "horizon: ten ", "simulation.horizon: got 'ten' (expected a number)"},
    {"non_finite", "eps: 4", "eps: .inf", "controllers.cbr.eps"},
    {"negative_true_mass", "M: 11", "M: -1", "plant.parameters.M: must be > 0"},
    {"zero_nominal_mass", "{M: 10, m: 1,", "{M: 10, m: 0,", "model.parameters.m: must be > 0"},
    {"unknown_parameter", "{M: 10, m: 1,", "{M: 10, mm: 1,", "model.parameters.mm"},
    {"singular_R", "R: identity", "R: [[1, 1], [1, 1]]", "model.R"},
    {"gain_not_spd", "J: 400 ", "J: -400 ", "controllers.cbr.J: is not positive definite"},
    {"gain_not_symmetric", "J: 400 ", "J: [[400, 1], [0, 400]] ", "controllers.cbr.J: is not symmetric"},
    {"gain_wrong_size", "J: 400 ", "J: [1, 2, 3] ", "controllers.cbr.J: has 3 entries"},
    {"geodesic_steps", "steps: 10", "steps: 0", "controllers.cbr.geodesic.steps"},
    {"geodesic_rule", "rule: euler", "rule: eulr", "controllers.cbr.geodesic.rule"},
    {"eps_below_one", "eps: 4", "eps: 0.5", "controllers.cbr.eps: must be >= 1"},
    {"horizon", "horizon: 10 ", "horizon: -1 ", "simulation.horizon: must be > 0"},
    {"rtol", "rtol: 1.0e-8", "rtol: 0", "simulation.rtol: must be > 0"},
    {"output_dt", "output_dt: 1.0e-3", "output_dt: 0", "simulation.output_dt"},
    {"integrator", "integrator: cvode_bdf", "integrator: cvode", "simulation.integrator"},
    {"initial_state_size", "q: [2, 1]", "q: [2, 1, 0]", "initial_state.q: has 3 entries (expected 2)"},
    {"reference_size", "offset: [0, 1.5]", "offset: [0, 1.5, 2]", "reference.offset"},
    {"expression_syntax", "g: \"9.8 + sin(t)\"", "g: \"9.8 + sin(t\"", "plant.parameters.g: cannot parse"},
    {"expression_unknown_name", "g: \"9.8 + sin(t)\"", "g: \"9.8 + x\"", "plant.parameters.g"},
    {"expression_not_positive", "l: 0.9", "l: \"0.5 - t\"", "plant.parameters.l: must be > 0, got 0 at t = 0.5"},
    {"expression_nan", "l: 0.9", "l: \"sqrt(0.5 - t)\"", "plant.parameters.l"},
    {"uncertainty_order", "M: [10, 12]", "M: [12, 10]", "uncertainty.M: lower bound 12 exceeds upper bound 10"},
    {"uncertainty_positive", "l: [0.8, 1.0]", "l: [-0.8, 1.0]", "uncertainty.l: must be > 0"},
    {"controller_type", "type: cbr_direct", "type: cbr_drect", "did you mean 'cbr_direct'"},
    {"controller_key", "eps: 4", "epss: 4", "controllers.cbr.epss: unknown key"},
    {"model_type", "type: cart_pendulum", "type: cart_pendulm", "model.type: unknown model"},
    {"settling_tolerance", "settling_tolerance: 0.01", "settling_tolerance: -1", "metrics.settling_tolerance"},
    {"disturbance_type", "disturbance: []", "disturbance: [{type: wind}]", "plant.disturbance[0].type"},
    {"lbr_eps_h", "eps_h: 0.05", "eps_h: 0", "controllers.lbr.eps_h: must be > 0"},
    {"disturbance_nan", "disturbance: []", "disturbance: [{type: expression, F: [\"sqrt(2 - t)\", \"0\"]}]",
     "plant.disturbance[0].F[0]: evaluates to"},
    {"lbr_rho_E", "rho_E: -0.3", "rho_E: -1", "controllers.lbr.rho_E: must be > -1"},
    {"lbr_kappa", "kappa: 20", "kappa: -2", "controllers.lbr.kappa: must be > 0"},
    {"lbr_rho", "rho: auto", "rho: [1, -2]", "controllers.lbr.rho"},
    {"lbr_rho_word", "rho: auto", "rho: automatic", "controllers.lbr.rho"},
    {"lbr_safety", "safety_factor: 1.2", "safety_factor: 0.5", "controllers.lbr.safety_factor: must be >= 1"},
    {"lbr_P", "P: 1\n", "P: [[1, 2], [2, 1]]\n", "controllers.lbr.P: is not positive definite"},
};

TEST(Scenario, LbrAutoBoundNeedsAnUncertaintySet) {
  std::string text = read_text_file(kPaper);
  const std::string block = "uncertainty:\n  M: [10, 12]\n  l: [0.8, 1.0]\n  m: 1.1\n  g: \"9.8 + sin(t)\"\n";
  const auto pos = text.find(block);
  ASSERT_NE(pos, std::string::npos);
  text.erase(pos, block.size());
  const std::string m = error_of([&] { load_scenario_string(text, "broken.yaml"); });
  EXPECT_NE(m.find("controllers.lbr.rho"), std::string::npos) << m;
  EXPECT_NE(m.find("uncertainty"), std::string::npos) << m;
  // With polynomial coefficients instead, the same file loads.
  EXPECT_NO_THROW(load_scenario_string(text, "fixed.yaml", {"controllers.lbr.rho=[5, 1, 0.1]"}));
}

INSTANTIATE_TEST_SUITE_P(Cases, BrokenScenario, ::testing::ValuesIn(kBroken),
                         [](const auto& info) { return std::string(info.param.what); });

}  // namespace
}  // namespace contrail
