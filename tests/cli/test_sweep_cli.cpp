// `contrail sweep` from the command line: the folder, byte-identical results
// for any thread count, and one-line errors that write nothing.

#include <gtest/gtest.h>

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

}  // namespace
#else
TEST(SweepCli, NotBuilt) { GTEST_SKIP() << "contrail_cli is not part of this build"; }
#endif
