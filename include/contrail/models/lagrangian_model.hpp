#pragma once
/// @file
/// CRTP helper that turns one templated function into a complete Model with
/// exact derivatives. A derived class provides
///
///     template <class P, class Vt, class Mt>
///     void eval(const P* theta, const Vt& q, const Vt& qd, Mt& N, Mt& C, Vt& G) const;
///
/// (Vt, Mt: Eigen vector/matrix types with scalar S = Vt::Scalar, indexed with () and [];
/// P: double, or Interval for the interval extension of proofs; an eval() taking
/// `const double*` works too, without an interval extension)
/// and `double potential_energy(data, theta, q)`. S is double or Dual; evaluation
/// with Dual gives the exact directional derivatives (forward-mode automatic
/// differentiation) used by inertia_bias_jvp and the CBR kernel. `Dof` is the
/// compile-time number of degrees of freedom, or Eigen::Dynamic (any dof()).
/// No evaluation allocates: with Eigen::Dynamic the scratch is heap storage in
/// the model's Data, sized once by make_data(); with a fixed Dof it is
/// fixed-size Eigen storage local to each evaluation (a compile-time size, so
/// no cap and nothing to size): the compiler keeps it in registers across the
/// model's sin/cos calls, where the kernel's scratch in the data cost the 2-DoF
/// CBR control step 8% more instructions (bench/RESULTS.md).

#include <Eigen/Cholesky>
#include <array>
#include <limits>
#include <type_traits>
#include <utility>

#include "contrail/core/dual.hpp"
#include "contrail/core/error.hpp"
#include "contrail/models/model.hpp"

/// GCC: no straight-line (SLP) vectorization of the geodesic's node loops, whose
/// packed loads of scalar stores stalled on store forwarding (bench/RESULTS.md).
/// Other compilers have no such attribute and get nothing.
#if defined(__GNUC__) && !defined(__clang__)
#define CONTRAIL_NO_SLP_VECTORIZE [[gnu::optimize("no-tree-slp-vectorize")]]
#else
#define CONTRAIL_NO_SLP_VECTORIZE
#endif

namespace contrail {

/// sin(x) and cos(x).
struct SineCosine {
  double sin, cos;
};
/// Both in one call. Declared `const` (no side effect, the result depends on x
/// only: errno is not part of the contract), so the compiler drops a call
/// whose result is unused: the geodesic's sines of coordinates a model does
/// not take the sine of.
[[gnu::const]] SineCosine sine_cosine(double x);

/// The scalar of the coordinates at a geodesic node (LagrangianModel's
/// incremental_geodesic): a DualT<T> that may carry the sine and cosine of its
/// innermost value (`trig`), which the geodesic computes by a rotation
/// recurrence along the straight line instead of a sincos call per node.
/// sin and cos of such a coordinate read them; any arithmetic gives a plain
/// DualT<T> (or, for the sum or difference of two carriers, a carrier by the
/// angle-addition formulas), so a model's eval() written for DualT works
/// unchanged. Compound assignment drops the carried values.
template <class T>
struct TrigDual : DualT<T> {
  double sn = 0.0, cs = 1.0;  ///< sin and cos of value(*this) when `trig`
  bool trig = false;
  constexpr TrigDual() = default;
  constexpr TrigDual(double x) : DualT<T>(x) {}           // NOLINT(google-explicit-constructor)
  constexpr TrigDual(const DualT<T>& x) : DualT<T>(x) {}  // NOLINT(google-explicit-constructor)
  constexpr TrigDual(const DualT<T>& x, SineCosine t) : DualT<T>(x), sn(t.sin), cs(t.cos), trig(true) {}
  TrigDual& operator+=(const DualT<T>& o) { return assign(DualT<T>::operator+=(o)); }
  TrigDual& operator-=(const DualT<T>& o) { return assign(DualT<T>::operator-=(o)); }
  TrigDual& operator*=(const DualT<T>& o) { return assign(DualT<T>::operator*=(o)); }
  TrigDual& operator/=(const DualT<T>& o) { return assign(DualT<T>::operator/=(o)); }

 private:
  TrigDual& assign(DualT<T>&) {
    trig = false;
    return *this;
  }
};

namespace detail {
template <class T>
[[gnu::always_inline]] inline T carried_cos(const T& a, double sn, double cs);
/// sin and cos of a (T: double or Dual) whose innermost value has sine sn and cosine cs.
template <class T>
[[gnu::always_inline]] inline T carried_sin(const T& a, double sn, double cs) {
  if constexpr (std::is_same_v<T, double>) {
    (void)a;
    (void)cs;
    return sn;
  } else {
    return {carried_sin(a.v, sn, cs), carried_cos(a.v, sn, cs) * a.d};
  }
}
template <class T>
[[gnu::always_inline]] inline T carried_cos(const T& a, double sn, double cs) {
  if constexpr (std::is_same_v<T, double>) {
    (void)a;
    (void)sn;
    return cs;
  } else {
    return {carried_cos(a.v, sn, cs), -carried_sin(a.v, sn, cs) * a.d};
  }
}
}  // namespace detail

template <class T>
[[gnu::always_inline]] inline DualT<T> sin(const TrigDual<T>& a) {
  if (!a.trig) return sin(static_cast<const DualT<T>&>(a));
  return {detail::carried_sin(a.v, a.sn, a.cs), detail::carried_cos(a.v, a.sn, a.cs) * a.d};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> cos(const TrigDual<T>& a) {
  if (!a.trig) return cos(static_cast<const DualT<T>&>(a));
  return {detail::carried_cos(a.v, a.sn, a.cs), -detail::carried_sin(a.v, a.sn, a.cs) * a.d};
}
template <class T>
[[gnu::always_inline]] inline TrigDual<T> operator+(const TrigDual<T>& a, const TrigDual<T>& b) {
  TrigDual<T> r(DualT<T>(a.v + b.v, a.d + b.d));
  if (a.trig && b.trig) r = TrigDual<T>(r, {a.sn * b.cs + a.cs * b.sn, a.cs * b.cs - a.sn * b.sn});
  return r;
}
template <class T>
[[gnu::always_inline]] inline TrigDual<T> operator-(const TrigDual<T>& a, const TrigDual<T>& b) {
  TrigDual<T> r(DualT<T>(a.v - b.v, a.d - b.d));
  if (a.trig && b.trig) r = TrigDual<T>(r, {a.sn * b.cs - a.cs * b.sn, a.cs * b.cs + a.sn * b.sn});
  return r;
}

template <class Derived, int Dof>
class LagrangianModel : public Model {
 public:
  template <class S>
  using V = Eigen::Matrix<S, Dof, 1>;
  template <class S>
  using M = Eigen::Matrix<S, Dof, Dof>;
  /// A fixed-size array of Dof values, for the fixed-Dof geodesic (only a fixed
  /// Dof calls it; with Eigen::Dynamic the size 1 only keeps its declaration
  /// well-formed, as clang checks it when the class is instantiated).
  template <class S>
  using FixedArray = std::array<S, (Dof > 0 ? Dof : 1)>;

  /// The arguments and results of one call of eval() over the scalar S.
  template <class S>
  struct Eval {
    explicit Eval(int n) {
      q.resize(n);
      qd.resize(n);
      G.resize(n);
      N.resize(n, n);
      C.resize(n, n);
    }
    V<S> q, qd, G;
    M<S> N, C;
  };

  /// Scratch of the CBR kernel over T (double: the control step; Dual: its
  /// derivative): the model evaluated over DualT<T>, N's value, its factor,
  /// Ru - h (then a = N^-1 (Ru - h)) and dh.
  template <class T>
  struct Kernel {
    explicit Kernel(int n) : eval(n) {
      N.resize(n, n);
      L.resize(n, n);
      r.resize(n);
      dh.resize(n);
    }
    Eval<DualT<T>> eval;
    M<T> N, L;
    V<T> r, dh;
  };

  /// The scratch of every evaluation, for n degrees of freedom.
  struct Scratch {
    explicit Scratch(int n) : plain(n), kernel(n), kernel_dual(n) {}
    Eval<double> plain;        ///< inertia_bias, coriolis, gravity
    Kernel<double> kernel;     ///< incremental_kernel; kernel.eval also serves inertia_bias_jvp
    Kernel<Dual> kernel_dual;  ///< incremental_kernel_dual
  };
  /// A fixed Dof keeps its scratch local to each evaluation (see the file comment).
  struct NoScratch {
    explicit NoScratch(int) {}
  };

  /// The per-thread data of every evaluation, made once for n = dof().
  struct Data final : ModelData {
    explicit Data(int n) : n(n), scratch(n) {}
    int n;  ///< the dof() it was made for
    /// Eigen::Dynamic: the evaluations' heap scratch, sized here once.
    std::conditional_t<Dof == Eigen::Dynamic, Scratch, NoScratch> scratch;
  };

  std::unique_ptr<ModelData> make_data() const override {
    return std::make_unique<Data>(Dof == Eigen::Dynamic ? dof() : Dof);
  }

  void inertia_bias(ModelData& data, CVecRef theta, CVecRef q, CVecRef qd, MatRef N, VecRef h) const override {
    Data& d = data_of(data);
    const int n = Dof == Eigen::Dynamic ? d.n : Dof;
    with_scratch<&Scratch::plain>(d, [&](Eval<double>& s) {
      // Plain loops: with a fixed Dof they unroll (Eigen's assignment to a
      // Ref was a quarter of the call for two degrees of freedom). h_i sums
      // C_ij qd_j in j's order, then adds G_i, as the product did.
      for (int i = 0; i < n; ++i) {
        s.q[i] = q[i];
        s.qd[i] = qd[i];
      }
      derived().eval(theta.data(), s.q, s.qd, s.N, s.C, s.G);
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) N(i, j) = s.N(i, j);
      for (int i = 0; i < n; ++i) {
        double hi = 0.0;
        for (int j = 0; j < n; ++j) hi += s.C(i, j) * s.qd[j];
        h[i] = hi + s.G[i];
      }
    });
  }

  void inertia_bias_jvp(ModelData& data, CVecRef theta, CVecRef q, CVecRef qd, CVecRef dq, CVecRef dqd, MatRef N,
                        VecRef h, MatRef dN, VecRef dh) const override {
    // One forward-mode pass: N, dN[dq], h, dh[dq, dqd].
    Data& d = data_of(data);
    const int n = Dof == Eigen::Dynamic ? d.n : Dof;
    with_scratch<&Scratch::kernel>(d, [&](Kernel<double>& k) {
      Eval<Dual>& s = k.eval;
      for (int i = 0; i < n; ++i) {
        s.q[i] = Dual(q[i], dq[i]);
        s.qd[i] = Dual(qd[i], dqd[i]);
      }
      derived().eval(theta.data(), s.q, s.qd, s.N, s.C, s.G);
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          N(i, j) = s.N(i, j).v;
          dN(i, j) = s.N(i, j).d;
        }
      }
      for (int i = 0; i < n; ++i) {
        Dual hi = s.G[i];
        for (int j = 0; j < n; ++j) hi += s.C(i, j) * s.qd[j];
        h[i] = hi.v;
        dh[i] = hi.d;
      }
    });
  }

  bool inertia_bias_dual4(ModelData& data, CVecRef theta, const DualN<4>* q, const DualN<4>* qd, DualN<4>* N,
                          DualN<4>* h) const override {
    if constexpr (Dof == 2) {
      // inertia_bias_jvp's pass with all four directions at once: the same
      // operations, so each direction's derivatives are the same bits.
      using D4 = DualN<4>;
      data_of(data);
      Eval<D4> s(Dof);
      for (int i = 0; i < Dof; ++i) {
        s.q[i] = q[i];
        s.qd[i] = qd[i];
      }
      derived().eval(theta.data(), s.q, s.qd, s.N, s.C, s.G);
      for (int i = 0; i < Dof; ++i) {
        D4 hi = s.G[i];
        for (int j = 0; j < Dof; ++j) hi += s.C(i, j) * s.qd[j];
        h[i] = hi;
        for (int j = 0; j < Dof; ++j) N[i + j * Dof] = s.N(i, j);
      }
      return true;
    } else {
      (void)data, (void)theta, (void)q, (void)qd, (void)N, (void)h;
      return false;
    }
  }

  bool incremental_kernel(ModelData& data, const double* theta, const double* q, const double* qd, const double* dq,
                          const double* dqd, const double* Ru, const double* v, double* w) const override {
    Data& d = data_of(data);
    if constexpr (Dof == Eigen::Dynamic) {
      return kernel<double>(d.scratch.kernel, d.n, theta, q, qd, dq, dqd, Ru, v, w);
    } else {
      Kernel<double> s(Dof);
      return kernel<double>(s, Dof, theta, q, qd, dq, dqd, Ru, v, w);
    }
  }

  bool incremental_kernel_dual(ModelData& data, const double* theta, const Dual* q, const Dual* qd, const Dual* dq,
                               const Dual* dqd, const Dual* Ru, const Dual* v, Dual* w) const override {
    Data& d = data_of(data);
    if constexpr (Dof == Eigen::Dynamic) {
      return kernel<Dual>(d.scratch.kernel_dual, d.n, theta, q, qd, dq, dqd, Ru, v, w);
    } else {
      Kernel<Dual> s(Dof);
      return kernel<Dual>(s, Dof, theta, q, qd, dq, dqd, Ru, v, w);
    }
  }
  bool has_dual_kernel() const override { return true; }

  /// The geodesic integral in one call (Model::incremental_geodesic) for a
  /// fixed Dof; Eigen::Dynamic returns false (the controllers' loop over
  /// incremental_kernel, with its scratch in the data, serves it).
  bool incremental_geodesic(ModelData& data, const GeodesicIntegral<double>& g, double* u) const override {
    return model_geodesic<double>(data, g, u);
  }
  bool incremental_geodesic_dual(ModelData& data, const GeodesicIntegral<Dual>& g, Dual* u) const override {
    return model_geodesic<Dual>(data, g, u);
  }
  bool incremental_geodesic_dual4(ModelData& data, const GeodesicIntegral<DualN<4>>& g, DualN<4>* u) const override {
    if constexpr (Dof == 2) {
      return model_geodesic<DualN<4>>(data, g, u);
    } else {
      (void)data, (void)g, (void)u;
      return false;
    }
  }

  void coriolis(ModelData& data, CVecRef theta, CVecRef q, CVecRef qd, MatRef C) const override {
    with_scratch<&Scratch::plain>(data_of(data), [&](Eval<double>& s) {
      s.q = q;
      s.qd = qd;
      derived().eval(theta.data(), s.q, s.qd, s.N, s.C, s.G);
      C = s.C;
    });
  }

  void gravity(ModelData& data, CVecRef theta, CVecRef q, VecRef G) const override {
    with_scratch<&Scratch::plain>(data_of(data), [&](Eval<double>& s) {
      s.q = q;
      s.qd.setZero();
      derived().eval(theta.data(), s.q, s.qd, s.N, s.C, s.G);
      G = s.G;
    });
  }

  bool exact_derivatives() const override { return true; }

  /// The interval extension (Model::eval_interval): eval() over DualT<Interval>
  /// with theta an Interval array. Available when the derived eval() takes the
  /// parameter pointer's type as a template parameter (`template <class P, ...>
  /// void eval(const P* theta, ...)`, as the built-in models do); a model whose
  /// eval() takes `const double*` has none (has_interval_extension() false).
  bool eval_interval(const Interval* theta, const DualT<Interval>* q, const DualT<Interval>* qd, DualT<Interval>* N,
                     DualT<Interval>* C, DualT<Interval>* G) const override {
    using DI = DualT<Interval>;
    if constexpr (evaluates<Interval, DI>()) {
      const int n = dof();
      Eval<DI> e(n);
      for (int i = 0; i < n; ++i) {
        e.q[i] = q[i];
        e.qd[i] = qd[i];
      }
      derived().eval(theta, e.q, e.qd, e.N, e.C, e.G);
      for (int j = 0; j < n; ++j) {
        G[j] = e.G[j];
        for (int i = 0; i < n; ++i) {
          N[i + j * n] = e.N(i, j);
          C[i + j * n] = e.C(i, j);
        }
      }
      return true;
    } else {
      return false;
    }
  }

  bool incremental_kernel_interval(const double* theta, const DualT<Interval>* q, const DualT<Interval>* qd,
                                   const DualT<Interval>* dq, const DualT<Interval>* dqd, const DualT<Interval>* Ru,
                                   const DualT<Interval>* v, DualT<Interval>* w) const override {
    using DI = DualT<Interval>;
    if constexpr (evaluates<double, DualT<DI>>()) {
      const int n = dof();
      Kernel<DI> s(n);
      return kernel<DI>(s, n, theta, q, qd, dq, dqd, Ru, v, w);
    } else {
      return false;
    }
  }

  bool has_interval_extension() const override {
    return evaluates<Interval, DualT<Interval>>() && evaluates<double, DualT<DualT<Interval>>>();
  }

 protected:
  /// `data` as this model's Data, checked (type, and size for Eigen::Dynamic):
  /// another model's data throws an internal Error (throw_foreign_model_data).
  /// Derived classes call it in potential_energy.
  Data& data_of(ModelData& data) const {
    Data& d = model_data_cast<Data>(data, *this);
    if constexpr (Dof == Eigen::Dynamic) {
      if (d.n != dof()) [[unlikely]]
        throw_foreign_model_data(*this);
    }
    return d;
  }

 private:
  /// The CBR kernel (see Model::incremental_kernel) over the scalar T: the
  /// model is evaluated once with DualT<T>, whose inner derivative is the
  /// direction (dq, dqd) of the kernel. `n_dynamic`: the Data's n.
  template <class T>
  bool kernel(Kernel<T>& s, int n_dynamic, const double* theta, const T* q, const T* qd, const T* dq, const T* dqd,
              const T* Ru, const T* v, T* w) const {
    using D = DualT<T>;
    const int n = Dof == Eigen::Dynamic ? n_dynamic : Dof;
    Eval<D>& e = s.eval;
    for (int i = 0; i < n; ++i) {
      e.q[i] = D(q[i], dq[i]);
      e.qd[i] = D(qd[i], dqd[i]);
    }
    derived().eval(theta, e.q, e.qd, e.N, e.C, e.G);
    for (int i = 0; i < n; ++i) {
      D hi = e.G[i];
      for (int j = 0; j < n; ++j) {
        hi += e.C(i, j) * e.qd[j];
        s.N(i, j) = e.N(i, j).v;
      }
      s.r[i] = Ru[i] - hi.v;  // first Ru - h, then a = N^-1 (Ru - h)
      s.dh[i] = hi.d;
    }
    s.L = s.N;  // factorised in place
    if (!spd_solve<T>(s.L, s.r, n)) return false;
    for (int i = 0; i < n; ++i) {
      T wi = s.dh[i];
      for (int j = 0; j < n; ++j) wi += e.N(i, j).d * s.r[j] - s.N(i, j) * v[j];
      w[i] = wi;
    }
    return true;
  }

  /// Both overrides of the geodesic integral: geodesic<T> for a fixed Dof,
  /// false for Eigen::Dynamic.
  template <class T>
  bool model_geodesic(ModelData& data, const GeodesicIntegral<T>& g, T* u) const {
    data_of(data);
    if constexpr (Dof == Eigen::Dynamic) {
      (void)g;
      (void)u;
      return false;
    } else {
      geodesic<T>(g, u);
      return true;
    }
  }

  /// The geodesic integral (Model::incremental_geodesic) over T = double or
  /// Dual, for a fixed Dof: the same nodes and quadrature as
  /// IncrementalController's loop over incremental_kernel (docs/method.md §5.1-§5.2),
  /// with three savings. (1) The first node is at s = 0 with u = u*, where
  /// R u* - h = N qrdd: there a = qrdd without a solve, and u* = R^-1 (N qrdd + h)
  /// comes from the same evaluation. (2) Every node lies on the grid s_m = m hg
  /// (hg = 1 / N_g for Euler, 1 / (2 N_g) for the midpoint rule and RK4), where
  /// coordinate i is qr_i + m hg e_i: its sine and cosine follow from those at
  /// m - 1 by one rotation by hg e_i (exact sincos at m = 0 and every 64
  /// grid points, so rounding stays below ~100 ulp), carried to eval() by
  /// TrigDual. (3) Everything is inlined, with fixed-size locals.
  template <class T>
  CONTRAIL_NO_SLP_VECTORIZE void geodesic(const GeodesicIntegral<T>& g, T* u_out) const {
    constexpr int n = Dof;
    const double hs = 1.0 / g.steps;
    const int sub = g.rule == GeodesicRule::kEuler ? 1 : 2;  // grid points per step
    const double hg = hs / sub;
    // Rotation state of each coordinate's sine and cosine at grid point m_at.
    double sn[n], cs[n], dsn[n], dcs[n];
    int m_at = 0;
    const auto seed = [&](int m) {
      for (int i = 0; i < n; ++i) {
        const SineCosine t = sine_cosine(g.qr[i] + (m * hg) * value(g.e[i]));
        sn[i] = t.sin;
        cs[i] = t.cos;
      }
      m_at = m;
    };
    seed(0);
    for (int i = 0; i < n; ++i) {
      const SineCosine t = sine_cosine(hg * value(g.e[i]));
      dsn[i] = t.sin;
      dcs[i] = t.cos;
    }
    const auto advance = [&](int m) {
      while (m_at < m) {
        if ((m_at + 1) % 64 == 0) {
          seed(m_at + 1);
          continue;
        }
        for (int i = 0; i < n; ++i) {
          const double s1 = sn[i] * dcs[i] + cs[i] * dsn[i];
          cs[i] = cs[i] * dcs[i] - sn[i] * dsn[i];
          sn[i] = s1;
        }
        ++m_at;
      }
    };
    using A = FixedArray<T>;  // by value: in registers for small n
    A uj, tmp;
    // The node at grid point m with input *uin (nullptr: the first node, u = u*,
    // which it writes to uj): du = gain R^-1 w.
    const auto node = [&](int m, const A* uin) -> A {
      advance(m);
      return geodesic_node<T>(g, m * hg, sn, cs, uin, uj);
    };
    for (int j = 0; j < g.steps; ++j) {
      const A* uin = j == 0 ? nullptr : &uj;  // the first node also gives u*
      switch (g.rule) {
        case GeodesicRule::kEuler: {
          const A k1 = node(j, uin);
          for (int i = 0; i < n; ++i) uj[i] += hs * k1[i];
          break;
        }
        case GeodesicRule::kMidpoint: {
          const A k1 = node(2 * j, uin);
          for (int i = 0; i < n; ++i) tmp[i] = uj[i] + (0.5 * hs) * k1[i];
          const A k2 = node(2 * j + 1, &tmp);
          for (int i = 0; i < n; ++i) uj[i] += hs * k2[i];
          break;
        }
        case GeodesicRule::kRk4: {
          const A k1 = node(2 * j, uin);
          for (int i = 0; i < n; ++i) tmp[i] = uj[i] + (0.5 * hs) * k1[i];
          const A k2 = node(2 * j + 1, &tmp);
          for (int i = 0; i < n; ++i) tmp[i] = uj[i] + (0.5 * hs) * k2[i];
          const A k3 = node(2 * j + 1, &tmp);
          for (int i = 0; i < n; ++i) tmp[i] = uj[i] + hs * k3[i];
          const A k4 = node(2 * j + 2, &tmp);
          for (int i = 0; i < n; ++i) uj[i] += (hs / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
          break;
        }
      }
    }
    for (int i = 0; i < n; ++i) u_out[i] = uj[i];
  }

  /// One node of geodesic(): du = gain R^-1 w at s (coordinate sines sn,
  /// cosines cs) with input *uin, or for uin = nullptr the first node (s = 0,
  /// u = u*, which it writes to ustar). Its scratch is local; du comes back by
  /// value (in registers for small n: through memory, the caller's packed
  /// loads of it after the node's scalar stores stalled on store forwarding).
  template <class T>
  CONTRAIL_NO_SLP_VECTORIZE FixedArray<T> geodesic_node(const GeodesicIntegral<T>& g, double s, const double* sn,
                                                        const double* cs, const FixedArray<T>* uin,
                                                        FixedArray<T>& ustar) const {
    constexpr int n = Dof;
    using D = TrigDual<T>;
    Eval<D> ev(n);
    for (int i = 0; i < n; ++i) {  // field by field (a built temporary copied in stalled on store forwarding)
      D& qi = ev.q[i];
      qi.v = g.qr[i] + s * g.e[i];
      qi.d = g.e[i];
      qi.sn = sn[i];
      qi.cs = cs[i];
      qi.trig = true;
      D& qdi = ev.qd[i];
      qdi.v = g.qrd[i] + s * g.ed[i];
      qdi.d = g.ed[i];
    }
    derived().eval(g.theta, ev.q, ev.qd, ev.N, ev.C, ev.G);
    T hv[n], dh[n], a[n], r[n], w[n];
    M<T> Nv, L;
    for (int i = 0; i < n; ++i) {
      DualT<T> hi = ev.G[i];
      for (int j = 0; j < n; ++j) {
        hi += ev.C(i, j) * ev.qd[j];
        Nv(i, j) = ev.N(i, j).v;
      }
      hv[i] = hi.v;
      dh[i] = hi.d;
    }
    bool ok;
    if (!uin) {  // s = 0, u = u*: R u* - h = N qrdd, so a = qrdd
      L = Nv;
      ok = spd_factor<T>(L);
      for (int i = 0; i < n; ++i) {
        T ri = hv[i];
        for (int j = 0; j < n; ++j) ri += Nv(i, j) * g.qrdd[j];
        r[i] = ri;
        a[i] = T(g.qrdd[i]);
      }
      apply_R<T>(g.R_inv, r, ustar.data());
    } else {
      apply_R<T>(g.R, uin->data(), a);
      V<T> av;
      for (int i = 0; i < n; ++i) av[i] = a[i] - hv[i];
      L = Nv;
      ok = spd_solve<T>(L, av, n);
      for (int i = 0; i < n; ++i) a[i] = av[i];
    }
    for (int i = 0; i < n; ++i) {
      T wi = dh[i];
      for (int j = 0; j < n; ++j) wi += ev.N(i, j).d * a[j] - Nv(i, j) * g.v[j];
      w[i] = ok ? wi : T(std::numeric_limits<double>::quiet_NaN());
    }
    apply_R<T>(g.R_inv, w, r);
    FixedArray<T> du;
    for (int i = 0; i < n; ++i) du[i] = g.gain * r[i];
    return du;
  }

  /// y = A x for an n x n column-major A (nullptr: the identity).
  template <class T>
  static void apply_R(const double* A, const T* x, T* y) {
    constexpr int n = Dof;
    for (int i = 0; i < n; ++i) {
      if (!A) {
        y[i] = x[i];
        continue;
      }
      T yi(0.0);
      for (int j = 0; j < n; ++j) yi += A[i + j * n] * x[j];
      y[i] = yi;
    }
  }

  /// Whether N is positive definite (N overwritten by its Cholesky factor
  /// beyond n = 2), without a solve.
  template <class T>
  static bool spd_factor(M<T>& N) {
    using std::sqrt;
    if constexpr (Dof == 1) {
      return value(N(0, 0)) > 0.0;
    } else if constexpr (Dof == 2) {
      return value(N(0, 0)) > 0.0 && value(N(0, 0) * N(1, 1) - N(0, 1) * N(1, 0)) > 0.0;
    } else {
      for (int j = 0; j < Dof; ++j) {
        T d = N(j, j);
        for (int k = 0; k < j; ++k) d -= N(j, k) * N(j, k);
        if (!(value(d) > 0.0)) return false;
        N(j, j) = sqrt(d);
        for (int i = j + 1; i < Dof; ++i) {
          T sij = N(i, j);
          for (int k = 0; k < j; ++k) sij -= N(i, k) * N(j, k);
          N(i, j) = sij / N(j, j);
        }
      }
      return true;
    }
  }

  /// Solves N a = r in place for SPD N (closed form for n = 2, Cholesky
  /// otherwise, which overwrites N with its factor); false if N is not
  /// positive definite.
  template <class T>
  static bool spd_solve(M<T>& N, V<T>& r, [[maybe_unused]] int n) {
    using std::sqrt;
    if constexpr (Dof == 2) {
      const T det = N(0, 0) * N(1, 1) - N(0, 1) * N(1, 0);
      if (!(value(N(0, 0)) > 0.0) || !(value(det) > 0.0)) return false;
      const T r0 = r[0], r1 = r[1], inv = T(1.0) / det;
      r[0] = (N(1, 1) * r0 - N(0, 1) * r1) * inv;
      r[1] = (N(0, 0) * r1 - N(1, 0) * r0) * inv;
      return true;
    } else {
      for (int j = 0; j < n; ++j) {  // N = L L' in place (lower triangle)
        T d = N(j, j);
        for (int k = 0; k < j; ++k) d -= N(j, k) * N(j, k);
        if (!(value(d) > 0.0)) return false;
        N(j, j) = sqrt(d);
        for (int i = j + 1; i < n; ++i) {
          T sij = N(i, j);
          for (int k = 0; k < j; ++k) sij -= N(i, k) * N(j, k);
          N(i, j) = sij / N(j, j);
        }
      }
      for (int i = 0; i < n; ++i) {  // L y = r
        for (int k = 0; k < i; ++k) r[i] -= N(i, k) * r[k];
        r[i] = r[i] / N(i, i);
      }
      for (int i = n - 1; i >= 0; --i) {  // L' a = y
        for (int k = i + 1; k < n; ++k) r[i] -= N(k, i) * r[k];
        r[i] = r[i] / N(i, i);
      }
      return true;
    }
  }

  /// f(scratch) with the scratch `Member` of Scratch: the data's for
  /// Eigen::Dynamic, a fixed-size local of the same type for a fixed Dof.
  template <auto Member, class F>
  static decltype(auto) with_scratch([[maybe_unused]] Data& d, F&& f) {
    if constexpr (Dof == Eigen::Dynamic) {
      return std::forward<F>(f)(d.scratch.*Member);
    } else {
      std::remove_reference_t<decltype(std::declval<Scratch&>().*Member)> local(Dof);
      return std::forward<F>(f)(local);
    }
  }

  const Derived& derived() const { return static_cast<const Derived&>(*this); }

  /// True when Derived::eval takes parameters of type P with scalar S.
  template <class P, class S>
  static constexpr bool evaluates() {
    return requires(const Derived& d, const P* th, Eval<S>& e) { d.eval(th, e.q, e.qd, e.N, e.C, e.G); };
  }
};

}  // namespace contrail

namespace Eigen {
template <class T>
struct NumTraits<contrail::TrigDual<T>> : NumTraits<contrail::DualT<T>> {
  using Real = contrail::TrigDual<T>;
  using NonInteger = contrail::TrigDual<T>;
  using Nested = contrail::TrigDual<T>;
  using Literal = contrail::TrigDual<T>;
};
}  // namespace Eigen
