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

  bool incremental_kernel(const double* theta, const double* q, const double* qd, const double* dq,
                          const double* dqd, const double* Ru, const double* v, double* w) const override {
    const int n = Dof == Eigen::Dynamic ? dof() : Dof;
    V<Dual> qs(n), qds(n), G(n);
    M<Dual> Ns(n, n), Cs(n, n);
    for (int i = 0; i < n; ++i) {
      qs[i] = Dual(q[i], dq[i]);
      qds[i] = Dual(qd[i], dqd[i]);
    }
    derived().eval(theta, qs, qds, Ns, Cs, G);
    M<double> Nv(n, n);
    V<double> r(n);  // first Ru - h, then a = N^-1 (Ru - h)
    V<double> dh(n);
    for (int i = 0; i < n; ++i) {
      Dual hi = G[i];
      for (int j = 0; j < n; ++j) {
        hi += Cs(i, j) * qds[j];
        Nv(i, j) = Ns(i, j).v;
      }
      r[i] = Ru[i] - hi.v;
      dh[i] = hi.d;
    }
    if (!spd_solve(Nv, r)) return false;
    for (int i = 0; i < n; ++i) {
      double wi = dh[i];
      for (int j = 0; j < n; ++j) wi += Ns(i, j).d * r[j] - Nv(i, j) * v[j];
      w[i] = wi;
    }
    return true;
  }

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
  /// Solves N a = r in place for SPD N (closed form for n = 2); false if N is not SPD.
  static bool spd_solve(const M<double>& N, V<double>& r) {
    if constexpr (Dof == 2) {
      const double det = N(0, 0) * N(1, 1) - N(0, 1) * N(1, 0);
      if (!(N(0, 0) > 0.0) || !(det > 0.0)) return false;
      const double r0 = r[0], r1 = r[1], inv = 1.0 / det;
      r[0] = (N(1, 1) * r0 - N(0, 1) * r1) * inv;
      r[1] = (N(0, 0) * r1 - N(1, 0) * r0) * inv;
      return true;
    } else {
      Eigen::LLT<M<double>> llt(N);
      if (llt.info() != Eigen::Success) return false;
      llt.solveInPlace(r);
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
