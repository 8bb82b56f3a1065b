#include "contrail/io/reproduce.hpp"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/lbr.hpp"
#include "contrail/core/error.hpp"
#include "contrail/io/output.hpp"
#include "contrail/io/run.hpp"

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

struct Variant {
  double lambda, eps_h;
  bool ok;
  std::string status;
  Metrics m;
};

std::string verdict_row(const std::vector<ClaimResult>& c) {
  std::string out;
  for (const auto& r : c) out += " | " + r.verdict;
  return out;
}

}  // namespace

std::vector<ClaimResult> evaluate_claims(const Metrics& cbr, const Metrics& lbr) {
  std::vector<ClaimResult> out;
  {
    ClaimResult r{"CBR has the smaller steady-state error", "RMS of norm(e) over [t_a, T]", rms_norm(cbr),
                  rms_norm(lbr), ""};
    r.verdict = r.cbr < r.lbr ? "holds" : "fails";
    out.push_back(r);
  }
  {
    ClaimResult r{"CBR's input is smoother (LBR jitters)", "total variation of u over [t_a, T]", tv_sum(cbr),
                  tv_sum(lbr), ""};
    const double ratio = r.lbr / r.cbr;
    r.verdict = ratio > 1.05 ? "holds" : (ratio < 0.95 ? "fails" : "no measurable difference");
    out.push_back(r);
  }
  {
    ClaimResult r{"CBR's initial input overshoot is larger", "max abs(u_i) over the run", peak(cbr), peak(lbr), ""};
    r.verdict = r.cbr > r.lbr ? "holds" : "fails";
    out.push_back(r);
  }
  return out;
}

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

  // 2. Sweeps of LBR's lambda and eps_h, continuous and sampled-data.
  auto sweep = [&](double rate, Metrics& cbr_metrics, std::string& cbr_status) {
    std::vector<Variant> out;
    std::vector<std::string> ov = overrides;
    if (rate > 0) ov.push_back("simulation.control_rate=" + format_double(rate));
    {
      const Scenario s = load_scenario_string(yaml, source, ov);
      RunOptions quiet;
      const ControllerRun r = run_controller(s, *s.find_controller(cbr_name), quiet);
      cbr_metrics = r.summary.metrics;
      cbr_status = to_string(r.summary.result.status);
    }
    for (double lam : o.lambdas) {
      for (double eh : o.eps_hs) {
        std::vector<std::string> v = ov;
        v.push_back("controllers." + lbr_name + ".lambda=" + format_double(lam));
        v.push_back("controllers." + lbr_name + ".eps_h=" + format_double(eh));
        const Scenario s = load_scenario_string(yaml, source, v);
        RunOptions quiet;
        const ControllerRun r = run_controller(s, *s.find_controller(lbr_name), quiet);
        out.push_back({lam, eh, r.ok(), to_string(r.summary.result.status), r.summary.metrics});
        if (o.log)
          *o.log << "sweep: rate " << (rate > 0 ? format_double(rate) + " Hz" : "continuous") << ", lambda " << lam
                 << ", eps_h " << eh << ": " << to_string(r.summary.result.status) << "\n";
      }
    }
    return out;
  };
  Metrics cbr_cont, cbr_samp;
  std::string cbr_cont_status, cbr_samp_status;
  const std::vector<Variant> cont = sweep(0.0, cbr_cont, cbr_cont_status);
  const std::vector<Variant> samp = sweep(o.sampled_rate, cbr_samp, cbr_samp_status);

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
  md << "## Setup\n\n"
     << "- Nominal model M = 10, m = 1, l = 1, g = 9.8; true plant M = 11, m = 1.1, l = 0.9, g = 9.8 + sin t; "
        "declared uncertainty M in [10, 12], l in [0.8, 1.0], m = 1.1, g = 9.8 + sin t.\n"
     << "- Reference qr = [sin t, 1.5 - cos t]; initial state chi = 2, theta = 1, chidot = thetadot = 0.1; "
        "horizon 10 s; integrator "
     << to_string(base.simulation.integrator) << " (rtol " << fmt(base.simulation.rtol) << ", atol "
     << fmt(base.simulation.atol) << "); continuous control.\n"
     << "- CBR (`" << cbr_name << "`, " << cbr_spec.type << "): J = P = 400 I, eps = " << fmt(cbr.eps)
     << ", geodesic N_g = " << cbr.geodesic_steps << " (" << cbr.geodesic_rule << "): the paper's values.\n"
     << "- LBR (`" << lbr_name << "`, docs/method.md §8): lambda = " << fmt(g.lambda) << ", kappa = " << fmt(g.kappa)
     << ", P = I, rho_E = " << fmt(g.rho_E) << ", eps_h = " << fmt(g.eps_h) << ", rho "
     << (rho_auto ? "computed at every step from the 4 vertices of the declared set, safety factor " +
                        fmt(lbr.scalar("rho_safety_factor"))
                  : std::string("polynomial"))
     << ". The paper gives no LBR gains. lambda = 1 is chosen so that the servo constraint converges at 1/s, "
        "the rate of CBR's slow closed-loop mode (about 0.9/s for these gains): both controllers then remove "
        "the initial error equally fast and the steady-state comparison is like for like. kappa = 20 drives "
        "beta_s into its ultimate bound within about 0.1 s; rho_E = -0.3 holds along the run (the smallest "
        "eigenvalue of sym(N^^-1 N) is about 0.8); eps_h = 0.05 is a moderate boundary layer.\n"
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
  auto sweep_table = [&](const std::vector<Variant>& vs, const Metrics& cm, const std::string& cstatus) {
    md << "CBR here: status " << cstatus << ", RMS ||e|| " << fmt(rms_norm(cm)) << ", TV " << fmt(tv_sum(cm))
       << ", peak |u| " << fmt(peak(cm)) << ".\n\n"
       << "| lambda | eps_h | LBR status | LBR RMS norm(e) | LBR TV of u | LBR max abs(u) | claim 1 | claim 2 | claim "
          "3 "
          "|\n|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& v : vs) {
      md << "| " << fmt(v.lambda) << " | " << fmt(v.eps_h) << " | " << v.status;
      if (v.ok && cstatus == "ok") {
        md << " | " << fmt(rms_norm(v.m)) << " | " << fmt(tv_sum(v.m)) << " | " << fmt(peak(v.m))
           << verdict_row(evaluate_claims(cm, v.m)) << " |\n";
      } else {
        md << " | n/a | n/a | n/a | n/a | n/a | n/a |\n";
      }
    }
    md << "\n";
  };
  md << "## What the claims depend on: a sweep of LBR's gains\n\n"
     << "Every other setting as above; kappa = " << fmt(g.kappa) << ", rho automatic.\n\n"
     << "### Continuous control\n\n";
  sweep_table(cont, cbr_cont, cbr_cont_status);
  md << "### Sampled-data control at " << fmt(o.sampled_rate)
     << " Hz (zero-order hold, both controllers)\n\n"
        "A sampled loop turns LBR's boundary layer (a gain rho^2 / ((1 + rho_E) eps_h) inside ||mu|| <= eps_h) "
        "into chattering once that gain times the sample period is large: this is where the paper's \"jitter\" "
        "appears. (CBR itself needs a fast loop: its closed-loop fast mode is near -2000 1/s, and at 1 kHz the "
        "sampled CBR loop diverges.)\n\n";
  sweep_table(samp, cbr_samp, cbr_samp_status);
  // The reading, derived from the verdicts (so it stays true when regenerated).
  auto count = [&](const std::vector<Variant>& vs, const Metrics& cm, int claim, const char* verdict) {
    int k = 0, total = 0;
    for (const auto& v : vs) {
      if (!v.ok) continue;
      ++total;
      k += evaluate_claims(cm, v.m)[static_cast<std::size_t>(claim)].verdict == verdict;
    }
    return std::to_string(k) + " of " + std::to_string(total);
  };
  md << "## Reading\n\n";
  const char* names[] = {"Claim 1 (smaller steady-state error)", "Claim 2 (smoother input)",
                         "Claim 3 (larger initial overshoot)"};
  for (int c = 0; c < 3; ++c) {
    md << "- " << names[c] << ": with the default LBR gains, **" << rep.claims[static_cast<std::size_t>(c)].verdict
       << "**; over the sweep it holds for " << count(cont, cbr_cont, c, "holds")
       << " LBR settings in continuous time and for " << count(samp, cbr_samp, c, "holds") << " at "
       << fmt(o.sampled_rate) << " Hz.\n";
  }
  md << "- Claim 3 is structural: at t = 0 CBR applies about (1 + eps) N (J e + P ed) with J = P = 400 and "
        "eps = 4 to an error of about 2, while LBR's initial input scales with kappa and lambda.\n"
        "- Claims 1 and 2 depend on LBR's gains, which the paper does not give: the tables above show which "
        "settings make each hold or fail.\n";
  rep.markdown = md.str();
  std::error_code ec;
  if (!doc.parent_path().empty()) fs::create_directories(doc.parent_path(), ec);
  write_text_file(o.doc_path, rep.markdown);
  return rep;
}

}  // namespace contrail
