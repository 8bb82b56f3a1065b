// Figures 3-6 and the comparison table, on a synthetic results directory:
// a CBR-like run (a 2e4 input spike at t = 0, then ~10 amplitude sinusoids,
// with assumptions.csv and eps), an LBR-like run (jittery input, no
// assumptions.csv, no eps, a null metric) and a diverged run.

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "contrail/plot/figures.hpp"

namespace contrail {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

bool contains_note(const FigureReport& r, const std::string& part) {
  for (const auto& note : r.notes)
    if (note.find(part) != std::string::npos) return true;
  return false;
}

/// Sets an environment variable for the lifetime of the object.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (old_) {
      ::setenv(name_.c_str(), old_->c_str(), 1);
    } else {
      ::unsetenv(name_.c_str());
    }
  }

 private:
  std::string name_;
  std::optional<std::string> old_;
};

/// Writes trajectory.csv of a 2-dof run over [0, horizon] on a 1 ms grid.
/// `jitter` adds a high-frequency component to the input (LBR-like).
void write_trajectory(const fs::path& dir, double horizon, double error_scale, double jitter) {
  std::ostringstream out;
  out << "t,q_1,q_2,dq_1,dq_2,qr_1,qr_2,dqr_1,dqr_2,e_1,e_2,de_1,de_2,u_1,u_2\n";
  const long steps = std::lround(horizon / 1e-3);
  for (long k = 0; k <= steps; ++k) {
    const double t = k * 1e-3;
    const double qr1 = std::sin(t), qr2 = 0.5 * std::cos(t);
    const double e1 = error_scale * (2.0 * std::exp(-4 * t) + 0.02 * std::sin(3 * t));
    const double e2 = error_scale * (1.0 * std::exp(-4 * t) + 0.01 * std::cos(2 * t));
    const double spike = 2e4 * std::exp(-t / 0.01) / error_scale;
    const double u1 = spike + 10 * std::sin(2 * t) + jitter * std::sin(700 * t);
    const double u2 = -0.7 * spike + 8 * std::cos(2 * t) + jitter * std::cos(900 * t);
    out << t << ',' << qr1 + e1 << ',' << qr2 + e2 << ",0,0," << qr1 << ',' << qr2 << ",0,0," << e1 << ',' << e2
        << ",0,0," << u1 << ',' << u2 << '\n';
  }
  write(dir / "trajectory.csv", out.str());
}

void write_assumptions(const fs::path& dir, double horizon) {
  std::ostringstream out;
  out << "t,true_inertia_norm,nominal_inertia_norm,ratio\n";
  for (long k = 0; k <= std::lround(horizon / 1e-3); ++k) {
    const double t = k * 1e-3;
    const double nominal = 11 + std::cos(0.5 * std::cos(t)), truth = nominal * (1.1 + 0.02 * std::sin(t));
    out << t << ',' << truth << ',' << nominal << ',' << truth / nominal << '\n';
  }
  write(dir / "assumptions.csv", out.str());
}

const char* kCoordinates = R"("coordinates": [{"name": "chi", "unit": "m"}, {"name": "theta", "unit": "rad"}])";

/// The synthetic results directory (CBR + LBR + a diverged run).
fs::path make_results(const std::string& name, bool with_assumptions = true, double horizon = 10.0) {
  const char* keep = std::getenv("CONTRAIL_TEST_FIGURES_DIR");
  fs::path root = (keep != nullptr && *keep != '\0') ? fs::path(keep) : fs::path(::testing::TempDir());
  fs::path dir = root / ("contrail_figures_" + name);
  fs::remove_all(dir);
  write_trajectory(dir / "cbr", horizon, 1.0, 0.0);
  write(dir / "cbr" / "summary.json", std::string(R"({"scenario": "paper", "controller": "cbr", "type": "CBR",
    "status": "ok", "eps": 4, )") + kCoordinates +
                                          R"(,
    "metrics": {"rms_error": [0.0125, 0.0071], "max_abs_error": [0.02, 0.01], "settling_time": 1.25,
      "peak_abs_input": [20010.5, 14008], "total_variation_input": [40.5, 32], "control_energy": 123456.5},
    "contraction": {"max_spectral_abscissa": -0.5, "rate": 0.75}})");
  if (with_assumptions) write_assumptions(dir / "cbr", horizon);
  write_trajectory(dir / "lbr", horizon, 3.0, 2.0);
  write(dir / "lbr" / "summary.json", std::string(R"({"scenario": "paper", "controller": "lbr", "type": "LBR",
    "status": "ok", )") + kCoordinates + R"(,
    "metrics": {"rms_error": [0.05, null], "max_abs_error": [0.08, 0.03], "settling_time": null,
      "peak_abs_input": [6700, 4700], "total_variation_input": [900, 700], "control_energy": 5000},
    "contraction": {"max_spectral_abscissa": null, "rate": null}})");
  write(dir / "zz_diverged" / "summary.json", R"({"scenario": "paper", "controller": "ct", "type": "computed_torque",
    "status": "diverged", "metrics": {"rms_error": [null, null], "max_abs_error": [null, null],
      "settling_time": null, "peak_abs_input": [1e30, 2e30], "total_variation_input": [null, null],
      "control_energy": null}})");
  return dir;
}

TEST(ComparisonCsv, OneRowPerRunEmptyForNullStatusKept) {
  const fs::path dir = make_results("comparison", true, 1.0);
  write_comparison_csv(dir.string());
  const std::string text = slurp(dir / "comparison.csv");
  const auto lines = lines_of(text);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0],
            "run,type,status,rms_error_1,max_abs_error_1,peak_abs_input_1,total_variation_input_1,"
            "rms_error_2,max_abs_error_2,peak_abs_input_2,total_variation_input_2,"
            "settling_time,control_energy,max_spectral_abscissa,contraction_rate");
  EXPECT_EQ(lines[1], "cbr,CBR,ok,0.0125,0.02,20010.5,40.5,0.0071,0.01,14008,32,1.25,123456.5,-0.5,0.75");
  EXPECT_EQ(lines[2], "lbr,LBR,ok,0.05,0.08,6700,900,,0.03,4700,700,,5000,,");
  EXPECT_EQ(lines[3], "zz_diverged,computed_torque,diverged,,,1e+30,,,,2e+30,,,,,");
  EXPECT_EQ(text.find("nan"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "comparison.csv.tmp"));
}

TEST(ComparisonCsv, UnreadableSummaryIsARowWithItsStatus) {
  const fs::path dir = make_results("comparison_bad", false, 0.1);
  write(dir / "broken" / "summary.json", "{not json");
  write_comparison_csv(dir.string());
  const auto lines = lines_of(slurp(dir / "comparison.csv"));
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[1], "broken,,unreadable summary,,,,,,,,,,,,");
}

TEST(ComparisonCsv, MissingDirectoryThrows) {
  EXPECT_THROW(write_comparison_csv("/nonexistent/contrail/results"), std::exception);
}

constexpr const char* kStems[] = {"fig3_tracking", "fig4_errors", "fig5_inputs", "fig6_inertia_ratio"};

TEST(RenderFigures, WithGnuplotWritesPngAndSvg) {
  if (!gnuplot_available()) GTEST_SKIP() << "gnuplot not on PATH";
  const fs::path dir = make_results("render");
  const FigureReport report = render_figures(dir.string());
  EXPECT_TRUE(report.gnuplot);
  for (const auto& note : report.notes) EXPECT_EQ(note.find("gnuplot failed"), std::string::npos) << note;
  EXPECT_TRUE(contains_note(report, "zz_diverged")) << "the diverged run is not plotted, and a note says so";
  const fs::path figs = dir / "figures";
  for (const char* stem : kStems) {
    const std::string png = slurp(figs / (std::string(stem) + ".png"));
    const std::string svg = slurp(figs / (std::string(stem) + ".svg"));
    ASSERT_GT(png.size(), 8u) << stem;
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << stem;
    EXPECT_NE(svg.find("<svg"), std::string::npos) << stem;
  }
  for (const auto& entry : fs::directory_iterator(figs)) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(name.find(".part"), std::string::npos) << name;
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
    EXPECT_EQ(name.find(".stderr"), std::string::npos) << name;
  }
  // The legend names the runs; the axes carry the coordinate names and units.
  const std::string fig5 = slurp(figs / "fig5.gp");
  EXPECT_NE(fig5.find("'cbr (CBR)'"), std::string::npos);
  EXPECT_NE(fig5.find("'u_theta [N m]'"), std::string::npos);
  EXPECT_NE(slurp(figs / "fig3.gp").find("'chi [m]'"), std::string::npos);
  EXPECT_NE(slurp(figs / "fig6.gp").find("'eps = 4'"), std::string::npos);
}

TEST(RenderFigures, WithoutGnuplotWritesDataAndScriptsOnly) {
  ScopedEnv env("CONTRAIL_GNUPLOT", "/nonexistent/gnuplot");
  EXPECT_FALSE(gnuplot_available());
  const fs::path dir = make_results("nognuplot", true, 2.0);
  const FigureReport report = render_figures(dir.string());
  EXPECT_FALSE(report.gnuplot);
  EXPECT_TRUE(contains_note(report, "gnuplot not found: figure data written, images skipped"));
  const fs::path figs = dir / "figures";
  for (const char* script : {"fig3.gp", "fig4.gp", "fig5.gp", "fig6.gp"}) EXPECT_TRUE(fs::exists(figs / script));
  EXPECT_TRUE(fs::exists(figs / "data_01_cbr.dat"));
  EXPECT_TRUE(fs::exists(figs / "data_02_lbr.dat"));
  EXPECT_TRUE(fs::exists(figs / "ratio_01_cbr.dat"));
  for (const char* stem : kStems) {
    EXPECT_FALSE(fs::exists(figs / (std::string(stem) + ".png"))) << stem;
    EXPECT_FALSE(fs::exists(figs / (std::string(stem) + ".svg"))) << stem;
  }
  for (const auto& path : report.written) EXPECT_TRUE(fs::exists(path)) << path;
}

TEST(RenderFigures, Fig6SkippedWithoutAssumptions) {
  ScopedEnv env("CONTRAIL_GNUPLOT", "/nonexistent/gnuplot");
  const fs::path dir = make_results("noassumptions", false, 1.0);
  const FigureReport report = render_figures(dir.string());
  EXPECT_TRUE(contains_note(report, "fig6 skipped"));
  EXPECT_FALSE(fs::exists(dir / "figures" / "fig6.gp"));
  EXPECT_TRUE(fs::exists(dir / "figures" / "fig5.gp"));
}

TEST(RenderFigures, DecimationKeepsTheFirst200msAtFullResolution) {
  ScopedEnv env("CONTRAIL_GNUPLOT", "/nonexistent/gnuplot");
  const fs::path dir = make_results("decimation", false, 30.0);
  render_figures(dir.string());
  int rows = 0, head_rows = 0;
  double last_t = -1;
  for (const auto& line : lines_of(slurp(dir / "figures" / "data_01_cbr.dat"))) {
    if (line.empty() || line[0] == '#') continue;
    const double t = std::stod(line.substr(0, line.find(' ')));
    ++rows;
    if (t <= 0.2 + 1e-9) ++head_rows;
    last_t = t;
  }
  EXPECT_EQ(head_rows, 201);  // 0, 1 ms, ..., 200 ms
  EXPECT_LE(rows, 4200);
  EXPECT_GE(rows, 3000);
  EXPECT_DOUBLE_EQ(last_t, 30.0);  // the end of the run is always kept
}

TEST(RenderFigures, GnuplotFailureIsANote) {
  const fs::path dir = make_results("gnuplotfails", false, 0.5);
  const fs::path fake = dir / "fake gnuplot.sh";  // a space: paths are quoted
  write(fake, "#!/bin/sh\necho 'boom: no such terminal' >&2\nexit 3\n");
  fs::permissions(fake, fs::perms::owner_all);
  ScopedEnv env("CONTRAIL_GNUPLOT", fake.c_str());
  ASSERT_TRUE(gnuplot_available());
  const FigureReport report = render_figures(dir.string());
  EXPECT_TRUE(report.gnuplot);
  EXPECT_TRUE(contains_note(report, "fig3.gp: gnuplot failed (exit 3): boom: no such terminal"));
  EXPECT_FALSE(fs::exists(dir / "figures" / "fig3_tracking.png"));
}

TEST(RenderFigures, MissingDirectoryThrows) { EXPECT_THROW(render_figures("/nonexistent/contrail"), std::exception); }

}  // namespace
}  // namespace contrail
