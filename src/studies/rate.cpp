#include "contrail/studies/rate.hpp"

#include <cmath>

#include "contrail/core/error.hpp"
#include "contrail/core/format.hpp"
#include "contrail/simulation/engine.hpp"
#include "contrail/studies/run.hpp"

namespace contrail {

namespace {

/// Steady-state max |e_i| of a run, or NaN if it did not finish.
double steady_error(const Problem& s, const ControllerSpec& spec, double rate, const StudyControl& control,
                    std::string* why) {
  Problem sk = s;
  sk.simulation.control_rate = rate;
  sk.metrics.contraction_stride = 0;
  RunStudyOptions ro;
  ro.record = false;
  ro.control.cancel = control.cancel;
  const ControllerRun r = run_controller(sk, spec, ro);
  if (!r.ok()) {
    if (why) *why = to_string(r.summary.result.status) + " at t = " + format_double(r.summary.result.t_end);
    return std::numeric_limits<double>::quiet_NaN();
  }
  return r.summary.metrics.max_abs_error.maxCoeff();
}

}  // namespace

std::vector<RateResult> find_min_rates(const Problem& s, const RateOptions& o, const StudyControl& control) {
  if (!(o.min_rate > 0.0) || !(o.max_rate > o.min_rate))
    throw_usage("rate: need 0 < --min-rate < --max-rate (got " + format_double(o.min_rate) + ", " +
                format_double(o.max_rate) + ")");
  if (!(o.relative_tol > 0.0)) throw_usage("rate: --rel-tol must be > 0");
  if (!std::isnan(o.tolerance) && !(o.tolerance > 0.0)) throw_usage("rate: --tolerance must be > 0");
  // An engine steps with a fixed step, so a control period must be a whole
  // number of its steps and there is no continuous-time loop to compare with.
  if (s.true_plant_prototype && s.true_plant_prototype->engine())
    throw_usage("rate: the true plant is integrated by " + s.true_plant_prototype->engine()->name() +
                " with a fixed step, which allows only the control periods that are whole numbers of its step; "
                "the rate search needs contrail's own plant (remove plant.engine)");
  std::vector<RateResult> out;
  for (const auto& spec : s.controllers) {
    RateResult r;
    r.controller = spec.name;
    std::string why;
    r.continuous_error = steady_error(s, spec, 0.0, control, &why);
    if (std::isnan(r.continuous_error)) {
      r.failure = "the continuous-time run does not finish: " + why;
      out.push_back(r);
      continue;
    }
    r.tolerance = std::isnan(o.tolerance) ? 2.0 * r.continuous_error : o.tolerance;
    auto pass = [&](double f, std::string* reason) {
      ++r.evaluations;
      const double e = steady_error(s, spec, f, control, reason);
      if (std::isnan(e)) return false;
      if (e > r.tolerance) {
        if (reason) *reason = "steady-state error " + format_double(e) + " > tolerance";
        return false;
      }
      return true;
    };
    std::string reason;
    if (!pass(o.max_rate, &reason)) {
      r.failure = "even " + format_double(o.max_rate) + " Hz fails: " + reason;
      out.push_back(r);
      continue;
    }
    double hi = o.max_rate, lo = o.min_rate;
    if (pass(lo, &reason)) {
      r.found = true;
      r.rate = lo;
      r.failure = "the slowest rate searched passes";
      out.push_back(r);
      continue;
    }
    r.failure = reason;
    while (hi / lo - 1.0 > o.relative_tol) {
      const double mid = std::sqrt(hi * lo);  // bisection on log(rate)
      std::string why_mid;
      if (pass(mid, &why_mid)) {
        hi = mid;
      } else {
        lo = mid;
        r.failure = why_mid;
      }
      if (control.progress) {
        const std::string line = spec.name + ": rate in [" + format_double(lo) + ", " + format_double(hi) + "] Hz";
        StudyProgress p;
        p.study = "rate";
        p.item = spec.name;
        p.done = r.evaluations;
        p.message = line;
        control.report(p);
      }
    }
    r.found = true;
    r.rate = hi;
    r.failing_rate = lo;
    out.push_back(r);
  }
  return out;
}

}  // namespace contrail
