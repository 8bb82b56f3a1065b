#include "contrail/studies/reproduce.hpp"

#include <cmath>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/core/format.hpp"
#include "contrail/studies/run.hpp"

namespace contrail {

namespace {

double rms_norm(const Metrics& m) { return std::sqrt(m.rms_error.squaredNorm()); }
double tv_sum(const Metrics& m) { return m.total_variation_input.sum(); }
double peak(const Metrics& m) { return m.peak_abs_input.maxCoeff(); }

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

GainSweep sweep_lbr_gains(const Problem& problem, const std::string& cbr_name, double rate,
                          const std::vector<double>& lambdas, const std::vector<double>& eps_hs,
                          const LbrFactory& make_lbr, const StudyControl& control) {
  const ControllerSpec* cbr = problem.find_controller(cbr_name);
  if (!cbr) throw_usage("reproduce: the problem has no controller named '" + cbr_name + "'");
  Problem p = problem;
  p.simulation.control_rate = rate;
  RunStudyOptions quiet;
  quiet.record = false;
  quiet.control.cancel = control.cancel;
  GainSweep out;
  out.rate = rate;
  {
    const ControllerRun r = run_controller(p, *cbr, quiet);
    out.cbr = r.summary.metrics;
    out.cbr_status = r.summary.result.status;
  }
  long done = 0;
  for (double lam : lambdas) {
    for (double eh : eps_hs) {
      ControllerSpec spec;
      spec.name = "lbr";
      spec.type = "lbr";
      spec.controller = make_lbr(lam, eh);
      const ControllerRun r = run_controller(p, spec, quiet);
      out.lbr.push_back({lam, eh, r.summary.result.status, r.summary.metrics});
      std::ostringstream line;
      line << "sweep: rate " << (rate > 0 ? format_double(rate) + " Hz" : "continuous") << ", lambda " << lam
           << ", eps_h " << eh << ": " << to_string(r.summary.result.status);
      const std::string text = line.str();
      StudyProgress prog;
      prog.study = "reproduce";
      prog.done = ++done;
      prog.total = static_cast<long>(lambdas.size() * eps_hs.size());
      prog.fraction = static_cast<double>(prog.done) / static_cast<double>(prog.total);
      prog.message = text;
      control.report(prog);
    }
  }
  return out;
}

}  // namespace contrail
