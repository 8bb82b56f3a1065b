// `contrail sweep` as a library call (io/sweep.hpp): the grid syntax, the
// points, sweep.csv and sweep.json.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/io/sweep.hpp"

namespace contrail {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(SweepGrid, ParsesListsYamlListsAndRanges) {
  EXPECT_EQ(parse_sweep_axis("controllers.cbr.eps=2, 4,8").values, (std::vector<std::string>{"2", "4", "8"}));
  const SweepAxis yaml = parse_sweep_axis("controllers.cbr.J=[100, [400, 300]]");
  EXPECT_EQ(yaml.key, "controllers.cbr.J");
  ASSERT_EQ(yaml.values.size(), 2u);
  EXPECT_EQ(yaml.values[0], "100");
  EXPECT_EQ(yaml.values[1], "[400, 300]");
  EXPECT_EQ(parse_sweep_axis("k=0:1:5").values, (std::vector<std::string>{"0", "0.25", "0.5", "0.75", "1"}));
  EXPECT_EQ(parse_sweep_axis("k=1:100:3:log").values, (std::vector<std::string>{"1", "10", "100"}));
  EXPECT_EQ(parse_sweep_axis("simulation.integrator=rk4,cvode_bdf").values.size(), 2u);
  for (const char* bad : {"k", "=1,2", "k=", "k=1,,2", "k=1:2:1", "k=0:1:3:log", "k=1:2:3:lin", "k=[]", "k=[1, 2"})
    EXPECT_THROW(parse_sweep_axis(bad), Error) << bad;
}

TEST(SweepGrid, PointsAreTheProductWithTheFirstAxisSlowest) {
  const auto p = sweep_points({{"a", {"1", "2"}}, {"b", {"x", "y", "z"}}});
  ASSERT_EQ(p.size(), 6u);
  EXPECT_EQ(p[0], (std::vector<std::string>{"a=1", "b=x"}));
  EXPECT_EQ(p[2], (std::vector<std::string>{"a=1", "b=z"}));
  EXPECT_EQ(p[3], (std::vector<std::string>{"a=2", "b=x"}));
}

TEST(SweepScenario, WritesOneRowPerPointAndControllerAndRefusesBadPointsBeforeRunning) {
  const Scenario s =
      load_scenario_string(default_scenario_yaml(), "<built-in>", {"simulation.horizon=1", "metrics.t_a=0.5"});
  const fs::path out = fs::temp_directory_path() / ("contrail_sweep_" + std::to_string(::getpid()));
  fs::remove_all(out);
  SweepOptions o;
  o.grid = {"controllers.cbr.eps=2,8", "controllers.lbr.lambda=1,5"};
  o.samples = 2;
  o.threads = 2;
  const SweepReport rep = sweep_scenario(s, o, out.string());
  EXPECT_EQ(rep.exit_code(), 0);
  const std::string csv = slurp(out / "sweep.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 4 * 2);  // header, 4 points x 2 controllers
  EXPECT_EQ(csv.rfind("point,controllers.cbr.eps,controllers.lbr.lambda,controller,type,status,runs,ok,"
                      "rms_error_1_mean,rms_error_1_median,rms_error_1_p95,rms_error_1_max,",
                      0),
            0u)
      << csv;
  EXPECT_NE(csv.find("\n3,8,5,lbr,lbr,ok,2,2,"), std::string::npos) << csv;
  const auto j = nlohmann::json::parse(slurp(out / "sweep.json"));
  EXPECT_EQ(j["points"], 4);
  EXPECT_EQ(j["items"], 8);
  EXPECT_EQ(j["axes"][1]["values"][1], "5");
  EXPECT_TRUE(fs::exists(out / "figures" / "sweep_cbr.gp"));
  fs::remove_all(out);
  // A value that the scenario refuses is an error naming the point; nothing is written.
  o.grid = {"controllers.cbr.eps=2,0.5"};
  try {
    sweep_scenario(s, o, out.string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sweep: point controllers.cbr.eps=0.5: "), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace contrail
