#include "contrail/simulation/simulate.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/simulation/engine.hpp"

namespace contrail {

IntegratorKind parse_integrator(const std::string& name) {
  if (name == "rk4") return IntegratorKind::kRk4;
  if (name == "dopri5") return IntegratorKind::kDopri5;
  if (name == "cvode_bdf" || name == "bdf") return IntegratorKind::kCvodeBdf;
  throw_usage("simulation.integrator: unknown integrator '" + name + "' (expected rk4, dopri5 or cvode_bdf)");
}

std::string to_string(IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::kRk4:
      return "rk4";
    case IntegratorKind::kDopri5:
      return "dopri5";
    case IntegratorKind::kCvodeBdf:
      return "cvode_bdf";
  }
  return "?";
}

OutputInput parse_output_input(const std::string& name) {
  if (name == "controller") return OutputInput::kController;
  if (name == "dynamics") return OutputInput::kDynamics;
  throw_usage("simulation.output_input: unknown source '" + name + "' (expected controller or dynamics)");
}

std::string to_string(OutputInput kind) { return kind == OutputInput::kDynamics ? "dynamics" : "controller"; }

std::string to_string(RunStatus status) {
  switch (status) {
    case RunStatus::kOk:
      return "ok";
    case RunStatus::kDiverged:
      return "diverged";
    case RunStatus::kInertiaNotSpd:
      return "inertia_not_spd";
    case RunStatus::kStepUnderflow:
      return "step_underflow";
    case RunStatus::kMaxSteps:
      return "max_steps";
    case RunStatus::kInterrupted:
      return "interrupted";
  }
  return "?";
}

void validate(const SimulationOptions& o) {
  auto positive = [](double v, const char* key) {
    if (!std::isfinite(v) || !(v > 0.0)) {
      std::ostringstream os;
      os << "simulation." << key << ": must be > 0 (got " << v << ")";
      throw_usage(os.str());
    }
  };
  if (!std::isfinite(o.t0)) throw_usage("simulation.t0: must be finite");
  positive(o.horizon, "horizon");
  positive(o.output_dt, "output_dt");
  positive(o.state_bound, "state_bound");
  if (o.integrator == IntegratorKind::kRk4) positive(o.dt, "dt");
  if (o.integrator != IntegratorKind::kRk4) {
    positive(o.rtol, "rtol");
    positive(o.atol, "atol");
  }
  if (!std::isfinite(o.h_max) || o.h_max < 0.0) throw_usage("simulation.h_max: must be >= 0 (0: no limit)");
  if (!std::isfinite(o.control_rate) || o.control_rate < 0.0)
    throw_usage("simulation.control_rate: must be >= 0 (0: continuous control)");
  if (o.output_dt > o.horizon) throw_usage("simulation.output_dt: must not exceed the horizon");
  if (o.max_steps < 1) throw_usage("simulation.max_steps: must be >= 1");

  // Ranges: what the integrators and the output grid can represent.
  const double t1 = o.t0 + o.horizon;
  if (!std::isfinite(t1))
    throw_usage("simulation.horizon: t0 + horizon = " + message_number(o.t0) + " + " + message_number(o.horizon) +
                " overflows (expected a finite end time: shorten simulation.horizon)");
  const double end_tol = kEndTolerance * std::max(1.0, std::abs(t1));
  if (!(o.horizon > end_tol))
    throw_usage("simulation.horizon: is " + message_number(o.horizon) +
                ", too short to resolve at t0 = " + message_number(o.t0) +
                " (a run ends within 1e-12 x max(1, |t0 + horizon|) = " + message_number(end_tol) +
                " of its end; expected a horizon > " + message_number(end_tol) + ", or a simulation.t0 nearer 0)");
  const double rows = output_rows(o);
  if (!(rows <= kMaxOutputRows)) {
    const std::string key = output_grid_key(o);
    const bool dt_first = key == "simulation.output_dt";
    throw_usage(key + ": is " + message_number(dt_first ? o.output_dt : o.horizon) +
                ": the output grid would have about " + message_number(rows) +
                " rows (horizon / output_dt + 1), more than the " + message_number(kMaxOutputRows) +
                " a run can index (" +
                (dt_first ? "raise simulation.output_dt, or shorten simulation.horizon"
                          : "shorten simulation.horizon, or raise simulation.output_dt") +
                ")");
  }
  const double res = kStepResolution * std::max({1.0, std::abs(o.t0), std::abs(t1)});
  const auto resolvable = [&](double step, const std::string& key, const char* what) {
    if (step >= res) return;
    throw_usage("simulation." + key + ": is " + message_number(step) +
                ", below the time resolution near t = " + message_number(std::abs(o.t0) > std::abs(t1) ? o.t0 : t1) +
                " (" + what + " must be >= 1e-14 x max(1, |t0|, |t0 + horizon|) = " + message_number(res) + ")");
  };
  resolvable(o.output_dt, "output_dt", "the output spacing");
  // Fixed (rk4) or bounded (h_max) steps: their count must fit in max_steps.
  const auto countable = [&](double step, const std::string& key, const std::string& need) {
    const double steps = std::ceil(o.horizon / step - 1e-9);
    if (steps > static_cast<double>(o.max_steps))
      throw_usage("simulation." + key + ": " + need + message_number(steps) + " steps (horizon / " + key +
                  ") to cover the horizon, more than simulation.max_steps = " + std::to_string(o.max_steps) +
                  " (raise simulation." + key + " or simulation.max_steps, or shorten simulation.horizon)");
  };
  if (o.integrator == IntegratorKind::kRk4) {
    resolvable(o.dt, "dt", "the RK4 step");
    countable(o.dt, "dt", "rk4 needs about ");
  } else if (o.h_max > 0.0) {
    resolvable(o.h_max, "h_max", "the largest step");
    countable(o.h_max, "h_max", "steps of at most h_max need at least ");
  }
}

double output_rows(const SimulationOptions& o) {
  // As the runner counts them: grid points k = 0 .. floor(ratio), then the horizon when off the grid.
  const double ratio = o.horizon / o.output_dt;
  const double n_out = std::floor(ratio + 1e-9);
  return n_out + 1.0 + (std::abs(ratio - n_out) > 1e-9 ? 1.0 : 0.0);
}

std::string output_grid_key(const SimulationOptions& o) {
  const SimulationOptions defaults;
  const double finer = defaults.output_dt / o.output_dt, longer = o.horizon / defaults.horizon;
  return finer > longer ? "simulation.output_dt" : "simulation.horizon";
}

namespace {

// Dormand-Prince 5(4) tableau (Dormand & Prince 1980) and the continuous
// extension of Shampine (1986) / Hairer-Norsett-Wanner (dense output, order 4).
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176, a65 = -5103.0 / 18656;
constexpr double a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784, a76 = 11.0 / 84;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200, e6 = 22.0 / 525,
                 e7 = -1.0 / 40;
constexpr double d1 = -12715105075.0 / 11282082432, d3 = 87487479700.0 / 32700410799, d4 = -10690763975.0 / 1880347072,
                 d5 = 701980252875.0 / 199316789632, d6 = -1453857185.0 / 822651844, d7 = 69997945.0 / 29380423;

class Runner {
 public:
  Runner(const TruePlant& plant, const Reference& ref, const Controller& ctrl, const SimulationOptions& o,
         Observer& obs, SimulationStats& stats)
      : plant_(plant),
        ref_(ref),
        ctrl_(ctrl),
        o_(o),
        obs_(obs),
        stats_(stats),
        n_(plant.dof()),
        pws_(plant.make_workspace()),
        cws_(ctrl.make_workspace()),
        qr_(n_),
        qrd_(n_),
        qrdd_(n_),
        u_(n_),
        ua_(n_),
        qdd_(n_) {
    const int m = 2 * n_;
    for (auto* v :
         {&k1_, &k2_, &k3_, &k4_, &k5_, &k6_, &k7_, &ytmp_, &ynew_, &yerr_, &r2_, &r3_, &r4_, &r5_, &yout_, &ydout_})
      v->resize(m);
    tf_ = o.t0 + o.horizon;
    const double ratio = o.horizon / o.output_dt;
    n_out_ = static_cast<long>(std::floor(ratio + 1e-9));
    extra_final_ = std::abs(ratio - static_cast<double>(n_out_)) > 1e-9;
    // With input limits the dynamics give the applied input only: the
    // commanded one at an output sample comes from the controller.
    rated_ = plant.has_rate_limits() && o.control_rate > 0.0;
    limited_ = plant.has_input_limits() || rated_;
    dynamics_input_ = o.output_input == OutputInput::kDynamics && !limited_ && !o.state_only;
  }

  SimulationResult run(CVecRef q0, CVecRef qd0) {
    SimulationResult res;
    Vec y(2 * n_);
    y << q0, qd0;
    t_ = o_.t0;
    next_out_ = 0;
    if (o_.control_rate > 0.0) sample_control(t_, y);
    if (!check_state(y, res)) return finish(res);
    emit_until(t_, y, nullptr);  // the initial sample
    const double Ts = o_.control_rate > 0.0 ? 1.0 / o_.control_rate : o_.horizon;
    long seg = 0;
    h_ = 0.0;
    while (t_ < tf_ - 1e-12 * std::max(1.0, std::abs(tf_))) {
      const double tb = std::min(tf_, o_.t0 + static_cast<double>(seg + 1) * Ts);
      ++seg;
      // Grid points at the next sampling instant wait for its new input.
      seg_end_ = (o_.control_rate > 0.0 && tb < tf_) ? tb : std::numeric_limits<double>::infinity();
      if (o_.control_rate > 0.0 && seg > 1) {
        // u(t) = u_j on [t_j, t_j+1): a grid point at t_j shows the new input.
        sample_control(t_, y);
        emit_range(t_, t_, y, nullptr, [](double, Vec&, Vec*) {});
      }
      bool ok = false;
      switch (o_.integrator) {
        case IntegratorKind::kDopri5:
          ok = segment_dopri(tb, y, res);
          break;
        case IntegratorKind::kRk4:
          ok = segment_rk4(tb, y, res);
          break;
        case IntegratorKind::kCvodeBdf:
          ok = segment_cvode(tb, y, res);
          break;
      }
      if (!ok) return finish(res);
    }
    res.status = RunStatus::kOk;
    res.t_end = t_;
    return finish(res);
  }

 private:
  SimulationResult& finish(SimulationResult& r) {
    if (r.status != RunStatus::kOk) r.t_end = t_fail_;
    return r;
  }

  void sample_control(double t, const Vec& y) {
    ref_.eval(t, qr_, qrd_, qrdd_);
    ctrl_.compute(t, y.head(n_), y.tail(n_), ReferenceSample{qr_, qrd_, qrdd_}, *cws_, u_);
    ++stats_.controller_evaluations;
    hold_ = true;
    // The held applied input: clipped, and moved from the previous sample's
    // by at most the rate limit times the period (the first sample: clipped only).
    plant_.saturate(u_, ua_);
    if (rated_) {
      if (have_prev_) plant_.limit_rate(prev_ua_, 1.0 / o_.control_rate, ua_);
      prev_ua_ = ua_;
      have_prev_ = true;
    }
  }

  void rhs(double t, CVecRef y, VecRef dy) {
    ++stats_.rhs_evaluations;
    if (!hold_) {
      ref_.eval(t, qr_, qrd_, qrdd_);
      ctrl_.compute(t, y.head(n_), y.tail(n_), ReferenceSample{qr_, qrd_, qrdd_}, *cws_, u_);
      ++stats_.controller_evaluations;
    }
    if (!plant_.acceleration(t, y.head(n_), y.tail(n_), hold_ ? ua_ : u_, pws_, qdd_)) {
      plant_fail_ = true;
      if (!std::isfinite(t_fail_plant_)) t_fail_plant_ = t;
      qdd_.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    dy.head(n_) = y.tail(n_);
    dy.tail(n_) = qdd_;
  }

  double grid_time(long k) const {
    if (k > n_out_) return tf_;
    return o_.t0 + static_cast<double>(k) * o_.output_dt;
  }
  long last_index() const { return extra_final_ ? n_out_ + 1 : n_out_; }

  /// Which grid points a step ending at t1 holds: those up to t1 (with a 1e-12
  /// relative slack) and before the segment's end (a sampling instant's point
  /// waits for its new input). Computed once per step: the observer's virtual
  /// call would otherwise make every grid point read the members again.
  struct GridLimits {
    long last;       ///< the last grid index
    double t_upto;   ///< a grid time above this is beyond the step
    double t_below;  ///< a grid time at or above this belongs to the next segment
    bool admits(double tk) const { return tk <= t_upto && tk < t_below; }
  };
  GridLimits grid_limits(double t1) const {
    // No segment end (continuous control): inf, not inf - inf.
    const double t_below = std::isfinite(seg_end_) ? seg_end_ - 1e-12 * std::max(1.0, std::abs(seg_end_)) : seg_end_;
    return {last_index(), t1 + 1e-12 * std::max(1.0, std::abs(t1)), t_below};
  }

  /// The sample at (t, y). `yd`: the integrator's derivative at t (its dense
  /// output's, or f itself at a step end), or nullptr. With
  /// OutputInput::kDynamics and yd given, the continuous loop's input is the
  /// one under which the true plant has that acceleration; otherwise the
  /// controller is called at (t, y).
  /// With SimulationOptions::state_only the sample holds t, q and qd only
  /// (emit_state); the dispatch stays small and inline, so that the grid loops
  /// do not pay for emit_full's frame, which holds the reference and input paths.
  void emit(double t, const Vec& y, const Vec* yd) {
    if (o_.state_only)
      emit_state(t, y.data());
    else
      emit_full(t, y, yd);
  }
  void emit_full(double t, const Vec& y, const Vec* yd) {
    const CVecMap q(y.data(), n_), qd(y.data() + n_, n_);
    ref_.eval(t, qr_, qrd_, qrdd_);
    if (!hold_) {
      if (yd && dynamics_input_) {
        plant_.input(t, y.head(n_), y.tail(n_), yd->tail(n_), pws_, u_);
      } else {
        ctrl_.compute(t, y.head(n_), y.tail(n_), ReferenceSample{qr_, qrd_, qrdd_}, *cws_, u_);
        ++stats_.controller_evaluations;
      }
    }
    if (limited_ && !hold_) plant_.saturate(u_, ua_);
    obs_.on_sample(Sample{t, q, qd, view(qr_), view(qrd_), view(qrdd_), view(u_), limited_ ? ua_.data() : nullptr});
    ++stats_.output_samples;
  }
  /// The sample of SimulationOptions::state_only: t, q and qd (the 2n values at y).
  void emit_state(double t, const double* y) {
    const CVecMap none(nullptr, 0);
    obs_.on_sample(Sample{t, CVecMap(y, n_), CVecMap(y + n_, n_), none, none, none, none, nullptr});
    ++stats_.output_samples;
  }

  /// Emits every grid point with time <= t1 not yet emitted, interpolating in
  /// the step [t0s, t1] with `interp(theta, y, yd)` (yd: nullptr, or the
  /// interpolant's time derivative to fill); yd1: the derivative at t1 or
  /// nullptr.
  template <class Interp>
  void emit_range(double t0s, double t1, const Vec& y1, const Vec* yd1, Interp&& interp) {
    const double hstep = t1 - t0s;
    const GridLimits lim = grid_limits(t1);
    while (next_out_ <= lim.last) {
      const double tk = grid_time(next_out_);
      if (!lim.admits(tk)) break;
      const double theta = hstep > 0 ? (tk - t0s) / hstep : 1.0;
      if (theta >= 1.0 - 1e-12) {
        emit(tk, y1, yd1);
      } else {
        Vec* yd = dynamics_input_ && !hold_ ? &ydout_ : nullptr;
        interp(theta, yout_, yd);
        emit(tk, yout_, yd);
      }
      ++next_out_;
    }
  }
  void emit_until(double t, const Vec& y, std::nullptr_t) {
    emit_range(t, t, y, nullptr, [](double, Vec&, Vec*) {});
  }

  /// Finite and within the state bound (a plain loop: called at every output sample).
  bool within_bound(const Vec& y) const {
    // Finite and |y_i| <= state_bound in one comparison without a branch per
    // entry: NaN compares false, and so does inf against a limit of at most
    // the largest double (a bound of inf admits every finite value).
    const double limit = std::min(o_.state_bound, std::numeric_limits<double>::max());
    bool inside = true;
    for (Eigen::Index i = 0; i < y.size(); ++i) inside &= std::abs(y[i]) <= limit;
    return inside;
  }

  /// After a step, or at a sample that left the bound: the plant's inertia,
  /// the state's bound, the cancel callback, the step limit and the progress.
  bool check_state(const Vec& y, SimulationResult& res) {
    if (plant_fail_) {
      res.status = RunStatus::kInertiaNotSpd;
      t_fail_ = t_fail_plant_;
      std::ostringstream os;
      os << "the true plant's inertia matrix is not positive definite at t = " << t_fail_plant_;
      res.message = os.str();
      return false;
    }
    if (!within_bound(y)) {
      res.status = RunStatus::kDiverged;
      t_fail_ = t_;
      std::ostringstream os;
      os << "the state " << (y.allFinite() ? "left the bound " + std::to_string(o_.state_bound) : "became NaN/Inf")
         << " at t = " << t_;
      res.message = os.str();
      return false;
    }
    if (o_.cancel && o_.cancel()) {
      res.status = RunStatus::kInterrupted;
      t_fail_ = t_;
      res.message = "interrupted";
      return false;
    }
    if (stats_.steps > o_.max_steps) {
      res.status = RunStatus::kMaxSteps;
      t_fail_ = t_;
      res.message = "more than " + std::to_string(o_.max_steps) + " integrator steps";
      return false;
    }
    if (o_.progress) {
      const double frac = (t_ - o_.t0) / o_.horizon;
      if (frac >= next_progress_) {
        o_.progress(frac);
        next_progress_ = frac + 0.01;
      }
    }
    return true;
  }

  bool segment_rk4(double tb, Vec& y, SimulationResult& res) {
    const double span = tb - t_;
    const long m = std::max<long>(1, static_cast<long>(std::ceil(span / o_.dt - 1e-9)));
    const double h = span / static_cast<double>(m);
    rhs(t_, y, k1_);
    for (long i = 0; i < m; ++i) {
      const double t0s = t_;
      ytmp_ = y + 0.5 * h * k1_;
      rhs(t0s + 0.5 * h, ytmp_, k2_);
      ytmp_ = y + 0.5 * h * k2_;
      rhs(t0s + 0.5 * h, ytmp_, k3_);
      ytmp_ = y + h * k3_;
      rhs(t0s + h, ytmp_, k4_);
      ynew_ = y + (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
      const double t1 = (i + 1 == m) ? tb : t0s + h;
      rhs(t1, ynew_, k7_);  // f at the new point: Hermite data and the next k1
      ++stats_.steps;
      t_ = t1;
      if (!check_state(ynew_, res)) return false;
      // Cubic Hermite interpolation (order 4, consistent with RK4).
      emit_range(t0s, t1, ynew_, &k7_, [&](double th, Vec& out, Vec* dout) {
        const double th2 = th * th, th3 = th2 * th;
        out = (2 * th3 - 3 * th2 + 1) * y + (th3 - 2 * th2 + th) * h * k1_ + (-2 * th3 + 3 * th2) * ynew_ +
              (th3 - th2) * h * k7_;
        if (dout)  // d/dt = (1/h) d/dth
          *dout = ((6 * th2 - 6 * th) / h) * y + (3 * th2 - 4 * th + 1) * k1_ + ((6 * th - 6 * th2) / h) * ynew_ +
                  (3 * th2 - 2 * th) * k7_;
      });
      y.swap(ynew_);
      k1_.swap(k7_);
    }
    return true;
  }

  double error_norm(const Vec& y0, const Vec& y1, const Vec& err) const {
    double s = 0.0;
    for (Eigen::Index i = 0; i < y0.size(); ++i) {
      const double sc = o_.atol + o_.rtol * std::max(std::abs(y0[i]), std::abs(y1[i]));
      const double r = err[i] / sc;
      s += r * r;
    }
    return std::sqrt(s / static_cast<double>(y0.size()));
  }

  double initial_step(const Vec& y, const Vec& f0, double span) {
    // Hairer, Norsett & Wanner, "Solving ODEs I", II.4: a first guess from the
    // sizes of y and f, refined by one explicit Euler step.
    const auto norm = [&](const Vec& v) {
      double s = 0.0;
      for (Eigen::Index i = 0; i < v.size(); ++i) {
        const double sc = o_.atol + o_.rtol * std::abs(y[i]);
        s += (v[i] / sc) * (v[i] / sc);
      }
      return std::sqrt(s / static_cast<double>(v.size()));
    };
    const double dn0 = norm(y), dn1 = norm(f0);
    double h0 = (dn0 < 1e-5 || dn1 < 1e-5) ? 1e-6 : 0.01 * dn0 / dn1;
    h0 = std::min(h0, span);
    ytmp_ = y + h0 * f0;
    rhs(t_ + h0, ytmp_, k2_);
    const double dn2 = norm(k2_ - f0) / h0;
    const double mx = std::max(dn1, dn2);
    const double h1 = mx <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / mx, 0.2);
    return std::min({100.0 * h0, h1, span});
  }

  bool segment_dopri(double tb, Vec& y, SimulationResult& res) {
    rhs(t_, y, k1_);
    if (h_ <= 0.0) h_ = initial_step(y, k1_, tb - t_);
    double err_old = 1e-4;
    bool rejected_last = false;
    constexpr double safe = 0.9, beta = 0.04, expo1 = 0.2 - beta * 0.75;
    constexpr double facc1 = 1.0 / 0.2, facc2 = 1.0 / 10.0;
    while (t_ < tb) {
      if (o_.h_max > 0.0) h_ = std::min(h_, o_.h_max);
      bool last = false;
      double h = h_;
      if (t_ + h >= tb - 1e-12 * std::max(1.0, std::abs(tb))) {
        h = tb - t_;
        last = true;
      }
      if (h < 1e-14 * std::max(1.0, std::abs(t_)) * 16.0) {
        res.status = RunStatus::kStepUnderflow;
        t_fail_ = t_;
        std::ostringstream os;
        os << "step size underflow (h = " << h << ") at t = " << t_ << ": the tolerance cannot be met";
        res.message = os.str();
        return false;
      }
      ytmp_ = y + h * a21 * k1_;
      rhs(t_ + c2 * h, ytmp_, k2_);
      ytmp_ = y + h * (a31 * k1_ + a32 * k2_);
      rhs(t_ + c3 * h, ytmp_, k3_);
      ytmp_ = y + h * (a41 * k1_ + a42 * k2_ + a43 * k3_);
      rhs(t_ + c4 * h, ytmp_, k4_);
      ytmp_ = y + h * (a51 * k1_ + a52 * k2_ + a53 * k3_ + a54 * k4_);
      rhs(t_ + c5 * h, ytmp_, k5_);
      ytmp_ = y + h * (a61 * k1_ + a62 * k2_ + a63 * k3_ + a64 * k4_ + a65 * k5_);
      rhs(t_ + h, ytmp_, k6_);
      ynew_ = y + h * (a71 * k1_ + a73 * k3_ + a74 * k4_ + a75 * k5_ + a76 * k6_);
      rhs(t_ + h, ynew_, k7_);
      yerr_ = h * (e1 * k1_ + e3 * k3_ + e4 * k4_ + e5 * k5_ + e6 * k6_ + e7 * k7_);
      double err = error_norm(y, ynew_, yerr_);
      if (!std::isfinite(err)) err = 1e10;  // NaN from a blown-up stage: reject and shrink
      if (plant_fail_ && err <= 1.0) err = 1e10;
      if (err <= 1.0) {
        // Accepted: dense-output coefficients, then emit grid points.
        const double t0s = t_;
        r2_ = ynew_ - y;
        r3_ = h * k1_ - r2_;
        r4_ = r2_ - h * k7_ - r3_;
        r5_ = h * (d1 * k1_ + d3 * k3_ + d4 * k4_ + d5 * k5_ + d6 * k6_ + d7 * k7_);
        ++stats_.steps;
        t_ = last ? tb : t_ + h;
        plant_fail_ = false;
        t_fail_plant_ = std::numeric_limits<double>::quiet_NaN();
        if (!check_state(ynew_, res)) return false;
        emit_range(t0s, t_, ynew_, &k7_, [&](double th, Vec& out, Vec* dout) {
          const double th1 = 1.0 - th;
          out = y + th * (r2_ + th1 * (r3_ + th * (r4_ + th1 * r5_)));
          if (dout) {  // the interpolant's derivative, d/dt = (1/h) d/dth
            const double hs = t_ - t0s;
            ytmp_ = r3_ + th * (r4_ + th1 * r5_);                         // B(th)
            *dout = r2_ + th1 * ytmp_;                                    // C(th)
            *dout += th * (-ytmp_ + th1 * (r4_ + th1 * r5_ - th * r5_));  // + th C'(th)
            *dout /= hs;
          }
        });
        y.swap(ynew_);
        k1_.swap(k7_);
        const double fac11 = std::pow(err, expo1);
        double fac = fac11 / std::pow(err_old, beta);
        fac = std::max(facc2, std::min(facc1, fac / safe));
        double hnew = h / fac;
        if (rejected_last) hnew = std::min(hnew, h);
        err_old = std::max(err, 1e-4);
        rejected_last = false;
        if (!last) h_ = hnew;
      } else {
        ++stats_.rejected_steps;
        const double fac11 = std::pow(std::min(err, 1e10), expo1);
        h_ = h / std::min(facc1, fac11 / safe);
        rejected_last = true;
        plant_fail_ = false;
        // A failing plant that cannot be stepped past: report it when steps vanish.
        if (h_ < 16e-14 * std::max(1.0, std::abs(t_)) && std::isfinite(t_fail_plant_)) {
          plant_fail_ = true;
          return check_state(y, res);
        }
        t_fail_plant_ = std::numeric_limits<double>::quiet_NaN();
        if (stats_.rejected_steps > o_.max_steps) {
          stats_.steps = o_.max_steps + 1;  // reported as kMaxSteps
          return check_state(y, res);
        }
      }
    }
    return true;
  }

  /// SUNDIALS CVODE, BDF with Newton iterations and a dense direct solver
  /// (difference-quotient Jacobian), one internal step per call (CV_ONE_STEP);
  /// the segment end is a hard stop (zero-order-hold switches). Output at grid
  /// points is CVODE's own interpolant, its Nordsieck polynomial of the last
  /// step: from its derivatives D_k at the step end tn (CVodeGetDky, k = 0..q,
  /// once per step that holds a grid point), y(t) = sum_k D_k (t - tn)^k / k!
  /// and y'(t) = sum_k D_k+1 (t - tn)^k / k! at every grid point of the step,
  /// the polynomial that CVode(tout, CV_NORMAL) and CVodeGetDky(t, 0 and 1)
  /// would evaluate there, without two library calls per output sample.
  bool segment_cvode(double tb, Vec& y, SimulationResult& res) {
    if (!cv_) cv_ = std::make_unique<Cvode>(static_cast<int>(y.size()), this, o_);
    Cvode& c = *cv_;
    Eigen::Map<Vec>(N_VGetArrayPointer(c.y), y.size()) = y;
    c.restart(t_);
    CVodeSetStopTime(c.mem, tb);
    while (t_ < tb) {
      sunrealtype tret = t_;
      const int flag = CVode(c.mem, tb, c.y, &tret, CV_ONE_STEP);
      c.collect(stats_);
      if (flag < 0) {
        t_ = tret;
        t_fail_ = tret;
        if (std::isfinite(t_fail_plant_)) {
          plant_fail_ = true;
          return check_state(y, res);
        }
        res.status = (flag == CV_TOO_MUCH_WORK) ? RunStatus::kMaxSteps : RunStatus::kStepUnderflow;
        std::ostringstream os;
        char* name = CVodeGetReturnFlagName(flag);  // malloc'd by SUNDIALS: ours to free
        os << "CVODE failed at t = " << tret << ": " << name;
        std::free(name);
        if (flag == CV_ERR_FAILURE || flag == CV_CONV_FAILURE || flag == CV_TOO_CLOSE)
          os << " (the tolerance cannot be met)";
        res.message = os.str();
        if (res.status == RunStatus::kStepUnderflow && !Eigen::Map<Vec>(N_VGetArrayPointer(c.y), y.size()).allFinite())
          res.status = RunStatus::kDiverged;
        return false;
      }
      const double t_end = (tret >= tb - 1e-12 * std::max(1.0, std::abs(tb))) ? tb : tret;
      y = Eigen::Map<Vec>(N_VGetArrayPointer(c.y), y.size());
      plant_fail_ = false;
      t_fail_plant_ = std::numeric_limits<double>::quiet_NaN();
      // The grid points of this step, each checked against the state bound.
      const bool want_yd = dynamics_input_ && !hold_;
      int q = -1;  // the interpolant's degree, once its derivatives are loaded
      bool yd_ok = false;
      const GridLimits lim = grid_limits(t_end);
      while (next_out_ <= lim.last) {
        const double tk = grid_time(next_out_);
        if (!lim.admits(tk)) break;
        if (q < 0) {
          q = c.load_derivatives(tret, y);
          yd_ok = q >= 1;
        }
        if (q < 0) {  // no interpolant (cannot happen after a successful step): the step end
          yout_ = y;
        } else {
          const double dt = tk - tret;
          interpolate(q, c.D.data(), yout_.size(), dt, yout_.data(), want_yd && yd_ok ? ydout_.data() : nullptr);
        }
        t_ = tk;
        // The interpolant may leave the bound between two step ends; the
        // step's other checks (cancel, step limit, progress) follow its end.
        if (!within_bound(yout_)) return check_state(yout_, res);
        emit(tk, yout_, want_yd && yd_ok ? &ydout_ : nullptr);
        ++next_out_;
      }
      t_ = t_end;
      if (!check_state(y, res)) return false;
    }
    return true;
  }

  /// CVODE's interpolant at dt from the step end, from its derivatives there
  /// (D: m x (q + 1), column k the k-th): Horner in dt, y = sum_k D_k dt^k / k!
  /// and, when `yd` is given, y' = sum_k D_k+1 dt^k / k!, entry by entry. The
  /// degree is a template argument (BDF orders 1 to 5), so that the loops over
  /// it unroll; the arithmetic is the same for every degree.
  template <int Q>
  static void interpolate_degree(const double* __restrict D, Eigen::Index m, double dt, double* __restrict y,
                                 double* __restrict yd) {
    double cy[Q + 1], cyd[Q + 1];
    for (int k = Q - 1; k >= 0; --k) cy[k] = dt / (k + 1);
    for (Eigen::Index i = 0; i < m; ++i) {
      double a = D[i + Q * m];
      for (int k = Q - 1; k >= 0; --k) a = D[i + k * m] + cy[k] * a;
      y[i] = a;
    }
    if (yd == nullptr) return;
    for (int k = Q - 1; k >= 1; --k) cyd[k] = dt / k;
    for (Eigen::Index i = 0; i < m; ++i) {
      double a = D[i + Q * m];
      for (int k = Q - 1; k >= 1; --k) a = D[i + k * m] + cyd[k] * a;
      yd[i] = a;
    }
  }
  static void interpolate(int q, const double* D, Eigen::Index m, double dt, double* y, double* yd) {
    switch (q) {
      case 0:
        return interpolate_degree<0>(D, m, dt, y, nullptr);  // no derivative (yd_ok needs q >= 1)
      case 1:
        return interpolate_degree<1>(D, m, dt, y, yd);
      case 2:
        return interpolate_degree<2>(D, m, dt, y, yd);
      case 3:
        return interpolate_degree<3>(D, m, dt, y, yd);
      case 4:
        return interpolate_degree<4>(D, m, dt, y, yd);
      default:
        return interpolate_degree<5>(D, m, dt, y, yd);  // q <= 5: D has 6 columns (load_derivatives)
    }
  }

  static int cvode_rhs(sunrealtype t, N_Vector yv, N_Vector ydv, void* user) {
    auto* self = static_cast<Runner*>(user);
    const Eigen::Index m = 2 * self->n_;
    Eigen::Map<const Vec> ym(N_VGetArrayPointer(yv), m);
    Eigen::Map<Vec> dm(N_VGetArrayPointer(ydv), m);
    if (!ym.allFinite()) return 1;
    self->rhs(t, ym, dm);
    if (self->plant_fail_) return 1;  // recoverable: CVODE retries with a smaller step
    return dm.allFinite() ? 0 : 1;
  }

  struct Cvode {
    Cvode(int m, Runner* self, const SimulationOptions& o) {
      SUNContext_Create(nullptr, &ctx);
      y = N_VNew_Serial(m, ctx);
      N_VEnableFusedOps_Serial(y, SUNTRUE);
      N_VConst(0.0, y);
      dky = N_VNew_Serial(m, ctx);
      D.resize(m, 6);
      A = SUNDenseMatrix(m, m, ctx);
      LS = SUNLinSol_Dense(y, A, ctx);
      mem = CVodeCreate(CV_BDF, ctx);
      CVodeInit(mem, &Runner::cvode_rhs, o.t0, y);
      CVodeSetUserData(mem, self);
      CVodeSStolerances(mem, o.rtol, o.atol);
      CVodeSetLinearSolver(mem, LS, A);
      CVodeSetMaxNumSteps(mem, 1000000);
      CVodeSetErrHandlerFn(
          mem, [](int, const char*, const char*, char*, void*) {}, nullptr);
      if (o.h_max > 0.0) CVodeSetMaxStep(mem, o.h_max);
    }
    ~Cvode() {
      CVodeFree(&mem);
      SUNLinSolFree(LS);
      SUNMatDestroy(A);
      N_VDestroy(y);
      N_VDestroy(dky);
      SUNContext_Free(&ctx);
    }
    Cvode(const Cvode&) = delete;
    Cvode& operator=(const Cvode&) = delete;
    /// D.col(k) = the k-th derivative of CVODE's interpolant at t (the last
    /// step's end), k = 0..q; returns q, or -1 when it could not be read.
    /// D.col(0) is `y_t`, the state CVode returned at t: the interpolant's
    /// value there (CVODE computes it by the same CVodeGetDky(t, 0) where a
    /// stop time cuts the step short), so one library call fewer per step.
    int load_derivatives(double t, const Vec& y_t) {
      int q = 0;
      if (CVodeGetLastOrder(mem, &q) != CV_SUCCESS) return -1;
      q = std::clamp(q, 0, static_cast<int>(D.cols()) - 1);
      D.col(0) = y_t;
      for (int k = 1; k <= q; ++k) {
        if (CVodeGetDky(mem, t, k, dky) != CV_SUCCESS) return k - 1;
        D.col(k) = Eigen::Map<const Vec>(N_VGetArrayPointer(dky), D.rows());
      }
      return q;
    }
    void restart(double t) {
      CVodeReInit(mem, t, y);
      counted_steps = counted_fails = counted_rhs = 0;
    }
    /// Adds the counters accumulated since the last call (ReInit resets them).
    void collect(SimulationStats& s) {
      long steps = 0, fails = 0, rhs = 0, rhs_ls = 0;
      CVodeGetNumSteps(mem, &steps);
      CVodeGetNumErrTestFails(mem, &fails);
      CVodeGetNumRhsEvals(mem, &rhs);
      CVodeGetNumLinRhsEvals(mem, &rhs_ls);
      s.steps += steps - counted_steps;
      s.rejected_steps += fails - counted_fails;
      counted_steps = steps;
      counted_fails = fails;
      (void)rhs;
      (void)rhs_ls;  // rhs evaluations are counted in Runner::rhs itself
    }
    SUNContext ctx = nullptr;
    N_Vector y = nullptr;
    N_Vector dky = nullptr;  ///< one derivative of the interpolant
    Mat D;                   ///< the interpolant's derivatives at the step end (load_derivatives), BDF order <= 5
    SUNMatrix A = nullptr;
    SUNLinearSolver LS = nullptr;
    void* mem = nullptr;
    long counted_steps = 0, counted_fails = 0, counted_rhs = 0;
  };

  std::unique_ptr<Cvode> cv_;
  const TruePlant& plant_;
  const Reference& ref_;
  const Controller& ctrl_;
  const SimulationOptions& o_;
  Observer& obs_;
  SimulationStats& stats_;
  int n_;
  TruePlantWorkspace pws_;
  std::unique_ptr<ControllerWorkspace> cws_;
  Vec qr_, qrd_, qrdd_, u_, ua_, prev_ua_, qdd_;
  Vec k1_, k2_, k3_, k4_, k5_, k6_, k7_, ytmp_, ynew_, yerr_, r2_, r3_, r4_, r5_, yout_, ydout_;
  bool hold_ = false;
  bool limited_ = false, rated_ = false, have_prev_ = false;
  bool dynamics_input_ = false;
  bool plant_fail_ = false;
  double t_fail_plant_ = std::numeric_limits<double>::quiet_NaN();
  double t_ = 0.0, tf_ = 0.0, h_ = 0.0, t_fail_ = 0.0;
  double next_progress_ = 0.0;
  double seg_end_ = std::numeric_limits<double>::infinity();
  long next_out_ = 0, n_out_ = 0;
  bool extra_final_ = false;
};

}  // namespace

SimulationResult simulate(const TruePlant& plant, const Reference& ref, const Controller& controller, CVecRef q0,
                          CVecRef qd0, const SimulationOptions& options, Observer& observer) {
  validate(options);
  if (plant.engine()) plant.engine()->validate(options);
  const int n = plant.dof();
  if (ref.dof() != n || controller.dof() != n)
    throw_usage("simulation: plant, reference and controller disagree on the number of degrees of freedom");
  if (q0.size() != n || qd0.size() != n)
    throw_usage("initial_state: q and dq must have " + std::to_string(n) + " components");
  if (plant.has_rate_limits() && !(options.control_rate > 0.0) && !plant.engine())
    throw_usage(
        "plant.input_rate_limits: needs a sampled-data loop (simulation.control_rate > 0) or an engine plant: in "
        "continuous time a rate limiter is a state of its own");
  if (plant.engine()) return plant.engine()->simulate(plant, ref, controller, q0, qd0, options, observer);
  const auto start = std::chrono::steady_clock::now();
  SimulationStats stats;
  Runner runner(plant, ref, controller, options, observer, stats);
  SimulationResult res = runner.run(q0, qd0);
  res.stats = stats;
  res.stats.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace contrail
