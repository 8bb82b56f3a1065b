// The MuJoCo plant from the command line: examples/iiwa14_mujoco.yaml through
// run (with --frames), montecarlo and the rate search's refusal.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "support/cli.hpp"
#include "support/text.hpp"

#if defined(CONTRAIL_CLI) && defined(CONTRAIL_WITH_MUJOCO)
namespace {

namespace fs = std::filesystem;

using contrail::testing::slurp;

fs::path scratch() {
  static const fs::path p = contrail::testing::make_scratch("contrail_test_mujoco_cli_");
  return p;
}

contrail::testing::CliResult run(const std::string& args) {
  return contrail::testing::run_cli(CONTRAIL_CLI, scratch(), args);
}

const std::string kExample = std::string("'") + CONTRAIL_SOURCE_DIR + "/examples/iiwa14_mujoco.yaml'";

TEST(MujocoCli, RunsEveryControllerOnTheMujocoPlant) {
  std::string frames;
#ifdef CONTRAIL_MUJOCO_RENDER
  frames = " --frames --fps 4 --frame-size 64x48";
#endif
  const auto r = run("run " + kExample + " --set simulation.horizon=1 --no-figures --out mj" + frames);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* c : {"cbr", "computed_torque", "lbr"}) {
    const std::string summary = slurp(scratch() / "mj" / c / "summary.json");
    EXPECT_NE(summary.find("\"status\": \"ok\""), std::string::npos) << c;
    EXPECT_NE(summary.find("\"name\": \"mujoco\""), std::string::npos) << c;
    EXPECT_NE(summary.find("\"steps\": 1000"), std::string::npos) << c;  // 1 s at MuJoCo's 1 ms
#ifdef CONTRAIL_MUJOCO_RENDER
    // 4 frames a second over [0, 1] s: t = 0, 0.25, 0.5, 0.75, 1.
    int count = 0;
    for (const auto& e : fs::directory_iterator(scratch() / "mj" / c / "frames")) {
      EXPECT_EQ(slurp(e.path()).substr(1, 3), "PNG") << e.path();
      ++count;
    }
    EXPECT_EQ(count, 5) << c;
#endif
  }
}

TEST(MujocoCli, MujocoIsLoadedWhenAScenarioAsksForIt) {
  // Not at start (Cli.OptionalLibrariesAreLoadedOnlyWhenUsed): here, and EGL with the frames.
  std::string frames;
#ifdef CONTRAIL_MUJOCO_RENDER
  frames = " --frames --fps 4 --frame-size 32x24";
#endif
  ::setenv("LD_DEBUG", "files", 1);
  const auto r = run("run " + kExample + " --set simulation.horizon=0.05 --no-figures --quiet --out lazy" + frames);
  ::unsetenv("LD_DEBUG");
  ASSERT_EQ(r.code, 0) << r.err.substr(0, 2000);
  EXPECT_NE(r.err.find("libmujoco"), std::string::npos);
#ifdef CONTRAIL_MUJOCO_RENDER
  EXPECT_NE(r.err.find("libEGL"), std::string::npos);
#endif
}

TEST(MujocoCli, EveryMujocoExampleRuns) {
  for (const char* name : {"iiwa14_mujoco", "ur5_mujoco", "two_link_arm_mujoco"}) {
    const std::string file = std::string("'") + CONTRAIL_SOURCE_DIR + "/examples/" + name + ".yaml'";
    const auto r = run("run " + file + " --set simulation.horizon=0.2 --no-figures --out " + name);
    EXPECT_EQ(r.code, 0) << name << ": " << r.err;
    EXPECT_NE(slurp(scratch() / name / "computed_torque" / "summary.json").find("\"name\": \"mujoco\""),
              std::string::npos)
        << name;
  }
}

TEST(MujocoCli, MonteCarloDrawsPlantsForMujoco) {
  const auto r =
      run("montecarlo " + kExample + " --set simulation.horizon=0.5 --samples 2 --threads 2 --no-figures --out mc");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = slurp(scratch() / "mc" / "samples.csv");
  EXPECT_NE(csv.find("payload.mass"), std::string::npos);
  EXPECT_EQ(csv.find(",diverged,"), std::string::npos) << csv;
}

TEST(MujocoCli, MisfitsAreOneLineErrors) {
  // A rate search needs periods that are not whole numbers of MuJoCo's step.
  const auto rate = run("rate " + kExample + " --out rate");
  EXPECT_EQ(rate.code, 2);
  EXPECT_NE(rate.err.find("rate: the true plant is integrated by mujoco"), std::string::npos) << rate.err;
  // An output grid finer than MuJoCo's step.
  const auto grid = run("run " + kExample + " --set simulation.output_dt=1.0e-4 --out grid");
  EXPECT_EQ(grid.code, 2);
  EXPECT_NE(grid.err.find("simulation.output_dt"), std::string::npos) << grid.err;
  EXPECT_FALSE(fs::exists(scratch() / "grid"));
  const auto engine = run("run " + kExample + " --set plant.engine=bullet --out bad");
  EXPECT_EQ(engine.code, 2);
  EXPECT_NE(engine.err.find("unknown engine 'bullet'"), std::string::npos) << engine.err;
}

}  // namespace
#else
TEST(MujocoCli, NotBuilt) { GTEST_SKIP() << "built without the CLI or without MuJoCo"; }
#endif
