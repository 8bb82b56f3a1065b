// `contrail tune` as a library call (io/tune.hpp): the gains read from the
// scenario, the outputs, and the tuned scenario rerunning to its objective.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/io/registry.hpp"
#include "contrail/io/tune.hpp"

namespace contrail {
namespace {

namespace fs = std::filesystem;

/// The paper's scenario on a 2 s horizon (steady-state window [1, 2] s).
Scenario quick_paper(std::vector<std::string> sets = {}) {
  sets.insert(sets.begin(), {"simulation.horizon=2", "metrics.t_a=1"});
  return load_scenario_string(default_scenario_yaml(), "<built-in>", sets);
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("contrail_tune_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(TuneScenario, EveryBuiltInControllerTypeDeclaresItsTunableGains) {
  for (const char* t : {"cbr_direct", "cbr_dual", "cbr_linear", "lbr", "computed_torque"}) {
    ControllerType type;
    ASSERT_TRUE(find_controller_type(t, &type)) << t;
    ASSERT_FALSE(type.tunable.empty()) << t;
    for (const auto& g : type.tunable) {
      EXPECT_LT(g.lo, g.hi) << t << "." << g.key;
      EXPECT_GE(g.fallback, g.lo) << t << "." << g.key;
      EXPECT_LE(g.fallback, g.hi) << t << "." << g.key;
      if (g.log_scale) {
        EXPECT_GT(g.lo, 0.0) << t << "." << g.key;
      }
    }
  }
  // The contract: CBR's J, P (diagonal), eps and N_g; LBR's lambda, kappa, eps_h; computed torque's Kp, Kd.
  ControllerType cbr, lbr, ct;
  find_controller_type("cbr_direct", &cbr);
  find_controller_type("lbr", &lbr);
  find_controller_type("computed_torque", &ct);
  auto keys = [](const ControllerType& t) {
    std::vector<std::string> k;
    for (const auto& g : t.tunable) k.push_back(g.key);
    return k;
  };
  EXPECT_EQ(keys(cbr), (std::vector<std::string>{"J", "P", "eps", "geodesic.steps"}));
  EXPECT_EQ(keys(lbr), (std::vector<std::string>{"lambda", "kappa", "eps_h"}));
  EXPECT_EQ(keys(ct), (std::vector<std::string>{"Kp", "Kd"}));
}

TEST(TuneScenario, StartsFromTheScenariosGainsWithinTheRegistrysBounds) {
  const Scenario s = quick_paper({"controllers.cbr.J=[300, 500]", "controllers.cbr.geodesic.steps=12"});
  TuneOptions o;
  o.controller = "cbr";
  const auto params = tune_parameters(s, o);
  ASSERT_EQ(params.size(), 6u);
  EXPECT_EQ(params[0].name, "J[1]");
  EXPECT_EQ(params[0].initial, 300.0);
  EXPECT_EQ(params[1].initial, 500.0);
  EXPECT_EQ(params[2].name, "P[1]");
  EXPECT_EQ(params[2].initial, 400.0);  // P: 400, a scalar for 400 I
  EXPECT_EQ(params[4].name, "eps");
  EXPECT_EQ(params[4].initial, 4.0);
  EXPECT_EQ(params[5].name, "geodesic.steps");
  EXPECT_TRUE(params[5].integer);
  EXPECT_EQ(params[5].initial, 12.0);
  // --gains selects, --bound narrows (all entries, or one).
  o.gains = {"J", "eps"};
  o.bounds = {"J=100:1000", "J[2]=200:600", "eps=1:10"};
  const auto sel = tune_parameters(s, o);
  ASSERT_EQ(sel.size(), 3u);
  EXPECT_EQ(sel[0].lo, 100.0);
  EXPECT_EQ(sel[0].hi, 1000.0);
  EXPECT_EQ(sel[1].lo, 200.0);
  EXPECT_EQ(sel[1].hi, 600.0);
  EXPECT_EQ(sel[2].hi, 10.0);
  // The overrides write the values back under the same keys.
  const auto sets = tune_overrides(s, o, sel, {250.0, 333.5, 2.0});
  EXPECT_EQ(sets, (std::vector<std::string>{"controllers.cbr.J=[250, 333.5]", "controllers.cbr.eps=2"}));
  const Scenario back = load_scenario_string(s.yaml, s.source, sets);
  EXPECT_EQ(back.find_controller("cbr")->controller->traits().parameter("J")->value,
            (Mat(2, 2) << 250, 0, 0, 333.5).finished());
}

TEST(TuneScenario, RefusesUnknownGainsBoundsAndControllers) {
  const Scenario s = quick_paper();
  TuneOptions o;
  o.controller = "cbr";
  o.gains = {"lambda"};
  try {
    tune_parameters(s, o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "tune: --gains: cbr_direct has no tunable gain 'lambda' (expected: J, P, eps, geodesic.steps)");
  }
  o.gains.clear();
  o.bounds = {"J=10"};
  EXPECT_THROW(tune_parameters(s, o), Error);
  o.bounds = {"kappa=1:2"};
  EXPECT_THROW(tune_parameters(s, o), Error);
  o.bounds.clear();
  o.controller = "nope";
  EXPECT_THROW(tune_parameters(s, o), Error);
  o.controller.clear();  // two controllers: --controller is required
  EXPECT_THROW(tune_parameters(s, o), Error);
  // Nothing is written for a refused tuning.
  const fs::path out = scratch("refused");
  o.controller = "cbr";
  o.input_limit = {1, 2, 3};  // three limits for two inputs
  EXPECT_THROW(tune_scenario(s, o, out.string()), Error);
  EXPECT_FALSE(fs::exists(out));
}

TEST(TuneScenario, WritesItsOutputsAndTheTunedScenarioRerunsToTheObjective) {
  const Scenario s = quick_paper();
  const fs::path out = scratch("cbr");
  TuneOptions o;
  o.controller = "cbr";
  o.samples = 3;
  o.seed = 7;
  o.threads = 2;
  o.input_limit = {30000.0};
  o.evaluations = 24;
  const TuneReport rep = tune_scenario(s, o, out.string());
  ASSERT_TRUE(rep.result.best.feasible);
  EXPECT_LE(rep.result.best.objective, rep.result.initial.objective);
  EXPECT_EQ(rep.exit_code(), 0);
  for (const char* f :
       {"tuned.yaml", "tune.json", "history.csv", "figures/tune_convergence.gp", "figures/tune_convergence.dat"})
    EXPECT_TRUE(fs::exists(out / f)) << f;

  const auto j = nlohmann::json::parse(slurp(out / "tune.json"));
  EXPECT_EQ(j["controller"], "cbr");
  EXPECT_EQ(j["samples"], 3);
  EXPECT_EQ(j["seed"], 7);
  EXPECT_EQ(j["evaluations"], rep.result.evaluations);
  EXPECT_EQ(j["history"].size(), rep.result.history.size());
  EXPECT_EQ(j["plants"].size(), 3u);
  EXPECT_DOUBLE_EQ(j["best"]["objective"].get<double>(), rep.result.best.objective);
  EXPECT_EQ(j["input_limit"][0], 30000.0);
  // The margins: U minus the largest commanded peak over the plants, >= 0 when feasible.
  for (const auto& m : j["input_margin"]) EXPECT_GE(m.get<double>(), 0.0);
  double worst_peak = 0.0;
  for (const auto& p : j["plants"]) worst_peak = std::max(worst_peak, p["peak_abs_input"][0].get<double>());
  EXPECT_DOUBLE_EQ(j["input_margin"][0].get<double>(), 30000.0 - worst_peak);
  EXPECT_EQ(j["gains"].size(), 6u);
  const std::string csv = slurp(out / "history.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(rep.result.history.size()) + 1);

  // Rerun the tuned scenario: its own gains, on the same plants, give the
  // reported objective (the gains round-trip exactly through the YAML).
  const Scenario tuned = load_scenario_file((out / "tuned.yaml").string());
  TuneOptions check = o;
  check.evaluations = 1;
  const TuneReport again = tune_scenario_in_memory(tuned, check);
  ASSERT_EQ(again.result.history.size(), 1u);
  EXPECT_EQ(again.result.initial.values, rep.result.best.values);
  EXPECT_DOUBLE_EQ(again.result.initial.objective, rep.result.best.objective);
  EXPECT_DOUBLE_EQ(again.result.initial.input_ratio, rep.result.best.input_ratio);
  fs::remove_all(out);
}

TEST(TuneScenario, AnUnreachableLimitExitsThreeWithTheLeastInfeasibleGains) {
  // CBR's initial input on the paper's example is structural (claim 3): no
  // gains in the box bring it under 100 N.
  const Scenario s = quick_paper();
  const fs::path out = scratch("infeasible");
  TuneOptions o;
  o.controller = "cbr";
  o.samples = 2;
  o.input_limit = {100.0};
  o.evaluations = 10;
  o.figures = false;
  const TuneReport rep = tune_scenario(s, o, out.string());
  EXPECT_FALSE(rep.result.best.feasible);
  EXPECT_EQ(rep.exit_code(), static_cast<int>(ErrorKind::kNumerical));
  EXPECT_GT(rep.result.best.input_ratio, 1.0);
  EXPECT_NE(slurp(out / "tuned.yaml").find("(NOT feasible)"), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "figures"));
  fs::remove_all(out);
}

}  // namespace
}  // namespace contrail
