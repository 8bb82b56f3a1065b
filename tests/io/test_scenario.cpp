// Scenario loading: examples, the built-in default, --set overrides, the
// controller registry and located errors for broken scenarios.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/lbr.hpp"
#include "contrail/core/error.hpp"
#include "contrail/io/registry.hpp"
#include "contrail/io/run.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "io/config_reader.hpp"
#include "support/text.hpp"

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
  for (const char* f : {"paper_cart_pendulum", "two_link_arm", "expression_reference", "iiwa14_payload"}) {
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
  EXPECT_TRUE(static_cast<bool>(s.uncertainty[3].fn));
  EXPECT_EQ(s.uncertainty[3].expression, "9.8 + sin(t)");
  EXPECT_NEAR(s.uncertainty[3].fn(0.5), 9.8 + std::sin(0.5), 1e-12);
  EXPECT_FALSE(s.uncertainty[3].is_range());
  EXPECT_TRUE(s.uncertainty[0].is_range());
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
      {"test_pd",
       "a test type (CBR with J = kp I)",
       {"kp"},
       [](const ConfigNode& node, const ControllerBuildContext& ctx) -> std::shared_ptr<const Controller> {
         const double kp = node.number_or("kp", 1.0);
         if (!(kp > 0)) node.child("kp").fail("must be > 0");
         return std::make_shared<CbrDirect>(ctx.nominal, kp * Mat::Identity(2, 2), Mat::Identity(2, 2), 1.0);
       }});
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
    {"geodesic_steps_huge", "steps: 10", "steps: 100000000000",
     "controllers.cbr.geodesic.steps: is 100000000000 (expected an integer in [1, 1000000])"},
    {"geodesic_steps_fraction", "steps: 10", "steps: 2.5",
     "controllers.cbr.geodesic.steps: is 2.5 (expected an integer in [1, 1000000])"},
    {"contraction_stride", "contraction_stride: 10", "contraction_stride: -1",
     "metrics.contraction_stride: is -1 (expected an integer in [0, 2147483647])"},
    {"metrics_metric_not_spd", "contraction_stride: 10",
     "metric: [[1, 2, 0, 0], [2, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]", "metrics.metric: is not positive definite"},
    {"metrics_metric_wrong_size", "contraction_stride: 10", "metric: [1, 2, 3]", "metrics.metric: has 3 entries"},
    {"synthesize_metric_word", "contraction_stride: 10", "synthesize_metric: maybe",
     "metrics.synthesize_metric: expected true or false"},
    {"synthesis_max_dof", "contraction_stride: 10", "synthesis_max_dof: 0",
     "metrics.synthesis_max_dof: is 0 (expected an integer in [1, 2147483647])"},
    {"horizon_huge", "horizon: 10 ", "horizon: 1e300 ", "simulation.horizon: is 1e300: the output grid would have"},
    {"output_dt_tiny", "output_dt: 1.0e-3", "output_dt: 1.0e-17", "simulation.output_dt: is 1e-17: the output grid"},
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

// --- Duplicate keys ------------------------------------------------------------

using contrail::testing::line_col;

/// The paper file with `insert` added after the line holding `after`;
/// returns the text and sets `line` to the inserted line's number (1-based).
std::string paper_with_line_after(const std::string& after, const std::string& insert, int& line) {
  std::string text = read_text_file(kPaper);
  const auto pos = text.find(after);
  EXPECT_NE(pos, std::string::npos) << after;
  const auto eol = text.find('\n', pos);
  line = 2 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
  text.insert(eol + 1, insert + "\n");
  return text;
}

TEST(Scenario, DuplicateKeyIsLocatedAtItsSecondOccurrence) {
  int line = 0;
  // Without the check, yaml-cpp's lookup finds the first and the run silently uses horizon 10.
  const std::string text = paper_with_line_after("  horizon: 10 ", "  horizon: 5", line);
  const std::string m = error_of([&] { load_scenario_string(text, "dup.yaml"); });
  EXPECT_EQ(m, "dup.yaml:" + std::to_string(line) + ":3: simulation.horizon: duplicate key (first at line " +
                   std::to_string(line - 1) + ")");
  // Overriding the key does not hide the file's duplicate.
  const std::string o = error_of([&] { load_scenario_string(text, "dup.yaml", {"simulation.horizon=3"}); });
  EXPECT_EQ(o.rfind("dup.yaml:" + std::to_string(line) + ":3: simulation.horizon: duplicate key", 0), 0u) << o;
}

TEST(Scenario, DuplicateKeysAreFoundAtAnyDepthAndInLists) {
  int line = 0;
  // In a list entry named by its name; a quoted key is the same key.
  std::string text = paper_with_line_after("    eps: 4", "    \"eps\": 5", line);
  EXPECT_EQ(error_of([&] { load_scenario_string(text, "dup.yaml"); }),
            "dup.yaml:" + std::to_string(line) + ":5: controllers.cbr.eps: duplicate key (first at line " +
                std::to_string(line - 1) + ")");
  // In a flow map, same line: the column of the first too.
  text = read_text_file(kPaper);
  const auto at = text.find("geodesic: {steps: 10, rule: euler}");
  ASSERT_NE(at, std::string::npos);
  const int gl = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  text.replace(at, std::strlen("geodesic: {steps: 10, rule: euler}"), "geodesic: {steps: 10, rule: euler, steps: 20}");
  EXPECT_EQ(error_of([&] { load_scenario_string(text, "dup.yaml"); }),
            "dup.yaml:" + std::to_string(gl) + ":40: controllers.cbr.geodesic.steps: duplicate key (first at line " +
                std::to_string(gl) + ", column 16)");
  // A top-level section given twice.
  text = read_text_file(kPaper) + "\nmetrics: {settling_tolerance: 0.02}\n";
  const std::string m = error_of([&] { load_scenario_string(text, "dup.yaml"); });
  EXPECT_NE(m.find(":1: metrics: duplicate key (first at line "), std::string::npos) << m;
  // In a list entry without a name: by index.
  text = read_text_file(kPaper);
  const auto d = text.find("disturbance: []");
  ASSERT_NE(d, std::string::npos);
  text.replace(d, std::strlen("disturbance: []"), "disturbance: [{type: constant, value: 1, value: 2}]");
  const std::string dm = error_of([&] { load_scenario_string(text, "dup.yaml"); });
  EXPECT_NE(dm.find(": plant.disturbance[0].value: duplicate key (first at line "), std::string::npos) << dm;
}

TEST(Scenario, DuplicateKeyFinderCornerCases) {
  const auto find = [](const std::string& text) { return find_duplicate_key(text, YAML::Load(text)); };
  EXPECT_FALSE(find("a: 1\nb: {a: 1, b: 2}\nc: [{a: 1}, {a: 2}]\n"));  // the same key in different maps
  EXPECT_FALSE(find(""));
  EXPECT_FALSE(find("[1, 2, 1]"));
  // An alias key is the scalar it names.
  auto dup = find("x: &k horizon\nsimulation: {horizon: 1, *k : 2}\n");
  ASSERT_TRUE(dup);
  EXPECT_EQ(dup->path, "simulation.horizon");
  // Null keys are equal to each other, not to the text "~".
  EXPECT_TRUE(find("a: {~: 1, null: 2}\n"));
  EXPECT_FALSE(find("a: {~: 1, \"~\": 2}\n"));
  // Without anchors the loaded tree answers first (every pair is kept), at any
  // depth: in a list in a map, in a map used as a key, after a clean map.
  EXPECT_FALSE(find("a: {b: [{c: 1, d: 2}, {c: 3}], e: {? {f: 1, g: 2} : 3}}\n"));
  dup = find("a: {b: 1}\nz: [{c: 1}, {x: [1, {c: 1, c: 2}]}]\n");
  ASSERT_TRUE(dup);
  EXPECT_EQ(dup->path, "z[1].x[1].c");
  EXPECT_TRUE(find("a: {? {f: 1, f: 2} : 3}\n"));
  // Anchored collections are not expanded: a document of 10^9 nodes once
  // aliases are followed is checked in linear time, and a node that contains
  // itself does not loop.
  std::string laughs = "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n";
  for (char c = 'b'; c <= 'j'; ++c) {
    laughs += std::string(1, c) + ": &" + c + " [";
    for (int i = 0; i < 10; ++i) laughs += std::string(i ? ", *" : "*") + static_cast<char>(c - 1);
    laughs += "]\n";
  }
  EXPECT_FALSE(find(laughs));
  EXPECT_FALSE(find("a: &a [*a, {b: 1}]\n"));
  dup = find("a: &a {b: 1}\nc: [*a, {d: 1, d: 2}]\n");
  ASSERT_TRUE(dup);
  EXPECT_EQ(dup->path, "c[1].d");
  EXPECT_EQ(dup->second.line, 1);
}

TEST(Scenario, DuplicateKeyInASetValueIsAnError) {
  EXPECT_EQ(error_of([] { load_scenario_file(kPaper, {"simulation={horizon: 1, horizon: 2}"}); }),
            "--set simulation: simulation.horizon: duplicate key at column 14 of the value (first at column 2)");
  const std::string m =
      error_of([] { load_scenario_file(kPaper, {"controllers.lbr={name: lbr, type: lbr, name: x}"}); });
  EXPECT_EQ(m.rfind("--set controllers.lbr: controllers.lbr.name: duplicate key", 0), 0u) << m;
  // Setting a key twice on the command line is not a duplicate: the last one wins.
  EXPECT_EQ(load_scenario_file(kPaper, {"simulation.horizon=2", "simulation.horizon=3"}).simulation.horizon, 3.0);
}

// --- Integer ranges and the simulation's limits -----------------------------------

TEST(Scenario, IntegerKeysStateTheirRange) {
  EXPECT_EQ(error_of([] { load_scenario_file(kPaper, {"controllers.cbr.geodesic.steps=100000000000"}); }),
            "--set controllers.cbr.geodesic.steps: controllers.cbr.geodesic.steps: is 100000000000 (expected an "
            "integer in [1, 1000000])");
  EXPECT_NO_THROW(load_scenario_file(kPaper, {"controllers.cbr.geodesic.steps=1000000"}));
  EXPECT_NE(error_of([] {
              load_scenario_file(kPaper, {"simulation.max_steps=0"});
            }).find("simulation.max_steps: is 0 (expected an integer in [1, 1000000000000000])"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              load_scenario_file(kPaper, {"simulation.max_steps=1e16"});
            }).find("simulation.max_steps: is 1e16 (expected an integer in [1, 1000000000000000])"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              load_scenario_file(kPaper, {"metrics.contraction_stride=2.5"});
            }).find("metrics.contraction_stride: is 2.5 (expected an integer in [0, 2147483647])"),
            std::string::npos);
  // model.dof: the reader's guard against absurd input (the library itself has no cap).
  const auto lin = [](const std::string& dof) {
    return "model: {type: linear, dof: " + dof +
           ", parameters: {}}\nreference: {type: sinusoid}\ncontrollers: [{type: computed_torque}]\n";
  };
  for (const std::string dof : {"0", "-3", "10001", "1000000000000"}) {
    EXPECT_EQ(error_of([&] { load_scenario_string(lin(dof), "lin.yaml"); }),
              "lin.yaml:1:28: model.dof: is " + dof + " (expected an integer in [1, 10000])");
  }
}

TEST(Scenario, LinearModelWithTwentyDegreesOfFreedomRunsCbr) {
  // More degrees of freedom than the former fixed capacity (12): the scenario
  // loads and the direct CBR controller tracks, with the closed-loop
  // contraction rate (exact 40 x 40 Jacobian) along the run.
  constexpr int n = 20;
  std::ostringstream yaml;
  yaml << "name: linear20\nmodel:\n  type: linear\n  dof: " << n << "\n  parameters: {";
  for (int i = 1; i <= n; ++i) yaml << (i > 1 ? ", " : "") << "m" << i << ": " << 1.0 + 0.1 * i << ", k" << i << ": 4";
  std::string initial;  // q(0) = qr(0) + 0.3: an error of 0.3 in every coordinate
  for (int i = 0; i < n; ++i) initial += i > 0 ? ", 0.3" : "0.3";
  yaml << "}\nplant:\n  parameters: {m1: 1.3, m20: 2.6, k5: 5}\n"
       << "reference: {type: sinusoid, sin: 0.5, omega: 2}\n"
       << "initial_state: {q: [" << initial << "]}\n"
       << "simulation: {horizon: 2, output_dt: 0.01}\n"
       << "metrics: {contraction_stride: 10}\n"
       << "controllers: [{name: cbr, type: cbr_direct, J: 100, P: 20, eps: 2}]\n";
  const Scenario s = load_scenario_string(yaml.str(), "linear20.yaml");
  ASSERT_EQ(s.model->dof(), n);
  ASSERT_EQ(s.controllers.size(), 1u);
  EXPECT_EQ(s.controllers[0].controller->dof(), n);
  EXPECT_EQ(s.make_true_plant().dof(), n);
  const ControllerRun run = run_controller(s, s.controllers[0], RunStudyOptions{});
  ASSERT_TRUE(run.ok()) << run.summary.result.message;
  const Metrics& m = run.summary.metrics;
  ASSERT_EQ(m.max_abs_error.size(), n);
  // With u = u* + K x exact here (constant N), the error obeys
  // N e'' = eps K_s e - (1 + eps) N (J e + P e'): modes near -5.5 and -54 1/s,
  // so the initial 0.3 is below 2e-3 after 1 s and over the window [1, 2] s
  // the mismatch (m1, m20, k5) adds about 1e-3: 1e-2 leaves a margin and
  // still fails for a controller that does not track.
  EXPECT_LT(m.max_abs_error.maxCoeff(), 1e-2) << m.max_abs_error.transpose();
  EXPECT_GT(m.settling_time, 0.0);  // ||e||_inf below 1e-2 for good: NaN (fails) otherwise
  EXPECT_LT(m.settling_time, 1.5);
  // Every 10th of the output samples evaluated: the 40 x 40 Jacobian at each.
  EXPECT_GT(m.contraction.evaluations, 0);
  EXPECT_EQ(m.contraction.failed, 0);
  EXPECT_TRUE(std::isfinite(m.contraction.max_spectral_abscissa));
}

TEST(Scenario, HorizonsOutOfRangeAreRefusedAtLoad) {
  // Once step_underflow at t = 0 with a CVODE error name.
  EXPECT_EQ(error_of([] { load_scenario_file(kPaper, {"simulation.horizon=1e300"}); }),
            "--set simulation.horizon: simulation.horizon: is 1e300: the output grid would have about 1e303 rows "
            "(horizon / output_dt + 1), more than the 9.01e15 a run can index (shorten simulation.horizon, or raise "
            "simulation.output_dt)");
  EXPECT_NE(error_of([] {
              load_scenario_file(kPaper, {"simulation.output_dt=1e-16"});
            }).find("simulation.output_dt: is 1e-16: the output grid would have about 1e17 rows"),
            std::string::npos);
  EXPECT_NE(error_of([] { load_scenario_file(kPaper, {"simulation.t0=1e300"}); })
                .find(":" + line_col(read_text_file(kPaper), "  horizon: 10", 11) +
                      ": simulation.horizon: is 10, too short to resolve at t0 = 1e300"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              load_scenario_file(kPaper, {"simulation.t0=1e308", "simulation.horizon=1e308"});
            }).find("simulation.horizon: t0 + horizon = 1e308 + 1e308 overflows"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              load_scenario_file(kPaper, {"simulation.t0=1e6", "simulation.output_dt=1e-9"});
            }).find("simulation.output_dt: is 1e-9, below the time resolution near t = 1e6"),
            std::string::npos);
  EXPECT_EQ(error_of([] {
              load_scenario_file(kPaper, {"simulation.integrator=rk4", "simulation.dt=1e-9"});
            }),
            "--set simulation.dt: simulation.dt: rk4 needs about 1e10 steps (horizon / dt) to cover the horizon, more "
            "than simulation.max_steps = 100000000 (raise simulation.dt or simulation.max_steps, or shorten "
            "simulation.horizon)");
  EXPECT_NO_THROW(
      load_scenario_file(kPaper, {"simulation.integrator=rk4", "simulation.dt=1e-9", "simulation.max_steps=1e10"}));
  EXPECT_NE(error_of([] {
              load_scenario_file(kPaper, {"simulation.h_max=1e-10"});
            }).find("simulation.h_max: steps of at most h_max need at least 1e11 steps (horizon / h_max)"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              load_scenario_file(kPaper, {"simulation.control_rate=1e8"});
            }).find("simulation.control_rate: is 1e8 Hz: the run has 1e9 control periods"),
            std::string::npos);
  // Located at the key in the file.
  std::string text = read_text_file(kPaper);
  text.replace(text.find("horizon: 10 "), 12, "horizon: 1e300 ");
  EXPECT_EQ(error_of([&] {
              load_scenario_string(text, "h.yaml");
            }).rfind("h.yaml:" + line_col(text, "  horizon: 1e300", 11) + ": simulation.horizon: is 1e300", 0),
            0u);
}

TEST(Scenario, MaxOutputBytesIsAPositiveNumber) {
  EXPECT_EQ(load_scenario_string(default_scenario_yaml(), "<built-in>").max_output_bytes, kDefaultMaxOutputBytes);
  EXPECT_EQ(load_scenario_file(kPaper, {"simulation.max_output_bytes=1e12"}).max_output_bytes, 1e12);
  EXPECT_NE(error_of([] {
              load_scenario_file(kPaper, {"simulation.max_output_bytes=0"});
            }).find("simulation.max_output_bytes: must be > 0"),
            std::string::npos);
  // Locations kept for messages after loading.
  const Scenario s = load_scenario_file(kPaper, {"simulation.max_output_bytes=1e12"});
  const std::string text = read_text_file(kPaper);
  EXPECT_EQ(s.location("simulation.output_dt"), kPaper + ":" + line_col(text, "  output_dt: 1.0e-3", 13));
  EXPECT_EQ(s.location("simulation.max_output_bytes"), "--set simulation.max_output_bytes");
  EXPECT_EQ(s.location("simulation.dt"),
            kPaper + ":" + line_col(text, "\nsimulation:", 1));  // absent: the section's key
  EXPECT_EQ(s.location("certify.stride"), kPaper);               // no certify section
}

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

namespace contrail {
namespace {

TEST(Scenario, AMissingRequiredKeyIsNamed) {
  // An absent required key of a registered type is named with its path (it
  // used to surface as yaml-cpp's "invalid node" exception).
  const std::string yaml =
      "name: missing\n"
      "model: {type: cart_pendulum, parameters: {M: 10, m: 1, l: 1, g: 9.8}}\n"
      "reference: {type: point_to_point, to: [1, 1], t0: 0, t1: 1}\n"
      "controllers:\n"
      "  - {name: ct, type: computed_torque}\n";
  const std::string m = error_of([&] { load_scenario_string(yaml, "missing.yaml"); });
  EXPECT_EQ(m.rfind("missing.yaml", 0), 0u) << m;
  EXPECT_NE(m.find("reference.from: got nothing (expected"), std::string::npos) << m;
  EXPECT_EQ(m.find("invalid node"), std::string::npos) << m;
}

}  // namespace
}  // namespace contrail

namespace contrail {
namespace {

TEST(Scenario, TheTruePlantMustLieInTheDeclaredSet) {
  const auto error = [](std::vector<std::string> sets) { return error_of([&] { load_scenario_file(kPaper, sets); }); };
  // Outside a declared range: located at the true plant's value.
  std::string m = error({"plant.parameters.M=13"});
  EXPECT_NE(m.find("--set plant.parameters.M: plant.parameters.M: the true plant's M = 13 lies outside the declared "
                   "uncertainty.M = [10, 12]"),
            std::string::npos)
      << m;
  // A declared constant or expression that the true plant does not have.
  m = error({"uncertainty.m=1.2"});
  EXPECT_NE(m.find("plant.parameters.m: the true plant's m = 1.1 differs from the declared uncertainty.m = 1.2"),
            std::string::npos)
      << m;
  m = error({"uncertainty.g=9.8 + cos(t)"});
  EXPECT_NE(m.find("the true plant's g = 9.8 at t = 0 differs from the declared uncertainty.g = 9.8 + cos(t)"),
            std::string::npos)
      << m;
  // An expression range check runs over the whole horizon.
  m = error({"uncertainty.g=[9, 10.5]"});
  EXPECT_NE(m.find("lies outside the declared uncertainty.g = [9, 10.5]"), std::string::npos) << m;
  EXPECT_NE(m.find(" at t = "), std::string::npos) << m;
  // An undeclared parameter is known: the true plant must have the nominal value.
  m = error({"uncertainty={M: [10, 12]}"});
  EXPECT_NE(m.find("plant.parameters.m: the true plant's m = 1.1 differs from the nominal 1, but uncertainty does "
                   "not declare m"),
            std::string::npos)
      << m;
  // On purpose: allowed, and the studies then read the set as declared.
  const Scenario s = load_scenario_file(kPaper, {"plant.parameters.M=13", "uncertainty.allow_outside=true"});
  EXPECT_EQ(s.uncertainty.size(), 4u);
  EXPECT_EQ(s.make_true_plant().schedule().at(0.0)[0], 13.0);
  EXPECT_NE(error({"uncertainty.allow_outside=maybe"}).find("uncertainty.allow_outside: expected true or false"),
            std::string::npos);
}

TEST(Scenario, MonteCarloReadsTheDeclaredSetAsDeclared) {
  // With allow_outside, a declared constant differs from the true plant: the
  // samples take the declared value (the one reading of the set).
  const Scenario s = load_scenario_file(
      kPaper, {"plant.parameters.m=1.3", "uncertainty.allow_outside=true", "simulation.horizon=0.2"});
  MonteCarloStudyOptions o;
  const SampleDraw d = draw_sample(s, o, 0);
  EXPECT_EQ(d.theta[1], 1.1);  // declared m = 1.1, not the true plant's 1.3
  const Problem p = sample_problem(s, d);
  EXPECT_EQ(p.make_true_plant().schedule().at(0.1)[1], 1.1);
  EXPECT_NEAR(p.make_true_plant().schedule().at(0.1)[3], 9.8 + std::sin(0.1), 1e-15);  // declared g(t)
}

/// A scenario on robots/two_link_arm.urdf with the given model/plant/uncertainty lines.
std::string urdf_scenario(const std::string& file, const std::string& model_extra, const std::string& rest) {
  return "model:\n  type: urdf\n  file: " + file + "\n" + model_extra +
         "reference: {type: sinusoid, sin: [0.5, 0.3], omega: [1, 2]}\n"
         "simulation: {horizon: 1}\n"
         "controllers:\n  - {name: ct, type: computed_torque, Kp: 100, Kd: 20}\n" +
         rest;
}

const std::string kTwoLink = kSrc + "/robots/two_link_arm.urdf";

TEST(Scenario, UrdfParametersByNameGroupAndNestedMap) {
  const Scenario s = load_scenario_string(
      urdf_scenario(kTwoLink,
                    "  parameters:\n"
                    "    links.link1.mass: 1.5\n"
                    "    links: {link2: {com: [0.4, 0, 0.01]}}\n"
                    "    links.link2.inertia: [0.002, 0, 0, 0.09, 0, 0.08]\n",
                    "plant:\n  parameters: {links.link2.inertia: 1.2, links.link2.mass: 1.1}\n"
                    "uncertainty:\n  links.link2.inertia: [1, 1.5]\n  links.link2.mass: [0.9, 1.2]\n"
                    "  links: {link1: {com: [[0.4, 0.6], 0, 0]}}\n"),
      "urdf.yaml");
  const Model& m = *s.model;
  EXPECT_EQ(m.name(), "urdf");
  const Vec& th = s.nominal_parameters;
  auto at = [&](const char* name) {
    const int i = m.parameter_index(name);
    EXPECT_GE(i, 0) << name;
    return i;
  };
  EXPECT_EQ(th[at("links.link1.mass")], 1.5);
  EXPECT_EQ(th[at("links.link2.com.x")], 0.4);
  EXPECT_EQ(th[at("links.link2.com.z")], 0.01);
  EXPECT_EQ(th[at("links.link2.inertia.iyy")], 0.09);
  EXPECT_EQ(th[at("links.link2.inertia.izz")], 0.08);
  EXPECT_EQ(th[at("links.link2.mass")], 1.0);     // the file's
  EXPECT_EQ(th[at("links.link2.inertia")], 1.0);  // the scale's nominal
  const Vec plant = s.make_true_plant().schedule().at(0.0);
  EXPECT_EQ(plant[at("links.link2.inertia")], 1.2);
  EXPECT_EQ(plant[at("links.link2.mass")], 1.1);
  EXPECT_EQ(plant[at("links.link1.mass")], 1.5);  // the nominal value
  ASSERT_EQ(s.uncertainty.size(), 5u);
  auto range = [&](const std::string& name) {
    for (const auto& r : s.uncertainty)
      if (r.name == name) return std::make_pair(r.lo, r.hi);
    ADD_FAILURE() << name << " is not declared";
    return std::make_pair(0.0, 0.0);
  };
  EXPECT_EQ(range("links.link2.inertia"), std::make_pair(1.0, 1.5));
  EXPECT_EQ(range("links.link1.com.x"), std::make_pair(0.4, 0.6));
  EXPECT_EQ(range("links.link1.com.y"), std::make_pair(0.0, 0.0));
}

TEST(Scenario, UrdfMistakesAreLocated) {
  const auto msg = [&](const std::string& model_extra, const std::string& rest, const std::string& file = "") {
    return error_of(
        [&] { load_scenario_string(urdf_scenario(file.empty() ? kTwoLink : file, model_extra, rest), "u.yaml"); });
  };
  std::string m = msg("  parameters: {links.link2.mas: 1}\n", "");
  EXPECT_NE(m.find("u.yaml:4:"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown parameter 'links.link2.mas' (did you mean 'links.link2.mass'?)"), std::string::npos) << m;
  m = msg("  parameters: {links.link2.com: [0.4, 0]}\n", "");
  EXPECT_NE(m.find("model.parameters.links.link2.com: expected a list of 3 values (x, y, z)"), std::string::npos) << m;
  m = msg("", "plant:\n  parameters: {links.link2.mass: -1}\n");
  EXPECT_NE(m.find("plant.parameters.links.link2.mass: must be > 0"), std::string::npos) << m;
  m = msg("", "", kSrc + "/robots/no_such_robot.urdf");
  EXPECT_NE(m.find("model.file"), std::string::npos) << m;
  EXPECT_NE(m.find("cannot read the URDF file"), std::string::npos) << m;
  m = msg("  payload: {link: link9, mass: 1}\n", "");
  EXPECT_NE(m.find("model.payload: "), std::string::npos) << m;
  EXPECT_NE(m.find("the robot has no link 'link9'"), std::string::npos) << m;
  m = msg("  payload: {link: link2}\n", "plant:\n  parameters: {payload.mass: -2}\n");
  EXPECT_NE(m.find("plant.parameters.payload.mass: must be >= 0"), std::string::npos) << m;
  m = msg("  parameters: {links.link2.com: [0.4, 0, 0], links.link2.com.y: 0.1}\n", "");
  EXPECT_NE(m.find("sets links.link2.com.y a second time (first at model.parameters.links.link2.com[1])"),
            std::string::npos)
      << m;
  m = msg("  dof: 3\n", "");
  EXPECT_NE(m.find("model.dof"), std::string::npos) << m;
  // A plant file of another robot.
  m = msg("", "plant: {type: urdf, file: " + kSrc + "/robots/ur5.urdf}\n");
  EXPECT_NE(m.find("plant.file: has 6 moving joints, the model 2"), std::string::npos) << m;
}

TEST(Scenario, UrdfFilesAreRelativeToTheScenarioAndAPlantFileGivesTheTruePlant) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("contrail_urdf_" + std::to_string(::getpid()));
  fs::create_directories(dir / "robots");
  std::string robot = read_text_file(kTwoLink);
  { std::ofstream(dir / "robots" / "arm.urdf") << robot; }
  // The true robot: link2 heavier (1 kg -> 1.4 kg).
  const auto pos = robot.find("<mass value=\"1\"", robot.find("<link name=\"link2\""));
  ASSERT_NE(pos, std::string::npos);
  robot.replace(pos, std::strlen("<mass value=\"1\""), "<mass value=\"1.4\"");
  { std::ofstream(dir / "robots" / "arm_true.urdf") << robot; }
  {
    std::ofstream(dir / "s.yaml") << urdf_scenario(
        "robots/arm.urdf", "",
        "plant: {type: urdf, file: robots/arm_true.urdf}\nuncertainty: {links.link2.mass: [1, 1.5]}\n");
  }
  const Scenario s = load_scenario_file((dir / "s.yaml").string());
  const int i = s.model->parameter_index("links.link2.mass");
  EXPECT_EQ(s.nominal_parameters[i], 1.0);
  EXPECT_EQ(s.make_true_plant().schedule().at(0.0)[i], 1.4);
  fs::remove_all(dir);
}

TEST(Scenario, SetReachesDottedParameterNames) {
  // --set splits its key path at dots; a map's own dotted key (a URDF
  // parameter) is one step, so the file's entry is replaced, not doubled.
  const Scenario s = load_scenario_file(kSrc + "/examples/iiwa14_payload.yaml",
                                        {"uncertainty.payload.mass=[2.5, 3.5]", "model.payload.mass=3"});
  ASSERT_EQ(s.uncertainty.size(), 1u);
  EXPECT_EQ(s.uncertainty[0].name, "payload.mass");
  EXPECT_EQ(s.uncertainty[0].lo, 2.5);
  EXPECT_EQ(s.uncertainty[0].hi, 3.5);
  EXPECT_EQ(s.nominal_parameters[s.model->parameter_index("payload.mass")], 3.0);
  // A name the file does not give: --set builds the nested form, read as the dotted name.
  const Scenario t =
      load_scenario_file(kSrc + "/examples/iiwa14_payload.yaml",
                         {"plant.parameters.links.iiwa_link_7.mass=0.5", "uncertainty.allow_outside=true"});
  EXPECT_EQ(t.make_true_plant().schedule().at(0.0)[t.model->parameter_index("links.iiwa_link_7.mass")], 0.5);
}

}  // namespace
}  // namespace contrail
