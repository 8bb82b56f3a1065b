// `contrail tune` and `contrail reproduce --input-limit` from the command
// line: outputs, exit codes, one-line errors, and determinism across thread counts.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "support/cli.hpp"

#ifdef CONTRAIL_CLI
namespace {

namespace fs = std::filesystem;

using contrail::testing::slurp;

fs::path scratch() {
  static const fs::path p = contrail::testing::make_scratch("contrail_test_tune_cli_");
  return p;
}

contrail::testing::CliResult run(const std::string& args) {
  return contrail::testing::run_cli(CONTRAIL_CLI, scratch(), args);
}

const std::string kQuick = " --set simulation.horizon=2 --set metrics.t_a=1";

TEST(TuneCli, TunesWritesItsFolderAndIsDeterministicAcrossThreadCounts) {
  const std::string common = "tune" + kQuick + " --controller cbr --samples 3 --evaluations 12 --input-limit 30000";
  const auto a = run(common + " --threads 1 --out a");
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_NE(a.err.find("tuned F = "), std::string::npos) << a.err;
  EXPECT_NE(a.err.find("--set controllers.cbr.J="), std::string::npos) << a.err;
  for (const char* f : {"tuned.yaml", "tune.json", "history.csv", "figures/tune_convergence.gp"})
    EXPECT_TRUE(fs::exists(scratch() / "a" / f)) << f;
  const auto b = run(common + " --threads 2 --out b --no-figures");
  ASSERT_EQ(b.code, 0) << b.err;
  // The history (gains, objectives) is the same; only the timings differ.
  const auto strip_time = [](std::string csv) {
    std::string out;
    std::size_t pos = 0;
    while (pos < csv.size()) {
      const std::size_t end = csv.find('\n', pos);
      const std::string line = csv.substr(pos, end - pos);
      out += line.substr(0, line.rfind(',')) + "\n";
      pos = end == std::string::npos ? csv.size() : end + 1;
    }
    return out;
  };
  EXPECT_EQ(strip_time(slurp(scratch() / "a" / "history.csv")), strip_time(slurp(scratch() / "b" / "history.csv")));
  EXPECT_EQ(slurp(scratch() / "a" / "tuned.yaml"), slurp(scratch() / "b" / "tuned.yaml"));
  EXPECT_FALSE(fs::exists(scratch() / "b" / "figures"));
  // The tuned scenario is a scenario: it runs.
  const auto r = run("run a/tuned.yaml --set simulation.horizon=2 --no-figures --quiet --out a_run");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(TuneCli, ExitsThreeWhenNoGainsMeetTheLimit) {
  const auto r = run("tune" + kQuick + " --controller cbr --samples 2 --evaluations 6 --input-limit 100 --out c");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("no feasible gains found"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(scratch() / "c" / "tuned.yaml"));
}

TEST(TuneCli, BadArgumentsAreOneLineErrorsAndWriteNothing) {
  for (const std::string& args :
       {std::string("--controller nope"), std::string("--controller cbr --gains lambda"),
        std::string("--controller cbr --bound J=1"), std::string("--controller cbr --input-limit 1,2,3"),
        std::string(""), std::string("--controller cbr --weights 1")}) {
    const auto r = run("tune" + kQuick + " --samples 2 --evaluations 2 --out bad " + args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find("contrail: error: tune: "), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(fs::exists(scratch() / "bad")) << args;
  }
}

TEST(TuneCli, ReproduceWithAnInputLimitAddsTheEqualBudgetSection) {
  const auto r = run("reproduce" + kQuick +
                     " --doc rep/report.md --out rep/results --input-limit 30000 --tune-samples 2 "
                     "--tune-evaluations 8");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string md = slurp(scratch() / "rep" / "report.md");
  EXPECT_NE(md.find("## Under an equal input budget"), std::string::npos) << md;
  EXPECT_NE(md.find("| 30000 | continuous | "), std::string::npos) << md;
  EXPECT_NE(md.find("| 30000 | 2000 Hz | "), std::string::npos) << md;
  EXPECT_NE(md.find("--input-limit 30000"), std::string::npos);
  EXPECT_NE(md.find("- Under an equal input budget: "), std::string::npos);
}

}  // namespace
#else
TEST(TuneCli, NotBuilt) { GTEST_SKIP() << "contrail_cli is not part of this build"; }
#endif
