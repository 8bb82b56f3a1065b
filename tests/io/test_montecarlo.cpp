// Monte Carlo studies (replay, thread-count independence, failures as data,
// split and merge, bad input) and the sampled-data rate search against the
// analytic stability boundary of a discretised linear loop.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/io/montecarlo.hpp"
#include "contrail/io/rate.hpp"

namespace contrail {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  return fs::temp_directory_path() / ("contrail_mc_" + std::to_string(::getpid())) / name;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The paper scenario, 1 s horizon (keeps the tests quick).
Scenario short_paper() {
  return load_scenario_string(default_scenario_yaml(), "<built-in>",
                              {"simulation.horizon=1", "metrics.t_a=0.5", "metrics.contraction_stride=0"});
}

nlohmann::json without_timing(const fs::path& summary) {
  auto j = nlohmann::json::parse(slurp(summary));
  j.erase("timing");
  return j;
}

TEST(MonteCarlo, ResultsDoNotDependOnTheThreadCountAndReplayIsExact) {
  const Scenario s = short_paper();
  MonteCarloOptions o;
  o.samples = 6;
  o.seed = 42;
  o.figures = false;
  o.threads = 1;
  run_montecarlo(s, "", o, scratch("t1").string());
  o.threads = 2;
  run_montecarlo(s, "", o, scratch("t2").string());
  EXPECT_EQ(slurp(scratch("t1") / "samples.csv"), slurp(scratch("t2") / "samples.csv"));
  EXPECT_EQ(without_timing(scratch("t1") / "summary.json"), without_timing(scratch("t2") / "summary.json"));
  // Replay sample 4: its metrics equal the study's row, digit for digit.
  replay_sample(s, o, 4, scratch("replay").string());
  const auto rs = nlohmann::json::parse(slurp(scratch("replay") / "cbr" / "summary.json"));
  std::istringstream csv(slurp(scratch("t1") / "samples.csv"));
  std::string header, line;
  std::getline(csv, header);
  bool seen = false;
  while (std::getline(csv, line)) {
    if (line.rfind("4,", 0) != 0 || line.find(",cbr,") == std::string::npos) continue;
    seen = true;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) f.push_back(c);
    // index,state,controller,M,l,status,t_end,rms_error_1,rms_error_2,...
    EXPECT_EQ(f[5], "ok");
    EXPECT_EQ(std::stod(f[7]), rs["metrics"]["rms_error"][0].get<double>());
    EXPECT_EQ(std::stod(f[8]), rs["metrics"]["rms_error"][1].get<double>());
  }
  EXPECT_TRUE(seen);
  // The draw itself depends only on (seed, index).
  const SampleDraw a = draw_sample(s, o, 3), b = draw_sample(s, o, 3), c = draw_sample(s, o, 2);
  EXPECT_EQ(a.theta, b.theta);
  EXPECT_NE(a.theta, c.theta);
  ASSERT_FALSE(s.ranged_parameters().empty());
  for (const auto& [i, u] : s.ranged_parameters()) {
    EXPECT_GE(a.theta[i], u->lo);
    EXPECT_LE(a.theta[i], u->hi);
  }
}

TEST(MonteCarlo, SplitPartsMergeIntoTheWholeStudy) {
  const Scenario s = short_paper();
  MonteCarloOptions o;
  o.samples = 5;
  o.figures = false;
  run_montecarlo(s, "", o, scratch("whole").string());
  o.first = 0;
  o.count = 2;
  run_montecarlo(s, "", o, scratch("p1").string());
  o.first = 2;
  o.count = -1;
  run_montecarlo(s, "", o, scratch("p2").string());
  merge_montecarlo({scratch("p2").string(), scratch("p1").string()}, scratch("merged").string());
  EXPECT_EQ(slurp(scratch("whole") / "samples.csv"), slurp(scratch("merged") / "samples.csv"));
  const auto w = nlohmann::json::parse(slurp(scratch("whole") / "summary.json"));
  const auto m = nlohmann::json::parse(slurp(scratch("merged") / "summary.json"));
  EXPECT_EQ(w["controllers"], m["controllers"]);
  EXPECT_EQ(m["status"], "complete");
}

/// A 1-DOF double integrator under computed torque whose true damping d1 is
/// uncertain in [-10, 0]: with Kd = 5, samples with d1 < -5 are unstable.
std::string unstable_mix() {
  return "name: mix\n"
         "model: {type: linear, dof: 1, parameters: {m1: 1, d1: 0, k1: 0}}\n"
         "plant: {parameters: {m1: 1, d1: 0, k1: 0}}\n"
         "uncertainty: {d1: [-10, 0]}\n"
         "reference: {type: sinusoid, offset: [0], sin: [0.5], cos: [0], omega: [1]}\n"
         "initial_state: {q: [0.3], dq: [0]}\n"
         "simulation: {horizon: 3, output_dt: 0.01, state_bound: 100}\n"
         "metrics: {contraction_stride: 0}\n"
         "controllers:\n  - {name: ct, type: computed_torque, Kp: 25, Kd: 5}\n";
}

TEST(MonteCarlo, ADivergingSampleIsRecordedAndTheStudyGoesOn) {
  const Scenario s = load_scenario_string(unstable_mix(), "mix.yaml");
  MonteCarloOptions o;
  o.samples = 12;
  o.figures = false;
  const auto rep = run_montecarlo(s, "mix.yaml", o, scratch("mix").string());
  EXPECT_EQ(rep.completed, 12);
  const std::string csv = slurp(scratch("mix") / "samples.csv");
  int ok = 0, diverged = 0;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    ok += line.find(",ok,") != std::string::npos;
    diverged += line.find(",diverged,") != std::string::npos;
    // A failed row keeps its parameters and status and has no metric numbers.
    if (line.find(",diverged,") != std::string::npos) {
      EXPECT_NE(line.find(",,"), std::string::npos) << line;
    }
  }
  EXPECT_GT(ok, 0);
  EXPECT_GT(diverged, 0);
  EXPECT_EQ(ok + diverged, 12);
  const auto j = nlohmann::json::parse(slurp(scratch("mix") / "summary.json"));
  EXPECT_NEAR(j["controllers"]["ct"]["success_rate"].get<double>(), ok / 12.0, 1e-12);
  EXPECT_NE(j["controllers"]["ct"]["worst_sample"]["replay"].get<std::string>().find("--replay"), std::string::npos);
  EXPECT_EQ(csv.find("nan"), std::string::npos);
}

TEST(MonteCarlo, BadInputIsRefused) {
  const Scenario s = short_paper();
  auto fails = [&](MonteCarloOptions o, const std::string& what) {
    try {
      run_montecarlo(s, "", o, scratch("bad").string());
      ADD_FAILURE() << "expected an error about " << what;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kUsage);
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  MonteCarloOptions o;
  o.samples = 0;
  fails(o, "--samples");
  o = {};
  o.threads = 0;
  fails(o, "--threads");
  EXPECT_THROW(parse_distribution("gaussian"), Error);
  o = {};
  o.samples = 3;
  EXPECT_THROW(replay_sample(s, o, 3, scratch("r").string()), Error);
  const Scenario none =
      load_scenario_string(default_scenario_yaml(), "<built-in>",
                           {"uncertainty={M: 11, m: 1.1, l: 0.9, g: '9.8 + sin(t)'}", "simulation.horizon=0.5"});
  try {
    run_montecarlo(none, "", MonteCarloOptions{}, scratch("bad").string());
    ADD_FAILURE() << "expected an error: no uncertainty ranges";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("uncertainty"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(scratch("bad")));
}

TEST(MonteCarlo, AStudyThatCannotFitIsRefusedBeforeAnythingIsWritten) {
  const Scenario s = load_scenario_string(unstable_mix(), "mix.yaml");
  const auto message = [&](const Scenario& sc, const MonteCarloOptions& o, const fs::path& out) {
    try {
      run_montecarlo(sc, "mix.yaml", o, out.string());
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kUsage);
      return std::string(e.what());
    }
    ADD_FAILURE() << "no error";
    return std::string();
  };
  MonteCarloOptions o;
  o.samples = 1'000'000'000;
  const fs::path out = scratch("huge") / "study";
  const std::string m = message(s, o, out);
  EXPECT_EQ(m.rfind("--samples: a study of 1e9 samples x 1 controller would write about 1e9 rows (", 0), 0u) << m;
  EXPECT_NE(m.find(" bytes) to " + out.string() +
                   ", over the limit of 2 GiB (lower --samples, split the study with "
                   "--first/--count, or raise simulation.max_output_bytes)"),
            std::string::npos)
      << m;
  EXPECT_FALSE(fs::exists(scratch("huge")));
  // A part of the same study fits: samples.csv rows, plus the envelope (every 10 ms of 3 s).
  o.first = 5;
  o.count = 3;
  EXPECT_EQ(estimate_montecarlo_output(s, o).rows, 3.0 + 301.0);
  // The error envelope grows with the horizon, whatever the number of samples.
  const Scenario longer = load_scenario_string(unstable_mix(), "mix.yaml", {"simulation.horizon=1e8"});
  o = {};
  o.samples = 3;
  const std::string h = message(longer, o, out);
  EXPECT_EQ(h.rfind("--set simulation.horizon: simulation.horizon: a study of 3 samples x 1 controller would write "
                    "about 1e10 rows (",
                    0),
            0u)
      << h;
  EXPECT_FALSE(fs::exists(scratch("huge")));
}

TEST(Rate, FindsTheDiscreteStabilityBoundaryOfALinearLoop) {
  // m qdd = u with u = -Kd ed - Kp e held over T: the discrete loop
  // x+ = Phi x, Phi = [[1 - Kp T^2/2, T - Kd T^2/2], [-Kp T, 1 - Kd T]], has
  // det = 1 - Kd T + Kp T^2 / 2 and trace 2 - Kd T - Kp T^2 / 2; Jury's test
  // gives stability iff T < min(2 Kd / Kp, 2 / Kd). Kp = 100, Kd = 5: T* = 0.1 s.
  const double kp = 100.0, kd = 5.0, T_star = std::min(2 * kd / kp, 2 / kd);
  // Cross-check the closed form with the spectral radius just inside/outside.
  auto radius = [&](double T) {
    Eigen::Matrix2d Phi;
    Phi << 1 - kp * T * T / 2, T - kd * T * T / 2, -kp * T, 1 - kd * T;
    return Phi.eigenvalues().cwiseAbs().maxCoeff();
  };
  ASSERT_LT(radius(0.99 * T_star), 1.0);
  ASSERT_GT(radius(1.01 * T_star), 1.0);
  const std::string yaml =
      "name: ct_rate\n"
      "model: {type: linear, dof: 1, parameters: {m1: 1, d1: 0, k1: 0}}\n"
      "plant: {parameters: {m1: 1, d1: 0, k1: 0}}\n"
      "reference: {type: sinusoid, offset: [0], sin: [0], cos: [0], omega: [1]}\n"
      "initial_state: {q: [0.1], dq: [0]}\n"
      "simulation: {horizon: 40, output_dt: 0.01, state_bound: 1000}\n"
      "controllers:\n  - {name: ct, type: computed_torque, Kp: 100, Kd: 5}\n";
  const Scenario s = load_scenario_string(yaml, "rate.yaml");
  RateOptions o;
  o.tolerance = 1.0;  // boundedness decides: the initial error is 0.1
  o.min_rate = 1.0;
  o.max_rate = 1000.0;
  o.relative_tol = 0.005;
  const auto r = find_min_rates(s, o);
  ASSERT_EQ(r.size(), 1u);
  ASSERT_TRUE(r[0].found) << r[0].failure;
  const double f_star = 1.0 / T_star;
  // Within the bisection tolerance, plus the slow growth/decay right at the
  // boundary over a 40 s run (rho = 1 -+ 1% needs ~100 periods to show).
  EXPECT_NEAR(r[0].rate / f_star, 1.0, 0.03) << "found " << r[0].rate << " Hz, analytic " << f_star << " Hz";
  EXPECT_LE(r[0].failing_rate, r[0].rate);
  EXPECT_THROW(find_min_rates(s, RateOptions{.tolerance = -1.0}), Error);
}

}  // namespace
}  // namespace contrail
