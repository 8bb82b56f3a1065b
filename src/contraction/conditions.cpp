#include "contrail/contraction/conditions.hpp"

#include <Eigen/Eigenvalues>
#include <limits>

namespace contrail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Mat abar(CMatRef dfn, CMatRef dft) {
  const Eigen::Index n = dfn.rows();
  Mat A = Mat::Zero(2 * n, 2 * n);
  A.topRightCorner(n, n) = 2.0 * Mat::Identity(n, n);
  A.bottomRows(n) = dfn + dft;
  return A;
}

Mat bbar(CMatRef Ninv, CMatRef Ntinv, CMatRef R) {
  const Eigen::Index n = Ninv.rows();
  Mat B = Mat::Zero(2 * n, n);
  B.bottomRows(n) = (Ninv + Ntinv) * R;
  return B;
}

}  // namespace

Mat paper_condition_matrix(CMatRef dfn, CMatRef dft, CMatRef Ninv, CMatRef Ntinv, CMatRef R, CMatRef K, CMatRef M,
                           double beta) {
  const Mat A = abar(dfn, dft), B = bbar(Ninv, Ntinv, R);
  const Mat MBK = M * B * K;
  return A.transpose() * M + MBK.transpose() + M * A + MBK + beta * M;
}

Mat paper_closed_loop_matrix(CMatRef dfn, CMatRef dft, CMatRef Ninv, CMatRef Ntinv, CMatRef R, CMatRef K) {
  return abar(dfn, dft) + bbar(Ninv, Ntinv, R) * K;
}

Mat paper_dual_condition_matrix(CMatRef dfn, CMatRef dft, CMatRef Ninv, CMatRef Ntinv, CMatRef R, CMatRef K, CMatRef W,
                                double beta) {
  const Mat A = abar(dfn, dft), B = bbar(Ninv, Ntinv, R);
  const Mat BKW = B * K * W;
  return W * A.transpose() + A * W + BKW.transpose() + BKW + beta * W;
}

double symmetric_lambda_max(CMatRef S) {
  Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (S + S.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues().maxCoeff();
}

double schur_condition(CMatRef S) {
  const Eigen::Index n = S.rows() / 2;
  const Mat S11 = 0.5 * (S.topLeftCorner(n, n) + S.topLeftCorner(n, n).transpose());
  if (!(symmetric_lambda_max(S11) < 0.0)) return kNaN;
  const Mat S12 = S.topRightCorner(n, n);
  const Mat S22 = S.bottomRightCorner(n, n);
  // S22 - S12' S11^-1 S12 = S22 + S12' (-S11)^-1 S12, with -S11 positive definite.
  return symmetric_lambda_max(S22 + S12.transpose() * (-S11).llt().solve(S12));
}

}  // namespace contrail
