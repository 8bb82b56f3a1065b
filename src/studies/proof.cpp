#include "contrail/studies/proof.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <thread>

#include "contrail/models/uncertainty.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "contrail/simulation/interval_closed_loop.hpp"
#include "contrail/studies/certify.hpp"
#include "core/small_spd.hpp"

namespace contrail {

namespace {

/// True when -S is certainly positive definite: Cholesky of -S - delta I with
/// delta = 1e-12 ||S||_F succeeds (the computed factor is exact for a
/// perturbation of norm below delta: Cholesky's backward error for n << 10^3).
bool certainly_negative_definite(const Mat& S) {
  const Eigen::Index m = S.rows();
  const double delta = 1e-12 * S.norm() + 1e-300;
  Mat L = -S;
  for (Eigen::Index j = 0; j < m; ++j) L(j, j) -= delta;
  return detail::small_cholesky(L, /*nan_fails=*/true);
}

}  // namespace

bool interval_metric_test(const IMat& A, const Mat& M, double beta, double* worst) {
  // Q(A) = A' M + M A + beta M is affine in A and lambda_max is convex, so over
  // the box of the widest entries (at most kVertexEntries) the maximum of
  // lambda_max(Q) is at a vertex; the other entries' spread is bounded by
  // the spectral radius of their radius matrix (Weyl).
  constexpr int kVertexEntries = 8;
  const Eigen::Index m = A.rows();
  struct Entry {
    Eigen::Index i, j;
    double r;
  };
  std::vector<Entry> wide;
  Mat Amid(m, m), Ar(m, m);
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index i = 0; i < m; ++i) {
      if (!A(i, j).is_finite()) {
        if (worst) *worst = std::numeric_limits<double>::infinity();
        return false;
      }
      Amid(i, j) = A(i, j).mid();
      Ar(i, j) = A(i, j).rad();
      if (Ar(i, j) > 0.0) wide.push_back({i, j, Ar(i, j)});
    }
  std::sort(wide.begin(), wide.end(), [](const Entry& a, const Entry& b) { return a.r > b.r; });
  if (wide.size() > static_cast<std::size_t>(kVertexEntries)) wide.resize(kVertexEntries);
  for (const Entry& w : wide) Ar(w.i, w.j) = 0.0;  // the rest's radius only
  // The rest's radius matrix |M| Ar + Ar' |M| (entrywise bound of Q's spread),
  // and its spectral radius (plus the floating-point margins below).
  const Mat Ma = M.cwiseAbs();
  const Mat Qrest = Ar.transpose() * Ma + Ma * Ar;
  Eigen::SelfAdjointEigenSolver<Mat> er(0.5 * (Qrest + Qrest.transpose()), Eigen::EigenvaluesOnly);
  const double rest = std::max(0.0, er.eigenvalues().maxCoeff()) * (1.0 + 1e-12);
  // Q at the low corner of the wide entries, and the step of each entry's
  // flip (G = E' M + M E for E = 2 r at (i, j)); vertices in Gray-code order.
  Mat Ac = Amid;
  for (const Entry& w : wide) Ac(w.i, w.j) = A(w.i, w.j).lo;
  Mat Q = Ac.transpose() * M + M * Ac + beta * M;
  Q = 0.5 * (Q + Q.transpose());
  std::vector<Mat> G;
  double scale = Q.norm();
  for (const Entry& w : wide) {
    Mat E = Mat::Zero(m, m);
    E(w.i, w.j) = A(w.i, w.j).hi - A(w.i, w.j).lo;
    Mat g = E.transpose() * M + M * E;
    scale += g.norm();
    G.push_back(0.5 * (g + g.transpose()));
  }
  // Rounding of the products and of up to 2^8 Gray-code updates: below
  // 1e-11 of the matrices' norms; the rest's bound and that margin shift every vertex.
  const double shift = rest + 1e-11 * scale + 1e-300;
  std::vector<int> sign(wide.size(), 0);
  const long vertices = 1L << wide.size();
  double w_max = -std::numeric_limits<double>::infinity();
  Mat S(m, m);
  for (long v = 0; v < vertices; ++v) {
    if (v > 0) {  // flip the entry of the lowest set bit of v (Gray code)
      int b = 0;
      while (!((v >> b) & 1)) ++b;
      Q += (sign[static_cast<std::size_t>(b)] ? -1.0 : 1.0) * G[static_cast<std::size_t>(b)];
      sign[static_cast<std::size_t>(b)] ^= 1;
    }
    S = Q;
    for (Eigen::Index i = 0; i < m; ++i) S(i, i) += shift;
    if (worst) {
      Eigen::SelfAdjointEigenSolver<Mat> es(S, Eigen::EigenvaluesOnly);
      w_max = std::max(w_max, es.eigenvalues().maxCoeff());
    } else if (!certainly_negative_definite(S)) {
      return false;
    }
  }
  if (worst) {
    *worst = w_max;  // the eigensolver's own backward error: 1e-12 of the norms
    return w_max + 1e-12 * scale < 0.0;
  }
  return true;
}

namespace {

using Clock = std::chrono::steady_clock;

/// A box in the proof's own coordinates: dimension 0 is t, 1..n e, n+1..2n
/// ed, then the uncertainty set's unit coordinates.
struct Box {
  std::vector<Interval> x;
  int depth = 0;
};

/// What each worker holds: its own copies of everything that is not thread-safe.
struct Worker {
  Worker(const Problem& pb, const ControllerSpec& spec, const UncertaintySet& set)
      : plant(pb.make_true_plant()), ref(pb.make_reference()), set(set), loop(plant, *ref, *spec.controller) {}
  TruePlant plant;
  std::unique_ptr<Reference> ref;
  UncertaintySet set;
  IntervalClosedLoop loop;
};

}  // namespace

ProofResult prove_contraction(const Problem& pb, const ControllerSpec& spec, const CertifyOptions& o, const Mat& M,
                              double beta, const StudyControl& control) {
  const auto start = Clock::now();
  const int n = pb.model->dof();
  ProofResult res;
  res.beta = beta;
  res.metric = M;
  res.budget_s = o.proof.budget_s;
  if (M.rows() != 2 * n || M.cols() != 2 * n || !(beta >= 0.0) || !std::isfinite(beta)) {
    res.status = "not_attempted";
    res.message = "no metric and rate to prove";
    return res;
  }
  const TruePlant proto = pb.make_true_plant();
  const auto ref0 = pb.make_reference();
  const std::string missing = interval_extension_missing(proto, *ref0, *spec.controller, pb.simulation.t0);
  if (!missing.empty()) {
    res.status = "unsupported";
    res.message = missing;
    return res;
  }
  UncertaintySet set;
  if (!pb.uncertainty.empty()) set = UncertaintySet(*pb.model, proto.schedule().at(pb.simulation.t0), pb.uncertainty);
  std::vector<int> declared;
  for (const auto& u : pb.uncertainty) declared.push_back(pb.model->parameter_index(u.name));
  const int U = set.uncertain_count();
  const double period = certificate_period(pb, o);
  const Vec e_box = o.e_box.size() ? o.e_box : Vec::Constant(n, 0.5);
  const Vec de_box = o.de_box.size() ? o.de_box : Vec::Constant(n, 0.5);
  const double s = o.region_scale, ps = o.scale_parameters ? std::min(1.0, s) : 1.0;

  // The parameter enclosure of a box: declared ones from the set, the others
  // from the true plant's schedule over the box's time interval.
  const int p = proto.schedule().size();
  auto theta_of = [&](const Worker& w, const Box& b, IVec& theta) {
    theta.resize(p);
    if (!w.plant.schedule().enclose(b.x[0], theta)) return false;
    if (!set.empty()) {
      IVec ts(p);
      if (!w.set.enclose(b.x.data() + 1 + 2 * n, b.x[0], ts)) return false;
      for (int i : declared) theta[i] = ts[i];
    }
    return true;
  };
  Box root;
  root.x.resize(static_cast<std::size_t>(1 + 2 * n + U));
  root.x[0] = Interval(pb.simulation.t0, pb.simulation.t0 + period);
  for (int i = 0; i < n; ++i) {
    root.x[static_cast<std::size_t>(1 + i)] = Interval(-s * e_box[i], s * e_box[i]);
    root.x[static_cast<std::size_t>(1 + n + i)] = Interval(-s * de_box[i], s * de_box[i]);
  }
  for (int j = 0; j < U; ++j)
    root.x[static_cast<std::size_t>(1 + 2 * n + j)] = Interval(0.5 - 0.5 * ps, 0.5 + 0.5 * ps);
  {  // the enclosures of time functions (checked once, on the whole region)
    Worker w(pb, spec, set);
    IVec th;
    if (!theta_of(w, root, th)) {
      res.status = "unsupported";
      res.message = "a time-varying parameter of the true plant or of the uncertainty set has no interval extension";
      return res;
    }
  }
  // The error box of a box.
  auto state_of = [n](const Box& b, IVec& e, IVec& ed) {
    for (int i = 0; i < n; ++i)
      e[i] = b.x[static_cast<std::size_t>(1 + i)], ed[i] = b.x[static_cast<std::size_t>(1 + n + i)];
  };
  // Where to split: the enclosure's width grows about linearly with each
  // dimension's width, at a rate measured once at the region's centre (the
  // box wide in dimension k alone); a box is halved along the dimension with
  // the largest rate times its relative width.
  std::vector<double> root_width(root.x.size()), rate(root.x.size(), 1.0);
  for (std::size_t k = 0; k < root.x.size(); ++k) root_width[k] = root.x[k].width();
  {
    Worker w(pb, spec, set);
    IVec e(n), ed(n), theta;
    IMat A;
    for (std::size_t k = 0; k < root.x.size(); ++k) {
      if (!(root_width[k] > 0.0)) continue;
      Box b = root;
      for (std::size_t j = 0; j < b.x.size(); ++j)
        if (j != k) b.x[j] = Interval(root.x[j].mid());
      state_of(b, e, ed);
      double width = std::numeric_limits<double>::infinity();
      if (theta_of(w, b, theta) && w.loop.jacobian(b.x[0], e, ed, theta, A)) {
        width = 0.0;
        for (Eigen::Index j = 0; j < A.cols(); ++j)
          for (Eigen::Index i = 0; i < A.rows(); ++i) width += A(i, j).width() * A(i, j).width();
        width = std::sqrt(width);
      }
      rate[k] = std::isfinite(width) ? width + 1e-300 : std::numeric_limits<double>::max();
    }
  }

  const int threads = o.proof.threads > 0 ? o.proof.threads : std::max(1u, std::thread::hardware_concurrency());
  res.threads = threads;
  std::mutex mu;
  std::vector<Box> stack{root}, open;
  int busy = 0;
  bool stop = false, timed_out = false;
  double proven_volume = 0.0;
  long evaluated = 0, proven_count = 0;
  int max_depth = 0;
  std::optional<ProofPoint> cex;
  double cex_rate = std::numeric_limits<double>::quiet_NaN();
  auto last_report = Clock::now();

  auto to_box = [&](const Box& b, const IVec& theta) {
    ProofBox pbx;
    pbx.t = b.x[0];
    pbx.e.resize(n);
    pbx.de.resize(n);
    for (int i = 0; i < n; ++i)
      pbx.e[i] = b.x[static_cast<std::size_t>(1 + i)], pbx.de[i] = b.x[static_cast<std::size_t>(1 + n + i)];
    pbx.theta = theta;
    pbx.depth = b.depth;
    return pbx;
  };

  auto work = [&]() {
    Worker w(pb, spec, set);
    IVec e(n), ed(n), theta;
    IMat A;
    const MetricRate in_M(M);
    for (;;) {
      Box b;
      {
        std::unique_lock<std::mutex> lock(mu);
        for (;;) {
          if (stop) return;
          if (!stack.empty()) break;
          if (busy == 0) return;
          lock.unlock();
          std::this_thread::sleep_for(std::chrono::microseconds(100));
          lock.lock();
        }
        b = std::move(stack.back());
        stack.pop_back();
        ++busy;
      }
      state_of(b, e, ed);
      bool pass = false;
      if (theta_of(w, b, theta) && w.loop.jacobian(b.x[0], e, ed, theta, A))
        pass = interval_metric_test(A, M, beta, nullptr);
      // A failed box: its centre's rate, a counterexample when below beta.
      std::optional<ProofPoint> point;
      double point_rate = 0.0;
      if (!pass) {
        ProofPoint c;
        c.t = b.x[0].mid();
        c.e.resize(n);
        c.de.resize(n);
        for (int i = 0; i < n; ++i) c.e[i] = e[i].mid(), c.de[i] = ed[i].mid();
        c.theta = w.plant.schedule().at(c.t);
        if (!set.empty()) {
          std::vector<double> mid(static_cast<std::size_t>(U));
          for (int j = 0; j < U; ++j)
            mid[static_cast<std::size_t>(j)] = b.x[static_cast<std::size_t>(1 + 2 * n + j)].mid();
          Vec th(p);
          w.set.point(mid.data(), c.t, th);
          for (int i : declared) c.theta[i] = th[i];
        }
        std::vector<std::unique_ptr<Disturbance>> dist;
        for (const auto& x : w.plant.disturbances()) dist.push_back(x->clone());
        const TruePlant pk(pb.model, w.plant.R(), ParameterSchedule::constant(c.theta), std::move(dist));
        ClosedLoop loop(pk, *w.ref, *spec.controller);
        Vec x(2 * n);
        x << c.e, c.de;
        Mat Ap(2 * n, 2 * n);
        point_rate = loop.jacobian(c.t, x, Ap) ? in_M.continuous(Ap) : -std::numeric_limits<double>::infinity();
        if (!(point_rate >= beta)) point = std::move(c);
      }
      std::lock_guard<std::mutex> lock(mu);
      --busy;
      ++evaluated;
      max_depth = std::max(max_depth, b.depth);
      if (pass) {
        ++proven_count;
        proven_volume += std::ldexp(1.0, -b.depth);
      } else if (point) {
        if (!cex) cex = std::move(point), cex_rate = point_rate;
        stop = true;
      } else if (b.depth >= o.proof.max_depth) {
        open.push_back(std::move(b));
      } else {
        std::size_t split = 0;
        double widest = -1.0;
        for (std::size_t k = 0; k < b.x.size(); ++k) {
          const double rel = root_width[k] > 0.0 ? rate[k] * (b.x[k].width() / root_width[k]) : 0.0;
          if (rel > widest) widest = rel, split = k;
        }
        Box lo = b, hi = std::move(b);
        const double mid = lo.x[split].mid();
        lo.x[split].hi = mid;
        hi.x[split].lo = mid;
        ++lo.depth;
        ++hi.depth;
        stack.push_back(std::move(hi));
        stack.push_back(std::move(lo));
      }
      const auto now = Clock::now();
      const double elapsed = std::chrono::duration<double>(now - start).count();
      if (elapsed > o.proof.budget_s) stop = true, timed_out = true;
      if (control.cancelled()) stop = true, timed_out = true;
      if (control.progress && now - last_report > std::chrono::seconds(1)) {
        last_report = now;
        StudyProgress prog;
        prog.study = "prove";
        prog.item = spec.name;
        prog.fraction = proven_volume;
        prog.done = evaluated;
        prog.elapsed_s = elapsed;
        control.report(prog);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();

  res.boxes_evaluated = evaluated;
  res.boxes_proven = proven_count;
  res.proven_fraction = std::min(1.0, proven_volume);
  res.max_depth = max_depth;
  open.insert(open.end(), std::make_move_iterator(stack.begin()), std::make_move_iterator(stack.end()));
  res.boxes_open = static_cast<long>(open.size());
  std::sort(open.begin(), open.end(), [](const Box& a, const Box& b) { return a.depth < b.depth; });
  {
    Worker w(pb, spec, set);
    for (std::size_t k = 0; k < open.size() && static_cast<int>(k) < o.proof.max_listed_boxes; ++k) {
      IVec th;
      if (!theta_of(w, open[k], th)) th = IVec();
      res.open_boxes.push_back(to_box(open[k], th));
    }
  }
  char line[256];
  if (cex) {
    res.status = "refuted";
    res.counterexample = std::move(cex);
    res.counterexample_rate = cex_rate;
    std::snprintf(line, sizeof line, "the rate in the metric is %.4g < beta = %.4g at t = %.6g", cex_rate, beta,
                  res.counterexample->t);
    res.message = line;
  } else if (open.empty()) {
    res.status = "proven";
    std::snprintf(line, sizeof line, "every one of %ld boxes passed", proven_count);
    res.message = line;
  } else {
    res.status = "open";
    std::snprintf(line, sizeof line, "%s: %ld boxes left open, %.4g of the region's volume proven",
                  timed_out ? "the time budget ran out" : "boxes too small to split", res.boxes_open,
                  res.proven_fraction);
    res.message = line;
  }
  res.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  StudyProgress prog;
  prog.study = "prove";
  prog.item = spec.name;
  prog.fraction = res.proven_fraction;
  prog.done = res.boxes_evaluated;
  prog.elapsed_s = res.wall_time_s;
  const std::string done_line = spec.name + ": proof " + res.status + " (" + res.message + ")";
  prog.message = done_line;
  control.report(prog);
  return res;
}

}  // namespace contrail
