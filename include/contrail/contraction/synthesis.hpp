#pragma once
/// @file
/// Synthesis of a constant contraction metric from Jacobian samples, by
/// bisection on the contraction rate over semidefinite feasibility problems,
/// and an independent check of the result with Eigen. Each problem goes first
/// to a built-in dense primal-dual interior-point solver for such small block
/// problems (src/contraction/small_sdp.hpp), then, when that run does not
/// decide the test, to DSDP under several settings in turn. The solvers only
/// propose: acceptance is the Eigen check, rejection needs a converged run
/// with a negative optimum, and the upper end comes from a dual certificate
/// checked here (so a solver's inaccuracy can cost precision, never soundness).
///
/// Problem. Given samples A_1, ..., A_K (each m x m: Jacobians of the closed
/// loop error dynamics, m = 2n for n degrees of freedom), find a constant
/// symmetric M and the largest rate beta with
///
///     A_i' M + M A_i + beta M <= 0   for all i,          (LMI)
///     I <= M <= c I,               c = max_condition.     (normalisation)
///
/// With V = dx' M dx, (LMI) gives dV/dt <= -beta V along every sampled
/// Jacobian, i.e. the M-distance between trajectories shrinks like
/// exp(-beta t / 2) (for beta > 0).
///
/// Normalisation. (LMI) is homogeneous in M, so M must be normalised. The
/// bound I <= M <= c I is used because it (a) excludes the trivial M = 0 and
/// keeps M uniformly positive definite without an arbitrary scale (any
/// feasible M can be rescaled so that lambda_min(M) = 1), (b) bounds the
/// condition number cond(M) <= c, which is what the tube radius and any
/// Euclidean bound derived from the metric depend on (a trace normalisation
/// tr M = 1 would leave cond(M) unbounded, so "optimal" rates could come with
/// useless, arbitrarily ill-conditioned metrics), and (c) keeps the SDP
/// bounded and strictly feasible, which interior-point solvers need.
/// The best rate is therefore the best rate over metrics with cond(M) <= c; it
/// can be below the unconstrained supremum for very non-normal samples.
///
/// Bisection range. Both ends are known before any SDP is solved:
///  - beta_lo = -max_i lambda_max(A_i + A_i') is feasible with M = I (the
///    logarithmic-norm bound), for every c >= 1;
///  - beta_hi = -2 max_i max Re lambda(A_i) is an upper bound for every common
///    M > 0 (of any condition number): if A_i v = lambda v, then
///    v^* (A_i' M + M A_i) v = 2 Re(lambda) v^* M v <= -beta v^* M v, and
///    v^* M v > 0, so Re(lambda) <= -beta / 2.
/// Feasibility is monotone in beta (if (M, beta) is feasible, so is
/// (M, beta') for beta' < beta, because M > 0), so bisection on [beta_lo,
/// beta_hi] is valid. Negative rates are allowed: for samples that are not
/// contracting (beta_hi <= 0) the result reports the best, non-positive rate
/// and the status kNotContracting, never a positive certificate.
///
/// Feasibility test at a fixed beta. The SDP solver solves (in DSDP's dual form)
///
///     maximise t  over  M = M' (m(m+1)/2 unknowns) and t
///     subject to  -(A_i' M + M A_i + beta M) - t I >= 0   (i in W),
///                 M - I >= 0,   c I - M >= 0,
///
/// on a working set W of samples (internally the bounds are imposed as
/// c^-1/2 I <= M <= c^1/2 I, the same set scaled by c^-1/2, which keeps the
/// variables far from DSDP's internal limits for any c). The LMI holds at
/// beta on W iff the optimal t* >= 0; since M >= I, t* >= beta_W - beta where
/// beta_W is the optimum rate over W. The solver's answer is never the certificate:
/// the candidate M is checked on ALL K samples with Eigen (symmetric
/// eigenvalues) and beta is accepted iff M > 0 and
///
///     max_i lambda_max(A_i' M + M A_i + beta M) <= feasibility_margin * s,
///     s = lambda_max(M) (2 max_i ||A_i||_F + |beta|).
///
/// Otherwise:
///  - if samples outside W are violated, the worst ones (max_cuts_per_round)
///    are added to W and the SDP is solved again (cutting planes / active
///    set: the SDP sees a few dozen of the K samples, the certificate is
///    checked on all of them; W persists across the bisection);
///  - beta is rejected if a solver shows t* < 0 on W (W is a subset, so beta
///    is infeasible for all samples): a converged run (the built-in solver's
///    optimum, or DSDP_CONVERGED with DSDP_PDFEASIBLE) with t < 0, or a run stopped by numerical difficulties
///    whose primal objective, an upper bound on t*, is negative with a
///    feasible primal point and a small duality gap;
///  - a run that ends without a decision (short steps, indefinite Schur
///    matrix, "numerical error", a point that does not verify) is repeated
///    with DSDP, then with other DSDP settings (solve to optimality, penalty, trust radius,
///    interior starting point, step tolerance). If none decides but DSDP's
///    primal bound shows t* < 1e-6 (normalised units), beta is within the
///    solver's resolution of the optimum and is rejected; this is counted in
///    unresolved_tests and named in the message. Otherwise the synthesis ends
///    with kSolverFailed.
/// A rejection only ever lowers the upper end of the bracket; no rate is
/// reported that the Eigen check did not accept.
///
/// Bracket steps (MetricSynthesisOptions::bracket_steps, the default). Each
/// test is then solved to optimality (no early stop), and a test moves the
/// ends of the bracket by more than its own point:
///  - Lower end: a verified M certifies by itself, on all samples, the rate
///        beta(M) = min_i lambda_min(-L^-1 (A_i'M + M A_i) L^-T),  M = L L',
///    (the largest beta with A_i'M + M A_i + beta M <= 0 for all i; at least
///    beta + t / lambda_max(M) for the M of a test with margin t). beta(M) is
///    confirmed by the same Eigen check before lo moves there (a
///    Dinkelbach step for this generalized-eigenvalue problem).
///  - Upper end: the solver's primal matrices X_w >= 0 of the LMI blocks (any
///    run, converged or not; projected onto the PSD cone and scaled to
///    sum_w tr X_w = 1) are a dual certificate. For every M in the scaled
///    normalisation a I <= M <= b I (a = c^-1/2, b = c^1/2) and every t that
///    satisfies the LMI blocks at a rate beta',
///        t <= -sum_w <A_w'M + M A_w + beta' M, X_w> = -<M, G(beta')>
///          <= phi(beta') = -a tr G(beta')_+ + b tr G(beta')_-,
///        G(beta') = sum_w (A_w X_w + X_w A_w') + beta' sum_w X_w,
///    so every beta' with phi(beta') < 0 (minus a round-off guard) is
///    infeasible on W, hence on all samples. phi is convex and non-increasing
///    in beta', and its root (found by bisection, with Eigen only) lowers hi.
///    This holds whatever the solver reports, for the tested beta and any other.
///  - Next point: the solver's optimum also gives the derivative of t* in beta,
///    -<M, S> (S = sum_w X_w), and with it the Newton estimate
///    beta + t* / <M, S> of the working-set optimum. The next test is there
///    when it lies inside the bracket (but at least a tenth of the way up
///    from lo); otherwise lo itself after a test that halved the bracket
///    (its optimal M moves lo again), otherwise the midpoint. A test at lo
///    that does not confirm lo, or a Newton point DSDP cannot decide, only
///    switches to the midpoint; a rejected Newton point is a rejection like
///    a midpoint's.
/// The stopping rule (bracket width <= beta_tolerance) and the meaning of
/// beta and beta_upper are the same as for plain bisection; bisections then
/// counts all feasibility tests (midpoints, lo and Newton points). On the
/// default certify scenario this takes about a fifth of the SDP solves, and
/// the optimal M's violate fewer samples outside W, so W stays smaller.
///
/// Result. M is returned scaled to lambda_min(M) = 1 (so I <= M <= cond(M) I,
/// cond(M) <= c); beta is the largest accepted rate, within beta_tolerance of
/// the smallest rejected one (beta_upper) unless max_bisections ran out.
/// The status is kOk for beta > 0 and kNotContracting for beta <= 0.
///
/// Samples are scaled internally by 1 / max_i ||A_i||_F (beta scales the same
/// way); all reported numbers are in the units of the input.
///
/// The built-in solver keeps no state: syntheses on several threads run in
/// parallel. DSDP is not thread-safe (it keeps static event logs); calls into
/// it are serialised by a process-wide mutex. DSDP itself prints nothing during a
/// normal solve; on an internal error it writes a trace to stdout, which the
/// library cannot redirect.

#include <limits>
#include <string>
#include <vector>

#include "contrail/core/types.hpp"

namespace contrail {

/// Settings of synthesize_metric().
struct MetricSynthesisOptions {
  /// c >= 1 in I <= M <= c I: the largest condition number allowed for M.
  double max_condition = 1e4;
  /// Bisection stops when the bracket [feasible beta, rejected beta] is at
  /// most this wide (absolute, in the units of the samples, 1/s). > 0.
  double beta_tolerance = 1e-4;
  /// Upper limit on the number of feasibility tests (SDPs at one rate:
  /// bisection midpoints and bracket-step points). >= 0.
  int max_bisections = 60;
  /// Relative tolerance of the independent Eigen check (see file comment):
  /// a pair (M, beta) is accepted iff max_i lambda_max(A_i'M + M A_i + beta M)
  /// <= feasibility_margin * lambda_max(M) * (2 max_i ||A_i||_F + |beta|).
  /// >= 0; the default is a few hundred times the double round-off.
  double feasibility_margin = 1e-10;
  /// Smallest rate of interest. When finite and above the logarithmic-norm
  /// bound beta_lo, the synthesis first tests this rate and returns
  /// kInfeasible if no metric achieves it (or if it exceeds the spectral upper
  /// bound beta_hi). -infinity (default): the search starts at beta_lo.
  double min_beta = -std::numeric_limits<double>::infinity();
  /// Most samples added to the working set per cutting-plane round. >= 1.
  int max_cuts_per_round = 4;
  /// true (default): the bracket steps of the file comment (each test solved
  /// to optimality; the verified metric's own rate raises the lower end, the
  /// dual certificate lowers the upper end, tests alternate between the lower
  /// end and the midpoint). false: plain bisection with feasibility runs that
  /// stop at the first t > 0 (the reference the steps are tested against).
  bool bracket_steps = true;
  /// true: every SDP goes to DSDP alone, without the built-in small solver
  /// first (the cross-check of that solver; about ten times slower on the
  /// run's 4 x 4 problems).
  bool dsdp_only = false;
};

/// Outcome of synthesize_metric().
enum class SynthesisStatus {
  kOk,              ///< verified M with beta > 0: the samples contract at rate beta in M
  kNotContracting,  ///< verified M, but the best rate found is beta <= 0: no contraction certificate
  kInfeasible,      ///< no M with I <= M <= c I achieves min_beta (only with a finite min_beta)
  kSolverFailed,    ///< neither SDP solver converged, or one reported an infeasible or unbounded problem
};
std::string to_string(SynthesisStatus status);  ///< "ok", "not_contracting", "infeasible", "solver_failed"

/// Result of synthesize_metric(). All numbers are in the units of the input.
struct MetricSynthesisResult {
  SynthesisStatus status = SynthesisStatus::kSolverFailed;
  std::string message;  ///< one line: what was found, or why it failed
  /// The metric of the best verified pair (M, beta). For kOk and
  /// kNotContracting this is the result; for kSolverFailed it is the best pair
  /// verified before the failure (still valid for that beta, but the
  /// bisection was not completed); empty for kInfeasible.
  Mat M;
  double beta = std::numeric_limits<double>::quiet_NaN();  ///< rate of the verified pair
  /// Upper end of the final bisection bracket: the smallest rate rejected
  /// (numerically, with the condition bound) or the spectral bound beta_hi.
  double beta_upper = std::numeric_limits<double>::quiet_NaN();
  double beta_spectral_bound = std::numeric_limits<double>::quiet_NaN();  ///< -2 max_i max Re lambda(A_i)
  double condition_number = std::numeric_limits<double>::quiet_NaN();     ///< lambda_max(M) / lambda_min(M)
  /// Independent check, over all samples: max_i lambda_max(A_i' M + M A_i + beta M).
  double max_residual_eigenvalue = std::numeric_limits<double>::quiet_NaN();
  double min_eigenvalue_M = std::numeric_limits<double>::quiet_NaN();  ///< lambda_min(M) (> 0 for a valid M)
  /// Feasibility tests (an SDP at one rate, with its cutting-plane rounds):
  /// bisection midpoints and, with bracket_steps, the lo and Newton points.
  int bisections = 0;
  int solver_calls = 0;      ///< SDP solves, both solvers (several per test when cutting planes are added)
  int dsdp_calls = 0;        ///< of which DSDP's: what the built-in solver left undecided (or all, with dsdp_only)
  int working_set_size = 0;  ///< samples in the SDP working set at the end
  /// Bisection tests whose sign DSDP could not decide with any of its
  /// settings but whose optimum it bounds by a tiny margin (t* < 1e-6 in the
  /// normalised problem): rejected "at the solver's resolution" (listed in
  /// the message). Such a rejection only lowers beta_upper, never beta.
  int unresolved_tests = 0;
  double solve_time_s = 0.0;  ///< wall time of the whole synthesis
  /// The SDP solvers, first to last: the built-in one (src/contraction/small_sdp.hpp), then DSDP.
  std::string solver = "built-in interior point, DSDP 5.8 fallback";
};

/// Synthesises a constant metric for the samples A (see the file comment).
/// Throws Error (kUsage) for an empty list, non-square or mismatched samples,
/// non-finite entries, or invalid options (max_condition < 1, beta_tolerance
/// <= 0, max_bisections < 0, feasibility_margin < 0, max_cuts_per_round < 1,
/// min_beta NaN or +infinity).
MetricSynthesisResult synthesize_metric(const std::vector<Mat>& A, const MetricSynthesisOptions& opts = {});

/// The discrete-time counterpart for the one-period maps Phi_i of a sampled
/// loop with period h > 0: a constant M (I <= M <= c I) and the largest rate
/// beta_d with
///
///     Phi_i' M Phi_i <= exp(-beta_d h) M   for all i,
///
/// so that dx' M dx shrinks by exp(-beta_d h) per period (beta_d is in 1/s,
/// comparable with the continuous rate). Bisection on beta_d between the
/// identity metric's rate and the spectral bound -2 ln(max_i rho(Phi_i)) / h.
/// Each test maps the Stein inequality to a continuous one by the Cayley
/// transform: with P_i = exp(beta_d h / 2) Phi_i and A_i = (P_i + I)^-1 (P_i - I),
///     P_i' M P_i - M = 2 (I - A_i)^-T (A_i' M + M A_i) (I - A_i)^-1,
/// a congruence, so P_i' M P_i <= M iff A_i' M + M A_i <= 0, which
/// synthesize_metric() decides (DSDP, checked with Eigen). The reported beta
/// is recomputed from the returned M on every Phi_i with
/// discrete_contraction_rate() (closed_loop.hpp's formula); beta_spectral_bound
/// is the discrete spectral bound. Same options and statuses as
/// synthesize_metric() (min_beta is ignored).
MetricSynthesisResult synthesize_discrete_metric(const std::vector<Mat>& Phi, double h,
                                                 const MetricSynthesisOptions& opts = {});

/// Radius of the error tube implied by a metric for a bounded disturbance,
/// with the rate convention of synthesize_metric (A'M + M A + beta M <= 0).
/// For de/dt = A(t) e + w, |w| <= d, W = sqrt(e' M e) obeys
/// dW/dt <= -(beta / 2) W + sqrt(lambda_max(M)) d, so ultimately
/// W <= 2 sqrt(lambda_max) d / beta and |e| <= W / sqrt(lambda_min), i.e.
///
///     radius = 2 sqrt(cond(M)) d / beta.
///
/// (The factor 2 is because beta is the decay rate of e'Me; for the distance
/// rate lambda = beta / 2 this reads sqrt(cond(M)) d / lambda.) Returns
/// +infinity for beta <= 0. Throws Error (kUsage) for a condition number < 1,
/// a negative disturbance bound, or a non-finite/NaN argument (beta may be
/// any finite value).
double error_tube_radius(double condition_number, double beta, double disturbance_bound);

}  // namespace contrail
