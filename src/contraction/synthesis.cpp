/// @file
/// Constant contraction-metric synthesis: bisection on the rate, DSDP for the
/// semidefinite feasibility problems, Eigen for the independent check. The
/// mathematics is documented in contrail/contraction/synthesis.hpp.

#include "contrail/contraction/synthesis.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <numeric>
#include <sstream>
#include <utility>

#include "contraction/dsdp_library.hpp"
#include "contraction/small_sdp.hpp"
#include "contrail/core/error.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "core/sym4_eigen.hpp"

namespace contrail {

namespace {

using Clock = std::chrono::steady_clock;

/// DSDP keeps static state (event logs): one solve at a time per process.
std::mutex& dsdp_mutex() {
  static std::mutex m;
  return m;
}

struct DsdpDeleter {
  decltype(&::DSDPDestroy) destroy;
  void operator()(DSDP_C* p) const { destroy(p); }
};
using DsdpHandle = std::unique_ptr<DSDP_C, DsdpDeleter>;

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string reason_name(DSDPTerminationReason r) {
  switch (r) {
    case DSDP_CONVERGED:
      return "converged";
    case DSDP_INFEASIBLE_START:
      return "infeasible start";
    case DSDP_SMALL_STEPS:
      return "short steps (numerical difficulties)";
    case DSDP_INDEFINITE_SCHUR_MATRIX:
      return "indefinite Schur matrix";
    case DSDP_MAX_IT:
      return "iteration limit";
    case DSDP_NUMERICAL_ERROR:
      return "numerical error";
    case DSDP_UPPERBOUND:
      return "objective bound reached";
    case DSDP_USER_TERMINATION:
      return "user termination";
    case CONTINUE_ITERATING:
      return "not finished";
  }
  return "unknown stop reason " + std::to_string(static_cast<int>(r));
}

std::string type_name(DSDPSolutionType t) {
  switch (t) {
    case DSDP_PDUNKNOWN:
      return "feasibility unknown";
    case DSDP_PDFEASIBLE:
      return "primal and dual feasible";
    case DSDP_UNBOUNDED:
      return "dual unbounded / primal infeasible";
    case DSDP_INFEASIBLE:
      return "dual infeasible / primal unbounded";
  }
  return "unknown solution type " + std::to_string(static_cast<int>(t));
}

/// Packed index of entry (i, j), i >= j, in DSDP's 'P' storage (lower
/// triangle by rows): i (i + 1) / 2 + j. Each stored value is the value of the
/// matrix entry (and of its mirror), not a doubled coefficient.
inline int packed(int i, int j) { return i * (i + 1) / 2 + j; }

/// f(the eigenvalues of the symmetric S, ascending): Jacobi rotations for
/// 4 x 4, the closed loops of two degrees of freedom (core/sym4_eigen.hpp:
/// Eigen's solvers spend more on their set-up than on the 4 x 4 work), else
/// Eigen's dynamic-size one.
template <class F>
auto on_sym_eigenvalues(const Mat& S, F&& f) {
  if (S.rows() == 4 && S.cols() == 4) {
    Eigen::Vector4d ev;
    detail::sym4_eigenvalues(Eigen::Matrix4d(S), ev);  // NaNs where Eigen's would not converge
    return f(ev);
  }
  const Eigen::SelfAdjointEigenSolver<Mat> es(S, Eigen::EigenvaluesOnly);
  return f(es.eigenvalues());
}

double lambda_max_sym(const Mat& S) {
  return on_sym_eigenvalues(S, [](const auto& ev) { return ev.maxCoeff(); });
}
double lambda_min_sym(const Mat& S) {
  return on_sym_eigenvalues(S, [](const auto& ev) { return ev.minCoeff(); });
}
/// lambda_min(S) and max |lambda(S)|.
std::pair<double, double> min_and_abs_max_sym(const Mat& S) {
  return on_sym_eigenvalues(S, [](const auto& ev) { return std::make_pair(ev.minCoeff(), ev.cwiseAbs().maxCoeff()); });
}

/// Outcome of one feasibility test at a fixed (scaled) beta.
struct Test {
  enum Kind {
    kFeasible,    ///< M verified with Eigen on all samples
    kInfeasible,  ///< DSDP shows the working-set optimum t* < 0
    kResolution,  ///< DSDP cannot tell the sign of t*, but shows t* < kResolutionT: rejected at its resolution
    kUndecided,   ///< DSDP failed on every configuration, far from the boundary
    kFailed,      ///< DSDP returned an error code or a non-finite point
    kCut,         ///< internal: samples were added to the working set, solve again
  } kind = kFailed;
  Mat M;
  std::string why;
  /// A rate rejected by the dual certificate of one of the test's DSDP runs
  /// (scaled units; +infinity if none): see Synthesizer::dual_rate_bound.
  double upper = std::numeric_limits<double>::infinity();
  /// Newton estimate of the working-set optimum from the deciding run when
  /// it converged, beta + t / <M, S> (NaN if none): the next test point.
  double newton = std::numeric_limits<double>::quiet_NaN();
};

/// What one DSDP run returned.
struct Solve {
  bool error = false;  ///< an error code / non-finite output: nothing usable
  bool hard = false;   ///< the error was in building the problem (it would repeat with any settings)
  bool converged = false;
  DSDPTerminationReason reason = CONTINUE_ITERATING;
  DSDPSolutionType type = DSDP_PDUNKNOWN;
  Mat M;
  double t = 0.0;
  double pobj = 0.0, dobj = 0.0;  ///< DSDP's primal (upper bound on t* for a feasible X) and dual objectives
  double pinfeas = 0.0;           ///< primal infeasibility of X
  double upper = std::numeric_limits<double>::infinity();   ///< dual_rate_bound of DSDP's X (+infinity if none)
  double slope = std::numeric_limits<double>::quiet_NaN();  ///< <M, S>: minus the derivative of t* in beta
  std::string why;
};

/// The solvers tried in turn until one run decides: our own dense
/// interior-point method (contraction/small_sdp.hpp), then DSDP with the
/// settings below (DSDP's interior-point iteration occasionally breaks down:
/// short steps, an indefinite Schur matrix, "numerical error").
enum class Config {
  kSmallSdp,     ///< solve_small_sdp; stops as soon as t >= kEarlyStopT unless the test wants the optimum
  kEarlyStop,    ///< default settings, stop as soon as t >= kEarlyStopT
  kPlain,        ///< default settings, solved to optimality
  kPenalty,      ///< DSDPUsePenalty(1)
  kTrustRadius,  ///< DSDPSetMaxTrustRadius(1)
  kInteriorY0,   ///< start at the strictly feasible point M = I, t = -10
  kStepTol,      ///< DSDPSetStepTolerance(1e-6)
};
constexpr Config kConfigs[] = {Config::kSmallSdp,    Config::kEarlyStop,  Config::kPlain,  Config::kPenalty,
                               Config::kTrustRadius, Config::kInteriorY0, Config::kStepTol};

/// Synthesis state shared by the feasibility tests (all in scaled units:
/// ||A_i||_F <= 1, so |beta| <= 2 in the bisection range).
class Synthesizer {
 public:
  Synthesizer(const std::vector<Mat>& A, double c, double margin, int cuts, bool dsdp_only, MetricSynthesisResult& res)
      : A_(A),
        m_(static_cast<int>(A.front().rows())),
        p_(m_ * (m_ + 1) / 2),
        c_(c),
        margin_(margin),
        cuts_(cuts),
        dsdp_only_(dsdp_only),
        res_(res),
        in_w_(A.size(), 0) {}

  void add_to_working_set(std::size_t i) {
    if (!in_w_[i]) {
      in_w_[i] = 1;
      W_.push_back(i);
    }
  }
  int working_set_size() const { return static_cast<int>(W_.size()); }

  /// Is the LMI feasible at beta on all samples? Cutting-plane loop over the
  /// working set; every accepted M is verified on all samples. optimal: solve
  /// every SDP to optimality (the M then has the largest margin t on W, and
  /// DSDP's X the tightest dual bound); otherwise the first run stops as soon
  /// as t > 0. Test::upper is the best dual bound of all the runs.
  Test test(double beta, bool optimal) {
    double upper = std::numeric_limits<double>::infinity();
    for (;;) {
      Test r;
      double best_pobj = std::numeric_limits<double>::infinity();
      std::string last_why;
      for (Config cfg : kConfigs) {
        if (optimal && cfg == Config::kEarlyStop) continue;
        if (dsdp_only_ && cfg == Config::kSmallSdp) continue;
        const Solve s = cfg == Config::kSmallSdp ? solve_small(beta, optimal) : solve(beta, cfg);
        upper = std::min(upper, s.upper);
        r = judge(beta, s);
        if (s.converged && s.slope > 0.0) r.newton = beta + s.t / s.slope;
        if (r.kind != Test::kUndecided) break;
        last_why = r.why;
        if (!s.error && s.pinfeas <= kPrimalInfeasTol) best_pobj = std::min(best_pobj, s.pobj);
      }
      if (r.kind == Test::kCut) continue;
      if (r.kind == Test::kUndecided && best_pobj < kResolutionT)
        r = {Test::kResolution,
             {},
             "DSDP could not decide (" + last_why + "); its primal bound t* <= " + fmt(best_pobj) +
                 " is below its resolution"};
      r.upper = upper;
      return r;
    }
  }

  /// The rate beta(M) - slack (at most beta_max) that M itself certifies on
  /// all samples, beta(M) = min_i lambda_min(-L^-1 (A_i'M + M A_i) L^-T)
  /// (M = L L'), confirmed by the same Eigen check as a DSDP point;
  /// -infinity if M is not positive definite or the check fails. The slack
  /// keeps the reported residual strictly negative, as for a midpoint.
  double certified_rate(const Mat& M, double beta_max, double slack) const {
    const double none = -std::numeric_limits<double>::infinity();
    Eigen::LLT<Mat> llt(M);
    if (llt.info() != Eigen::Success) return none;
    double b = std::numeric_limits<double>::infinity();
    Mat S(m_, m_);
    for (const Mat& a : A_) {
      S.noalias() = a.transpose() * M;
      S += S.transpose().eval();
      // B = -L^-1 S L^-T
      Mat B = llt.matrixL().solve(S);
      B = llt.matrixL().solve(B.transpose()).eval();
      B = -0.5 * (B + B.transpose());
      b = std::min(b, lambda_min_sym(B));
    }
    b = std::min(b, beta_max + slack) - slack;
    if (!std::isfinite(b)) return none;
    return verified(M, b) ? b : none;
  }

 private:
  /// The Eigen check of the file comment: M > 0 and max_i lambda_max(A_i'M +
  /// M A_i + beta M) <= margin * lambda_max(M) * (2 + |beta|) (scaled units).
  bool verified(const Mat& M, double beta) const {
    const auto [min_M, abs_max_M] = min_and_abs_max_sym(M);
    if (!(min_M > 0.0)) return false;
    const double tol = margin_ * abs_max_M * (2.0 + std::abs(beta));
    const std::vector<double> r = residuals(M, beta);
    return *std::max_element(r.begin(), r.end()) <= tol;
  }

  /// Weak duality for the working-set SDP, from the LMI blocks' dual matrices
  /// X_w >= 0 of a DSDP run (any PSD X_w with sum_w tr X_w = 1 will do, so
  /// the bound does not rely on DSDP having converged). For every M with
  /// a I <= M <= b I (a = c^-1/2, b = c^1/2, the scaled normalisation) and
  /// every t with -(A_w'M + M A_w + beta M) - t I >= 0 on W,
  ///     t = t sum_w tr X_w <= -sum_w <A_w'M + M A_w + beta M, X_w> = -<M, G(beta)>,
  ///     G(beta) = sum_w (A_w X_w + X_w A_w') + beta S,  S = sum_w X_w,
  /// and max over the normalisation of -<M, G> is
  ///     phi(beta) = -a tr G(beta)_+ + b tr G(beta)_-
  /// (eigen-decompose G: M takes a on its positive and b on its negative
  /// eigenvalues). phi is convex and non-increasing in beta (S >= 0); any
  /// beta with phi(beta) < 0 admits no M on W, hence none on all samples.
  /// Returns such a beta (the smallest up to a bisection on phi's sign),
  /// +infinity if none is found.
  /// slope: <M, S> for DSDP's M, the derivative of -t* in beta at an optimum
  /// (the Newton step's denominator).
  double dual_rate_bound(const std::vector<Mat>& X, double beta, const Mat& M, double& slope) const {
    const double inf = std::numeric_limits<double>::infinity();
    Mat G0 = Mat::Zero(m_, m_), S = Mat::Zero(m_, m_);
    double trace = 0.0;
    for (std::size_t w = 0; w < X.size(); ++w) {
      // Project X_w onto the PSD cone (DSDP's X is PSD up to round-off).
      Eigen::SelfAdjointEigenSolver<Mat> es(X[w]);
      if (es.info() != Eigen::Success) return inf;
      const Vec d = es.eigenvalues().cwiseMax(0.0);
      const Mat Xw = es.eigenvectors() * d.asDiagonal() * es.eigenvectors().transpose();
      const Mat AX = A_[W_[w]] * Xw;
      G0 += AX + AX.transpose();
      S += Xw;
      trace += d.sum();
    }
    if (!(trace > 0.0) || !std::isfinite(trace)) return inf;
    G0 /= trace;
    S /= trace;
    slope = (M.array() * S.array()).sum();
    const double a = 1.0 / std::sqrt(c_), b = std::sqrt(c_);
    // Round-off in G and its eigenvalues: O(1e-16 * b * |G|); demand a margin.
    const double guard = 1e-12 * b * (G0.norm() + S.norm() * (std::abs(beta) + 1.0));
    auto phi = [&](double x) {
      return on_sym_eigenvalues(G0 + x * S, [&](const auto& ev) {
        double v = 0.0;
        for (int i = 0; i < m_; ++i) {
          const double e = ev(i);
          v += e > 0.0 ? -a * e : -b * e;
        }
        return v;
      });
    };
    // The slope of phi is in [-b, -a] (tr S = 1), so phi(x) < 0 for
    // x > beta + (phi(beta) + guard) / a; bisect [beta_neg_lo, x_hi] on the sign.
    const double p0 = phi(beta);
    if (!std::isfinite(p0)) return inf;
    double x_ok, x_bad;  // phi(x_ok) >= -guard (not rejected), phi(x_bad) < -guard
    if (p0 < -guard) {
      x_bad = beta;
      x_ok = beta + (p0 + guard) / a;  // phi(x_ok) >= p0 - a (x_ok - beta)... only a guess
      if (phi(x_ok) < -guard) return x_ok;
    } else {
      x_ok = beta;
      x_bad = beta + (p0 + guard) / a + 1e-12;
      for (int k = 0; k < 60 && !(phi(x_bad) < -guard); ++k) x_bad = beta + 2.0 * (x_bad - beta) + 1e-12;
      if (!(phi(x_bad) < -guard)) return inf;
    }
    for (int k = 0; k < 100 && x_bad - x_ok > 1e-13 * (1.0 + std::abs(x_bad)); ++k) {
      const double x = 0.5 * (x_ok + x_bad);
      (phi(x) < -guard ? x_bad : x_ok) = x;
    }
    return x_bad;
  }

  /// Residuals r_i = lambda_max(A_i'M + M A_i + beta M) over all samples.
  std::vector<double> residuals(const Mat& M, double beta) const {
    std::vector<double> r(A_.size());
    Mat S(m_, m_);
    for (std::size_t i = 0; i < A_.size(); ++i) {
      S.noalias() = A_[i].transpose() * M;
      S += S.transpose().eval();
      S += beta * M;
      r[i] = lambda_max_sym(S);
    }
    return r;
  }

  /// Decides from one DSDP run (kCut: samples were added, solve again;
  /// kUndecided: try the next configuration).
  Test judge(double beta, const Solve& s) {
    if (s.error) return {s.hard ? Test::kFailed : Test::kUndecided, {}, s.why};
    const auto [min_M, abs_max_M] = min_and_abs_max_sym(s.M);
    const bool spd = min_M > 0.0;
    const std::vector<double> r = residuals(s.M, beta);
    const double tol = margin_ * abs_max_M * (2.0 + std::abs(beta));
    const double rmax = *std::max_element(r.begin(), r.end());
    // The certificate is the Eigen check, whatever DSDP's status.
    if (spd && rmax <= tol) return {Test::kFeasible, s.M, {}};
    // Rejection needs DSDP's evidence that the working-set optimum is negative
    // (the working set is a subset of the samples, so this rejects beta for
    // all of them): a converged run with t* < 0, or a run stopped by
    // numerical difficulties whose primal objective, an upper bound on t* for
    // a feasible X, is negative, with a small primal infeasibility and gap.
    if (s.converged && s.t < 0.0) return {Test::kInfeasible, {}, "working-set SDP optimum t = " + fmt(s.t) + " < 0"};
    const bool stopped = !s.converged && s.reason != DSDP_UPPERBOUND;
    const bool small_gap = std::abs(s.pobj - s.dobj) <= kNearGapTol * (1.0 + std::abs(s.pobj) + std::abs(s.dobj));
    if (stopped && s.pinfeas <= kPrimalInfeasTol && small_gap && s.pobj < 0.0)
      return {Test::kInfeasible, {}, "working-set SDP primal bound t* <= " + fmt(s.pobj) + " < 0 (" + s.why + ")"};
    // Not verified: add the worst violators outside the working set (always
    // sound, whatever DSDP's status: they are samples of the problem).
    std::vector<std::size_t> viol;
    for (std::size_t i = 0; i < r.size(); ++i)
      if (r[i] > tol && !in_w_[i]) viol.push_back(i);
    if (viol.empty()) {
      if (stopped) return {Test::kUndecided, {}, s.why};
      return {Test::kUndecided,
              {},
              "DSDP's point fails the Eigen check on its own working set (" + fmt(rmax) + " > " + fmt(tol) + ")"};
    }
    const std::size_t k = std::min<std::size_t>(viol.size(), static_cast<std::size_t>(cuts_));
    std::partial_sort(viol.begin(), viol.begin() + static_cast<std::ptrdiff_t>(k), viol.end(),
                      [&](std::size_t a, std::size_t b) { return r[a] > r[b]; });
    for (std::size_t j = 0; j < k; ++j) add_to_working_set(viol[j]);
    return {Test::kCut, {}, {}};
  }

  /// F_k = A'E_k + E_k A + beta E_k for sample i and the basis E_k of
  /// symmetric matrices (E_k = e_i e_j' + e_j e_i', or e_i e_i' on the
  /// diagonal, k = packed(i, j)): M = sum_k y_k E_k.
  void lmi_coefficient(std::size_t sample, int k, double beta, Mat& F) const {
    const Mat& A = A_[sample];
    const Mat E = basis(k);
    F.noalias() = A.transpose() * E;
    F.noalias() += E * A;
    F += beta * E;
  }
  /// The symmetric m x m matrix whose entries (i, j), i >= j, are
  /// `values[packed(i, j)]` (the solvers' y, DSDP's X blocks).
  Mat unpack(const double* values) const {
    Mat S(m_, m_);
    for (int i = 0; i < m_; ++i)
      for (int j = 0; j <= i; ++j) S(i, j) = S(j, i) = values[packed(i, j)];
    return S;
  }
  /// M and t from a solver's y (M's entries in packed order, then t); a
  /// non-finite point is an error of the run.
  void take_point(Solve& out, const double* y, const std::string& solver) const {
    out.M = unpack(y);
    out.t = y[p_];
    if (!out.M.allFinite() || !std::isfinite(out.t)) {
      out.error = true;
      out.why = solver + " returned a non-finite point (" + reason_name(out.reason) + ")";
    }
  }
  Mat basis(int k) const {
    int i = 0;
    while ((i + 1) * (i + 2) / 2 <= k) ++i;
    const int j = k - i * (i + 1) / 2;
    Mat E = Mat::Zero(m_, m_);
    E(i, j) = 1.0;
    E(j, i) = 1.0;
    return E;
  }

  /// The same problem as solve() below, by solve_small_sdp: the working set's
  /// LMI blocks -(A_w'M + M A_w + beta M) - t I >= 0 and the two bound blocks
  /// M - c^-1/2 I >= 0, c^1/2 I - M >= 0; maximise t. Unless `optimal`, it
  /// stops as soon as t >= kEarlyStopT (as DSDP's first configuration).
  Solve solve_small(double beta, bool optimal) {
    Solve out;
    const int nvars = p_ + 1;
    const double sc = std::sqrt(c_);
    detail::SmallSdp P;
    const std::size_t nb = W_.size() + 2;
    P.C.assign(nb, Mat::Zero(m_, m_));
    P.A.assign(nb, std::vector<Mat>(static_cast<std::size_t>(nvars), Mat::Zero(m_, m_)));
    P.b = Vec::Zero(nvars);
    P.b[p_] = 1.0;
    for (std::size_t w = 0; w < W_.size(); ++w) {
      for (int k = 0; k < p_; ++k) lmi_coefficient(W_[w], k, beta, P.A[w][static_cast<std::size_t>(k)]);
      P.A[w][static_cast<std::size_t>(p_)] = Mat::Identity(m_, m_);
    }
    const std::size_t blo = nb - 2, bhi = nb - 1;
    P.C[blo] = -(1.0 / sc) * Mat::Identity(m_, m_);
    P.C[bhi] = sc * Mat::Identity(m_, m_);
    for (int k = 0; k < p_; ++k) {
      P.A[blo][static_cast<std::size_t>(k)] = -basis(k);
      P.A[bhi][static_cast<std::size_t>(k)] = basis(k);
    }
    detail::SmallSdpOptions so;
    if (!optimal) so.stop_at = kEarlyStopT;
    ++res_.solver_calls;
    const detail::SmallSdpResult r = detail::solve_small_sdp(P, so);
    using St = detail::SmallSdpResult::Status;
    out.converged = r.status == St::kOptimal;
    out.reason = r.status == St::kOptimal         ? DSDP_CONVERGED
                 : r.status == St::kStopAt        ? DSDP_UPPERBOUND
                 : r.status == St::kMaxIterations ? DSDP_MAX_IT
                                                  : DSDP_NUMERICAL_ERROR;
    out.type = out.converged ? DSDP_PDFEASIBLE : DSDP_PDUNKNOWN;
    if (!out.converged)
      out.why = "the interior-point solver stopped with \"" + reason_name(out.reason) + "\" after " +
                std::to_string(r.iterations) + " iterations";
    take_point(out, r.y.data(), "the interior-point solver");
    out.pobj = r.pobj;
    out.dobj = r.dobj;
    out.pinfeas = r.pinfeas;
    if (out.error) return out;
    if (r.X.size() == nb) {
      std::vector<Mat> X(r.X.begin(), r.X.begin() + static_cast<std::ptrdiff_t>(W_.size()));
      bool ok = true;
      for (const Mat& x : X) ok = ok && x.allFinite();
      if (ok) out.upper = dual_rate_bound(X, beta, out.M, out.slope);
    }
    return out;
  }

  /// One DSDP solve on the working set at fixed beta. Variables y_1..y_p are
  /// the entries M(i, j), i >= j, in packed order; y_{p+1} = t. DSDP's dual
  /// form is: maximise b'y s.t. C - sum_k y_k A_k >= 0 in every block. The
  /// normalisation is imposed as c^-1/2 I <= M <= c^1/2 I (the documented
  /// I <= M <= c I scaled by c^-1/2), which keeps both eigenvalue bounds, t
  /// and y far from DSDP's internal limits (|y| <= 1e7) for any c.
  Solve solve(double beta, Config cfg) {
    Solve out;
    const int nblocks = static_cast<int>(W_.size()) + 2;
    const int nvars = p_ + 1;
    const double sc = std::sqrt(c_);
    // DSDP keeps pointers to the data arrays: they must outlive the solve.
    std::vector<double> dense(W_.size() * static_cast<std::size_t>(p_ * p_));
    std::vector<int> diag_idx(m_), e_idx(p_);
    std::vector<double> ones(m_, 1.0), lower(m_, -1.0 / sc), upper(m_, sc), e_pos(1, 1.0), e_neg(1, -1.0);
    for (int i = 0; i < m_; ++i) diag_idx[i] = packed(i, i);
    std::iota(e_idx.begin(), e_idx.end(), 0);

    Mat F(m_, m_);
    for (std::size_t w = 0; w < W_.size(); ++w) {
      for (int k = 0; k < p_; ++k) {
        lmi_coefficient(W_[w], k, beta, F);
        double* dst = dense.data() + (w * p_ + k) * p_;
        for (int r = 0; r < m_; ++r)
          for (int s = 0; s <= r; ++s) dst[packed(r, s)] = F(r, s);
      }
    }

    std::lock_guard<std::mutex> lock(dsdp_mutex());
    auto fail = [&](const std::string& what, int code) {
      out.error = true;
      out.hard = what != "DSDPSolve failed";
      out.why = what + " (DSDP error code " + std::to_string(code) + ")";
      return out;
    };
    const char* why = nullptr;
    const detail::DsdpLibrary* api = detail::dsdp_library(&why);
    if (api == nullptr) {
      out.error = true;
      out.hard = true;
      out.why = why;
      return out;
    }
    DSDP raw = nullptr;
    int info = api->DSDPCreate(nvars, &raw);
    if (info != 0 || raw == nullptr) return fail("DSDPCreate failed", info);
    DsdpHandle dsdp(raw, DsdpDeleter{api->DSDPDestroy});
    SDPCone cone = nullptr;
    info = api->DSDPCreateSDPCone(dsdp.get(), nblocks, &cone);
    for (int b = 0; b < nblocks && info == 0; ++b) info = api->SDPConeSetBlockSize(cone, b, m_);
    // LMI blocks: C = 0, A_k = F_k, A_t = I:  -(A'M + M A + beta M) - t I >= 0.
    for (std::size_t w = 0; w < W_.size() && info == 0; ++w) {
      const int b = static_cast<int>(w);
      for (int k = 0; k < p_ && info == 0; ++k)
        info = api->SDPConeSetADenseVecMat(cone, b, k + 1, m_, 1.0, dense.data() + (w * p_ + k) * p_, p_);
      if (info == 0) info = api->SDPConeSetASparseVecMat(cone, b, nvars, m_, 1.0, 0, diag_idx.data(), ones.data(), m_);
    }
    // Bound blocks: M - c^-1/2 I >= 0 (C = -c^-1/2 I, A_k = -E_k), c^1/2 I - M >= 0 (C = c^1/2 I, A_k = E_k).
    const int blo = nblocks - 2, bhi = nblocks - 1;
    if (info == 0) info = api->SDPConeSetASparseVecMat(cone, blo, 0, m_, 1.0, 0, diag_idx.data(), lower.data(), m_);
    if (info == 0) info = api->SDPConeSetASparseVecMat(cone, bhi, 0, m_, 1.0, 0, diag_idx.data(), upper.data(), m_);
    for (int k = 0; k < p_ && info == 0; ++k) {
      info = api->SDPConeSetASparseVecMat(cone, blo, k + 1, m_, 1.0, 0, e_idx.data() + k, e_neg.data(), 1);
      if (info == 0)
        info = api->SDPConeSetASparseVecMat(cone, bhi, k + 1, m_, 1.0, 0, e_idx.data() + k, e_pos.data(), 1);
    }
    // Objective: maximise t.
    for (int k = 1; k <= p_ && info == 0; ++k) info = api->DSDPSetDualObjective(dsdp.get(), k, 0.0);
    if (info == 0) info = api->DSDPSetDualObjective(dsdp.get(), nvars, 1.0);
    if (info == 0) info = api->DSDPSetGapTolerance(dsdp.get(), 1e-7);
    if (info == 0) info = api->DSDPSetMaxIts(dsdp.get(), 200);
    if (info == 0) {
      switch (cfg) {
        case Config::kEarlyStop:
          info = api->DSDPSetDualBound(dsdp.get(), kEarlyStopT);
          break;
        case Config::kPlain:
        case Config::kSmallSdp:  // not a DSDP setting (solve_small)
          break;
        case Config::kPenalty:
          info = api->DSDPUsePenalty(dsdp.get(), 1);
          break;
        case Config::kTrustRadius:
          info = api->DSDPSetMaxTrustRadius(dsdp.get(), 1.0);
          break;
        case Config::kInteriorY0:
          // M = I, t = -10: strictly feasible (lambda_max(A + A') <= 2, |beta| <= 2, c > 1).
          for (int i = 0; i < m_ && info == 0; ++i) info = api->DSDPSetY0(dsdp.get(), packed(i, i) + 1, 1.0);
          if (info == 0) info = api->DSDPSetY0(dsdp.get(), nvars, -10.0);
          break;
        case Config::kStepTol:
          info = api->DSDPSetStepTolerance(dsdp.get(), 1e-6);
          break;
      }
    }
    if (info != 0) return fail("DSDP data setup failed", info);
    if ((info = api->DSDPSetup(dsdp.get())) != 0) return fail("DSDPSetup failed", info);
    ++res_.solver_calls;
    ++res_.dsdp_calls;
    if ((info = api->DSDPSolve(dsdp.get())) != 0) return fail("DSDPSolve failed", info);
    api->DSDPStopReason(dsdp.get(), &out.reason);
    api->DSDPGetSolutionType(dsdp.get(), &out.type);
    out.converged = out.reason == DSDP_CONVERGED && out.type == DSDP_PDFEASIBLE;
    if (!out.converged)
      out.why = "DSDP stopped with \"" + reason_name(out.reason) + "\", solution type \"" + type_name(out.type) + "\"";
    std::vector<double> y(nvars);
    if ((info = api->DSDPGetY(dsdp.get(), y.data(), nvars)) != 0) return fail("DSDPGetY failed", info);
    take_point(out, y.data(), "DSDP");
    api->DSDPGetPPObjective(dsdp.get(), &out.pobj);
    api->DSDPGetDDObjective(dsdp.get(), &out.dobj);
    api->DSDPGetPInfeasibility(dsdp.get(), &out.pinfeas);
    // DSDP's primal matrices of the LMI blocks: a dual certificate, whatever
    // the run's status (dual_rate_bound checks it independently).
    if (api->DSDPComputeX(dsdp.get()) == 0) {
      std::vector<Mat> X(W_.size(), Mat(m_, m_));
      bool ok = true;
      for (std::size_t w = 0; w < W_.size() && ok; ++w) {
        double* xx = nullptr;
        int nn = 0;
        ok = api->SDPConeGetXArray(cone, static_cast<int>(w), &xx, &nn) == 0 && xx != nullptr && nn == p_;
        if (ok) X[w] = unpack(xx);
        ok = ok && X[w].allFinite();
      }
      if (ok) out.upper = dual_rate_bound(X, beta, out.M, out.slope);
    }
    return out;
  }

  /// The first run of a test stops as soon as t >= kEarlyStopT: a strictly
  /// positive t is all that feasibility needs.
  static constexpr double kEarlyStopT = 1e-10;
  /// Evidence of a negative optimum from a run that stopped early.
  static constexpr double kPrimalInfeasTol = 1e-6;
  static constexpr double kNearGapTol = 1e-3;
  /// A rate whose working-set optimum DSDP bounds by t* < kResolutionT but
  /// whose sign it cannot decide is rejected (the LMI entries are O(1)).
  static constexpr double kResolutionT = 1e-6;

  const std::vector<Mat>& A_;
  int m_, p_;
  double c_, margin_;
  int cuts_;
  bool dsdp_only_;
  MetricSynthesisResult& res_;
  std::vector<char> in_w_;
  std::vector<std::size_t> W_;
};

void validate(const std::vector<Mat>& A, const MetricSynthesisOptions& o) {
  const std::string where = "synthesize_metric: ";
  if (A.empty()) throw_usage(where + "empty sample list (expected at least one Jacobian sample)");
  const Eigen::Index m = A.front().rows();
  for (std::size_t i = 0; i < A.size(); ++i) {
    if (A[i].rows() != A[i].cols() || A[i].rows() == 0)
      throw_usage(where + "sample " + std::to_string(i) + " is " + std::to_string(A[i].rows()) + "x" +
                  std::to_string(A[i].cols()) + " (expected a non-empty square matrix)");
    if (A[i].rows() != m)
      throw_usage(where + "sample " + std::to_string(i) + " is " + std::to_string(A[i].rows()) + "x" +
                  std::to_string(A[i].cols()) + " (expected " + std::to_string(m) + "x" + std::to_string(m) +
                  " like sample 0)");
    if (!A[i].allFinite())
      throw_usage(where + "sample " + std::to_string(i) + " has a non-finite entry (expected finite values)");
  }
  if (!(o.max_condition >= 1.0) || !std::isfinite(o.max_condition))
    throw_usage(where + "max_condition = " + fmt(o.max_condition) + " (expected a finite value >= 1)");
  if (!(o.beta_tolerance > 0.0) || !std::isfinite(o.beta_tolerance))
    throw_usage(where + "beta_tolerance = " + fmt(o.beta_tolerance) + " (expected a finite value > 0)");
  if (o.max_bisections < 0)
    throw_usage(where + "max_bisections = " + std::to_string(o.max_bisections) + " (expected >= 0)");
  if (!(o.feasibility_margin >= 0.0) || !std::isfinite(o.feasibility_margin))
    throw_usage(where + "feasibility_margin = " + fmt(o.feasibility_margin) + " (expected a finite value >= 0)");
  if (std::isnan(o.min_beta) || o.min_beta == std::numeric_limits<double>::infinity())
    throw_usage(where + "min_beta = " + fmt(o.min_beta) + " (expected a finite value or -infinity)");
  if (o.max_cuts_per_round < 1)
    throw_usage(where + "max_cuts_per_round = " + std::to_string(o.max_cuts_per_round) + " (expected >= 1)");
}

}  // namespace

std::string to_string(SynthesisStatus status) {
  switch (status) {
    case SynthesisStatus::kOk:
      return "ok";
    case SynthesisStatus::kNotContracting:
      return "not_contracting";
    case SynthesisStatus::kInfeasible:
      return "infeasible";
    case SynthesisStatus::kSolverFailed:
      return "solver_failed";
  }
  return "unknown";
}

double error_tube_radius(double condition_number, double beta, double disturbance_bound) {
  const std::string where = "error_tube_radius: ";
  if (!std::isfinite(condition_number) || condition_number < 1.0)
    throw_usage(where + "condition number " + fmt(condition_number) + " (expected a finite value >= 1)");
  if (!std::isfinite(beta)) throw_usage(where + "beta = " + fmt(beta) + " (expected a finite value)");
  if (!std::isfinite(disturbance_bound) || disturbance_bound < 0.0)
    throw_usage(where + "disturbance bound " + fmt(disturbance_bound) + " (expected a finite value >= 0)");
  if (beta <= 0.0) return std::numeric_limits<double>::infinity();
  return 2.0 * std::sqrt(condition_number) * disturbance_bound / beta;
}

MetricSynthesisResult synthesize_metric(const std::vector<Mat>& A_in, const MetricSynthesisOptions& opts) {
  const auto t0 = Clock::now();
  validate(A_in, opts);
  MetricSynthesisResult res;
  const int m = static_cast<int>(A_in.front().rows());
  const std::size_t K = A_in.size();

  // Scale the samples to max ||A_i||_F = 1 (rates scale by the same factor).
  double scale = 0.0;
  for (const Mat& a : A_in) scale = std::max(scale, a.norm());
  if (scale == 0.0) scale = 1.0;
  std::vector<Mat> A(K);
  for (std::size_t i = 0; i < K; ++i) A[i] = A_in[i] / scale;

  // Known ends of the bracket (scaled): lo feasible with M = I, hi spectral bound.
  double lo = std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  std::size_t arg_spec = 0, arg_log = 0;
  for (std::size_t i = 0; i < K; ++i) {
    const double b_log = -lambda_max_sym(A[i] + A[i].transpose());
    const double b_spec = -2.0 * spectral_abscissa(A[i]);
    if (b_log < lo) lo = b_log, arg_log = i;
    if (b_spec < hi) hi = b_spec, arg_spec = i;
  }
  hi = std::max(hi, lo);                       // lo <= hi in exact arithmetic; guard round-off
  res.beta_spectral_bound = hi * scale + 0.0;  // + 0.0: no "-0"
  Mat M_lo = Mat::Identity(m, m);

  Synthesizer syn(A, opts.max_condition, opts.feasibility_margin, opts.max_cuts_per_round, opts.dsdp_only, res);
  syn.add_to_working_set(arg_spec);
  syn.add_to_working_set(arg_log);

  auto finish = [&](SynthesisStatus st, std::string msg) {
    res.status = st;
    res.message = std::move(msg);
    res.working_set_size = syn.working_set_size();
    res.solve_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return res;
  };
  auto fill_check = [&]() {
    // The LMI is homogeneous in M: report M scaled to lambda_min(M) = 1.
    Eigen::SelfAdjointEigenSolver<Mat> es0(M_lo, Eigen::EigenvaluesOnly);
    res.M = M_lo / es0.eigenvalues().minCoeff();
    res.M = 0.5 * (res.M + res.M.transpose()).eval();
    res.beta = lo * scale + 0.0;
    res.beta_upper = hi * scale + 0.0;
    Eigen::SelfAdjointEigenSolver<Mat> esM(res.M, Eigen::EigenvaluesOnly);
    res.min_eigenvalue_M = esM.eigenvalues().minCoeff();
    res.condition_number = esM.eigenvalues().maxCoeff() / res.min_eigenvalue_M;
    // Independent check on the input samples (original units).
    double rmax = -std::numeric_limits<double>::infinity();
    for (const Mat& a : A_in) {
      Mat S = a.transpose() * res.M;
      S += S.transpose().eval();
      S += res.beta * res.M;
      rmax = std::max(rmax, lambda_max_sym(S));
    }
    res.max_residual_eigenvalue = rmax;
  };

  // With max_condition = 1, M = I is the only candidate (no SDP needed).
  const bool identity_only = opts.max_condition <= 1.0 + 1e-12;
  std::string notes;
  // Bracket steps (file comment): every verified M moves lo to the rate it
  // certifies by itself, every DSDP run's dual certificate may lower hi.
  const bool steps = opts.bracket_steps;
  auto accept = [&](Test& r, double at) {
    lo = std::max(lo, at);
    M_lo = std::move(r.M);
    if (steps) {
      // A thousandth of the tolerance below M's own rate (scaled units).
      const double b = syn.certified_rate(M_lo, hi, 1e-3 * opts.beta_tolerance / scale);
      if (b > lo) lo = b;
    }
  };
  auto bound = [&](const Test& r) {
    if (steps && r.upper < hi) hi = std::max(r.upper, lo);
  };
  auto decided = [&](const Test& r, double at) -> bool {
    if (r.kind == Test::kResolution) {
      ++res.unresolved_tests;
      notes += "; beta = " + fmt(at * scale) + " rejected: " + r.why;
    }
    return r.kind != Test::kFailed && r.kind != Test::kUndecided;
  };

  // A rate requested by the caller above the M = I bound: test it first.
  if (std::isfinite(opts.min_beta) && opts.min_beta / scale > lo) {
    const double mb = opts.min_beta / scale;
    res.beta_upper = std::min(hi, mb) * scale;
    if (mb > hi)
      return finish(SynthesisStatus::kInfeasible, "min_beta = " + fmt(opts.min_beta) +
                                                      " exceeds the spectral upper bound -2 max Re eig = " +
                                                      fmt(hi * scale) + ": no common metric achieves it");
    if (identity_only)
      return finish(SynthesisStatus::kInfeasible, "min_beta = " + fmt(opts.min_beta) +
                                                      " exceeds the rate of M = I, the only metric with max_condition "
                                                      "= 1 (" +
                                                      fmt(lo * scale) + ")");
    Test r = syn.test(mb, steps && opts.max_bisections > 0);
    if (r.kind == Test::kFeasible) bound(r);
    if (!decided(r, mb)) {
      fill_check();
      return finish(SynthesisStatus::kSolverFailed, "DSDP failed at beta = " + fmt(opts.min_beta) + ": " + r.why +
                                                        "; M and beta hold the identity metric's rate");
    }
    if (r.kind != Test::kFeasible) {
      res.beta_upper = opts.min_beta;
      return finish(SynthesisStatus::kInfeasible, "no metric with cond <= " + fmt(opts.max_condition) +
                                                      " achieves min_beta = " + fmt(opts.min_beta) + " (" + r.why +
                                                      ")");
    }
    accept(r, mb);
  }

  // Bisection on [lo, hi]: lo always has a verified metric M_lo. With bracket
  // steps the test point is the Newton estimate of the previous test when it
  // lies in the bracket (at least a tenth of the way up), else lo itself
  // after a test that halved the bracket, else the midpoint.
  if (identity_only) hi = lo;
  bool at_lo = steps;
  double newton = std::numeric_limits<double>::quiet_NaN();
  while ((hi - lo) * scale > opts.beta_tolerance && res.bisections < opts.max_bisections) {
    const double mid = 0.5 * (lo + hi), width = hi - lo;
    double x = at_lo ? lo : mid;
    if (steps && newton > lo && newton < hi) x = std::max(newton, lo + 0.1 * width);
    Test r = syn.test(x, steps);
    ++res.bisections;
    bound(r);
    newton = r.newton;
    if (x <= lo && r.kind != Test::kFeasible) {
      // lo is verified: a run that does not confirm it says nothing about the
      // bracket (beyond the dual bound above); bisect instead.
      at_lo = false;
      continue;
    }
    if (x != mid && (r.kind == Test::kUndecided || r.kind == Test::kFailed)) {
      // DSDP could not decide at a Newton point (near the optimum, where
      // t* is tiny): fall back to the midpoint rather than fail.
      at_lo = false;
      newton = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    if (!decided(r, x)) {
      fill_check();
      return finish(SynthesisStatus::kSolverFailed, "DSDP failed at beta = " + fmt(x * scale) + ": " + r.why +
                                                        "; M and beta hold the best pair verified before");
    }
    if (r.kind == Test::kFeasible)
      accept(r, x);
    else
      hi = x;
    at_lo = steps && hi - lo <= 0.5 * width;
  }
  fill_check();
  const bool converged = (hi - lo) * scale <= opts.beta_tolerance;
  std::string msg = "beta = " + fmt(res.beta) + " (bracket [" + fmt(res.beta) + ", " + fmt(res.beta_upper) +
                    "]), cond(M) = " + fmt(res.condition_number) + ", max residual eigenvalue " +
                    fmt(res.max_residual_eigenvalue) + " over " + std::to_string(K) + " samples";
  if (!converged) msg += " (bisection limit reached before beta_tolerance)";
  if (res.unresolved_tests > 0)
    msg += "; " + std::to_string(res.unresolved_tests) + " rate(s) rejected at DSDP's resolution" + notes;
  if (res.beta > 0.0) return finish(SynthesisStatus::kOk, "contracting: " + msg);
  return finish(SynthesisStatus::kNotContracting, "not contracting: best rate is non-positive (spectral bound " +
                                                      fmt(res.beta_spectral_bound) + "); " + msg);
}

MetricSynthesisResult synthesize_discrete_metric(const std::vector<Mat>& Phi, double h,
                                                 const MetricSynthesisOptions& opts) {
  const auto t0 = Clock::now();
  if (!(h > 0.0) || !std::isfinite(h)) throw_usage("synthesize_discrete_metric: the period must be > 0");
  if (Phi.empty()) throw_usage("synthesize_discrete_metric: no samples");
  const Eigen::Index m = Phi[0].rows();
  for (const Mat& p : Phi)
    if (p.rows() != m || p.cols() != m || !p.allFinite())
      throw_usage("synthesize_discrete_metric: samples must be finite and all " + std::to_string(m) + " x " +
                  std::to_string(m));
  const Mat I = Mat::Identity(m, m);
  auto rate_in = [&](const Mat& M) {  // min over the maps of the rate in M
    const MetricRate in_M(M);
    double r = std::numeric_limits<double>::infinity();
    for (const Mat& p : Phi) r = std::min(r, in_M.discrete(p, h));
    return r;
  };
  MetricSynthesisResult res;
  double rho = 0.0;
  for (const Mat& p : Phi) rho = std::max(rho, spectral_radius(p));
  double lo = rate_in(I), hi = -2.0 * std::log(rho) / h;
  hi = std::max(hi, lo);
  res.beta_spectral_bound = hi;
  Mat M_lo = I;
  MetricSynthesisOptions inner = opts;
  inner.min_beta = 0.0;
  inner.max_bisections = 0;
  std::vector<Mat> Ac(Phi.size());
  while (hi - lo > opts.beta_tolerance && res.bisections < opts.max_bisections) {
    const double mid = 0.5 * (lo + hi);
    const double sc = std::exp(0.5 * mid * h);
    bool ok = true;
    for (std::size_t i = 0; i < Phi.size() && ok; ++i) {
      const Mat P = sc * Phi[i];
      Eigen::PartialPivLU<Mat> lu(P + I);
      if (!(std::abs(lu.determinant()) > 1e-12))
        ok = false;
      else
        Ac[i] = lu.solve(P - I);
    }
    ++res.bisections;
    bool feasible = false;
    if (ok) {
      const MetricSynthesisResult r = synthesize_metric(Ac, inner);
      res.solver_calls += r.solver_calls;
      res.unresolved_tests += r.unresolved_tests;
      res.working_set_size = std::max(res.working_set_size, r.working_set_size);
      if ((r.status == SynthesisStatus::kOk || r.status == SynthesisStatus::kNotContracting) && r.M.size() != 0) {
        feasible = true;
        M_lo = r.M;
      }
    }
    if (feasible)
      lo = mid;
    else
      hi = mid;
  }
  Eigen::SelfAdjointEigenSolver<Mat> esM(M_lo, Eigen::EigenvaluesOnly);
  res.M = 0.5 * (M_lo + M_lo.transpose()) / esM.eigenvalues().minCoeff();
  Eigen::SelfAdjointEigenSolver<Mat> es2(res.M, Eigen::EigenvaluesOnly);
  res.min_eigenvalue_M = es2.eigenvalues().minCoeff();
  res.condition_number = es2.eigenvalues().maxCoeff() / res.min_eigenvalue_M;
  res.beta = rate_in(res.M) + 0.0;
  res.beta_upper = hi;
  double rmax = -std::numeric_limits<double>::infinity();
  for (const Mat& p : Phi) {
    const Mat S = p.transpose() * res.M * p - std::exp(-res.beta * h) * res.M;
    rmax = std::max(rmax, lambda_max_sym(0.5 * (S + S.transpose())));
  }
  res.max_residual_eigenvalue = rmax;
  const std::string msg = "beta_d = " + fmt(res.beta) + " (bracket [" + fmt(lo) + ", " + fmt(hi) +
                          "]), cond(M) = " + fmt(res.condition_number) + " over " + std::to_string(Phi.size()) +
                          " one-period maps, h = " + fmt(h) + " s";
  res.status = res.beta > 0.0 ? SynthesisStatus::kOk : SynthesisStatus::kNotContracting;
  res.message = (res.beta > 0.0 ? "contracting: "
                                : "not contracting: best rate is non-positive (spectral bound " +
                                      fmt(res.beta_spectral_bound) + "); ") +
                msg;
  res.solve_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return res;
}

}  // namespace contrail
