#include "contrail/io/reproduce.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/io/output.hpp"
#include "contrail/io/progress.hpp"
#include "contrail/io/run.hpp"
#include "contrail/io/tune.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "contrail/studies/certify.hpp"

namespace contrail {

namespace {

namespace fs = std::filesystem;

double rms_norm(const Metrics& m) { return std::sqrt(m.rms_error.squaredNorm()); }
double tv_sum(const Metrics& m) { return m.total_variation_input.sum(); }
double peak(const Metrics& m) { return m.peak_abs_input.maxCoeff(); }

std::string fmt(double v, int digits = 4) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream os;
  os << std::setprecision(digits) << v;
  return os.str();
}

const ControllerSpec& find(const Scenario& s, const std::string& name, const char* what) {
  const ControllerSpec* c = s.find_controller(name);
  if (!c) throw_usage(std::string("reproduce: the scenario has no ") + what + " controller named '" + name + "'");
  return *c;
}

/// A matrix in words: "400 I", "diag(1, 2)" or its rows.
std::string matrix_text(const Mat& m) {
  if (m.size() == 1) return fmt(m(0, 0));
  if (m.rows() == m.cols() && m.isApprox(m(0, 0) * Mat::Identity(m.rows(), m.cols()), 0.0))
    return m(0, 0) == 1.0 ? std::string("I") : fmt(m(0, 0)) + " I";
  std::ostringstream os;
  if (m.rows() == m.cols() && Mat(m.diagonal().asDiagonal()) == m) {
    os << "diag(";
    for (Eigen::Index i = 0; i < m.rows(); ++i) os << (i ? ", " : "") << fmt(m(i, i));
    os << ")";
    return os.str();
  }
  os << "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    os << (i ? "; " : "");
    for (Eigen::Index j = 0; j < m.cols(); ++j) os << (j ? ", " : "") << fmt(m(i, j));
  }
  os << "]";
  return os.str();
}

/// A YAML node on one line: scalars as written, [a, b], {k: v}.
std::string flow_text(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  std::string out;
  if (node.IsSequence()) {
    for (const auto& x : node) out += (out.empty() ? "" : ", ") + flow_text(x);
    return "[" + out + "]";
  }
  if (node.IsMap()) {
    for (const auto& kv : node) out += (out.empty() ? "" : ", ") + kv.first.Scalar() + ": " + flow_text(kv.second);
    return "{" + out + "}";
  }
  return "null";
}

/// The scenario's section at `path` ("plant.parameters") as one line of YAML
/// flow text, as the user wrote it (after --set), or "" when absent.
std::string section_text(const std::string& yaml, const std::string& path) {
  YAML::Node node = YAML::Load(yaml);
  std::stringstream ss(path);
  std::string key;
  while (std::getline(ss, key, '.')) {
    if (!node.IsMap() || !node[key]) return "";
    node = node[key];
  }
  return flow_text(node);
}

/// name = value for each of the names and the values.
std::string assignments(const std::vector<std::string>& names, CVecRef values) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i)
    out += (i ? ", " : "") + names[i] + " = " + fmt(values[static_cast<Eigen::Index>(i)]);
  return out;
}

/// The declared uncertainty set in words: "M in [10, 12], m = 1.1, g = 9.8 + sin(t)".
std::string uncertainty_text(const std::vector<ParameterRange>& set) {
  std::string out;
  for (const auto& u : set) {
    out += (out.empty() ? "" : ", ") + u.name;
    if (u.fn)
      out += " = " + u.expression;
    else if (u.lo < u.hi)
      out += " in [" + fmt(u.lo) + ", " + fmt(u.hi) + "]";
    else
      out += " = " + fmt(u.lo);
  }
  return out.empty() ? "none" : out;
}

/// Eigenvalues of the closed loop's Jacobian at the last sample of a run:
/// the slowest (largest real part) and fastest (smallest) modes.
std::pair<double, double> closed_loop_modes(const Scenario& s, const ControllerSpec& spec, const ControllerRun& run) {
  const int n = s.model->dof();
  const TrajectoryRecorder& tr = *run.trajectory;
  const std::size_t last = tr.rows() - 1;
  Vec x(2 * n);
  for (int i = 0; i < n; ++i) {
    x[i] = tr.at(last, 1 + 4 * n + i);      // e
    x[n + i] = tr.at(last, 1 + 5 * n + i);  // de
  }
  const TruePlant plant = s.make_true_plant();
  const auto ref = s.make_reference();
  ClosedLoop loop(plant, *ref, *spec.controller);
  Mat A(2 * n, 2 * n);
  if (!loop.jacobian(tr.at(last, 0), x, A))
    return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  const Eigen::VectorXcd ev = A.eigenvalues();
  return {ev.real().maxCoeff(), ev.real().minCoeff()};
}

/// min over a run of lambda_min(sym(P N^(q)^-1 N(q) P^-1)), the quantity LBR's
/// rho_E bounds from below by 1 + rho_E (docs/method.md §8.2).
double min_inertia_margin(const Scenario& s, const ControllerRun& run, const Mat& P) {
  const int n = s.model->dof();
  const TrajectoryRecorder& tr = *run.trajectory;
  const TruePlant plant = s.make_true_plant();
  const Mat Pinv = P.inverse();
  double lo = std::numeric_limits<double>::infinity();
  for (std::size_t r = 0; r < tr.rows(); ++r) {
    Vec q(n);
    for (int i = 0; i < n; ++i) q[i] = tr.at(r, 1 + i);
    const Mat X = P * plant.inertia(tr.at(r, 0), q).inverse() * s.nominal->N(q) * Pinv;
    const Mat S = 0.5 * (X + X.transpose());
    lo = std::min(lo, Eigen::SelfAdjointEigenSolver<Mat>(S, Eigen::EigenvaluesOnly).eigenvalues().minCoeff());
  }
  return lo;
}

std::string verdict_row(const std::vector<ClaimResult>& c) {
  std::string out;
  for (const auto& r : c) out += " | " + r.verdict;
  return out;
}

std::string point_text(const Model& model, const RegionPointReport& p) {
  std::vector<std::string> names;
  for (const auto& q : model.parameters()) names.push_back(q.name);
  return "t = " + fmt(p.t, 3) + " s, e = [" + fmt(p.e[0], 3) + ", " + fmt(p.e[1], 3) + "], de = [" + fmt(p.de[0], 3) +
         ", " + fmt(p.de[1], 3) + "], " + assignments(names, p.theta);
}

/// The contraction figures of the runs, a certificate in the scenario's
/// box, and the largest certified region, all computed here.
void contraction_section(std::ostringstream& md, const Scenario& base, const std::vector<const ControllerSpec*>& specs,
                         const std::vector<const ControllerRun*>& runs, const ReproduceOptions& o) {
  CertifyOptions co = base.certify;
  co.samples = o.certify_samples;
  Scenario two = base;
  two.controllers = {*specs[0], *specs[1]};
  const Certificate cert = certify_problem(two, co, message_progress(o.log));
  RegionSearchOptions search;
  search.tolerance = 0.05;
  const auto found = find_certified_region(two, co, search, message_progress(o.log));
  md << "## Contraction\n\n"
     << "Rates are those of the squared distance dx' M dx (distances shrink at half of them), in 1/s; the spectral "
        "abscissa max Re lambda(Acl) of the frozen closed-loop Jacobian needs no metric, and no constant metric "
        "gives a rate above -2 times it (docs/method.md §10).\n\n"
     << "| controller | along the run: max Re lambda(Acl) | rate in the run's own metric (cond M) | certified in "
        "the box e, de within "
     << fmt(cert.e_box[0]) << ", " << fmt(cert.de_box[0])
     << " | max Re lambda over the box | largest certified scale of the box | rate there |\n"
        "|---|---|---|---|---|---|---|\n";
  for (std::size_t c = 0; c < 2; ++c) {
    const ContractionMetrics& cm = runs[c]->summary.metrics.contraction;
    const ControllerCertificate& cc = cert.controllers[c];
    const RegionSearchResult& rs = found[c];
    md << "| " << cc.controller << " | " << fmt(cm.max_spectral_abscissa, 3)
       << " (t = " << fmt(cm.max_spectral_abscissa_time, 3) << " s) | " << fmt(cm.rate, 3) << " ("
       << fmt(cm.condition_number, 3) << ") | "
       << (cc.certified() ? "yes, rate " + fmt(cc.region.worst_rate, 3) : std::string("no")) << " | "
       << fmt(cc.region.max_spectral_abscissa, 3) << " | " << fmt(rs.scale, 3)
       << (std::isnan(rs.failed_scale) ? std::string(" (the largest tried)")
                                       : " (fails at " + fmt(rs.failed_scale, 3) + ")")
       << " | " << (rs.certificate ? fmt(rs.certificate->region.worst_rate, 3) : std::string("n/a")) << " |\n";
  }
  const ControllerCertificate& cb = cert.controllers[0];
  md << "\nThe region is the box times the declared uncertainty set times one period of the reference, sampled ("
     << co.samples << " samples, seed " << co.seed
     << "; sampled, not proven), with a metric synthesised over its samples. "
     << "CBR's largest frozen-Jacobian eigenvalue in the box, " << fmt(cb.region.max_spectral_abscissa, 3)
     << " 1/s, is at " << point_text(*base.model, cb.region.abscissa_point)
     << (cb.region.max_spectral_abscissa > 0.0
             ? ": positive, so no constant metric certifies CBR in that box; docs/method.md §10.6 explains the point."
             : ".")
     << " Along the run CBR's largest value is at t = "
     << fmt(runs[0]->summary.metrics.contraction.max_spectral_abscissa_time, 3) << " s"
     << (runs[0]->summary.metrics.contraction.max_spectral_abscissa_time == base.simulation.t0
             ? std::string(", the initial state")
             : std::string())
     << ".\n\n";
  if (cb.paper_condition) {
    const PaperConditionResult& pc = *cb.paper_condition;
    md << "The paper's condition " << pc.equation() << " for CBR, with a metric synthesised for its own gain: the "
       << "best beta along the run is "
       << fmt(pc.along_run_metric ? pc.along_run_metric->best_beta_along_run : pc.used.best_beta_along_run, 3)
       << " and over the box " << fmt(pc.used.best_beta_region, 3)
       << "; its matrix Abar + Bbar K has a largest Re lambda of " << fmt(pc.run_max_spectral_abscissa, 3)
       << " 1/s along the run and " << fmt(pc.region_max_spectral_abscissa, 3) << " 1/s over the box"
       << (pc.run_max_spectral_abscissa > 0.0 ? ", so no metric satisfies it along the run (docs/method.md §10.6)" : "")
       << ".\n\n";
  }
}

/// Tunes one controller of `base` under limit U and returns its side of the comparison.
BudgetComparison::Side tune_side(const Scenario& base, const std::string& name, double U, const ReproduceOptions& o) {
  TuneOptions t;
  t.controller = name;
  t.samples = o.tune_samples;
  t.seed = o.tune_seed;
  t.threads = o.tune_threads;
  t.input_limit = {U};
  t.evaluations = o.tune_evaluations;
  t.figures = false;
  const TuneReport r = tune_scenario_in_memory(base, t);
  BudgetComparison::Side s;
  s.overrides = r.overrides;
  s.objective = r.result.best.objective;
  s.input_ratio = r.result.best.input_ratio;
  s.feasible = r.result.best.feasible;
  s.evaluations = r.result.evaluations;
  s.runs = r.result.closed_loop_runs;
  if (o.log)
    *o.log << "reproduce: " << name << " tuned under U = " << fmt(U) << ": F = " << fmt(s.objective) << ", peak "
           << fmt(s.input_ratio * U) << (s.feasible ? "" : " (no feasible gains)") << ", " << s.runs << " runs\n";
  return s;
}

/// The tuned pair at limit U on the true plant saturating at U, at control
/// rate `rate` (0: continuous): the claims, or none with a status when a run
/// did not finish.
void run_tuned_pair(const Scenario& base, const std::string& cbr_name, const std::string& lbr_name, BudgetComparison& b,
                    double rate, std::vector<ClaimResult>& claims, std::string& status) {
  std::vector<std::string> sets = b.cbr.overrides;
  sets.insert(sets.end(), b.lbr.overrides.begin(), b.lbr.overrides.end());
  std::string lim = "[";
  for (int i = 0; i < base.model->dof(); ++i) lim += (i ? ", " : "") + format_double(b.limit);
  sets.push_back("plant.input_limits=" + lim + "]");
  sets.push_back("metrics.contraction_stride=0");
  if (rate > 0) sets.push_back("simulation.control_rate=" + format_double(rate));
  const Scenario s = load_scenario_string(base.yaml, base.source, sets);
  RunStudyOptions ro;
  ro.record = false;
  const ControllerRun c = run_controller(s, *s.find_controller(cbr_name), ro);
  const ControllerRun l = run_controller(s, *s.find_controller(lbr_name), ro);
  status.clear();
  if (!c.ok()) status += "CBR " + to_string(c.summary.result.status) + " at t = " + fmt(c.summary.result.t_end, 3);
  if (!l.ok())
    status += (status.empty() ? "" : ", ") + std::string("LBR ") + to_string(l.summary.result.status) +
              " at t = " + fmt(l.summary.result.t_end, 3);
  if (status.empty()) {
    status = "ok";
    claims = evaluate_claims(c.summary.metrics, l.summary.metrics);
  }
}

/// The gains of a tuned side in words: "J = [1, 2], eps = 1.5".
std::string gains_text(const BudgetComparison::Side& s) {
  std::string out;
  for (const auto& ov : s.overrides) {
    const auto eq = ov.find('=');
    const std::string key = ov.substr(0, eq);
    std::string v = ov.substr(eq + 1);
    // Shorten the numbers of the override to 3 significant digits.
    std::string shortened, num;
    auto flush = [&] {
      if (!num.empty()) shortened += fmt(std::stod(num), 3);
      num.clear();
    };
    for (char ch : v) {
      if (std::isdigit(static_cast<unsigned char>(ch)) || ch == '.' || ch == 'e' || ch == '-' || ch == '+') {
        num += ch;
      } else {
        flush();
        shortened += ch;
      }
    }
    flush();
    out += (out.empty() ? "" : ", ") + key.substr(key.rfind('.') + 1) + " = " + shortened;
  }
  return out;
}

}  // namespace

ReproduceReport reproduce_paper(const std::string& yaml, const std::string& source,
                                const std::vector<std::string>& overrides, const ReproduceOptions& o,
                                const std::string& cbr_name, const std::string& lbr_name) {
  const Scenario base = load_scenario_string(yaml, source, overrides);
  const ControllerSpec& cbr_spec = find(base, cbr_name, "CBR");
  const ControllerSpec& lbr_spec = find(base, lbr_name, "LBR");
  const ControllerTraits lbr = lbr_spec.controller->traits();
  const ControllerTraits cbr = cbr_spec.controller->traits();
  if (lbr.type != "lbr") throw_usage("reproduce: controller '" + lbr_name + "' is not of type lbr");
  if (!cbr.geodesic)
    throw_usage("reproduce: controller '" + cbr_name + "' is not a CBR controller (cbr_direct, cbr_dual)");

  // 1. The comparison itself, with figures, as `contrail run` writes it.
  RunOptions ro;
  ro.log = o.log;
  const RunReport main = run_scenario(base, o.results_dir, ro);
  const ControllerRun* cbr_run = nullptr;
  const ControllerRun* lbr_run = nullptr;
  for (const auto& r : main.runs) {
    if (r.summary.controller == cbr_name) cbr_run = &r;
    if (r.summary.controller == lbr_name) lbr_run = &r;
  }
  if (!cbr_run->ok() || !lbr_run->ok())
    throw Error(ErrorKind::kNumerical, "reproduce: the comparison runs did not finish (see " + o.results_dir + ")");
  ReproduceReport rep;
  rep.claims = evaluate_claims(cbr_run->summary.metrics, lbr_run->summary.metrics);

  // 2. Sweeps of LBR's lambda and eps_h, continuous and sampled-data: each
  // variant is LBR rebuilt from the scenario text with the two gains replaced.
  const LbrFactory make_lbr = [&](double lam, double eh) {
    std::vector<std::string> v = overrides;
    v.push_back("controllers." + lbr_name + ".lambda=" + format_double(lam));
    v.push_back("controllers." + lbr_name + ".eps_h=" + format_double(eh));
    return load_scenario_string(yaml, source, v).find_controller(lbr_name)->controller;
  };
  const StudyControl log = message_progress(o.log);
  const GainSweep cont = sweep_lbr_gains(base, cbr_name, 0.0, o.lambdas, o.eps_hs, make_lbr, log);
  const GainSweep samp = sweep_lbr_gains(base, cbr_name, o.sampled_rate, o.lambdas, o.eps_hs, make_lbr, log);
  // CBR at half the sweep's rate: how fast its loop must be.
  const double slow_rate = 0.5 * o.sampled_rate;
  const RunStatus cbr_at_slow_rate = sweep_lbr_gains(base, cbr_name, slow_rate, {}, {}, make_lbr).cbr_status;
  // 2b. The equal-input-budget comparison: both tuned under each limit.
  for (double U : o.input_limits) {
    if (!(U > 0.0) || !std::isfinite(U))
      throw_usage("reproduce: --input-limit: every limit must be finite and > 0 (got " + fmt(U) + ")");
    BudgetComparison b;
    b.limit = U;
    b.cbr = tune_side(base, cbr_name, U, o);
    b.lbr = tune_side(base, lbr_name, U, o);
    run_tuned_pair(base, cbr_name, lbr_name, b, 0.0, b.continuous, b.continuous_status);
    run_tuned_pair(base, cbr_name, lbr_name, b, o.sampled_rate, b.sampled, b.sampled_status);
    rep.budget.push_back(std::move(b));
  }

  // 3. Figures next to the report.
  const fs::path doc = o.doc_path;
  std::string fig_prefix;
  if (!o.figures_subdir.empty()) {
    const fs::path dst = doc.parent_path() / o.figures_subdir;
    std::error_code ec;
    fs::create_directories(dst, ec);
    for (const char* f : {"fig3_tracking", "fig4_errors", "fig5_inputs", "fig6_inertia_ratio"}) {
      for (const char* ext : {".png", ".svg"}) {
        const fs::path src = fs::path(o.results_dir) / "figures" / (std::string(f) + ext);
        if (fs::exists(src)) fs::copy_file(src, dst / src.filename(), fs::copy_options::overwrite_existing, ec);
        if (ec) throw Error(ErrorKind::kIo, "cannot copy " + src.string() + ": " + ec.message());
      }
    }
    fig_prefix = o.figures_subdir + "/";
  } else {
    fig_prefix = (fs::path(o.results_dir) / "figures").string() + "/";
  }

  // 4. The report.
  const struct {
    double lambda, kappa, rho_E, eps_h;
  } g{lbr.scalar("lambda"), lbr.scalar("kappa"), lbr.scalar("rho_E"), lbr.scalar("eps_h")};
  const bool rho_auto = lbr.parameter("rho") && lbr.parameter("rho")->text == "auto";
  std::ostringstream md;
  md << "# Reproducing the paper's comparison: CBR against LBR\n\n"
     << "Generated by `contrail reproduce` from the scenario `" << base.name << "` (" << source
     << "); do not edit by hand, regenerate it:\n\n"
     << "    build/apps/contrail reproduce --doc " << o.doc_path << "\n\n"
     << "The paper (Zhang, He et al., IEEE Access 8, 2020, Section V) compares its direct incremental feedback "
        "control (CBR, Theorem 1, integrated along the geodesic (24)) with a Lyapunov-based robust control (LBR, "
        "its reference [31]) on the vehicle with an inverted pendulum, in Figs. 3 to 6, and draws three "
        "conclusions from them. This page measures each one.\n\n";
  // Every setting and number below comes from the scenario that ran.
  const auto coords = base.model->coordinate_names();
  std::vector<std::string> rates;
  for (const auto& c : coords) rates.push_back(c + "dot");
  const auto& pinfo = base.model->parameters();
  std::vector<std::string> pnames;
  for (const auto& p : pinfo) pnames.push_back(p.name);
  const Mat J = cbr.parameter("J") ? cbr.parameter("J")->value : Mat();
  const Mat P = cbr.parameter("P") ? cbr.parameter("P")->value : Mat();
  const Mat lbr_P =
      lbr.parameter("P") ? lbr.parameter("P")->value : Mat::Identity(base.model->dof(), base.model->dof());
  const int n = base.model->dof();
  const bool paper_gains = J.size() && P.size() && J.isApprox(400.0 * Mat::Identity(n, n), 0.0) &&
                           P.isApprox(400.0 * Mat::Identity(n, n), 0.0) && cbr.eps == 4.0;
  const auto [slow, fast] = closed_loop_modes(base, cbr_spec, *cbr_run);
  const double margin = min_inertia_margin(base, *lbr_run, lbr_P);
  const double e0 = [&] {
    Vec e(n);
    for (int i = 0; i < n; ++i) e[i] = cbr_run->trajectory->at(0, 1 + 4 * n + i);
    return e.norm();
  }();
  const std::string plant_text = section_text(base.yaml, "plant.parameters");
  const std::string ref_text = section_text(base.yaml, "reference");
  md << "## Setup\n\n"
     << "- Nominal model (`" << base.model->name() << "`) " << assignments(pnames, base.nominal->theta())
     << "; true plant " << (plant_text.empty() ? std::string("as the nominal model") : plant_text)
     << "; declared uncertainty " << uncertainty_text(base.uncertainty) << ".\n"
     << "- Reference " << ref_text << "; initial state " << assignments(coords, base.q0) << ", "
     << assignments(rates, base.dq0) << "; horizon " << fmt(base.simulation.horizon) << " s; integrator "
     << to_string(base.simulation.integrator) << " (rtol " << fmt(base.simulation.rtol) << ", atol "
     << fmt(base.simulation.atol) << "); "
     << (base.simulation.control_rate > 0 ? "sampled-data control at " + fmt(base.simulation.control_rate) + " Hz"
                                          : std::string("continuous control"))
     << ".\n"
     << "- CBR (`" << cbr_name << "`, " << cbr_spec.type << "): J = " << matrix_text(J) << ", P = " << matrix_text(P)
     << ", eps = " << fmt(cbr.eps) << ", geodesic N_g = " << cbr.geodesic_steps << " (" << cbr.geodesic_rule << ")"
     << (paper_gains ? ": the paper's gains" : "")
     << ". Its closed loop at the end of the run (t = " << fmt(base.simulation.t0 + base.simulation.horizon)
     << " s) has its slowest mode at Re lambda = " << fmt(slow, 3) << " 1/s and its fastest at " << fmt(fast, 3)
     << " 1/s.\n"
     << "- LBR (`" << lbr_name << "`, docs/method.md §8): lambda = " << fmt(g.lambda) << ", kappa = " << fmt(g.kappa)
     << ", P = " << matrix_text(lbr_P) << ", rho_E = " << fmt(g.rho_E) << ", eps_h = " << fmt(g.eps_h) << ", rho "
     << (rho_auto ? "computed at every step from the " + std::to_string(1L << base.ranged_parameters().size()) +
                        " vertices of the declared set, safety factor " + fmt(lbr.scalar("rho_safety_factor"))
                  : std::string("polynomial"))
     << ". The paper gives no LBR gains; these are the scenario's. With lambda near the rate of CBR's slow mode, "
        "both controllers remove the initial error about equally fast and the steady-state comparison is like for "
        "like (here lambda = "
     << fmt(g.lambda) << " 1/s against " << fmt(-slow, 3) << " 1/s). rho_E's bound "
     << "lambda_min(sym(P N^^-1 N P^-1)) >= 1 + rho_E = " << fmt(1.0 + g.rho_E) << " "
     << (margin >= 1.0 + g.rho_E ? "holds" : "fails")
     << " along LBR's run (its smallest value there: " << fmt(margin, 3) << ").\n"
     << "- LBR's guaranteed ultimate bound on ||beta_s|| for these gains: " << fmt(lbr.ultimate_bound)
     << " (sqrt(lambda_max(P)/lambda_min(P)) sqrt(eps_h / (4 kappa (1 + rho_E)))).\n\n";
  md << "## Figures\n\n"
     << "Fig. 3, tracking (q and qr against t):\n\n![Fig. 3](" << fig_prefix << "fig3_tracking.png)\n\n"
     << "Fig. 4, errors (right: zoom after the transient, y-range of the steady state):\n\n![Fig. 4](" << fig_prefix
     << "fig4_errors.png)\n\n"
     << "Fig. 5, inputs (right: zoom after CBR's initial spike):\n\n![Fig. 5](" << fig_prefix << "fig5_inputs.png)\n\n"
     << "Fig. 6, Assumption 2 along the run, ||N^(q(t))|| / ||N(q(t))|| against eps (the ratio stays in ["
     << fmt(cbr_run->summary.min_inertia_ratio) << ", " << fmt(cbr_run->summary.max_inertia_ratio)
     << "], inside [1/eps, eps] = [" << fmt(1.0 / cbr.eps) << ", " << fmt(cbr.eps) << "]):\n\n![Fig. 6](" << fig_prefix
     << "fig6_inertia_ratio.png)\n\n";
  md << "## The paper's three claims\n\n"
     << "| claim | measure | CBR | LBR | verdict |\n|---|---|---|---|---|\n";
  for (const auto& c : rep.claims)
    md << "| " << c.claim << " | " << c.measure << " | " << fmt(c.cbr) << " | " << fmt(c.lbr) << " | **" << c.verdict
       << "** |\n";
  const Metrics& mc = cbr_run->summary.metrics;
  const Metrics& ml = lbr_run->summary.metrics;
  md << "\nPer coordinate (t_a = " << fmt(mc.t_a) << " s): RMS error CBR [" << fmt(mc.rms_error[0]) << ", "
     << fmt(mc.rms_error[1]) << "], LBR [" << fmt(ml.rms_error[0]) << ", " << fmt(ml.rms_error[1])
     << "]; peak |u| CBR [" << fmt(mc.peak_abs_input[0]) << ", " << fmt(mc.peak_abs_input[1]) << "], LBR ["
     << fmt(ml.peak_abs_input[0]) << ", " << fmt(ml.peak_abs_input[1]) << "]; control energy CBR "
     << fmt(mc.control_energy) << ", LBR " << fmt(ml.control_energy) << ".\n\n"
     << "Verdict rules: claim 1 holds when CBR's RMS of norm(e) is the smaller; claim 2 holds when LBR's total "
        "variation exceeds CBR's by more than 5% (within 5% there is no measurable difference: the total "
        "variation of a smooth tracking input is then dominated by the reference itself); claim 3 holds when "
        "CBR's peak input is the larger.\n\n";
  auto sweep_table = [&](const GainSweep& sw) {
    const Metrics& cm = sw.cbr;
    const std::string cstatus = to_string(sw.cbr_status);
    md << "CBR here: status " << cstatus << ", RMS ||e|| " << fmt(rms_norm(cm)) << ", TV " << fmt(tv_sum(cm))
       << ", peak |u| " << fmt(peak(cm)) << ".\n\n"
       << "| lambda | eps_h | LBR status | LBR RMS norm(e) | LBR TV of u | LBR max abs(u) | claim 1 | claim 2 | claim "
          "3 "
          "|\n|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& v : sw.lbr) {
      md << "| " << fmt(v.lambda) << " | " << fmt(v.eps_h) << " | " << to_string(v.status);
      if (v.ok() && cstatus == "ok") {
        md << " | " << fmt(rms_norm(v.metrics)) << " | " << fmt(tv_sum(v.metrics)) << " | " << fmt(peak(v.metrics))
           << verdict_row(evaluate_claims(cm, v.metrics)) << " |\n";
      } else {
        md << " | n/a | n/a | n/a | n/a | n/a | n/a |\n";
      }
    }
    md << "\n";
  };
  md << "## What the claims depend on: a sweep of LBR's gains\n\n"
     << "Every other setting as above; kappa = " << fmt(g.kappa) << ", rho " << (rho_auto ? "automatic" : "polynomial")
     << ".\n\n"
     << "### Continuous control\n\n";
  sweep_table(cont);
  md << "### Sampled-data control at " << fmt(o.sampled_rate)
     << " Hz (zero-order hold, both controllers)\n\n"
        "A sampled loop turns LBR's boundary layer (a gain rho^2 / ((1 + rho_E) eps_h) inside ||mu|| <= eps_h) "
        "into chattering once that gain times the sample period is large: this is where the paper's \"jitter\" "
        "appears. (CBR itself needs a fast loop: its closed-loop fast mode is at "
     << fmt(fast, 3) << " 1/s, and at " << fmt(slow_rate) << " Hz the sampled CBR loop ends "
     << to_string(cbr_at_slow_rate) << ".)\n\n";
  sweep_table(samp);
  // The reading, derived from the verdicts (so it stays true when regenerated).
  auto count = [&](const GainSweep& sw, int claim, const char* verdict) {
    int k = 0, total = 0;
    for (const auto& v : sw.lbr) {
      if (!v.ok()) continue;
      ++total;
      k += evaluate_claims(sw.cbr, v.metrics)[static_cast<std::size_t>(claim)].verdict == verdict;
    }
    return std::to_string(k) + " of " + std::to_string(total);
  };
  if (!rep.budget.empty()) {
    md << "## Under an equal input budget\n\n"
       << "Each controller tuned by `contrail tune` under the same limit |u_i| <= U on every input: minimise the "
          "worst case, over "
       << o.tune_samples << " plants drawn from the declared set (seed " << o.tune_seed
       << "), of the steady-state RMS ||e||, subject to every run finishing and every commanded |u_i| <= U; "
       << o.tune_evaluations
       << " evaluations each (DIRECT-L, then COBYLA; docs/tuning.md). The tuned pair then runs on the true plant, "
          "which saturates its input at U (`plant.input_limits`), in continuous time and at "
       << fmt(o.sampled_rate) << " Hz. Peaks are of the commanded input. Regenerate with the limits of this table:\n\n"
       << "    build/apps/contrail reproduce --doc " << o.doc_path << " --input-limit ";
    for (std::size_t k = 0; k < rep.budget.size(); ++k) md << (k ? "," : "") << format_double(rep.budget[k].limit);
    md << "\n\n| U | CBR tuned | worst-case RMS, peak | LBR tuned | worst-case RMS, peak |\n|---|---|---|---|---|\n";
    auto side = [&](const BudgetComparison::Side& s, double U) {
      return gains_text(s) + " | " + fmt(s.objective, 3) + ", " + fmt(s.input_ratio * U, 3) +
             (s.feasible ? "" : " (**over U**: no feasible gains found)");
    };
    for (const auto& b : rep.budget)
      md << "| " << format_double(b.limit) << " | " << side(b.cbr, b.limit) << " | " << side(b.lbr, b.limit) << " |\n";
    md << "\nThe claims for each tuned pair (CBR, LBR: verdict):\n\n"
       << "| U | loop | claim 1: RMS of norm(e) | claim 2: TV of u | claim 3: peak of abs(u) "
          "|\n|---|---|---|---|---|\n";
    auto claims_row = [&](double U, const char* loop, const std::vector<ClaimResult>& c, const std::string& st) {
      md << "| " << format_double(U) << " | " << loop << " | ";
      if (c.empty()) {
        md << st << " | | |\n";
        return;
      }
      for (std::size_t i = 0; i < c.size(); ++i)
        md << fmt(c[i].cbr, 3) << ", " << fmt(c[i].lbr, 3) << ": **" << c[i].verdict << "**"
           << (i + 1 < c.size() ? " | " : " |\n");
    };
    for (const auto& b : rep.budget) {
      claims_row(b.limit, "continuous", b.continuous, b.continuous_status);
      claims_row(b.limit, (fmt(o.sampled_rate) + " Hz").c_str(), b.sampled, b.sampled_status);
    }
    md << "\n";
  }
  if (o.certify_samples > 0) contraction_section(md, base, {&cbr_spec, &lbr_spec}, {cbr_run, lbr_run}, o);
  md << "## Reading\n\n";
  const char* names[] = {"Claim 1 (smaller steady-state error)", "Claim 2 (smoother input)",
                         "Claim 3 (larger initial overshoot)"};
  for (int c = 0; c < 3; ++c) {
    md << "- " << names[c] << ": with the default LBR gains, **" << rep.claims[static_cast<std::size_t>(c)].verdict
       << "**; over the sweep it holds for " << count(cont, c, "holds") << " LBR settings in continuous time and for "
       << count(samp, c, "holds") << " at " << fmt(o.sampled_rate) << " Hz.\n";
  }
  md << "- Claim 3 is structural: at t = 0 CBR applies about (1 + eps) N (J e + P ed) with J = " << matrix_text(J)
     << ", P = " << matrix_text(P) << " and eps = " << fmt(cbr.eps) << " to an error of norm " << fmt(e0, 3)
     << ", while LBR's initial input scales with kappa and lambda.\n"
        "- Claims 1 and 2 depend on LBR's gains, which the paper does not give: the tables above show which "
        "settings make each hold or fail.\n";
  if (!rep.budget.empty()) {
    double cbr_min = std::numeric_limits<double>::infinity(), cbr_least = cbr_min;
    for (const auto& b : rep.budget) {
      if (b.cbr.feasible) cbr_min = std::min(cbr_min, b.limit);
      cbr_least = std::min(cbr_least, b.cbr.input_ratio * b.limit);
    }
    md << "- Under an equal input budget: ";
    if (std::isfinite(cbr_min))
      md << "CBR's tuning meets the limit from U = " << format_double(cbr_min) << " on";
    else
      md << "CBR's tuning meets none of the limits";
    md << " (the smallest commanded peak it reached over the limits tried is " << fmt(cbr_least, 3)
       << "); below that the tuned CBR is clipped by the plant. For each limit, claim 1 holds in continuous time "
          "for ";
    int held = 0, measured = 0;
    for (const auto& b : rep.budget)
      if (!b.continuous.empty()) ++measured, held += b.continuous[0].verdict == "holds";
    md << held << " of " << measured << " tuned pairs.\n";
  }
  rep.markdown = md.str();
  std::error_code ec;
  if (!doc.parent_path().empty()) fs::create_directories(doc.parent_path(), ec);
  write_text_file(o.doc_path, rep.markdown);
  return rep;
}

}  // namespace contrail
