#pragma once
/// @file
/// The reproduce study's measurements: the verdicts of the paper's three
/// claims (Section V) from two runs' metrics, and a sweep of LBR's gains that
/// shows what the claims depend on. io/reproduce.hpp runs the comparison on
/// the paper's scenario and writes the report.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "contrail/studies/control.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail {

/// One verdict of the paper's claims, with the numbers behind it.
struct ClaimResult {
  std::string claim, measure;
  double cbr = 0.0, lbr = 0.0;
  std::string verdict;  ///< "holds", "fails" or "no measurable difference"
};

/// The verdicts of the three claims from two runs' metrics:
/// 1. steady-state error: RMS of norm(e) over [t_a, T], CBR < LBR;
/// 2. smoothness: total variation of u over [t_a, T] (summed over the
///    inputs), LBR > 1.05 CBR holds, within 5% "no measurable difference";
/// 3. initial overshoot: peak |u_i| over the run, CBR > LBR.
std::vector<ClaimResult> evaluate_claims(const Metrics& cbr, const Metrics& lbr);

/// One LBR setting of a sweep and its run.
struct GainVariant {
  double lambda = 0.0, eps_h = 0.0;
  RunStatus status = RunStatus::kOk;
  Metrics metrics;
  bool ok() const { return status == RunStatus::kOk; }
};

/// A sweep at one control rate: CBR's run and one LBR run per (lambda, eps_h).
struct GainSweep {
  double rate = 0.0;  ///< [Hz]; 0: continuous control
  RunStatus cbr_status = RunStatus::kOk;
  Metrics cbr;
  std::vector<GainVariant> lbr;  ///< lambda-major order
};

/// Builds LBR with the given lambda and eps_h, every other setting as in the problem's.
using LbrFactory = std::function<std::shared_ptr<const Controller>(double lambda, double eps_h)>;

/// Runs controller `cbr_name` of the problem and `make_lbr(lambda, eps_h)` for
/// every lambda x eps_h, at control rate `rate` (zero-order hold; 0:
/// continuous). Throws a usage Error when the problem has no controller
/// `cbr_name`. Progress: a message per LBR run.
GainSweep sweep_lbr_gains(const Problem& problem, const std::string& cbr_name, double rate,
                          const std::vector<double>& lambdas, const std::vector<double>& eps_hs,
                          const LbrFactory& make_lbr, const StudyControl& control = {});

}  // namespace contrail
