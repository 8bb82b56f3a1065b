// `contrail reproduce`: claim verdicts from metrics, and the generated report.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "contrail/io/reproduce.hpp"

namespace contrail {
namespace {

namespace fs = std::filesystem;

Metrics metrics(Vec rms, Vec tv, Vec peak) {
  Metrics m;
  m.rms_error = std::move(rms);
  m.total_variation_input = std::move(tv);
  m.peak_abs_input = std::move(peak);
  return m;
}

TEST(Reproduce, ClaimVerdictsFollowTheMetrics) {
  const Metrics cbr =
      metrics((Vec(2) << 3, 4).finished(), (Vec(2) << 50, 50).finished(), (Vec(2) << 2e4, 10).finished());
  // LBR: larger error (norm 5.1 vs 5), much rougher input, smaller peak.
  const Metrics lbr =
      metrics((Vec(2) << 3, 4.1).finished(), (Vec(2) << 200, 100).finished(), (Vec(2) << 300, 5).finished());
  auto c = evaluate_claims(cbr, lbr);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_DOUBLE_EQ(c[0].cbr, 5.0);
  EXPECT_EQ(c[0].verdict, "holds");
  EXPECT_EQ(c[1].verdict, "holds");
  EXPECT_EQ(c[2].verdict, "holds");
  // Swapped roles: every claim fails; a 2% TV difference is no difference.
  c = evaluate_claims(lbr, cbr);
  EXPECT_EQ(c[0].verdict, "fails");
  EXPECT_EQ(c[1].verdict, "fails");
  EXPECT_EQ(c[2].verdict, "fails");
  const Metrics close =
      metrics((Vec(2) << 3, 4).finished(), (Vec(2) << 51, 51).finished(), (Vec(2) << 1, 1).finished());
  EXPECT_EQ(evaluate_claims(cbr, close)[1].verdict, "no measurable difference");
}

TEST(Reproduce, WritesTheReportWithClaimsSweepsAndFigures) {
  const fs::path dir = fs::temp_directory_path() / ("contrail_reproduce_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ReproduceOptions o;
  o.results_dir = (dir / "results").string();
  o.doc_path = (dir / "docs" / "report.md").string();
  o.lambdas = {1.0, 5.0};
  o.eps_hs = {0.05};
  o.certify_samples = 60;  // the contraction section, on few region samples
  // A 2 s horizon keeps the test short; the paper's run is 10 s.
  const auto rep = reproduce_paper(default_scenario_yaml(), "<built-in>", {"simulation.horizon=2", "metrics.t_a=1"}, o);
  ASSERT_EQ(rep.claims.size(), 3u);
  for (const auto& c : rep.claims) {
    EXPECT_TRUE(std::isfinite(c.cbr) && std::isfinite(c.lbr)) << c.claim;
    EXPECT_FALSE(c.verdict.empty());
  }
  // CBR's huge initial input is structural (claim 3).
  EXPECT_EQ(rep.claims[2].verdict, "holds");
  std::ifstream in(o.doc_path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string md = ss.str();
  EXPECT_EQ(md, rep.markdown);
  EXPECT_NE(md.find("## The paper's three claims"), std::string::npos);
  EXPECT_NE(md.find("| 5 | 0.05 | ok |"), std::string::npos) << md;
  EXPECT_NE(md.find("Sampled-data control at 2000 Hz"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "results" / "comparison.csv"));
  EXPECT_TRUE(fs::exists(dir / "docs" / "figures" / "paper-reproduction" / "fig4.gp") ||
              fs::exists(dir / "results" / "figures" / "fig4.gp"));
  // The setup is the scenario's, not fixed text.
  EXPECT_NE(md.find("J = 400 I, P = 400 I, eps = 4"), std::string::npos) << md;
  EXPECT_NE(md.find("the paper's gains"), std::string::npos);
  EXPECT_NE(md.find("horizon 2 s"), std::string::npos);
  // The contraction section, computed: both controllers' rows, the sample count used.
  EXPECT_NE(md.find("## Contraction"), std::string::npos);
  EXPECT_NE(md.find("| cbr | "), std::string::npos) << md;
  EXPECT_NE(md.find("| lbr | "), std::string::npos);
  EXPECT_NE(md.find("(60 samples, seed 1;"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Reproduce, TheReportStatesTheSettingsThatRan) {
  // Every setting in the report comes from the scenario actually run: change
  // CBR's gains, LBR's P, the true plant and the horizon, and the text follows.
  const fs::path dir = fs::temp_directory_path() / ("contrail_reproduce_set_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ReproduceOptions o;
  o.results_dir = (dir / "results").string();
  o.doc_path = (dir / "report.md").string();
  o.figures_subdir.clear();
  o.lambdas = {1.0};
  o.eps_hs = {0.05};
  o.certify_samples = 0;  // no contraction section
  const auto rep = reproduce_paper(
      default_scenario_yaml(), "<built-in>",
      {"simulation.horizon=1.5", "controllers.cbr.J=[300, 200]", "controllers.lbr.P=2", "plant.parameters.M=11.5"}, o);
  const std::string& md = rep.markdown;
  EXPECT_NE(md.find("J = diag(300, 200), P = 400 I"), std::string::npos) << md;
  EXPECT_EQ(md.find("the paper's gains"), std::string::npos);
  EXPECT_NE(md.find("P = 2 I, rho_E"), std::string::npos);
  EXPECT_NE(md.find("true plant {M: 11.5,"), std::string::npos);
  EXPECT_EQ(md.find("## Contraction"), std::string::npos);
  EXPECT_NE(md.find("horizon 1.5 s"), std::string::npos);
  EXPECT_EQ(md.find("400 and eps = 4"), std::string::npos);  // the old fixed sentence
  fs::remove_all(dir);
}

}  // namespace
}  // namespace contrail
