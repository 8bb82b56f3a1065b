/// @file
/// The small dense SDP solver of small_sdp.hpp (the method is described there).

#include "contraction/small_sdp.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <type_traits>

#include "core/sym4_eigen.hpp"

namespace contrail::detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// One block, with its coefficient matrices stacked as columns: column k of
/// `vA` is vec(A_jk) (column-major, n^2 entries), so that sum_k y_k A_jk =
/// mat(vA y) and (<A_jk, Z>)_k = vA' vec(Z).
/// BM is the blocks' matrix type: Eigen::Matrix4d when every block is 4 x 4
/// (the synthesis' blocks for the built-in two-degree-of-freedom models: no
/// heap, unrolled products), else the dynamic Mat.
template <class BM>
struct Block {
  int n = 0;
  BM C;
  Mat vA;
  double c_norm = 0.0;
  // Iterates and scratch, sized once.
  BM X, S, Sinv, Rd, T, dX, dS, dXa, dSa, R, G, XAS;
  std::vector<char> nonzero;  ///< per variable: A_jk != 0
  Eigen::LLT<BM> llt_s, llt_x;
  Eigen::SelfAdjointEigenSolver<BM> es;
};

template <class BM>
Eigen::Map<const Vec> as_vec(const BM& m) {
  return {m.data(), m.size()};
}
template <class BM>
Eigen::Map<Vec> as_vec(BM& m) {
  return {m.data(), m.size()};
}

/// sum_k y_k A_jk into out (n x n).
template <class BM>
void combine(const Block<BM>& b, const Vec& y, BM& out) {
  out.resize(b.n, b.n);
  as_vec(out).noalias() = b.vA * y;
}

/// The largest alpha with Z + alpha dZ >= 0, from Z's Cholesky factor;
/// +infinity when dZ does not reduce any eigenvalue.
template <class BM>
double max_step(const Eigen::LLT<BM>& llt, const BM& dZ, BM& scratch, Eigen::SelfAdjointEigenSolver<BM>& es) {
  scratch = llt.matrixL().solve(dZ);
  scratch = llt.matrixL().solve(scratch.transpose()).eval();  // L^-1 dZ L^-T
  scratch = 0.5 * (scratch + scratch.transpose()).eval();
  double lmin;
  if constexpr (std::is_same_v<BM, Eigen::Matrix4d>) {
    Eigen::Vector4d ev;
    if (!sym4_eigenvalues(scratch, ev)) return 0.0;  // core/sym4_eigen.hpp
    lmin = ev(0);
  } else {
    es.compute(scratch, Eigen::EigenvaluesOnly);
    if (es.info() != Eigen::Success) return 0.0;
    lmin = es.eigenvalues()(0);
  }
  return lmin < 0.0 ? -1.0 / lmin : kInf;
}

template <class BM>
SmallSdpResult solve_blocks(const SmallSdp& P, const SmallSdpOptions& o) {
  SmallSdpResult res;
  const std::size_t J = P.C.size();
  const Eigen::Index nv = P.b.size();
  res.y = Vec::Zero(nv);
  if (J == 0 || P.A.size() != J || nv == 0) return res;
  using Block = contrail::detail::Block<BM>;

  std::vector<Block> blocks(J);
  double total_n = 0.0;
  const double b_norm = P.b.norm();
  for (std::size_t j = 0; j < J; ++j) {
    Block& B = blocks[j];
    B.n = static_cast<int>(P.C[j].rows());
    const int n = B.n;
    B.C = P.C[j];
    B.c_norm = B.C.norm();
    B.vA.resize(static_cast<Eigen::Index>(n) * n, nv);
    double a_max = 0.0, ratio = 0.0;
    for (Eigen::Index k = 0; k < nv; ++k) {
      const Mat& A = P.A[j][static_cast<std::size_t>(k)];
      B.vA.col(k) = as_vec(A);
      const double an = A.norm();
      a_max = std::max(a_max, an);
      ratio = std::max(ratio, (1.0 + std::abs(P.b[k])) / (1.0 + an));
    }
    // The usual starting point (as in SDPT3): far inside both cones, scaled to the data.
    const double sq = std::sqrt(static_cast<double>(n));
    const double xi = std::max({10.0, sq, n * ratio});
    const double eta = std::max({10.0, sq, a_max, B.c_norm});
    B.X = xi * BM::Identity(n, n);
    B.S = eta * BM::Identity(n, n);
    for (BM* m : {&B.Sinv, &B.Rd, &B.T, &B.dX, &B.dS, &B.dXa, &B.dSa, &B.R, &B.G}) m->resize(n, n);
    B.XAS.resize(n, n);
    B.nonzero.resize(static_cast<std::size_t>(nv));
    for (Eigen::Index k = 0; k < nv; ++k) B.nonzero[static_cast<std::size_t>(k)] = B.vA.col(k).squaredNorm() > 0.0;
    total_n += n;
  }

  Vec& y = res.y;
  Vec rp(nv), rhs(nv), dy(nv), dya(nv), Ay(nv);
  Mat H(nv, nv);
  Eigen::LLT<Mat> llt_h(nv);

  // The right-hand side of the Schur system for the current R_j (in B.R):
  // rp_k - sum_j <A_jk, R_j - T_j>, T_j = X_j Rd_j S_j^-1.
  auto direction = [&](Vec& d) -> bool {
    rhs = rp;
    for (Block& B : blocks) {
      B.G = B.R - B.T;
      rhs.noalias() -= B.vA.transpose() * as_vec(B.G);
    }
    d = llt_h.solve(rhs);
    if (!d.allFinite()) return false;
    for (Block& B : blocks) {
      combine(B, d, B.dS);
      B.dS = B.Rd - B.dS;  // dS = Rd - sum_l dy_l A_l
      B.G.noalias() = B.X * B.dS;
      B.dX.noalias() = B.R - B.G * B.Sinv;  // dX = R - X dS S^-1, symmetrised
      B.dX = 0.5 * (B.dX + B.dX.transpose()).eval();
    }
    return true;
  };
  // The step lengths to the boundary of both cones (capped at `cap`).
  auto steps = [&](double& ap, double& ad) -> bool {
    ap = ad = kInf;
    for (Block& B : blocks) {
      B.llt_x.compute(B.X);
      if (B.llt_x.info() != Eigen::Success) return false;
      ap = std::min(ap, max_step(B.llt_x, B.dX, B.G, B.es));
      ad = std::min(ad, max_step(B.llt_s, B.dS, B.G, B.es));
    }
    return true;
  };

  for (int it = 0; it <= o.max_iterations; ++it) {
    res.iterations = it;
    // Residuals and objectives at the current point.
    rp = P.b;
    double pobj = 0.0, xs = 0.0, dinf = 0.0, dinf_rel = 0.0;
    for (Block& B : blocks) {
      rp.noalias() -= B.vA.transpose() * as_vec(B.X);
      combine(B, y, B.G);
      B.Rd = B.C - B.G - B.S;
      pobj += (B.C.array() * B.X.array()).sum();
      xs += (B.X.array() * B.S.array()).sum();
      const double rn = B.Rd.norm();
      dinf = std::max(dinf, rn);
      dinf_rel = std::max(dinf_rel, rn / (1.0 + B.c_norm));
    }
    const double dobj = P.b.dot(y);
    const double mu = xs / total_n;
    res.pobj = pobj;
    res.dobj = dobj;
    res.pinfeas = rp.cwiseAbs().maxCoeff();
    res.dinfeas = dinf;
    if (!std::isfinite(pobj) || !std::isfinite(dobj) || !std::isfinite(mu)) {
      res.status = SmallSdpResult::Status::kNumerical;
      break;
    }
    if (dobj >= o.stop_at) {  // is y itself dual feasible?
      bool feasible = true;
      for (Block& B : blocks) {
        B.G = B.Rd + B.S;  // C - sum_k y_k A_k, the slack of y itself
        B.llt_x.compute(B.G);
        if (B.llt_x.info() != Eigen::Success) {
          feasible = false;
          break;
        }
      }
      if (feasible) {
        res.status = SmallSdpResult::Status::kStopAt;
        break;
      }
    }
    const double gap = std::abs(pobj - dobj) / (1.0 + std::abs(pobj) + std::abs(dobj));
    const bool signed_optimum = (pobj > 0.0 && dobj > 0.0) || (pobj < 0.0 && dobj < 0.0);
    if ((gap <= o.sign_gap_tolerance || (gap <= o.gap_tolerance && signed_optimum)) &&
        rp.norm() / (1.0 + b_norm) <= o.feasibility_tolerance && dinf_rel <= o.feasibility_tolerance) {
      res.status = SmallSdpResult::Status::kOptimal;
      break;
    }
    if (it == o.max_iterations) {
      res.status = SmallSdpResult::Status::kMaxIterations;
      break;
    }

    // The Schur matrix H_kl = sum_j tr(A_jk X_j A_jl S_j^-1) = sum_j
    // <A_jk, X_j A_jl S_j^-1>: one product X A_l S^-1 per variable l and
    // block, then its inner products with the A_k, k >= l (H is symmetric).
    H.setZero();
    bool ok = true;
    for (Block& B : blocks) {
      B.llt_s.compute(B.S);
      if (B.llt_s.info() != Eigen::Success) {
        ok = false;
        break;
      }
      B.Sinv = B.llt_s.solve(BM::Identity(B.n, B.n));
      B.Sinv = 0.5 * (B.Sinv + B.Sinv.transpose()).eval();
      const int n = B.n;
      for (Eigen::Index l = 0; l < nv; ++l) {
        if (!B.nonzero[static_cast<std::size_t>(l)]) continue;
        const Eigen::Map<const BM> Al(B.vA.col(l).data(), n, n);
        B.G.noalias() = B.X * Al;
        B.XAS.noalias() = B.G * B.Sinv;
        H.col(l).tail(nv - l).noalias() += B.vA.rightCols(nv - l).transpose() * as_vec(B.XAS);
      }
      B.G.noalias() = B.X * B.Rd;
      B.T.noalias() = B.G * B.Sinv;
    }
    if (!ok) {
      res.status = SmallSdpResult::Status::kNumerical;
      break;
    }
    llt_h.compute(H);  // reads the lower triangle, the one filled above
    if (llt_h.info() != Eigen::Success) {
      res.status = SmallSdpResult::Status::kNumerical;
      break;
    }

    // Predictor: sigma = 0.
    for (Block& B : blocks) B.R = -B.X;
    double ap = 0.0, ad = 0.0;
    if (!direction(dya) || !steps(ap, ad)) {
      res.status = SmallSdpResult::Status::kNumerical;
      break;
    }
    ap = std::min(1.0, ap);
    ad = std::min(1.0, ad);
    double mu_aff = 0.0;
    for (Block& B : blocks) {
      mu_aff += ((B.X + ap * B.dX).array() * (B.S + ad * B.dS).array()).sum();
      B.dXa = B.dX;
      B.dSa = B.dS;
    }
    mu_aff /= total_n;
    const double ratio = std::max(0.0, mu_aff / mu);
    const double sigma = std::min(1.0, ratio * ratio * ratio);

    // Corrector: centring sigma mu and Mehrotra's second-order term.
    for (Block& B : blocks) {
      B.G.noalias() = B.dXa * B.dSa;
      B.R.noalias() = -B.G * B.Sinv;
      B.R += sigma * mu * B.Sinv - B.X;
    }
    if (!direction(dy) || !steps(ap, ad)) {
      res.status = SmallSdpResult::Status::kNumerical;
      break;
    }
    const double tau = 0.95;
    ap = std::min(1.0, tau * ap);
    ad = std::min(1.0, tau * ad);
    if (ap < 1e-12 && ad < 1e-12) {
      res.status = SmallSdpResult::Status::kNumerical;
      break;
    }
    for (Block& B : blocks) {
      B.X += ap * B.dX;
      B.S += ad * B.dS;
    }
    y += ad * dy;
  }
  res.X.reserve(J);
  for (Block& B : blocks) res.X.push_back(B.X);
  return res;
}

}  // namespace

SmallSdpResult solve_small_sdp(const SmallSdp& P, const SmallSdpOptions& o) {
  const bool all_4x4 =
      !P.C.empty() && std::all_of(P.C.begin(), P.C.end(), [](const Mat& C) { return C.rows() == 4 && C.cols() == 4; });
  return all_4x4 ? solve_blocks<Eigen::Matrix4d>(P, o) : solve_blocks<Mat>(P, o);
}

}  // namespace contrail::detail
