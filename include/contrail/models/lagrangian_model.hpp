#pragma once
/// @file
/// CRTP helper that turns one templated function into a complete Model with
/// exact derivatives. A derived class provides
///
///     template <class Vt, class Mt>
///     void eval(const double* theta, const Vt& q, const Vt& qd, Mt& N, Mt& C, Vt& G) const;
///
/// (Vt, Mt: Eigen vector/matrix types with scalar S = Vt::Scalar, indexed with () and [])
/// and `double potential_energy(theta, q)`. S is double or Dual; evaluation
/// with Dual gives the exact directional derivatives (forward-mode automatic
/// differentiation) used by inertia_bias_jvp and the CBR kernel. `Dof` is the
/// compile-time number of degrees of freedom, or Eigen::Dynamic (then at most
/// kMaxDof, stored on the stack): no evaluation allocates.

#include <Eigen/Cholesky>

#include "contrail/core/dual.hpp"
#include "contrail/core/error.hpp"
#include "contrail/models/model.hpp"

namespace contrail {

template <class Derived, int Dof>
class LagrangianModel : public Model {
  static constexpr int kCap = Dof == Eigen::Dynamic ? kMaxDof : Dof;

 public:
  template <class S>
  using V = Eigen::Matrix<S, Dof, 1, 0, kCap, 1>;
  template <class S>
  using M = Eigen::Matrix<S, Dof, Dof, 0, kCap, kCap>;

  void inertia_bias(CVecRef theta, CVecRef q, CVecRef qd, MatRef N, VecRef h) const override {
    const int n = dof();
    V<double> qs = q, qds = qd, G(n);
    M<double> Ns(n, n), Cs(n, n);
    derived().eval(theta.data(), qs, qds, Ns, Cs, G);
    N = Ns;
    h.noalias() = Cs * qds;
    h += G;
  }

  void inertia_bias_jvp(CVecRef theta, CVecRef q, CVecRef qd, CVecRef dq, CVecRef dqd, MatRef N, VecRef h, MatRef dN,
                        VecRef dh) const override {
    const int n = dof();
    V<double> hv(n), dhv(n);
    M<double> Nv(n, n), dNv(n, n);
    dual_eval(theta, q, qd, dq, dqd, Nv, dNv, hv, dhv);
    N = Nv;
    dN = dNv;
    h = hv;
    dh = dhv;
  }

  bool incremental_kernel(const double* theta, const double* q, const double* qd, const double* dq, const double* dqd,
                          const double* Ru, const double* v, double* w) const override {
    return kernel<double>(theta, q, qd, dq, dqd, Ru, v, w);
  }

  bool incremental_kernel_dual(const double* theta, const Dual* q, const Dual* qd, const Dual* dq, const Dual* dqd,
                               const Dual* Ru, const Dual* v, Dual* w) const override {
    return kernel<Dual>(theta, q, qd, dq, dqd, Ru, v, w);
  }
  bool has_dual_kernel() const override { return true; }

  void coriolis(CVecRef theta, CVecRef q, CVecRef qd, MatRef C) const override {
    const int n = dof();
    V<double> qs = q, qds = qd, G(n);
    M<double> Ns(n, n), Cs(n, n);
    derived().eval(theta.data(), qs, qds, Ns, Cs, G);
    C = Cs;
  }

  void gravity(CVecRef theta, CVecRef q, VecRef G) const override {
    const int n = dof();
    V<double> qs = q, qds = V<double>::Zero(n), Gs(n);
    M<double> Ns(n, n), Cs(n, n);
    derived().eval(theta.data(), qs, qds, Ns, Cs, Gs);
    G = Gs;
  }

  bool exact_derivatives() const override { return true; }

 private:
  /// The CBR kernel (see Model::incremental_kernel) over the scalar T: the
  /// model is evaluated once with DualT<T>, whose inner derivative is the
  /// direction (dq, dqd) of the kernel.
  template <class T>
  bool kernel(const double* theta, const T* q, const T* qd, const T* dq, const T* dqd, const T* Ru, const T* v,
              T* w) const {
    using D = DualT<T>;
    const int n = Dof == Eigen::Dynamic ? dof() : Dof;
    V<D> qs(n), qds(n), G(n);
    M<D> Ns(n, n), Cs(n, n);
    for (int i = 0; i < n; ++i) {
      qs[i] = D(q[i], dq[i]);
      qds[i] = D(qd[i], dqd[i]);
    }
    derived().eval(theta, qs, qds, Ns, Cs, G);
    M<T> Nv(n, n);
    V<T> r(n);  // first Ru - h, then a = N^-1 (Ru - h)
    V<T> dh(n);
    for (int i = 0; i < n; ++i) {
      D hi = G[i];
      for (int j = 0; j < n; ++j) {
        hi += Cs(i, j) * qds[j];
        Nv(i, j) = Ns(i, j).v;
      }
      r[i] = Ru[i] - hi.v;
      dh[i] = hi.d;
    }
    M<T> L = Nv;  // factorised in place
    if (!spd_solve<T>(L, r)) return false;
    for (int i = 0; i < n; ++i) {
      T wi = dh[i];
      for (int j = 0; j < n; ++j) wi += Ns(i, j).d * r[j] - Nv(i, j) * v[j];
      w[i] = wi;
    }
    return true;
  }

  /// Solves N a = r in place for SPD N (closed form for n = 2, Cholesky
  /// otherwise, which overwrites N with its factor); false if N is not
  /// positive definite.
  template <class T>
  static bool spd_solve(M<T>& N, V<T>& r) {
    using std::sqrt;
    if constexpr (Dof == 2) {
      const T det = N(0, 0) * N(1, 1) - N(0, 1) * N(1, 0);
      if (!(value(N(0, 0)) > 0.0) || !(value(det) > 0.0)) return false;
      const T r0 = r[0], r1 = r[1], inv = T(1.0) / det;
      r[0] = (N(1, 1) * r0 - N(0, 1) * r1) * inv;
      r[1] = (N(0, 0) * r1 - N(1, 0) * r0) * inv;
      return true;
    } else {
      const int n = static_cast<int>(N.rows());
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

  const Derived& derived() const { return static_cast<const Derived&>(*this); }

  /// One forward-mode pass: N, dN[dq], h, dh[dq, dqd].
  void dual_eval(CVecRef theta, CVecRef q, CVecRef qd, CVecRef dq, CVecRef dqd, M<double>& Nv, M<double>& dNv,
                 V<double>& hv, V<double>& dhv) const {
    const int n = dof();
    V<Dual> qs(n), qds(n), G(n);
    M<Dual> Ns(n, n), Cs(n, n);
    for (int i = 0; i < n; ++i) {
      qs[i] = Dual(q[i], dq[i]);
      qds[i] = Dual(qd[i], dqd[i]);
    }
    derived().eval(theta.data(), qs, qds, Ns, Cs, G);
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        Nv(i, j) = Ns(i, j).v;
        dNv(i, j) = Ns(i, j).d;
      }
    }
    for (int i = 0; i < n; ++i) {
      Dual hi = G[i];
      for (int j = 0; j < n; ++j) hi += Cs(i, j) * qds[j];
      hv[i] = hi.v;
      dhv[i] = hi.d;
    }
  }
};

}  // namespace contrail
