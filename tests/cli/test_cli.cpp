// The contrail binary: exit codes, one-line errors, and the paper run's files.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "contrail/io/registry.hpp"
#include "contrail/plot/figures.hpp"
#include "support/cli.hpp"
#include "support/text.hpp"

#ifndef CONTRAIL_CLI
// Built without the CLI (CONTRAIL_BUILD_APPS=OFF): nothing to test.
TEST(Cli, NotBuilt) { GTEST_SKIP() << "contrail_cli is not part of this build"; }
#else
namespace {

namespace fs = std::filesystem;

const std::string kCli = CONTRAIL_CLI;
const std::string kSrc = CONTRAIL_SOURCE_DIR;

using Result = contrail::testing::CliResult;
using contrail::testing::slurp;

fs::path scratch() {
  static const fs::path p = contrail::testing::make_scratch("contrail_test_cli_");
  return p;
}

/// Runs `contrail ARGS` (a shell-quoted string) in the scratch folder and captures its output.
Result run(const std::string& args) { return contrail::testing::run_cli(kCli, scratch(), args); }

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

/// `contrail ARGS` with glibc's loader naming every file it opens (on stderr).
Result run_listing_libraries(const std::string& args) {
  ::setenv("LD_DEBUG", "files", 1);
  Result r = run(args);
  ::unsetenv("LD_DEBUG");
  return r;
}

TEST(Cli, OptionalLibrariesAreLoadedOnlyWhenUsed) {
  // DSDP (the synthesis' fallback solver), NLopt (the tuner), urdfdom (in the
  // URDF parser module), MuJoCo and EGL (an engine and its frames) and Open
  // MPI (the transport under mpirun) are loaded when first used
  // (src/core/shared_library.hpp): a command that uses none of them maps none
  // of them, nor their own dependencies.
  for (const std::string args : {"--help", "run --quiet --no-figures --out lazy"}) {
    const Result r = run_listing_libraries(args);
    ASSERT_EQ(r.code, 0) << args << ": " << r.err.substr(0, 2000);
    ASSERT_NE(r.err.find("libc.so"), std::string::npos) << "the loader did not list its files";
    for (const char* lib : {"libdsdp", "liblapack", "libgfortran", "libmpi", "libmujoco", "libEGL", "libqhull",
                            "libnlopt", "liburdfdom", "libtinyxml", "libconsole_bridge", "libcontrail_urdf_parser"})
      EXPECT_EQ(r.err.find(lib), std::string::npos) << args << " mapped " << lib;
  }
  // (DSDP loads when a synthesis needs it: MetricSynthesis.TheBuiltInSolverAgreesWithDsdp.)
  // The tuner loads NLopt when it starts its search.
  const Result tune =
      run_listing_libraries("tune -c lbr -n 1 -e 4 --no-figures --quiet --set simulation.horizon=0.5 --out lazy_tune");
  ASSERT_EQ(tune.code, 0) << tune.err.substr(0, 2000);
  EXPECT_NE(tune.err.find("libnlopt"), std::string::npos) << "tune did not load NLopt";
  // The first URDF loads the parser module, and urdfdom with it.
  const Result urdf = run_listing_libraries("model info " + kSrc + "/robots/ur5.urdf");
  ASSERT_EQ(urdf.code, 0) << urdf.err.substr(0, 2000);
  for (const char* lib : {"libcontrail_urdf_parser", "liburdfdom_model"})
    EXPECT_NE(urdf.err.find(lib), std::string::npos) << "model info did not load " << lib;
  // A module that cannot be loaded is a one-line error naming it.
  ::setenv("CONTRAIL_URDF_PARSER", "/nonexistent/libcontrail_urdf_parser.so", 1);
  const Result missing = run("model info " + kSrc + "/robots/ur5.urdf");
  ::unsetenv("CONTRAIL_URDF_PARSER");
  EXPECT_EQ(missing.code, 1);
  EXPECT_EQ(lines(missing.err), 1) << missing.err;
  EXPECT_NE(missing.err.find("the URDF parser module libcontrail_urdf_parser.so cannot be loaded"), std::string::npos)
      << missing.err;
}

TEST(Cli, HelpExitsZeroAndDocumentsExitCodes) {
  const Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("run"), std::string::npos);
  EXPECT_NE(r.out.find("scenario"), std::string::npos);
  EXPECT_NE(r.out.find("Exit codes"), std::string::npos);
  for (const char* sub :
       {"run --help", "scenario --help", "scenario print --help", "scenario check --help", "plot --help"}) {
    const Result s = run(sub);
    EXPECT_EQ(s.code, 0) << sub;
    EXPECT_NE(s.out.find("Exit codes"), std::string::npos) << sub;
  }
  EXPECT_NE(run("run --help").out.find("--set"), std::string::npos);
  // A command line naming a command builds that one alone; any other builds
  // them all: the list names every command, and a typo is a usage error.
  for (const char* cmd : {"run", "scenario", "plot", "reproduce", "tune", "sweep", "certify", "montecarlo", "merge",
                          "rate", "types", "model"})
    EXPECT_NE(r.out.find(std::string("\n  ") + cmd + " "), std::string::npos) << cmd;
  const Result typo = run("runn --quiet");
  EXPECT_EQ(typo.code, 2);
  EXPECT_NE(typo.err.find("contrail: error: "), std::string::npos) << typo.err;
}

// `contrail --help` names the registered types of each registry, read from the
// registries (the CLI and this test link the same library).
TEST(Cli, HelpListsTheRegisteredTypes) {
  const Result r = run("--help");
  ASSERT_EQ(r.code, 0);
  EXPECT_NE(r.out.find(contrail::registered_types_summary()), std::string::npos) << r.out;
  for (const char* line : {"  model.type: cart_pendulum, two_link_arm, linear, urdf\n",
                           "  reference.type: sinusoid, point_to_point, expression\n",
                           "  plant.disturbance[].type: none, constant, sinusoid, friction, expression\n",
                           "  controllers[].type: cbr_direct, cbr_dual, cbr_linear, computed_torque, lbr\n"})
    EXPECT_NE(r.out.find(line), std::string::npos) << line << r.out;
  EXPECT_NE(r.out.find("types"), std::string::npos);
}

// `contrail types` prints each registry's names, descriptions and keys; with
// --json the same as JSON. Both are the library's descriptions, byte for byte.
TEST(Cli, TypesPrintsEveryRegistry) {
  const Result text = run("types");
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_EQ(text.out, contrail::registered_types_text());
  EXPECT_TRUE(text.err.empty()) << text.err;
  for (const char* heading :
       {"model types (model.type):\n", "reference types (reference.type):\n",
        "disturbance types (plant.disturbance[].type):\n", "controller types (controllers[].type):\n"})
    EXPECT_NE(text.out.find(heading), std::string::npos) << heading;
  EXPECT_NE(text.out.find("\n  lbr: "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("    keys: lambda, kappa, P, rho_E, eps_h, rho, safety_factor, rho_disturbance\n"),
            std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("\n  none: no force\n    keys: (none)\n"), std::string::npos) << text.out;

  const Result json = run("types --json");
  ASSERT_EQ(json.code, 0) << json.err;
  EXPECT_EQ(json.out, contrail::registered_types_json());
  EXPECT_EQ(json.out.rfind("{\n  \"models\": {\n    \"key\": \"model.type\",", 0), 0u) << json.out;
  for (const auto& reg : contrail::registered_types())
    for (const auto& t : reg.types) EXPECT_NE(json.out.find("\"name\": \"" + t.name + "\""), std::string::npos);

  const Result help = run("types --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--json"), std::string::npos);
  EXPECT_NE(help.out.find("Exit codes"), std::string::npos);
  const Result bad = run("types --jsn");
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(lines(bad.err), 1) << bad.err;
}

TEST(Cli, RunsThePaperScenario) {
  const Result r = run("run '" + kSrc + "/examples/paper_cart_pendulum.yaml' --out paper");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("cbr: ok"), std::string::npos) << r.err;
  const fs::path dir = scratch() / "paper" / "cbr";
  ASSERT_TRUE(fs::exists(dir / "summary.json"));
  EXPECT_NE(slurp(dir / "summary.json").find("\"status\": \"ok\""), std::string::npos);
  std::ifstream in(dir / "trajectory.csv");
  std::string header, line, first, last;
  std::getline(in, header);
  EXPECT_EQ(header, "t,q_1,q_2,dq_1,dq_2,qr_1,qr_2,dqr_1,dqr_2,e_1,e_2,de_1,de_2,u_1,u_2");
  std::getline(in, first);
  last = first;
  int rows = 1;
  while (std::getline(in, line)) last = line, ++rows;
  EXPECT_EQ(rows, 10001);
  const auto a = split(first), b = split(last);
  ASSERT_EQ(a.size(), 15u);
  ASSERT_EQ(b.size(), 15u);
  EXPECT_EQ(std::stod(b[0]), 10.0);
  const double e0 = std::hypot(std::stod(a[9]), std::stod(a[10]));
  const double e1 = std::hypot(std::stod(b[9]), std::stod(b[10]));
  EXPECT_GT(e0, 1.0);
  EXPECT_LT(e1, 1e-2 * e0) << "final |e| " << e1 << " vs initial " << e0;
  EXPECT_EQ(fs::exists(scratch() / ("paper.tmp-" + std::to_string(::getpid()))), false);
  for (const auto& e : fs::directory_iterator(scratch()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

bool starts_with_bytes(const fs::path& p, const std::string& magic) {
  const std::string s = slurp(p);
  return s.size() > magic.size() && s.compare(0, magic.size(), magic) == 0;
}

TEST(Cli, PaperComparisonHasOneRowPerControllerAndTheFigures) {
  const Result r = run("run --out cmp");
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path dir = scratch() / "cmp";
  std::ifstream in(dir / "comparison.csv");
  std::string header, line;
  std::getline(in, header);
  const auto cols = split(header);
  ASSERT_GE(cols.size(), 4u);
  EXPECT_EQ(cols[0], "run");
  std::vector<std::vector<std::string> > rows;
  while (std::getline(in, line)) rows.push_back(split(line));
  ASSERT_EQ(rows.size(), 2u);  // cbr and lbr
  EXPECT_EQ(rows[0][0], "cbr");
  EXPECT_EQ(rows[1][0], "lbr");
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), cols.size()) << line;
    EXPECT_EQ(row[2], "ok");
    for (std::size_t c = 3; c < row.size(); ++c) {
      ASSERT_FALSE(row[c].empty()) << cols[c] << " of " << row[0];
      EXPECT_TRUE(std::isfinite(std::stod(row[c]))) << cols[c] << " of " << row[0];
    }
  }
  // Fig. 6 data for each run.
  EXPECT_TRUE(fs::exists(dir / "cbr" / "assumptions.csv"));
  if (contrail::gnuplot_available()) {
    for (const char* f : {"fig3_tracking", "fig4_errors", "fig5_inputs", "fig6_inertia_ratio"}) {
      EXPECT_TRUE(starts_with_bytes(dir / "figures" / (std::string(f) + ".png"), "\x89PNG\r\n\x1a\n")) << f;
      EXPECT_NE(slurp(dir / "figures" / (std::string(f) + ".svg")).find("<svg"), std::string::npos) << f;
    }
  }
  // `contrail plot` re-renders from the saved results without simulating.
  fs::remove_all(dir / "figures");
  fs::remove(dir / "comparison.csv");
  const Result p = run("plot cmp");
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_TRUE(fs::exists(dir / "comparison.csv"));
  EXPECT_TRUE(fs::exists(dir / "figures" / "fig4.gp"));
  if (contrail::gnuplot_available()) {
    EXPECT_TRUE(fs::exists(dir / "figures" / "fig5_inputs.png"));
  }
  EXPECT_EQ(run("plot nowhere").code, 4);
}

TEST(Cli, OutputsAreByteIdenticalAcrossRunsExceptTimings) {
  ASSERT_EQ(run("run --out det1 --set simulation.horizon=2").code, 0);
  ASSERT_EQ(run("run --out det2 --set simulation.horizon=2").code, 0);
  int compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(scratch() / "det1")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), scratch() / "det1");
    std::string a = slurp(e.path()), b = slurp(scratch() / "det2" / rel);
    if (rel.filename() == "summary.json") {
      // Timings live in their own field: drop that line before comparing.
      auto strip = [](std::string s) {
        const auto p = s.find("\"wall_time_s\"");
        return p == std::string::npos ? s : s.substr(0, p);
      };
      a = strip(a);
      b = strip(b);
    }
    EXPECT_EQ(a, b) << rel;
    ++compared;
  }
  EXPECT_GE(compared, 7);
}

TEST(Cli, RunsTheBuiltInDefaultWithOverrides) {
  const Result r = run("run --out short --set simulation.horizon=0.5 --set controllers.cbr.geodesic.steps=20");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(scratch() / "short" / "cbr" / "trajectory.csv"));
}

TEST(Cli, ScenarioPrintShowsTheDefault) {
  const Result r = run("scenario print");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, slurp(kSrc + "/examples/paper_cart_pendulum.yaml"));
  const Result s = run("scenario print --set controllers.cbr.eps=5");
  EXPECT_EQ(s.code, 0) << s.err;
  EXPECT_NE(s.out.find("eps: 5"), std::string::npos);
}

TEST(Cli, ScenarioCheckAcceptsEveryExample) {
  for (const char* f : {"paper_cart_pendulum", "two_link_arm", "expression_reference"}) {
    const Result r = run("scenario check '" + kSrc + "/examples/" + f + ".yaml'");
    EXPECT_EQ(r.code, 0) << f << ": " << r.err;
  }
  // --set takes exactly one value: a positional after it is the scenario.
  const Result r = run("scenario check --set controllers.cbr.eps=5 '" + kSrc + "/examples/two_link_arm.yaml'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("two_link_arm"), std::string::npos) << r.err;
}

TEST(Cli, BadScenarioExitsTwoWithOneLine) {
  std::ofstream(scratch() / "bad.yaml") << slurp(kSrc + "/examples/paper_cart_pendulum.yaml") + "\nbogus: 1\n";
  const Result r = run("scenario check bad.yaml");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("contrail: error: bad.yaml:", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("bogus"), std::string::npos) << r.err;

  const Result s = run("run --out never --set controllers.cbr.eps=0.5");
  EXPECT_EQ(s.code, 2);
  EXPECT_EQ(lines(s.err), 1) << s.err;
  EXPECT_NE(s.err.find("--set controllers.cbr.eps"), std::string::npos) << s.err;
  EXPECT_FALSE(fs::exists(scratch() / "never"));

  const Result u = run("run --bogus-option");
  EXPECT_EQ(u.code, 2);
  EXPECT_EQ(lines(u.err), 1) << u.err;
}

using contrail::testing::line_col;

/// Expects `contrail ARGS` to exit 2 with one line starting "contrail: error: " + `start`, leaving
/// neither `out` (a path under the scratch folder) nor its first component nor a staging folder.
void expect_refused(const std::string& args, const std::string& start, const std::string& out) {
  const Result r = run(args);
  EXPECT_EQ(r.code, 2) << args << ": " << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("contrail: error: " + start, 0), 0u) << r.err;
  EXPECT_FALSE(fs::exists(scratch() / fs::path(out).begin()->string())) << out;
  for (const auto& e : fs::directory_iterator(scratch()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST(Cli, InputOnceAcceptedSilentlyIsRefusedWithExitTwo) {
  // A duplicate key (once: the run used the first, horizon 10).
  std::string text = slurp(kSrc + "/examples/paper_cart_pendulum.yaml");
  const auto pos = text.find("  horizon: 10 ");
  ASSERT_NE(pos, std::string::npos);
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
  text.insert(text.find('\n', pos) + 1, "  horizon: 5\n");
  std::ofstream(scratch() / "dup.yaml") << text;
  const std::string dup = "dup.yaml:" + std::to_string(line + 1) +
                          ":3: simulation.horizon: duplicate key (first at line " + std::to_string(line) + ")";
  expect_refused("run dup.yaml --out dup_out/results", dup, "dup_out");
  EXPECT_EQ(run("scenario check dup.yaml").err, "contrail: error: " + dup + "\n");
  expect_refused("run --out dup_set --set 'simulation={horizon: 1, horizon: 2}'",
                 "--set simulation: simulation.horizon: duplicate key at column 14 of the value (first at column 2)",
                 "dup_set");
  // An output that cannot fit (once 6.9 GB written before it was stopped), for each command.
  expect_refused("run --out big_run/results --set simulation.output_dt=1e-12",
                 "--set simulation.output_dt: simulation.output_dt: a run of 2 controllers would write about 2e13 rows "
                 "(8.03e15 bytes) to big_run/results, over the limit of 2 GiB (raise simulation.output_dt, shorten "
                 "simulation.horizon, or raise simulation.max_output_bytes)",
                 "big_run");
  expect_refused("montecarlo --samples 1000000000 --out big_mc/study",
                 "--samples: a study of 1e9 samples x 2 controllers would write about 2e9 rows (", "big_mc");
  expect_refused("certify --out big_cert/c --set simulation.output_dt=1e-9",
                 "--set simulation.output_dt: simulation.output_dt: a certificate of 2 controllers would write about "
                 "2e9 rows (",
                 "big_cert");
  expect_refused("run --out small_limit --set simulation.max_output_bytes=1000",
                 "<built-in>:" + line_col(slurp(kSrc + "/examples/paper_cart_pendulum.yaml"), "  horizon: 10", 11) +
                     ": simulation.horizon: a run of 2 controllers would write about 20002 rows (",
                 "small_limit");
  // A horizon beyond what the output grid can index (once step_underflow at t = 0).
  expect_refused("run --out huge_horizon --set simulation.horizon=1e300",
                 "--set simulation.horizon: simulation.horizon: is 1e300: the output grid would have about 1e303 rows "
                 "(horizon / output_dt + 1), more than the 9.01e15 a run can index (shorten simulation.horizon, or "
                 "raise simulation.output_dt)",
                 "huge_horizon");
  // The real range of an integer.
  expect_refused("run --out many_steps --set controllers.cbr.geodesic.steps=100000000000",
                 "--set controllers.cbr.geodesic.steps: controllers.cbr.geodesic.steps: is 100000000000 (expected an "
                 "integer in [1, 1000000])",
                 "many_steps");
}

TEST(Cli, MissingFileExitsFour) {
  const Result r = run("run does_not_exist.yaml --out x");
  EXPECT_EQ(r.code, 4);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("cannot open does_not_exist.yaml"), std::string::npos) << r.err;
}

TEST(Cli, UnfinishedRunExitsThreeAndStillWritesResults) {
  const Result r = run("run --out div --set simulation.horizon=1 --set simulation.state_bound=1.5");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_TRUE(fs::exists(scratch() / "div" / "cbr" / "summary.json"));
}

}  // namespace
#endif  // CONTRAIL_CLI
