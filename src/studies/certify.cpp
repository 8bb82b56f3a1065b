#include "contrail/studies/certify.hpp"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "contrail/analysis/assumptions.hpp"
#include "contrail/controllers/cbr.hpp"
#include "contrail/core/error.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "contrail/simulation/engine.hpp"
#include "contrail/studies/metric_fit.hpp"
#include "contrail/studies/random.hpp"

namespace contrail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// One sampled point of the region check, as unit draws (scaled per use).
struct RegionDraw {
  double t = 0.0;
  Vec ue, ude;               ///< in [-1, 1]
  std::vector<double> cube;  ///< the uncertainty box's unit coordinates
};

/// Abar + Bbar K at (t, q, qd, u): the matrix whose (17) is
/// Abar_K' M + M Abar_K + beta M (conditions.hpp), with the applied u.
bool paper_matrix(const Problem& pb, ClosedLoop& loop, const Controller& ctrl, double t, CVecRef q, CVecRef qd,
                  CVecRef u, Mat& out) {
  const int n = pb.model->dof();
  Mat dfn_q(n, n), dfn_qd(n, n), dft_q(n, n), dft_qd(n, n), B(n, n);
  pb.nominal->forward_dynamics_derivatives(q, qd, u, dfn_q, dfn_qd);
  if (!loop.plant_jacobian(t, q, qd, u, dft_q, dft_qd, B)) return false;
  Mat dfn(n, 2 * n), dft(n, 2 * n);
  dfn << dfn_q, dfn_qd;
  dft << dft_q, dft_qd;
  const Mat Ninv = pb.nominal->N(q).inverse();
  const Mat Ntinv = B * pb.nominal->R_inv();  // B = N^^-1 R (same R in plant and model)
  Mat K;
  if (!ctrl.incremental_gain(q, qd, u, K)) return false;
  out = paper_closed_loop_matrix(dfn, dft, Ninv, Ntinv, pb.nominal->R(), K);
  return out.allFinite();
}

/// Along-run evaluation for one controller (every `stride` output samples).
class AlongRun final : public Observer {
 public:
  AlongRun(const Problem& pb, const TruePlant& plant, const Reference& ref, const Controller& ctrl,
           const CertifyOptions& o, ControllerCertificate& out)
      : pb_(pb),
        plant_(plant),
        ctrl_(ctrl),
        o_(o),
        out_(out),
        loop_(plant, ref, ctrl),
        inertia_(plant, *pb.nominal, 1) {
    condition_ = o.paper_condition ? ctrl.traits().condition : PaperCondition::kNone;
  }

  void on_sample(const Sample& s) override {
    if (index_++ % std::max(1, o_.stride) != 0) return;
    const int n = plant_.dof();
    Vec x(2 * n);
    x << s.q - s.qr, s.qd - s.qrd;
    Mat A(2 * n, 2 * n);
    if (!loop_.jacobian(s.t, x, A)) return;
    Mat P;
    if (has_condition() && !paper_matrix(pb_, loop_, ctrl_, s.t, s.q, s.qd, s.u, P)) return;
    out_.t.push_back(s.t);
    out_.abscissa.push_back(spectral_abscissa(A));
    acl.push_back(std::move(A));
    if (has_condition()) abar.push_back(std::move(P));
    inertia_.on_sample(s);
  }

  /// (17) for Theorem 1's gain, (22) for Theorem 2's (traits().condition).
  bool has_condition() const { return condition_ == PaperCondition::kDirect || condition_ == PaperCondition::kDual; }
  const InertiaRatioRecorder& inertia() const { return inertia_; }

  std::vector<Mat> acl, abar;

 private:
  const Problem& pb_;
  const TruePlant& plant_;
  const Controller& ctrl_;
  const CertifyOptions& o_;
  ControllerCertificate& out_;
  ClosedLoop loop_;
  InertiaRatioRecorder inertia_;
  PaperCondition condition_ = PaperCondition::kNone;
  long index_ = 0;
};

/// The region's unit draws, the same for every controller and every scale
/// (common random numbers): sample k from its own stream, drawing t, e, de,
/// then the uncertainty box's unit coordinates.
std::vector<RegionDraw> draw_region(const Problem& pb, const CertifyOptions& o, double period, int uncertain) {
  const int n = pb.model->dof();
  std::vector<RegionDraw> region(static_cast<std::size_t>(o.samples));
  for (std::size_t k = 0; k < region.size(); ++k) {
    RegionDraw& p = region[k];
    RandomStream rng(stream_state(o.seed, k));
    p.t = pb.simulation.t0 + period * rng.uniform();
    p.ue.resize(n);
    p.ude.resize(n);
    for (int i = 0; i < n; ++i) p.ue[i] = 2.0 * rng.uniform() - 1.0;
    for (int i = 0; i < n; ++i) p.ude[i] = 2.0 * rng.uniform() - 1.0;
    p.cube.resize(static_cast<std::size_t>(std::max(1, uncertain)));
    for (auto& c : p.cube) c = rng.uniform();
  }
  return region;
}

/// The metric fit of the studies' certify settings. `relative`: to 1e-3 of
/// the spectral bound (the paper's conditions, diagnostics), else to the
/// synthesis's absolute beta_tolerance (the certificate's own metric).
MetricFit fit(const std::vector<Mat>& samples, const CertifyOptions& o, bool relative = false) {
  MetricFitOptions fo;
  fo.synthesis = o.synthesis;
  fo.max_samples = o.synthesis_samples;
  if (relative) {
    fo.relative_tolerance = true;
    fo.synthesis.beta_tolerance = 1e-3;
  }
  return fit_metric(samples, fo);
}

double min_rate_in(const std::vector<Mat>& As, std::size_t from, std::size_t to, const Mat& M) {
  double r = kInf;
  const MetricRate in_M(M);
  for (std::size_t k = from; k < to; ++k) r = std::min(r, in_M.continuous(As[k]));
  return from < to ? r : kNaN;
}

}  // namespace

void validate(const CertifyOptions& o, int n) {
  if (o.metric.size() != 0) check_spd(o.metric, 2 * n, "certify.metric");
  if (o.paper_metric.size() != 0) check_spd(o.paper_metric, 2 * n, "certify.paper_metric");
  if (!std::isfinite(o.paper_beta) || !(o.paper_beta > 0.0))
    throw_usage("certify.beta: must be > 0 (got " + std::to_string(o.paper_beta) + ")");
  if (o.samples < 1) throw_usage("certify.samples: must be >= 1 (got " + std::to_string(o.samples) + ")");
  if (o.stride < 1) throw_usage("certify.stride: must be >= 1");
  for (const auto* b : {&o.e_box, &o.de_box}) {
    const char* key = b == &o.e_box ? "certify.e_box" : "certify.de_box";
    if (b->size() != 0 && b->size() != n)
      throw_usage(std::string(key) + ": has " + std::to_string(b->size()) + " entries (expected " + std::to_string(n) +
                  ")");
    for (Eigen::Index i = 0; i < b->size(); ++i)
      if (!std::isfinite((*b)[i]) || (*b)[i] < 0.0)
        throw_usage(std::string(key) + ": half-widths must be >= 0 (a box with lower > upper)");
  }
  if (!std::isnan(o.period) && !(o.period > 0.0)) throw_usage("certify.period: must be > 0");
  if (!std::isnan(o.disturbance_bound) && !(o.disturbance_bound >= 0.0))
    throw_usage("certify.disturbance_bound: must be >= 0");
  if (!(o.synthesis.max_condition >= 1.0)) throw_usage("certify.max_condition: must be >= 1");
  if (!std::isfinite(o.region_scale) || !(o.region_scale >= 0.0)) throw_usage("certify.region_scale: must be >= 0");
  if (o.synthesis_samples < 2) throw_usage("certify.synthesis_samples: must be >= 2");
  if (!std::isfinite(o.proof.budget_s) || !(o.proof.budget_s > 0.0))
    throw_usage("certify.proof_budget: must be > 0 seconds");
  if (!std::isnan(o.proof.rate) && (!std::isfinite(o.proof.rate) || !(o.proof.rate >= 0.0)))
    throw_usage("certify.proof_rate: must be >= 0");
  if (!(o.proof.rate_fraction > 0.0) || !(o.proof.rate_fraction <= 1.0))
    throw_usage("certify.proof_rate_fraction: must be in (0, 1]");
  if (o.proof.threads < 0) throw_usage("certify.proof_threads: must be >= 0 (0: the hardware's)");
}

double certificate_period(const Problem& pb, const CertifyOptions& o) {
  if (!std::isnan(o.period)) return o.period;
  const auto ref = pb.make_reference();
  const double period = ref->period();
  return std::isfinite(period) ? std::min(period, pb.simulation.horizon) : pb.simulation.horizon;
}

ControllerCertificate certify_controller(const Problem& pb, const ControllerSpec& spec, const CertifyOptions& o,
                                         const StudyControl& control) {
  const int n = pb.model->dof();
  const double period = certificate_period(pb, o);
  const Vec e_box = o.e_box.size() ? o.e_box : Vec::Constant(n, 0.5);
  const Vec de_box = o.de_box.size() ? o.de_box : Vec::Constant(n, 0.5);
  const double s = o.region_scale, ps = o.scale_parameters ? std::min(1.0, s) : 1.0;
  const TruePlant proto = pb.make_true_plant();
  UncertaintySet set;
  if (!pb.uncertainty.empty()) set = UncertaintySet(*pb.model, proto.schedule().at(pb.simulation.t0), pb.uncertainty);
  std::vector<int> declared;
  for (const auto& u : pb.uncertainty) declared.push_back(pb.model->parameter_index(u.name));
  const std::vector<RegionDraw> draws = draw_region(pb, o, period, set.uncertain_count());

  ControllerCertificate cc;
  cc.controller = spec.name;
  cc.type = spec.type;
  const Controller& ctrl = *spec.controller;
  // 1. Along the run.
  const TruePlant plant = pb.make_true_plant();
  const auto ref = pb.make_reference();
  AlongRun along(pb, plant, *ref, ctrl, o, cc);
  SimulationOptions sim = pb.simulation;
  sim.cancel = control.cancel;
  cc.run_status = simulate(plant, *ref, ctrl, pb.q0, pb.dq0, sim, along).status;
  for (std::size_t k = 0; k < cc.abscissa.size(); ++k)
    if (std::isnan(cc.max_spectral_abscissa) || cc.abscissa[k] > cc.max_spectral_abscissa)
      cc.max_spectral_abscissa = cc.abscissa[k], cc.time_of_max_abscissa = cc.t[k];

  // 2. The region's samples: Acl (and Abar_K) at each point.
  RegionResult& rg = cc.region;
  rg.scale = s;
  rg.samples = static_cast<long>(draws.size());
  AssumptionsResult& as = cc.assumptions;
  as.sampled_min_ratio = kInf;
  std::vector<Mat> region_acl, region_abar;
  std::vector<RegionPointReport> points;
  region_acl.reserve(draws.size());
  auto ws = ctrl.make_workspace();
  for (std::size_t k = 0; k < draws.size(); ++k) {
    if (control.cancelled()) throw Error(ErrorKind::kNumerical, "certify: interrupted");
    const RegionDraw& d = draws[k];
    RegionPointReport p;
    p.index = static_cast<long>(k);
    p.t = d.t;
    p.e = s * e_box.cwiseProduct(d.ue);
    p.de = s * de_box.cwiseProduct(d.ude);
    // Declared parameters from the (scaled) set; the others as the true plant has them at t.
    p.theta.resize(proto.schedule().size());
    proto.schedule().eval(d.t, p.theta);
    if (!set.empty()) {
      std::vector<double> cube = d.cube;
      for (auto& c : cube) c = 0.5 + ps * (c - 0.5);
      Vec th(p.theta.size());
      set.point(cube.data(), d.t, th);
      for (int i : declared) p.theta[i] = th[i];
    }
    std::vector<std::unique_ptr<Disturbance>> dist;
    for (const auto& x : proto.disturbances()) dist.push_back(x->clone());
    const TruePlant pk(pb.model, proto.R(), ParameterSchedule::constant(p.theta), std::move(dist));
    ClosedLoop loop(pk, *ref, ctrl, *ws);  // one controller workspace for all samples
    Vec x(2 * n);
    x << p.e, p.de;
    Mat A(2 * n, 2 * n);
    if (!loop.jacobian(d.t, x, A)) {
      ++rg.failed_samples;
      continue;
    }
    Vec qr(n), qrd(n), qrdd(n), u(n);
    ref->eval(d.t, qr, qrd, qrdd);
    const Vec q = qr + p.e, qd = qrd + p.de;
    if (along.has_condition()) {
      ctrl.compute(d.t, q, qd, ReferenceSample{qr, qrd, qrdd}, *ws, u);
      Mat P;
      if (!paper_matrix(pb, loop, ctrl, d.t, q, qd, u, P)) {
        ++rg.failed_samples;
        continue;
      }
      region_abar.push_back(std::move(P));
    }
    const double a = spectral_abscissa(A);
    if (a > rg.max_spectral_abscissa) rg.max_spectral_abscissa = a, rg.abscissa_point = p;
    region_acl.push_back(std::move(A));
    points.push_back(std::move(p));
    // Assumptions 1 and 2 at q = qr(t) + e.
    const double nt = symmetric_norm(pk.inertia(d.t, q)), nn = symmetric_norm(pb.nominal->N(q));
    as.sampled_max_true_norm = std::max(as.sampled_max_true_norm, nt);
    as.sampled_min_ratio = std::min(as.sampled_min_ratio, nt / nn);
    as.sampled_max_ratio = std::max(as.sampled_max_ratio, nt / nn);
  }

  // 3. The closed-loop metric: the user's, or one fitted to region + run.
  const std::size_t T = along.acl.size();
  // The region's samples alone: the run is reported in the same metric but
  // does not limit the region's certificate (its start may lie outside the box).
  const std::vector<Mat>& all = region_acl.empty() ? along.acl : region_acl;
  if (o.metric.size() != 0) {
    cc.metric_source = "user";
    cc.metric = o.metric;
  } else if (o.synthesize && !all.empty()) {
    const MetricFit f = fit(all, o);
    SynthesisReport sr;
    sr.result = f.synthesis;
    sr.samples = static_cast<long>(all.size());
    sr.subset_size = f.subset_size;
    sr.rounds = f.rounds;
    sr.min_rate = f.min_rate;
    if (f.has_metric()) {
      cc.metric_source = "synthesised";
      cc.metric = f.synthesis.M;
    }
    cc.synthesis = std::move(sr);
  }
  if (cc.metric.size() == 0) {
    cc.metric_source = "identity";
    cc.metric = Mat::Identity(2 * n, 2 * n);
  }
  const MetricRate in_M(cc.metric);
  for (std::size_t k = 0; k < T; ++k) {
    cc.rate.push_back(in_M.continuous(along.acl[k]));
    if (std::isnan(cc.min_rate) || cc.rate[k] < cc.min_rate) cc.min_rate = cc.rate[k], cc.time_of_min = cc.t[k];
  }
  for (std::size_t k = 0; k < region_acl.size(); ++k) {
    const double r = in_M.continuous(region_acl[k]);
    if (r < rg.worst_rate) rg.worst_rate = r, rg.worst = points[k];
  }
  if (cc.synthesis) {
    SynthesisReport& sr = *cc.synthesis;
    sr.along_run_min_rate = cc.min_rate;
    if (sr.min_rate > 0.0 && !std::isnan(o.disturbance_bound))
      sr.tube_radius = error_tube_radius(sr.result.condition_number, sr.min_rate, o.disturbance_bound);
  }

  // 3b. The proof over the region, in the certificate's metric.
  if (o.proof.enabled) {
    if (rg.contracting()) {
      const double beta = std::isnan(o.proof.rate) ? o.proof.rate_fraction * rg.worst_rate : o.proof.rate;
      cc.proof = prove_contraction(pb, spec, o, cc.metric, beta, control);
    } else {
      ProofResult pr;
      pr.status = "not_attempted";
      pr.message = "the sampled region check found no contracting metric to prove";
      cc.proof = std::move(pr);
    }
  }

  // 4. The paper's condition with a metric that can satisfy it.
  if (along.has_condition()) {
    PaperConditionResult pc;
    const ControllerTraits traits = ctrl.traits();
    pc.theorem = traits.condition == PaperCondition::kDirect ? 1 : 2;
    std::vector<Mat> abars = region_abar;
    abars.insert(abars.end(), along.abar.begin(), along.abar.end());
    const std::size_t RA = region_abar.size();
    auto best = [&](const Mat& M, bool dual, ConditionMetric& cm) {
      // (17) holds with M at beta iff beta <= rate of Abar_K in M; (22) with
      // W iff beta <= rate of Abar_K in W^-1 (multiply (22) by W^-1 on both sides).
      const Mat Mr = dual ? Mat(M.inverse()) : M;
      cm.best_beta_region = min_rate_in(abars, 0, RA, Mr);
      cm.best_beta_along_run = min_rate_in(abars, RA, abars.size(), Mr);
    };
    // A metric fitted to `samples` (their transposes for (22): A W + W A' +
    // beta W <= 0 is the LMI of A' in W), with its best betas.
    auto fitted = [&](const std::vector<Mat>& samples, bool dual, const char* source) {
      std::optional<ConditionMetric> cm;
      std::vector<Mat> tr;
      if (dual)
        for (const Mat& A : samples) tr.push_back(A.transpose());
      const MetricFit f = fit(dual ? tr : samples, o, true);
      if (!f.has_metric()) return cm;
      cm.emplace();
      cm->source = source;
      cm->metric = f.synthesis.M;
      best(cm->metric, dual, *cm);
      return cm;
    };
    if (pc.theorem == 1) {
      std::optional<ConditionMetric> cm;
      if (o.paper_metric.size() == 0 && o.synthesize && !abars.empty()) cm = fitted(abars, false, "synthesised");
      if (cm) {
        pc.used = *cm;
      } else {
        pc.used.source = o.paper_metric.size() != 0 ? "user" : "identity";
        pc.used.metric = o.paper_metric.size() != 0 ? o.paper_metric : Mat(Mat::Identity(2 * n, 2 * n));
        best(pc.used.metric, false, pc.used);
      }
    } else {
      pc.used.source = "controller";
      pc.used.metric = traits.dual_metric;
      best(pc.used.metric, true, pc.used);
      if (o.synthesize && !abars.empty()) pc.synthesised = fitted(abars, true, "synthesised");
    }
    // The condition along the run alone, with a metric fitted to it.
    if (o.synthesize && !along.abar.empty() && o.paper_metric.size() == 0) {
      pc.along_run_metric = fitted(along.abar, pc.theorem == 2, "synthesised on the run");
      if (pc.along_run_metric) pc.along_run_metric->best_beta_region = kNaN;
    }
    auto max_abscissa = [](const std::vector<Mat>& As, std::size_t from, std::size_t to) {
      double a = kNaN;
      for (std::size_t k = from; k < to; ++k)
        a = std::isnan(a) ? spectral_abscissa(As[k]) : std::max(a, spectral_abscissa(As[k]));
      return a;
    };
    pc.region_max_spectral_abscissa = max_abscissa(abars, 0, RA);
    pc.run_max_spectral_abscissa = max_abscissa(abars, RA, abars.size());
    pc.metric = pc.used.metric;
    const double b_all = std::isnan(pc.used.best_beta_region)
                             ? pc.used.best_beta_along_run
                             : std::min(pc.used.best_beta_region, pc.used.best_beta_along_run);
    if (pc.theorem == 1) {
      pc.beta = pc.used.source == "user" ? o.paper_beta : b_all;
    } else {
      pc.beta = traits.dual_beta;
    }
    pc.max_lambda = -kInf;
    for (std::size_t k = 0; k < along.abar.size(); ++k) {
      const Mat& A = along.abar[k];
      const Mat& M = pc.metric;
      const Mat S =
          pc.theorem == 1 ? Mat(A.transpose() * M + M * A + pc.beta * M) : Mat(M * A.transpose() + A * M + pc.beta * M);
      const double lm = symmetric_lambda_max(S), sc = schur_condition(S);
      cc.condition.push_back(lm);
      cc.schur.push_back(sc);
      pc.max_lambda = std::max(pc.max_lambda, lm);
      if (std::isnan(pc.first_nonnegative_time) && lm >= 0.0) pc.first_nonnegative_time = cc.t[k];
      if (!std::isnan(sc))
        pc.schur_complement_max = std::isnan(pc.schur_complement_max) ? sc : std::max(pc.schur_complement_max, sc);
    }
    cc.paper_condition = std::move(pc);
  }

  // 5. Assumptions.
  as.eps = ctrl.traits().eps;
  as.xi = o.xi;
  const auto& inr = along.inertia();
  as.run_max_true_norm = inr.max_true_norm();
  as.run_min_ratio = inr.min_ratio();
  as.run_max_ratio = inr.max_ratio();
  as.sampled = rg.samples - rg.failed_samples;
  if (!std::isnan(o.xi)) as.assumption1_holds = std::max(as.sampled_max_true_norm, as.run_max_true_norm) <= o.xi;
  if (!std::isnan(as.eps))
    as.assumption2_holds = std::max(as.sampled_max_ratio, as.run_max_ratio) <= as.eps &&
                           std::min(as.sampled_min_ratio, as.run_min_ratio) >= 1.0 / as.eps;
  return cc;
}

Certificate certify_problem(const Problem& pb, const CertifyOptions& o, const StudyControl& control) {
  const int n = pb.model->dof();
  validate(o, n);
  const auto start = std::chrono::steady_clock::now();
  Certificate cert;
  cert.problem = pb.name;
  cert.options = o;
  cert.e_box = o.e_box.size() ? o.e_box : Vec::Constant(n, 0.5);
  cert.de_box = o.de_box.size() ? o.de_box : Vec::Constant(n, 0.5);
  cert.period = certificate_period(pb, o);
  if (pb.true_plant_prototype && pb.true_plant_prototype->engine())
    cert.plant_engine = pb.true_plant_prototype->engine()->describe();
  long done = 0;
  for (const auto& spec : pb.controllers) {
    cert.controllers.push_back(certify_controller(pb, spec, o, control));
    if (!cert.controllers.back().region.contracting()) cert.all_sampled_regions_contracting = false;
    StudyProgress prog;
    prog.study = "certify";
    prog.item = spec.name;
    prog.done = ++done;
    prog.total = static_cast<long>(pb.controllers.size());
    prog.fraction = static_cast<double>(prog.done) / static_cast<double>(prog.total);
    prog.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    control.report(prog);
  }
  cert.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return cert;
}

namespace {

/// The largest proven scale at or below rs.scale (find_certified_region()).
void prove_largest(const Problem& pb, const ControllerSpec& spec, const CertifyOptions& o_in,
                   const RegionSearchOptions& search, const StudyControl& control, RegionSearchResult& rs) {
  CertifyOptions o = o_in;
  o.paper_condition = false;
  int tries = 0;
  auto attempt = [&](double scale) {
    ++tries;
    o.region_scale = scale;
    ControllerCertificate cc = certify_controller(pb, spec, o, control);
    RegionSearchStep st;
    st.scale = scale;
    st.certified = cc.proof && cc.proof->proven();
    st.rate = cc.proof ? cc.proof->beta : kNaN;
    rs.proof_steps.push_back(st);
    if (st.certified && scale >= rs.proven_scale) rs.proven_scale = scale, rs.proven_certificate = std::move(cc);
    if (!st.certified && (std::isnan(rs.proof_failed_scale) || scale < rs.proof_failed_scale))
      rs.proof_failed_scale = scale;
    const bool unsupported = !st.certified && cc.proof && cc.proof->status == "unsupported";
    return std::make_pair(st.certified, unsupported);
  };
  double lo = 0.0, hi = rs.scale;
  auto [ok, unsupported] = attempt(hi);
  if (ok || unsupported) return;
  while (tries < search.max_proof_steps) {  // halve until a proof passes
    const double next = 0.5 * hi;
    if (attempt(next).first) {
      lo = next;
      break;
    }
    hi = next;
  }
  while (lo > 0.0 && tries < search.max_proof_steps && hi - lo > search.tolerance * hi) {
    const double mid = 0.5 * (lo + hi);
    if (attempt(mid).first)
      lo = mid;
    else
      hi = mid;
  }
}

}  // namespace

std::vector<RegionSearchResult> find_certified_region(const Problem& pb, const CertifyOptions& o_in,
                                                      const RegionSearchOptions& search, const StudyControl& control) {
  validate(o_in, pb.model->dof());
  if (!(search.max_scale > 0.0) || !(search.tolerance > 0.0) || search.max_steps < 2)
    throw_usage("find-region: max_scale and tolerance must be > 0, max_steps >= 2");
  const double top = o_in.scale_parameters ? std::min(1.0, search.max_scale) : search.max_scale;
  const auto start = std::chrono::steady_clock::now();
  std::vector<RegionSearchResult> out;
  long done = 0;
  for (const auto& spec : pb.controllers) {
    RegionSearchResult rs;
    rs.controller = spec.name;
    CertifyOptions o = o_in;
    o.paper_condition = false;
    o.proof.enabled = false;  // proved once, at the scale found (below)
    auto attempt = [&](double scale) {
      o.region_scale = scale;
      ControllerCertificate cc = certify_controller(pb, spec, o, control);
      RegionSearchStep st;
      st.scale = scale;
      st.certified = cc.certified();
      st.rate = cc.region.worst_rate;
      rs.steps.push_back(st);
      if (st.certified && scale >= rs.scale) rs.scale = scale, rs.certificate = std::move(cc);
      if (!st.certified && (std::isnan(rs.failed_scale) || scale < rs.failed_scale)) rs.failed_scale = scale;
      StudyProgress prog;
      prog.study = "find-region";
      prog.item = spec.name;
      prog.done = ++done;
      char line[160];
      std::snprintf(line, sizeof line, "%s: region scale %.4g %s (rate %.4g)", spec.name.c_str(), scale,
                    st.certified ? "certified" : "not certified", st.rate);
      prog.message = line;
      prog.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      control.report(prog);
      return st.certified;
    };
    // Bracket: up from 1 by doubling, or down from 1 by halving.
    double lo = 0.0, hi = kNaN;
    double sc = std::min(1.0, top);
    int steps = 0;
    if (attempt(sc)) {
      lo = sc;
      while (steps + 1 < search.max_steps && lo < top) {
        const double next = std::min(top, 2.0 * lo);
        ++steps;
        if (attempt(next))
          lo = next;
        else {
          hi = next;
          break;
        }
      }
    } else {
      hi = sc;
      while (steps + 1 < search.max_steps) {
        const double next = 0.5 * hi;
        ++steps;
        if (attempt(next)) {
          lo = next;
          break;
        }
        hi = next;
        if (hi < search.tolerance * sc) break;
      }
    }
    // Bisection inside [lo, hi].
    while (!std::isnan(hi) && lo > 0.0 && steps + 1 < search.max_steps && hi - lo > search.tolerance * hi) {
      const double mid = 0.5 * (lo + hi);
      ++steps;
      if (attempt(mid))
        lo = mid;
      else
        hi = mid;
    }
    if (o_in.proof.enabled && rs.certificate) prove_largest(pb, spec, o_in, search, control, rs);
    out.push_back(std::move(rs));
  }
  return out;
}

}  // namespace contrail
