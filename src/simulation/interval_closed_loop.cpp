#include "contrail/simulation/interval_closed_loop.hpp"

#include <vector>

namespace contrail {

bool interval_spd_solve(IMat N, IMat& Y) {
  const Eigen::Index n = N.rows();
  for (Eigen::Index j = 0; j < n; ++j) {  // N = L L' in place (lower triangle)
    Interval d = N(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= sqr(N(j, k));
    if (!(d.lo > 0.0) || !d.is_finite()) return false;
    N(j, j) = sqrt(d);
    for (Eigen::Index i = j + 1; i < n; ++i) {
      Interval s = N(i, j);
      for (Eigen::Index k = 0; k < j; ++k) s -= N(i, k) * N(j, k);
      N(i, j) = s / N(j, j);
    }
  }
  for (Eigen::Index c = 0; c < Y.cols(); ++c) {
    for (Eigen::Index i = 0; i < n; ++i) {  // L z = y
      Interval s = Y(i, c);
      for (Eigen::Index k = 0; k < i; ++k) s -= N(i, k) * Y(k, c);
      Y(i, c) = s / N(i, i);
    }
    for (Eigen::Index i = n - 1; i >= 0; --i) {  // L' x = z
      Interval s = Y(i, c);
      for (Eigen::Index k = i + 1; k < n; ++k) s -= N(k, i) * Y(k, c);
      Y(i, c) = s / N(i, i);
    }
  }
  return true;
}

std::string interval_extension_missing(const TruePlant& plant, const Reference& ref, const Controller& controller,
                                       double t0) {
  const int n = plant.dof();
  if (!plant.model().has_interval_extension())
    return "model '" + plant.model().name() + "' has no interval extension (its eval() takes no interval parameters)";
  IVec qr(n), qrd(n), qrdd(n);
  if (!ref.enclose(Interval(t0), qr, qrd, qrdd)) return "reference '" + ref.kind() + "' has no interval extension";
  IVec F = IVec::Constant(n, Interval(0.0)), zero = IVec::Constant(n, Interval(0.0));
  IMat dq = IMat::Constant(n, n, Interval(0.0)), dqd = dq;
  for (const auto& d : plant.disturbances())
    if (!d->add_enclosure(Interval(t0), qr, qrd, F, dq, dqd))
      return "disturbance '" + d->kind() + "' has no interval extension";
  IVec u;
  IMat a, b;
  if (!controller.input_jacobian_interval(qr, qrd, qrdd, zero, zero, u, a, b))
    return "controller type '" + controller.type() + "' has no interval extension";
  return {};
}

IntervalClosedLoop::IntervalClosedLoop(const TruePlant& plant, const Reference& ref, const Controller& controller)
    : plant_(plant), ref_(ref), ctrl_(controller), n_(plant.dof()) {}

bool IntervalClosedLoop::jacobian(Interval t, const IVec& e, const IVec& ed, const IVec& theta, IMat& A) const {
  using DI = DualT<Interval>;
  const int n = n_;
  IVec qr(n), qrd(n), qrdd(n);
  if (!ref_.enclose(t, qr, qrd, qrdd)) return false;
  IVec u;
  IMat du_de, du_ded;
  if (!ctrl_.input_jacobian_interval(qr, qrd, qrdd, e, ed, u, du_de, du_ded)) return false;
  const IVec q = qr + e, qd = qrd + ed;
  IVec F = IVec::Constant(n, Interval(0.0));
  IMat dF_dq = IMat::Constant(n, n, Interval(0.0)), dF_dqd = dF_dq;
  for (const auto& d : plant_.disturbances())
    if (!d->add_enclosure(t, q, qd, F, dF_dq, dF_dqd)) return false;

  // The model over the box along each coordinate direction of q, then of qd:
  // N, h = C qd + G and their derivatives dN[e_k], dh[e_k].
  const Model& m = plant_.model();
  std::vector<DI> qv(n), qdv(n), N(n * n), C(n * n), G(n);
  IMat Nv(n, n), rhs(n, 2 * n);
  IVec h(n);
  std::vector<IMat> dN(static_cast<std::size_t>(n), IMat(n, n));
  IMat dh(n, 2 * n);
  for (int k = 0; k < 2 * n; ++k) {
    for (int i = 0; i < n; ++i) {
      qv[i] = DI(q[i], Interval(i == k ? 1.0 : 0.0));
      qdv[i] = DI(qd[i], Interval(n + i == k ? 1.0 : 0.0));
    }
    if (!m.eval_interval(theta.data(), qv.data(), qdv.data(), N.data(), C.data(), G.data())) return false;
    for (int i = 0; i < n; ++i) {
      DI hi = G[i];
      for (int j = 0; j < n; ++j) hi += C[i + j * n] * qdv[j];
      dh(i, k) = hi.d;
      if (k == 0) h[i] = hi.v;
      for (int j = 0; j < n; ++j) {
        if (k == 0) Nv(i, j) = N[i + j * n].v;
        if (k < n) dN[static_cast<std::size_t>(k)](i, j) = N[i + j * n].d;
      }
    }
  }
  // a = N^-1 (R u - h - F), the true plant's acceleration over the box.
  const Mat& R = plant_.R();
  IMat a(n, 1);
  for (int i = 0; i < n; ++i) {
    Interval ri = -h[i] - F[i];
    for (int j = 0; j < n; ++j) ri += R(i, j) * u[j];
    a(i, 0) = ri;
  }
  if (!interval_spd_solve(Nv, a)) return false;
  // Column k of the bottom rows: N^-1 (R du/dx_k - dN[e_k] a - dh[e_k] - dF/dx_k),
  // one solve for both terms (tighter than solving them apart).
  for (int k = 0; k < 2 * n; ++k) {
    for (int i = 0; i < n; ++i) {
      Interval ri = -dh(i, k) - (k < n ? dF_dq(i, k) : dF_dqd(i, k - n));
      for (int j = 0; j < n; ++j) {
        ri += R(i, j) * (k < n ? du_de(j, k) : du_ded(j, k - n));
        if (k < n) ri -= dN[static_cast<std::size_t>(k)](i, j) * a(j, 0);
      }
      rhs(i, k) = ri;
    }
  }
  if (!interval_spd_solve(Nv, rhs)) return false;
  A = IMat::Constant(2 * n, 2 * n, Interval(0.0));
  for (int i = 0; i < n; ++i) A(i, n + i) = Interval(1.0);
  A.bottomRows(n) = rhs;
  for (Eigen::Index j = 0; j < A.cols(); ++j)
    for (Eigen::Index i = 0; i < A.rows(); ++i)
      if (!A(i, j).is_finite()) return false;
  return true;
}

}  // namespace contrail
