// `contrail sweep` from the command line: the folder, byte-identical results
// for any thread count, and one-line errors that write nothing.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "support/cli.hpp"

#ifdef CONTRAIL_CLI
namespace {

namespace fs = std::filesystem;

using contrail::testing::slurp;

fs::path scratch() {
  static const fs::path p = contrail::testing::make_scratch("contrail_test_sweep_cli_");
  return p;
}

contrail::testing::CliResult run(const std::string& args) {
  return contrail::testing::run_cli(CONTRAIL_CLI, scratch(), args);
}

const std::string kQuick = " --set simulation.horizon=1 --set metrics.t_a=0.5";

TEST(SweepCli, WritesTheSameCsvForAnyThreadCount) {
  const std::string grid = " --grid controllers.cbr.eps=2,4,8 --grid controllers.cbr.geodesic.steps=5:10:2";
  const auto a = run("sweep" + kQuick + grid + " --threads 1 --out a");
  ASSERT_EQ(a.code, 0) << a.err;
  const auto b = run("sweep" + kQuick + grid + " --threads 2 --out b --no-figures");
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(slurp(scratch() / "a" / "sweep.csv"), slurp(scratch() / "b" / "sweep.csv"));
  EXPECT_NE(a.err.find("6 points written to a/sweep.csv"), std::string::npos) << a.err;
  for (const char* f : {"sweep.json", "figures/sweep_cbr.gp", "figures/sweep_lbr.dat"})
    EXPECT_TRUE(fs::exists(scratch() / "a" / f)) << f;
  EXPECT_FALSE(fs::exists(scratch() / "b" / "figures"));
  const auto m = run("sweep" + kQuick + " --grid controllers.lbr.eps_h=0.5,0.05 --samples 2 --threads 2 --out m");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_NE(slurp(scratch() / "m" / "sweep.csv").find("rms_error_1_p95"), std::string::npos);
}

TEST(SweepCli, BadGridsAreOneLineErrorsAndWriteNothing) {
  for (const std::string& grid : {std::string("controllers.cbr.eps"), std::string("controllers.cbr.eps=1:2:1"),
                                  std::string("controllers.nope.eps=1,2"), std::string("controllers.cbr.eps=0.5")}) {
    const auto r = run("sweep" + kQuick + " --grid '" + grid + "' --out bad");
    EXPECT_EQ(r.code, 2) << grid << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << grid << ": " << r.err;
    EXPECT_NE(r.err.find("contrail: error: sweep: "), std::string::npos) << grid << ": " << r.err;
    EXPECT_FALSE(fs::exists(scratch() / "bad")) << grid;
  }
  const auto none = run("sweep" + kQuick + " --out bad");
  EXPECT_EQ(none.code, 2);  // --grid is required
}

TEST(SweepCli, AKilledSweepResumesToTheFilesOfAnUninterruptedOne) {
  const std::string grid =
      " --grid controllers.cbr.eps=1:8:4 --grid controllers.lbr.lambda=0.5:5:3 --samples 6 --threads 2 -q";
  ASSERT_EQ(run("sweep" + grid + " --out whole").code, 0);
  // Kill -9 once the journal holds a few items (the study has 72).
  const std::string kill = "cd '" + scratch().string() + "' && { '" + CONTRAIL_CLI + "' sweep" + grid +
                           " --out killed & pid=$!; " +
                           R"sh(while [ "$(cat killed.partial/journal.csv 2>/dev/null | wc -l)" -lt 5 ]; do )sh" +
                           "sleep 0.02; done; kill -9 $pid; wait $pid; }";
  std::system(kill.c_str());
  ASSERT_TRUE(fs::exists(scratch() / "killed.partial" / "journal.csv"));
  EXPECT_FALSE(fs::exists(scratch() / "killed"));
  // Without --resume the unfinished sweep is not overwritten.
  const auto refused = run("sweep" + grid + " --out killed");
  EXPECT_EQ(refused.code, 2);
  EXPECT_NE(refused.err.find("add --resume killed"), std::string::npos) << refused.err;
  // Another grid cannot resume it.
  const auto other = run("sweep --grid controllers.cbr.eps=1,2 --samples 6 --resume killed");
  EXPECT_EQ(other.code, 2);
  EXPECT_NE(other.err.find("of another scenario, grid"), std::string::npos) << other.err;
  const auto resumed = run("sweep" + grid + " --resume killed");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(slurp(scratch() / "killed" / "sweep.csv"), slurp(scratch() / "whole" / "sweep.csv"));
  EXPECT_FALSE(fs::exists(scratch() / "killed.partial"));  // removed once complete
  for (const auto& e : fs::directory_iterator(scratch()))
    EXPECT_EQ(e.path().filename().string().find("killed.tmp-"), std::string::npos) << e.path();
  // Nothing left to resume.
  EXPECT_EQ(run("sweep" + grid + " --resume killed").code, 2);
}

}  // namespace
#else
TEST(SweepCli, NotBuilt) { GTEST_SKIP() << "contrail_cli is not part of this build"; }
#endif
