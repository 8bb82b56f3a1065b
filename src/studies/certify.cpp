#include "contrail/studies/certify.hpp"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>

#include "contrail/analysis/assumptions.hpp"
#include "contrail/controllers/cbr.hpp"
#include "contrail/core/error.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "contrail/studies/random.hpp"

namespace contrail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// One sampled point of the region check.
struct RegionPoint {
  double t = 0.0;
  Vec e, de, theta;
};

/// Along-run evaluation for one controller (every `stride` output samples).
class AlongRun final : public Observer {
 public:
  AlongRun(const Problem& pb, const TruePlant& plant, const Reference& ref, const Controller& ctrl,
           const CertifyOptions& o, const Mat& paper_metric, ControllerCertificate& out)
      : pb_(pb),
        plant_(plant),
        ctrl_(ctrl),
        o_(o),
        paper_metric_(paper_metric),
        out_(out),
        loop_(plant, ref, ctrl),
        inertia_(plant, *pb.nominal, 1) {
    const ControllerTraits traits = ctrl.traits();
    condition_ = traits.condition;
    dual_metric_ = traits.dual_metric;
    dual_beta_ = traits.dual_beta;
  }

  void on_sample(const Sample& s) override {
    if (index_++ % std::max(1, o_.stride) != 0) return;
    const int n = plant_.dof();
    Vec x(2 * n);
    x << s.q - s.qr, s.qd - s.qrd;
    Mat A(2 * n, 2 * n);
    if (!loop_.jacobian(s.t, x, A)) return;
    out_.t.push_back(s.t);
    acl.push_back(A);
    out_.rate.push_back(contraction_rate(A, o_.metric));
    inertia_.on_sample(s);
    if (has_condition()) {
      // (17)/(22) at the applied input u.
      Mat dfn_q(n, n), dfn_qd(n, n), dft_q(n, n), dft_qd(n, n), B(n, n);
      pb_.nominal->forward_dynamics_derivatives(s.q, s.qd, s.u, dfn_q, dfn_qd);
      loop_.plant_jacobian(s.t, s.q, s.qd, s.u, dft_q, dft_qd, B);
      Mat dfn(n, 2 * n), dft(n, 2 * n);
      dfn << dfn_q, dfn_qd;
      dft << dft_q, dft_qd;
      const Mat Ninv = pb_.nominal->N(s.q).inverse();
      const Mat Ntinv = B * pb_.nominal->R_inv();  // B = N^^-1 R (same R in plant and model)
      Mat S, K;
      ctrl_.incremental_gain(s.q, s.qd, s.u, K);
      if (condition_ == PaperCondition::kDirect) {
        S = paper_condition_matrix(dfn, dft, Ninv, Ntinv, pb_.nominal->R(), K, paper_metric_, o_.paper_beta);
      } else {
        S = paper_dual_condition_matrix(dfn, dft, Ninv, Ntinv, pb_.nominal->R(), K, dual_metric_, dual_beta_);
      }
      out_.condition.push_back(symmetric_lambda_max(S));
      out_.schur.push_back(schur_condition(S));
    }
  }

  /// (17) for Theorem 1's gain, (22) for Theorem 2's (traits().condition).
  bool has_condition() const { return condition_ == PaperCondition::kDirect || condition_ == PaperCondition::kDual; }
  int theorem() const { return condition_ == PaperCondition::kDirect ? 1 : 2; }
  const Mat& dual_metric() const { return dual_metric_; }
  double dual_beta() const { return dual_beta_; }
  const InertiaRatioRecorder& inertia() const { return inertia_; }

  std::vector<Mat> acl;

 private:
  const Problem& pb_;
  const TruePlant& plant_;
  const Controller& ctrl_;
  const CertifyOptions& o_;
  const Mat& paper_metric_;
  ControllerCertificate& out_;
  ClosedLoop loop_;
  InertiaRatioRecorder inertia_;
  PaperCondition condition_ = PaperCondition::kNone;
  Mat dual_metric_;
  double dual_beta_ = kNaN;
  long index_ = 0;
};

/// The region's samples, the same for every controller (common random
/// numbers): sample k from its own stream, drawing t, e, de, then the
/// uncertainty box's unit coordinates.
std::vector<RegionPoint> draw_region(const Problem& pb, const CertifyOptions& o, const Certificate& cert,
                                     const TruePlant& proto, const UncertaintySet& set) {
  const int n = pb.model->dof();
  std::vector<RegionPoint> region(static_cast<std::size_t>(o.samples));
  std::vector<double> cube(static_cast<std::size_t>(std::max(1, set.uncertain_count())));
  std::vector<int> declared;
  for (const auto& u : pb.uncertainty) declared.push_back(pb.model->parameter_index(u.name));
  for (std::size_t k = 0; k < region.size(); ++k) {
    RegionPoint& p = region[k];
    RandomStream rng(stream_state(o.seed, k));
    p.t = pb.simulation.t0 + cert.period * rng.uniform();
    p.e.resize(n);
    p.de.resize(n);
    for (int i = 0; i < n; ++i) p.e[i] = cert.e_box[i] * (2.0 * rng.uniform() - 1.0);
    for (int i = 0; i < n; ++i) p.de[i] = cert.de_box[i] * (2.0 * rng.uniform() - 1.0);
    for (auto& c : cube) c = rng.uniform();
    p.theta.resize(proto.schedule().size());
    // Declared parameters from the set; the others as the true plant has them at t.
    proto.schedule().eval(p.t, p.theta);
    if (!set.empty()) {
      Vec th(p.theta.size());
      set.point(cube.data(), p.t, th);
      for (int i : declared) p.theta[i] = th[i];
    }
  }
  return region;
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
}

double certificate_period(const Problem& pb, const CertifyOptions& o) {
  if (!std::isnan(o.period)) return o.period;
  const auto ref = pb.make_reference();
  const double period = ref->period();
  return std::isfinite(period) ? std::min(period, pb.simulation.horizon) : pb.simulation.horizon;
}

Certificate certify_problem(const Problem& pb, const CertifyOptions& o, const StudyControl& control) {
  const int n = pb.model->dof();
  validate(o, n);
  const auto start = std::chrono::steady_clock::now();
  Certificate cert;
  cert.problem = pb.name;
  cert.options = o;
  cert.metric = o.metric.size() ? o.metric : Mat::Identity(2 * n, 2 * n);
  cert.paper_metric = o.paper_metric.size() ? o.paper_metric : Mat::Identity(2 * n, 2 * n);
  cert.e_box = o.e_box.size() ? o.e_box : Vec::Constant(n, 0.5);
  cert.de_box = o.de_box.size() ? o.de_box : Vec::Constant(n, 0.5);
  cert.period = certificate_period(pb, o);

  // The uncertainty set to sample (undeclared parameters at the true plant's
  // value at t0; with no declaration at all, the true plant itself).
  const TruePlant proto = pb.make_true_plant();
  UncertaintySet set;
  if (!pb.uncertainty.empty()) set = UncertaintySet(*pb.model, proto.schedule().at(pb.simulation.t0), pb.uncertainty);
  const std::vector<RegionPoint> region = draw_region(pb, o, cert, proto, set);

  long done = 0;
  for (const auto& spec : pb.controllers) {
    ControllerCertificate cc;
    cc.controller = spec.name;
    cc.type = spec.type;
    // 1-3. Along the run.
    const TruePlant plant = pb.make_true_plant();
    const auto ref = pb.make_reference();
    AlongRun along(pb, plant, *ref, *spec.controller, o, cert.paper_metric, cc);
    SimulationOptions sim = pb.simulation;
    sim.cancel = control.cancel;
    cc.run_status = simulate(plant, *ref, *spec.controller, pb.q0, pb.dq0, sim, along).status;
    for (std::size_t k = 0; k < cc.rate.size(); ++k)
      if (std::isnan(cc.min_rate) || cc.rate[k] < cc.min_rate) cc.min_rate = cc.rate[k], cc.time_of_min = cc.t[k];
    if (along.has_condition()) {
      PaperConditionResult pc;
      pc.theorem = along.theorem();
      pc.metric = pc.theorem == 1 ? cert.paper_metric : along.dual_metric();
      pc.beta = pc.theorem == 1 ? o.paper_beta : along.dual_beta();
      pc.max_lambda = -std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < cc.condition.size(); ++k) {
        pc.max_lambda = std::max(pc.max_lambda, cc.condition[k]);
        if (std::isnan(pc.first_nonnegative_time) && cc.condition[k] >= 0.0) pc.first_nonnegative_time = cc.t[k];
        if (!std::isnan(cc.schur[k]))
          pc.schur_complement_max =
              std::isnan(pc.schur_complement_max) ? cc.schur[k] : std::max(pc.schur_complement_max, cc.schur[k]);
      }
      cc.paper_condition = pc;
    }
    // 4. Region check (and the Acl samples for the synthesis).
    std::vector<Mat> As;
    As.reserve(region.size());
    RegionResult& rg = cc.region;
    rg.samples = static_cast<long>(region.size());
    std::size_t worst_k = 0;
    AssumptionsResult& as = cc.assumptions;
    as.sampled_min_ratio = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < region.size(); ++k) {
      if (control.cancelled()) throw Error(ErrorKind::kNumerical, "certify: interrupted");
      const RegionPoint& p = region[k];
      std::vector<std::unique_ptr<Disturbance>> dist;
      for (const auto& d : proto.disturbances()) dist.push_back(d->clone());
      const TruePlant pk(pb.model, proto.R(), ParameterSchedule::constant(p.theta), std::move(dist));
      ClosedLoop loop(pk, *ref, *spec.controller);
      Vec x(2 * n);
      x << p.e, p.de;
      Mat A(2 * n, 2 * n);
      if (!loop.jacobian(p.t, x, A)) {
        ++rg.failed_samples;
        continue;
      }
      As.push_back(A);
      const double r = contraction_rate(A, o.metric);
      if (r < rg.worst_rate) rg.worst_rate = r, worst_k = k;
      // Assumptions 1 and 2 at q = qr(t) + e.
      Vec qr(n), qrd(n), qrdd(n);
      ref->eval(p.t, qr, qrd, qrdd);
      const Vec q = qr + p.e;
      const double nt = symmetric_norm(pk.inertia(p.t, q)), nn = symmetric_norm(pb.nominal->N(q));
      as.sampled_max_true_norm = std::max(as.sampled_max_true_norm, nt);
      as.sampled_min_ratio = std::min(as.sampled_min_ratio, nt / nn);
      as.sampled_max_ratio = std::max(as.sampled_max_ratio, nt / nn);
    }
    const RegionPoint& wp = region[worst_k];
    rg.worst_index = static_cast<long>(worst_k);
    rg.worst_t = wp.t;
    rg.worst_e = wp.e;
    rg.worst_de = wp.de;
    rg.worst_theta = wp.theta;
    if (!rg.contracting()) cert.all_sampled_regions_contracting = false;
    as.eps = spec.controller->traits().eps;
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
    // 5. Metric synthesis over the region's samples.
    if (o.synthesize && !As.empty()) {
      SynthesisReport sr;
      sr.result = synthesize_metric(As, o.synthesis);
      sr.samples = static_cast<long>(As.size());
      if (sr.result.status == SynthesisStatus::kOk) {
        if (!std::isnan(o.disturbance_bound))
          sr.tube_radius = error_tube_radius(sr.result.condition_number, sr.result.beta, o.disturbance_bound);
        for (const Mat& A : along.acl) {  // the rate along the run in the synthesised metric
          const double r = contraction_rate(A, sr.result.M);
          if (std::isnan(sr.along_run_min_rate) || r < sr.along_run_min_rate) sr.along_run_min_rate = r;
        }
      }
      cc.synthesis = std::move(sr);
    }
    cert.controllers.push_back(std::move(cc));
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

}  // namespace contrail
