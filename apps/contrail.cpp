/// @file
/// The `contrail` command-line tool. It only parses arguments and calls the
/// library; each subcommand is one add_*_command() (options) plus one
/// function doing the work. To add a subcommand (plot, certify, montecarlo,
/// rate ...), write both and register it in main().

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <functional>
#include <iostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "contrail/core/error.hpp"
#include "contrail/engines/mujoco.hpp"
#include "contrail/io/certificate.hpp"
#include "contrail/io/model_report.hpp"
#include "contrail/io/montecarlo.hpp"
#include "contrail/io/progress.hpp"
#include "contrail/io/rate.hpp"
#include "contrail/io/registry.hpp"
#include "contrail/io/reproduce.hpp"
#include "contrail/io/run.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/io/sweep.hpp"
#include "contrail/io/tune.hpp"
#include "contrail/plot/figures.hpp"
#include "contrail/studies/mpi.hpp"

namespace {

using contrail::Error;
using contrail::ErrorKind;

constexpr const char* kExitCodes =
    "Exit codes:\n"
    "  0  success\n"
    "  1  internal error (a bug; please report it)\n"
    "  2  bad input: command line or scenario file (the message says FILE:LINE:COL: key.path: what)\n"
    "  3  a run did not finish (diverged, step underflow, interrupted ...); results are still\n"
    "     written and the status is recorded in each summary.json\n"
    "  4  I/O error: a file could not be read or written\n";

constexpr const char* kScenarioHelp =
    "Scenario file (YAML, see docs/scenario-format.md); default: the built-in paper example "
    "(print it with `contrail scenario print`)";

constexpr const char* kSetHelp =
    "Override a scenario value before validation: KEY.PATH=VALUE, VALUE parsed as YAML; list "
    "entries by name or index (e.g. --set controllers.cbr.geodesic.steps=20, "
    "--set 'controllers.cbr.J=[[400,0],[0,300]]', --set simulation.control_rate=500). Repeatable.";

/// Set by SIGINT/SIGTERM: running simulations stop with status "interrupted".
std::atomic<bool> g_cancel{false};
extern "C" void on_signal(int) { g_cancel.store(true); }

/// The MPI job this process is a rank of (started by mpirun or srun), or
/// nullptr: montecarlo and sweep share their study among the ranks.
contrail::StudyComm* g_comm = nullptr;
/// Whether this process prints what a command says (rank 0 of a job only).
bool speaks() { return !g_comm || g_comm->rank() == 0; }

/// Arguments shared by the commands that read a scenario.
struct ScenarioArgs {
  std::string file;               ///< empty: built-in default
  std::vector<std::string> sets;  ///< --set KEY=VALUE
};

void add_scenario_args(CLI::App& cmd, ScenarioArgs& args, bool required_file) {
  auto* opt = cmd.add_option("SCENARIO", args.file, kScenarioHelp);
  if (required_file) {
    opt->required();
    opt->description("Scenario file (YAML, see docs/scenario-format.md)");
  }
  cmd.add_option("--set", args.sets, kSetHelp)->type_name("KEY=VALUE")->allow_extra_args(false)->take_all();
}

contrail::Scenario load(const ScenarioArgs& args) {
  if (args.file.empty())
    return contrail::load_scenario_string(contrail::default_scenario_yaml(), "<built-in>", args.sets);
  return contrail::load_scenario_file(args.file, args.sets);
}

// --- contrail run ------------------------------------------------------------------

struct RunArgs {
  ScenarioArgs scenario;
  std::string out = "results";
  bool quiet = false;
  bool no_figures = false;
  int threads = 0;
  bool frames = false;
  contrail::FrameOptions frame;
  std::string frame_size = "640x480";
};

int run_command(const RunArgs& args) {
  const contrail::Scenario scenario = load(args.scenario);
  contrail::RunOptions options;
  options.log = args.quiet ? nullptr : &std::cerr;
  options.progress = ::isatty(STDERR_FILENO) != 0;
  options.cancel = &g_cancel;
  options.figures = !args.no_figures;
  options.threads = args.threads;
  options.keep_trajectories = args.frames;  // only the frames read them back; the files are written as they come
  if (args.frames) {
    const std::string why = contrail::mujoco_frames_unavailable();
    if (!why.empty()) throw contrail::Error(contrail::ErrorKind::kUsage, "--frames: " + why);
    contrail::FrameOptions frame = args.frame;
    if (std::sscanf(args.frame_size.c_str(), "%dx%d", &frame.width, &frame.height) != 2 || frame.width < 1 ||
        frame.height < 1)
      throw contrail::Error(contrail::ErrorKind::kUsage,
                            "--frame-size: expected WIDTHxHEIGHT, e.g. 640x480 (got '" + args.frame_size + "')");
    // Part of the atomic output: DIR/<controller>/frames/.
    options.after_runs = [&scenario, frame, log = options.log](const std::string& staging,
                                                               const contrail::RunReport& report) {
      for (const auto& run : report.runs) {
        if (!run.trajectory) continue;
        const std::string dir = staging + "/" + run.summary.controller + "/frames";
        const int n =
            contrail::write_mujoco_frames(scenario.make_true_plant(), scenario.model_file, *run.trajectory, dir, frame);
        if (log) *log << run.summary.controller << ": " << n << " frames\n";
      }
    };
  }
  const contrail::RunReport report = contrail::run_scenario(scenario, args.out, options);
  if (!args.quiet) std::cerr << "results written to " << report.out_dir << "\n";
  return report.exit_code();
}

void add_run_command(CLI::App& app, std::function<int()>& action) {
  auto args = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand("run", "Simulate every controller of a scenario and write the results");
  add_scenario_args(*cmd, args->scenario, false);
  cmd->add_option("--out,-o", args->out,
                  "Output folder (written atomically: it appears complete or not at all; an existing one is "
                  "replaced). Holds scenario.yaml and, per controller, NAME/trajectory.csv and NAME/summary.json")
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", args->quiet, "No progress or per-run lines on stderr");
  cmd->add_flag("--no-figures", args->no_figures,
                "Skip comparison.csv and the figures (render them later with `contrail plot DIR`)");
  cmd->add_option("--threads,-j", args->threads,
                  "Worker threads: the controllers simulated at once, one per thread, then their files and "
                  "metric syntheses shared out (0: the machine's cores; results do not depend on it)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--frames", args->frames,
                "Also render each run with MuJoCo (offscreen) as NAME/frames/frame_00000.png, ... (a robot "
                "model: the MuJoCo plant, or the model's URDF)");
  cmd->add_option("--fps", args->frame.fps, "--frames: frames per simulated second")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--frame-size", args->frame_size, "--frames: WIDTHxHEIGHT in pixels")->capture_default_str();
  cmd->footer(kExitCodes);
  cmd->callback([args, &action] { action = [args] { return run_command(*args); }; });
}

// --- contrail scenario print | check -------------------------------------------------

void add_scenario_command(CLI::App& app, std::function<int()>& action) {
  auto* group = app.add_subcommand("scenario", "Inspect scenario files");
  group->require_subcommand(1);
  group->footer(kExitCodes);

  auto print_args = std::make_shared<ScenarioArgs>();
  auto* print =
      group->add_subcommand("print", "Validate a scenario and print its effective YAML (after --set) on stdout");
  add_scenario_args(*print, *print_args, false);
  print->footer(kExitCodes);
  print->callback([print_args, &action] {
    action = [print_args] {
      std::cout << load(*print_args).yaml << std::flush;
      return 0;
    };
  });

  auto check_args = std::make_shared<ScenarioArgs>();
  auto* check = group->add_subcommand("check", "Validate a scenario file without running it (exit 0 when valid)");
  add_scenario_args(*check, *check_args, true);
  check->footer(kExitCodes);
  check->callback([check_args, &action] {
    action = [check_args] {
      const contrail::Scenario s = load(*check_args);
      std::cerr << s.source << ": ok (" << s.name << ", " << s.model->name() << ", " << s.controllers.size()
                << " controller" << (s.controllers.size() == 1 ? "" : "s") << ")\n";
      return 0;
    };
  });
}

// --- contrail plot ------------------------------------------------------------------

struct PlotArgs {
  std::string dir;
};

int plot_command(const PlotArgs& args) {
  contrail::write_comparison_csv(args.dir);
  const contrail::FigureReport report = contrail::render_figures(args.dir);
  for (const auto& note : report.notes) std::cerr << "figures: " << note << "\n";
  std::cerr << args.dir << "/comparison.csv and " << report.written.size() << " files in " << args.dir
            << "/figures/ written\n";
  return 0;
}

void add_plot_command(CLI::App& app, std::function<int()>& action) {
  auto args = std::make_shared<PlotArgs>();
  auto* cmd = app.add_subcommand("plot", "Re-render comparison.csv and the figures from saved results (no simulation)");
  cmd->add_option("DIR", args->dir, "Results folder written by `contrail run --out DIR`")->required();
  cmd->footer(std::string("Writes DIR/comparison.csv (one row per run) and DIR/figures/: fig3_tracking, fig4_errors, "
                          "fig5_inputs, fig6_inertia_ratio as PNG and SVG, with the gnuplot scripts (figN.gp) and "
                          "data they plot: restyle by editing a script and running `gnuplot figN.gp` in that folder. "
                          "With more than 12 coordinates, figs. 3-5 are split into pages (fig3_tracking_2, ...). "
                          "Without gnuplot, the data and scripts are still written.\n\n") +
              kExitCodes);
  cmd->callback([args, &action] { action = [args] { return plot_command(*args); }; });
}

// --- contrail certify -----------------------------------------------------------------

struct CertifyArgs {
  ScenarioArgs scenario;
  std::string out = "results/certificate";
  int samples = 0;
  long long seed = -1;
  bool find_region = false;
  bool find_region_parameters = false;
  double max_scale = 8.0;
  bool prove = false;
  double proof_budget = 0.0;
};

int certify_command(const CertifyArgs& args) {
  contrail::Scenario scenario = load(args.scenario);
  if (args.prove) scenario.certify.proof.enabled = true;
  if (args.proof_budget > 0.0) scenario.certify.proof.budget_s = args.proof_budget;
  if (args.samples != 0) scenario.certify.samples = args.samples;
  if (args.seed >= 0) scenario.certify.seed = static_cast<unsigned long long>(args.seed);
  contrail::RegionSearchOptions search;
  search.max_scale = args.max_scale;
  if (args.find_region_parameters) scenario.certify.scale_parameters = true;
  const bool find = args.find_region || args.find_region_parameters || scenario.certify.proof.enabled;
  contrail::certify_scenario(scenario, scenario.certify, args.out,
                             contrail::message_progress(find ? &std::cerr : nullptr, &g_cancel),
                             args.find_region || args.find_region_parameters ? &search : nullptr);
  std::cerr << "certificate written to " << args.out << "/certificate.json\n";
  return 0;
}

void add_certify_command(CLI::App& app, std::function<int()>& action) {
  auto args = std::make_shared<CertifyArgs>();
  auto* cmd = app.add_subcommand("certify",
                                 "Check contraction: the closed loop's rate in a synthesised metric, the paper's "
                                 "conditions, Assumptions 1-2, a sampled region and the largest certified one");
  add_scenario_args(*cmd, args->scenario, false);
  cmd->add_option("--out,-o", args->out, "Output folder (certificate.json, figures/)")->capture_default_str();
  cmd->add_option("--samples", args->samples, "Region samples (overrides certify.samples; default 10000)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->seed, "Random seed of the region samples (overrides certify.seed)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--find-region", args->find_region,
                "Also find, by bisection on a scale s of the e / de box, the largest region in which a metric "
                "certifies each controller (find_region in certificate.json)");
  cmd->add_flag("--find-region-parameters", args->find_region_parameters,
                "As --find-region, scaling the declared parameter box about its centre by min(s, 1) too");
  cmd->add_option("--max-scale", args->max_scale, "Largest scale --find-region tries")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--prove", args->prove,
                "Also try to prove each sampled certificate over its whole region (interval branch and bound): "
                "certificate \"proven\" or \"sampled\" with the open boxes; with --find-region, also the "
                "largest proven scale at or below the certified one (overrides certify.prove)");
  cmd->add_option("--proof-budget", args->proof_budget,
                  "Wall-clock seconds per controller's proof (overrides certify.proof_budget; default 60)")
      ->check(CLI::PositiveNumber);
  cmd->footer(std::string("For every controller: the closed loop's spectral abscissa (metric-free) and its rate "
                          "along the run and over a sampled region (error box x uncertainty set x one period; "
                          "labelled sampled, not proven) in certify.metric or a metric synthesised over the region "
                          "(DSDP); the paper's (17)/(22) with a metric synthesised for the controller's own gain "
                          "(or certify.paper_metric) and the best beta for which they hold; Assumptions 1 and 2; "
                          "the error tube. --find-region adds the largest certified scale of the error box. --prove "
                          "tries to prove each sampled certificate over its whole region (interval branch and "
                          "bound within --proof-budget seconds: proven, or sampled with the boxes left open). "
                          "Settings: the scenario's certify section (docs/scenario-format.md).\n\n") +
              kExitCodes);
  cmd->callback([args, &action] { action = [args] { return certify_command(*args); }; });
}

// --- contrail montecarlo | merge | rate ------------------------------------------------

struct MonteCarloArgs {
  ScenarioArgs scenario;
  std::string out = "results/montecarlo";
  long samples = 100;
  unsigned long long seed = 1;
  int threads = 1;
  std::string distribution = "uniform";
  double sigma = 0.25;
  std::vector<double> q0_spread, dq0_spread;
  long first = 0, count = -1, replay = -1;
  bool no_figures = false;
  std::string resume;
};

contrail::Vec to_vec(const std::vector<double>& v) {
  return v.empty() ? contrail::Vec()
                   : contrail::Vec(Eigen::Map<const contrail::Vec>(v.data(), static_cast<long>(v.size())));
}

int montecarlo_command(const MonteCarloArgs& a) {
  const contrail::Scenario scenario = load(a.scenario);
  contrail::MonteCarloOptions o;
  o.samples = a.samples;
  o.seed = a.seed;
  o.threads = a.threads;
  o.distribution = contrail::parse_distribution(a.distribution);
  o.sigma_fraction = a.sigma;
  o.q0_spread = to_vec(a.q0_spread);
  o.dq0_spread = to_vec(a.dq0_spread);
  o.first = a.first;
  o.count = a.count;
  o.cancel = &g_cancel;
  o.log = speaks() ? &std::cerr : nullptr;
  o.figures = !a.no_figures;
  o.comm = g_comm;
  std::string out = a.out;
  if (!a.resume.empty()) {
    o.resume = true;
    out = a.resume;
  }
  if (a.replay >= 0) {
    if (g_comm && g_comm->size() > 1) throw contrail::Error(ErrorKind::kUsage, "--replay: run it without mpirun");
    const std::string out = a.out + "/replay_" + std::to_string(a.replay);
    contrail::replay_sample(scenario, o, a.replay, out);
    std::cerr << "sample " << a.replay << " replayed into " << out << "\n";
    return 0;
  }
  const auto rep = contrail::run_montecarlo(scenario, a.scenario.file, o, out);
  if (speaks())
    std::cerr << rep.completed << " of " << rep.requested << " samples written to " << rep.out_dir
              << (rep.partial ? " (partial: interrupted)" : "") << "\n";
  return rep.partial ? static_cast<int>(ErrorKind::kNumerical) : 0;
}

void add_montecarlo_command(CLI::App& app, std::function<int()>& action) {
  auto a = std::make_shared<MonteCarloArgs>();
  auto* cmd = app.add_subcommand("montecarlo", "Run every controller on N plants drawn from the uncertainty set");
  add_scenario_args(*cmd, a->scenario, false);
  cmd->add_option("--samples,-n", a->samples, "Number of samples N of the study (>= 1)")->capture_default_str();
  cmd->add_option("--seed", a->seed, "Study seed; sample k's generator is SplitMix64(seed, k)")->capture_default_str();
  cmd->add_option("--threads,-j", a->threads, "Worker threads (results do not depend on it)")->capture_default_str();
  cmd->add_option("--distribution", a->distribution, "uniform | truncated_normal (per declared range)")
      ->capture_default_str();
  cmd->add_option("--sigma", a->sigma, "truncated_normal: standard deviation as a fraction of the range's width")
      ->capture_default_str();
  cmd->add_option("--q0-spread", a->q0_spread, "Uniform dispersion of the initial q: +- these half-widths")
      ->expected(1, 64);
  cmd->add_option("--dq0-spread", a->dq0_spread, "Uniform dispersion of the initial dq: +- these half-widths")
      ->expected(1, 64);
  cmd->add_option("--first", a->first, "Run only samples [first, first + count): split a study across machines")
      ->capture_default_str();
  cmd->add_option("--count", a->count, "Number of samples of this part (-1: to the end)")->capture_default_str();
  cmd->add_option("--replay", a->replay, "Rerun sample K alone with full trajectories into OUT/replay_K");
  cmd->add_flag("--no-figures", a->no_figures, "Skip the histograms and the error envelope");
  auto* out_opt =
      cmd->add_option("--out,-o", a->out, "Output folder (samples.csv, summary.json, figures/)")->capture_default_str();
  cmd->add_option("--resume", a->resume,
                  "Continue the unfinished study of folder DIR (journaled in DIR.partial/; give the same scenario, "
                  "--set and study options): only the missing samples run, and the files equal those of an "
                  "uninterrupted study")
      ->type_name("DIR")
      ->excludes(out_opt);
  cmd->footer(std::string("Writes OUT/samples.csv (one row per sample and controller: generator state, parameters, "
                          "status, metrics), OUT/summary.json (per controller: mean, median, p95, max of each "
                          "metric, success rate, worst sample with its replay command) and OUT/figures/. A sample "
                          "that diverges is recorded with its status and the study goes on. Ctrl-C stops within a "
                          "second and writes the finished samples, marked partial; --resume OUT continues it. Under "
                          "`mpirun -n N` the ranks share the samples (rank 0 writes the files: docs/distributed.md). "
                          "Merge parts with `contrail merge`.\n\n") +
              kExitCodes);
  cmd->callback([a, &action] { action = [a] { return montecarlo_command(*a); }; });
}

void add_merge_command(CLI::App& app, std::function<int()>& action) {
  auto dirs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>("results/montecarlo");
  auto* cmd = app.add_subcommand("merge", "Merge Monte Carlo parts (--first/--count) into one study with its summary");
  cmd->add_option("DIRS", *dirs, "Study folders written by `contrail montecarlo`")->required();
  cmd->add_option("--out,-o", *out, "Output folder")->capture_default_str();
  cmd->footer(kExitCodes);
  cmd->callback([dirs, out, &action] {
    action = [dirs, out] {
      contrail::merge_montecarlo(*dirs, *out);
      std::cerr << "merged " << dirs->size() << " studies into " << *out << "\n";
      return 0;
    };
  });
}

struct RateArgs {
  ScenarioArgs scenario;
  std::string out = "results/rate";
  contrail::RateOptions options;
};

int rate_command(RateArgs& a) {
  const contrail::Scenario scenario = load(a.scenario);
  const auto results = contrail::find_min_rates(scenario, a.options, contrail::message_progress(&std::cerr, &g_cancel));
  contrail::write_rate_report(results, a.out);
  for (const auto& r : results) {
    std::cerr << r.controller << ": ";
    if (r.found)
      std::cerr << "slowest rate " << r.rate << " Hz (sample period " << 1.0 / r.rate << " s; tolerance " << r.tolerance
                << " on max |e_i| over [t_a, T])\n";
    else
      std::cerr << "no rate found: " << r.failure << "\n";
  }
  std::cerr << "report written to " << a.out << "/rate.json\n";
  return 0;
}

void add_rate_command(CLI::App& app, std::function<int()>& action) {
  auto a = std::make_shared<RateArgs>();
  auto* cmd = app.add_subcommand("rate", "Find the slowest sampled-data control rate each controller tolerates");
  add_scenario_args(*cmd, a->scenario, false);
  cmd->add_option("--tolerance", a->options.tolerance,
                  "Tolerance on the steady-state max |e_i| over [t_a, T] (default: 2 x the continuous run's)");
  cmd->add_option("--min-rate", a->options.min_rate, "Lower end of the search [Hz]")->capture_default_str();
  cmd->add_option("--max-rate", a->options.max_rate, "Upper end of the search [Hz] (must pass)")->capture_default_str();
  cmd->add_option("--rel-tol", a->options.relative_tol, "Bisection tolerance on the rate (relative)")
      ->capture_default_str();
  cmd->add_option("--out,-o", a->out, "Output folder (rate.json)")->capture_default_str();
  cmd->footer(std::string("A rate passes when the run with zero-order-hold control at that rate finishes (bounded) "
                          "and its steady-state error stays within the tolerance; bisection on log(rate).\n\n") +
              kExitCodes);
  cmd->callback([a, &action] { action = [a] { return rate_command(*a); }; });
}

// --- contrail reproduce -------------------------------------------------------------

struct ReproduceArgs {
  ScenarioArgs scenario;
  contrail::ReproduceOptions options;
};

int reproduce_command(ReproduceArgs& args) {
  args.options.log = &std::cerr;
  const std::string yaml =
      args.scenario.file.empty() ? contrail::default_scenario_yaml() : contrail::read_text_file(args.scenario.file);
  const std::string source = args.scenario.file.empty() ? "<built-in>" : args.scenario.file;
  const auto report = contrail::reproduce_paper(yaml, source, args.scenario.sets, args.options);
  for (const auto& c : report.claims) std::cerr << c.claim << ": " << c.verdict << "\n";
  std::cerr << "report written to " << args.options.doc_path << "\n";
  return 0;
}

void add_reproduce_command(CLI::App& app, std::function<int()>& action) {
  auto args = std::make_shared<ReproduceArgs>();
  auto* cmd = app.add_subcommand(
      "reproduce", "Measure the paper's CBR-versus-LBR claims, sweep LBR's gains and write a Markdown report");
  add_scenario_args(*cmd, args->scenario, false);
  cmd->add_option("--out,-o", args->options.results_dir, "Results folder of the comparison run (with figures)")
      ->capture_default_str();
  cmd->add_option("--doc", args->options.doc_path, "The report to write (figures are copied beside it)")
      ->capture_default_str();
  cmd->add_option("--sampled-rate", args->options.sampled_rate,
                  "Sampled-data rate [Hz] of the second sweep (zero-order hold)")
      ->capture_default_str();
  cmd->add_option("--input-limit", args->options.input_limits,
                  "U1,U2,...: add the equal-input-budget section: for each limit U (on every input), CBR and LBR "
                  "each tuned under it (contrail tune), then the claims for the tuned pair on the plant "
                  "saturating at U, continuous and at --sampled-rate")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  cmd->add_option("--tune-samples", args->options.tune_samples, "--input-limit: plants per tuning")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--tune-evaluations", args->options.tune_evaluations, "--input-limit: evaluations per tuning")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->footer(std::string("The scenario must hold a CBR controller named cbr and an LBR controller named lbr (the "
                          "built-in paper scenario does).\n\n") +
              kExitCodes);
  cmd->callback([args, &action] { action = [args] { return reproduce_command(*args); }; });
}

// --- contrail sweep -----------------------------------------------------------------

struct SweepArgs {
  ScenarioArgs scenario;
  std::string out = "results/sweep";
  std::string resume;
  contrail::SweepOptions options;
  unsigned long long seed = 1;
  bool quiet = false, no_figures = false;
};

int sweep_command(SweepArgs& a) {
  const contrail::Scenario scenario = load(a.scenario);
  contrail::SweepOptions o = a.options;
  o.seed = a.seed;
  o.log = a.quiet ? nullptr : &std::cerr;
  o.live = !a.quiet && ::isatty(STDERR_FILENO) != 0;
  o.cancel = &g_cancel;
  o.figures = !a.no_figures;
  o.comm = g_comm;
  if (!speaks()) o.log = nullptr;
  std::string out = a.out;
  if (!a.resume.empty()) {
    o.resume = true;
    out = a.resume;
  }
  const contrail::SweepReport rep = contrail::sweep_scenario(scenario, o, out);
  if (!a.quiet && speaks())
    std::cerr << rep.result.points.size() << " points written to " << rep.out_dir << "/sweep.csv"
              << (rep.result.partial ? " (partial: interrupted)" : "") << "\n";
  return rep.exit_code();
}

void add_sweep_command(CLI::App& app, std::function<int()>& action) {
  auto a = std::make_shared<SweepArgs>();
  auto* cmd = app.add_subcommand("sweep",
                                 "Run every combination of a grid of scenario settings, each point once or as a Monte "
                                 "Carlo over the uncertainty set (common random numbers across the points)");
  add_scenario_args(*cmd, a->scenario, false);
  cmd->add_option("--grid", a->options.grid,
                  "KEY=v1,v2,... | KEY=[v1, v2, ...] (YAML list) | KEY=lo:hi:count[:log]: one axis of the grid, KEY a "
                  "--set key path; repeatable (the first axis varies slowest)")
      ->type_name("KEY=VALUES")
      ->allow_extra_args(false)
      ->take_all()
      ->required();
  cmd->add_option("--samples,-n", a->options.samples,
                  "K: each point a Monte Carlo of K plants drawn from the declared set (0: one run on the true plant)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of the plant draws (as contrail montecarlo --seed)")->capture_default_str();
  cmd->add_option("--threads,-j", a->options.threads,
                  "Runs at once (0: the machine's cores; the result does not depend on it)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--out,-o", a->out,
                  "Output folder (written atomically): sweep.csv, sweep.json, figures/sweep_NAME.{png,svg} (two "
                  "numeric keys)")
      ->capture_default_str();
  cmd->add_option("--resume", a->resume,
                  "Continue the unfinished sweep of folder DIR (journaled in DIR.partial/; give the same scenario, "
                  "--set, --grid, --samples and --seed): only the missing runs are made, and the files equal those "
                  "of an uninterrupted sweep")
      ->type_name("DIR")
      ->excludes("--out");
  cmd->add_flag("--no-figures", a->no_figures, "Skip the heat maps");
  cmd->add_flag("--quiet,-q", a->quiet, "No progress on stderr");
  cmd->footer(std::string("sweep.csv has one row per point and controller: the grid values, status, runs, ok, then "
                          "the run metrics (with --samples: NAME_mean, NAME_median, NAME_p95, NAME_max over the "
                          "finished samples). A run that does not finish is a result (its status), not an error; "
                          "exit 3 only when interrupted. Under `mpirun -n N` the ranks share the runs (rank 0 writes "
                          "the files). See docs/sweep.md and docs/distributed.md.\n\n") +
              kExitCodes);
  cmd->callback([a, &action] { action = [a] { return sweep_command(*a); }; });
}

// --- contrail tune ------------------------------------------------------------------

struct TuneArgs {
  ScenarioArgs scenario;
  std::string out = "results/tune";
  contrail::TuneOptions options;
  unsigned long long seed = 1;
  bool quiet = false, no_figures = false;
};

int tune_command(TuneArgs& a) {
  const contrail::Scenario scenario = load(a.scenario);
  contrail::TuneOptions o = a.options;
  o.seed = a.seed;
  o.log = a.quiet ? nullptr : &std::cerr;
  o.live = !a.quiet && ::isatty(STDERR_FILENO) != 0;
  o.cancel = &g_cancel;
  o.figures = !a.no_figures;
  const contrail::TuneReport rep = contrail::tune_scenario(scenario, o, a.out);
  if (!a.quiet) std::cerr << "tuned.yaml, tune.json and history.csv written to " << rep.out_dir << "\n";
  return rep.exit_code();
}

void add_tune_command(CLI::App& app, std::function<int()>& action) {
  auto a = std::make_shared<TuneArgs>();
  auto* cmd = app.add_subcommand("tune",
                                 "Tune a controller's gains for the worst case over plants drawn from the "
                                 "uncertainty set, under an input limit (NLopt: DIRECT-L, then COBYLA)");
  add_scenario_args(*cmd, a->scenario, false);
  cmd->add_option("--controller,-c", a->options.controller,
                  "The controller to tune (its name; default: the scenario's only controller)");
  cmd->add_option("--samples,-n", a->options.samples, "K: plants drawn from the declared set (common random numbers)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--input-limit", a->options.input_limit,
                  "U1,U2,...: every commanded |u_i| must stay <= U_i on every plant (one value: every input; "
                  "default: plant.input_limits, else no limit)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  cmd->add_option("--budget", a->options.budget_s,
                  "Wall-clock budget in seconds (the search stops at the first evaluation past it; the result "
                  "then depends on the machine's speed, and tune.json says so)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--evaluations,-e", a->options.evaluations,
                  "Evaluation budget (each runs the K plants; 1: evaluate the scenario's own gains only)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of the plant draws (as contrail montecarlo --seed)")->capture_default_str();
  cmd->add_option("--threads,-j", a->options.threads,
                  "Plants simulated at once (0: the machine's cores; the result does not depend on it)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--gains", a->options.gains,
                  "Tune only these keys, e.g. J,eps (default: every tunable gain of the type; `contrail types` "
                  "lists them)")
      ->delimiter(',');
  cmd->add_option("--bound", a->options.bounds,
                  "Search range of a gain, KEY=LO:HI (every entry of a diagonal gain) or KEY[i]=LO:HI; repeatable")
      ->type_name("KEY=LO:HI")
      ->allow_extra_args(false)
      ->take_all();
  cmd->add_option("--weights", a->options.weights, "w1,w2,...: weights of the error norm sqrt(sum w_i rms_i^2)")
      ->delimiter(',');
  cmd->add_option("--starts", a->options.starts, "Local (COBYLA) starts from the best distinct points")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--out,-o", a->out,
                  "Output folder (written atomically): tuned.yaml, tune.json, history.csv, "
                  "figures/tune_convergence.{png,svg}")
      ->capture_default_str();
  cmd->add_flag("--no-figures", a->no_figures, "Skip the convergence figure");
  cmd->add_flag("--quiet,-q", a->quiet, "No progress or summary on stderr");
  cmd->footer(std::string("Minimises F = max over the K plants of sqrt(sum_i w_i rms_i^2), the RMS error over "
                          "the steady-state window [metrics.t_a, T], subject to every run finishing and every "
                          "commanded |u_i| <= U_i. Deterministic for a given seed (any thread count) unless "
                          "--budget ends it. Exit 3 when no feasible gains were found (tuned.yaml then holds the "
                          "least infeasible ones). See docs/tuning.md.\n\n") +
              kExitCodes);
  cmd->callback([a, &action] { action = [a] { return tune_command(*a); }; });
}

// --- contrail types ------------------------------------------------------------------

void add_types_command(CLI::App& app, std::function<int()>& action) {
  auto json = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand(
      "types", "List the registered model, reference, disturbance and controller types with their keys");
  cmd->add_flag("--json", *json, "Print JSON instead of text");
  cmd->footer(kExitCodes);
  cmd->callback([json, &action] {
    action = [json] {
      std::cout << (*json ? contrail::registered_types_json() : contrail::registered_types_text()) << std::flush;
      return 0;
    };
  });
}

// --- contrail model info | eval -----------------------------------------------------

constexpr const char* kModelFileHelp =
    "The model: a URDF file (*.urdf, e.g. robots/iiwa14.urdf), a built-in model name (cart_pendulum, "
    "two_link_arm; linear with --dof N) or a scenario file (*.yaml: its model and nominal parameters)";

struct ModelInfoArgs {
  contrail::ModelSourceOptions source;
  bool json = false;
};

struct ModelEvalArgs {
  contrail::ModelSourceOptions source;
  contrail::ModelEvalOptions eval;
};

/// The options that say where the model comes from (shared by info and eval).
void add_model_source_args(CLI::App& cmd, contrail::ModelSourceOptions& o) {
  cmd.add_option("FILE", o.file, kModelFileHelp)->required();
  cmd.add_option("--dof", o.dof, "The built-in linear model's number of coordinates")->check(CLI::PositiveNumber);
  cmd.add_option("--gravity", o.gravity, "URDF only: gravity in the base (root link) frame [m/s^2] (default 0,0,-9.81)")
      ->type_name("GX,GY,GZ");
  cmd.add_option("--payload-link", o.payload_link,
                 "URDF only: a point-mass payload on this link (adds the parameters payload.mass, payload.com.x/y/z)")
      ->type_name("NAME");
  cmd.add_option("--payload-mass", o.payload_mass,
                 "URDF only: the payload's mass [kg] (default 0; needs --payload-link)")
      ->type_name("M");
  cmd.add_option("--payload-com", o.payload_com,
                 "URDF only: the payload's position in the link's frame [m] (default 0,0,0; needs --payload-link)")
      ->type_name("X,Y,Z");
}

void add_model_command(CLI::App& app, std::function<int()>& action) {
  auto* group = app.add_subcommand("model",
                                   "Inspect a model (URDF, built-in or a scenario's): joints, links, "
                                   "parameters, and N, C, G and the forward dynamics at one state");
  group->require_subcommand(1);
  group->footer(std::string("Check a URDF before writing a scenario around it: `contrail model info robots/ur5.urdf` "
                            "lists its joints, links and parameters (the names that --param, a scenario's "
                            "model.parameters and uncertainty take); `contrail model eval robots/ur5.urdf --q ...` "
                            "prints the dynamics at one state as JSON.\n\n") +
                kExitCodes);

  auto info_args = std::make_shared<ModelInfoArgs>();
  auto* info = group->add_subcommand(
      "info",
      "Print a model's type, robot, degrees of freedom, joints (type, unit, limits), links (massive, with "
      "their mass; fixed) and parameters (nominal value, unit, description)");
  add_model_source_args(*info, info_args->source);
  info->add_flag("--json", info_args->json,
                 "Print JSON instead of text: model, robot, dof, joints [{name, type, unit, lower, upper, effort, "
                 "velocity}], links [{name, mass}], fixed_links, parameters [{name, unit, nominal, description}] "
                 "(null where the model has no value)");
  info->footer(std::string("A nominal value is the URDF's own (inertial values), the scenario's model.parameters, "
                           "or none for a built-in model (\"-\", null in JSON).\n\n") +
               kExitCodes);
  info->callback([info_args, &action] {
    action = [info_args] {
      const contrail::ModelSource m = contrail::load_model_source(info_args->source);
      std::cout << (info_args->json ? contrail::model_info_json(m) : contrail::model_info_text(m)) << std::flush;
      return 0;
    };
  });

  auto eval_args = std::make_shared<ModelEvalArgs>();
  auto* eval = group->add_subcommand(
      "eval",
      "Evaluate a model at one state: N(q), C(q, qd) qd, G(q), h = C qd + G and C(q, qd) as JSON; with "
      "--derivatives also qdd = FD(q, qd, u) and its exact derivatives dFD/dq, dFD/dqd");
  add_model_source_args(*eval, eval_args->source);
  eval->add_option("--q", eval_args->eval.q, "The configuration: one number per joint, in the order of `model info`")
      ->type_name("A,B,...")
      ->required();
  eval->add_option("--qd", eval_args->eval.qd, "The velocities, one per joint (default: zeros)")->type_name("A,B,...");
  auto* derivatives =
      eval->add_flag("--derivatives", eval_args->eval.derivatives,
                     "Also qdd = FD(q, qd, u) = N^-1 (u - h) and dFD/dq, dFD/dqd (n x n) at fixed u, with R = I "
                     "(u is the generalised force; exact for the URDF and built-in models)");
  eval->add_option("--u", eval_args->eval.u, "The generalised forces of --derivatives, one per joint (default: zeros)")
      ->type_name("A,B,...")
      ->needs(derivatives);
  eval->add_option("--param", eval_args->eval.params,
                   "Set a parameter (a name that `model info` lists, e.g. links.link1.mass=1.2 or m1=1); "
                   "repeatable. A built-in model has no nominal values: give every parameter")
      ->type_name("NAME=VALUE")
      ->allow_extra_args(false)
      ->take_all();
  eval->footer(
      std::string(
          "Prints JSON: model, source, parameters (the values used), q, qd, N (a list of rows), "
          "Cqd (= h - G), G, h, C and, with --derivatives, u, qdd, dFD_dq, dFD_dqd (lists of rows) "
          "and exact_derivatives. Numbers read back exactly; negative entries need no quoting: --q -0.5,1.\n\n") +
      kExitCodes);
  eval->callback([eval_args, &action] {
    action = [eval_args] {
      const contrail::ModelSource m = contrail::load_model_source(eval_args->source);
      const contrail::ModelEvaluation e = contrail::evaluate_model(m, eval_args->eval);
      std::cout << contrail::model_evaluation_json(m, e) << std::flush;
      return 0;
    };
  });
}

/// The end of a command that failed with `e`: the one-line message on rank 0
/// (or the rank that failed, when rank 0 cannot say it), the exit code. In an
/// MPI job, a rank that failed before its study started still takes part in
/// the start (so no rank waits for it), and one that fails inside a study it
/// cannot leave cleanly ends the whole job.
int fail(const Error& e) {
  if (!g_comm || g_comm->size() <= 1) {
    std::cerr << "contrail: error: " << e.what() << "\n";
    return e.exit_code();
  }
  if (dynamic_cast<const contrail::StudyAborted*>(&e)) return e.exit_code();  // rank 0 says why
  if (g_comm->phase() == contrail::StudyComm::Phase::kIdle) {
    try {
      contrail::start_shared_study(g_comm, std::string(), &e);
    } catch (const contrail::StudyAborted& a) {
      return a.exit_code();
    } catch (const Error& x) {
      std::cerr << "contrail: error: " << x.what() << "\n";
      return x.exit_code();
    }
  }
  std::cerr << "contrail: error: " << (g_comm->rank() ? "rank " + std::to_string(g_comm->rank()) + ": " : "")
            << e.what() << "\n";
  if (g_comm->phase() == contrail::StudyComm::Phase::kStudy) g_comm->abort(e.exit_code());
  return e.exit_code();
}

int run_main(int argc, char** argv) {
  CLI::App app{
      "contrail: contraction-based robust tracking control of uncertain mechanical systems.\n"
      "Runs scenarios (YAML: model, true plant, reference, controllers) and writes trajectories and metrics.",
      "contrail"};
  app.require_subcommand(1);

  // A command line that starts with a command's name builds that command
  // alone (the parse, its help and its errors only see it); any other (no
  // command, `--help`, a typo) builds them all, for the list and the
  // suggestions. Building all twelve was most of `contrail --help`'s own work.
  using Adder = void (*)(CLI::App&, std::function<int()>&);
  static constexpr std::pair<std::string_view, Adder> kCommands[] = {
      {"run", add_run_command},         {"scenario", add_scenario_command},
      {"plot", add_plot_command},       {"reproduce", add_reproduce_command},
      {"tune", add_tune_command},       {"sweep", add_sweep_command},
      {"certify", add_certify_command}, {"montecarlo", add_montecarlo_command},
      {"merge", add_merge_command},     {"rate", add_rate_command},
      {"types", add_types_command},     {"model", add_model_command},
  };
  const std::string_view first = argc > 1 ? std::string_view(argv[1]) : std::string_view();
  const bool named =
      std::any_of(std::begin(kCommands), std::end(kCommands), [&](const auto& c) { return c.first == first; });
  if (!named)
    app.footer(std::string("Run `contrail COMMAND --help` for a command's options.\n\nRegistered types (their keys: "
                           "`contrail types`):\n") +
               contrail::registered_types_summary() + "\n" + kExitCodes);
  std::function<int()> action;
  for (const auto& [name, add] : kCommands)
    if (!named || name == first) add(app, action);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return speaks() ? app.exit(e) : 0;
  } catch (const CLI::CallForAllHelp& e) {
    return speaks() ? app.exit(e) : 0;
  } catch (const CLI::ParseError& e) {  // the same on every rank: nobody waits
    std::string msg = e.what();
    for (char& c : msg)
      if (c == '\n') c = ' ';
    if (speaks()) std::cerr << "contrail: error: " << msg << " (run `contrail --help`)\n";
    return static_cast<int>(ErrorKind::kUsage);
  }
  try {
    if (g_comm && g_comm->size() > 1) {
      const auto chosen = app.get_subcommands();
      const std::string name = chosen.empty() ? std::string() : chosen.front()->get_name();
      if (name != "montecarlo" && name != "sweep")
        throw Error(ErrorKind::kUsage, "contrail " + name + " does not share its work among " + g_comm->describe() +
                                           ": run it without mpirun (montecarlo and sweep do)");
    }
    return action ? action() : 0;
  } catch (const Error& e) {
    return fail(e);
  } catch (const std::exception& e) {
    return fail(Error(ErrorKind::kInternal, std::string("internal error: ") + e.what()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  // An MPI job's rank (mpirun, srun) joins it first; a plain run makes no MPI call.
  std::unique_ptr<contrail::StudyComm> session;
  try {
    session = contrail::mpi_session(&argc, &argv);
  } catch (const contrail::StudyAborted& e) {
    return e.exit_code();
  } catch (const Error& e) {
    std::cerr << "contrail: error: " << e.what() << "\n";
    return e.exit_code();
  }
  g_comm = session.get();
  return run_main(argc, argv);
}
