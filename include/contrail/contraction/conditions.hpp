#pragma once
/// @file
/// The mathematics of the paper's contraction conditions at one point
/// (docs/method.md §10): the matrices of (17) (Theorem 1) and (22) (Theorem 2)
/// and their Schur-complement form. Synthesis layer: no scenario, no files;
/// the certify study (studies/certify.hpp) evaluates them along a run.

#include "contrail/core/types.hpp"

namespace contrail {

/// The matrix of (17) at one point: S = Abar' M + K' Bbar' M + M Abar + M Bbar K + beta M with
/// Abar = [[0, 2I], [df2/de + df^2/de, df2/ded + df^2/ded]], Bbar = [0; (N^-1 + N^^-1) R] (13).
/// dfn_dx, dft_dx: n x 2n derivatives of the nominal and true f2 at (x, u); Ninv, Ntinv: n x n.
Mat paper_condition_matrix(CMatRef dfn_dx, CMatRef dft_dx, CMatRef Ninv, CMatRef Ntinv, CMatRef R, CMatRef K, CMatRef M,
                           double beta);
/// Abar + Bbar K: (17) is exactly A' M + M A + beta M and (22) A W + W A' +
/// beta W with this A, LMIs in M and W for a fixed gain K.
Mat paper_closed_loop_matrix(CMatRef dfn_dx, CMatRef dft_dx, CMatRef Ninv, CMatRef Ntinv, CMatRef R, CMatRef K);
/// The dual form (22): W Abar' + Abar W + W K' Bbar' + Bbar K W + beta W.
Mat paper_dual_condition_matrix(CMatRef dfn_dx, CMatRef dft_dx, CMatRef Ninv, CMatRef Ntinv, CMatRef R, CMatRef K,
                                CMatRef W, double beta);
/// lambda_max((S + S') / 2): the condition holds (strictly) when this is < 0.
double symmetric_lambda_max(CMatRef S);
/// lambda_max(S22 - S12' S11^-1 S12) for S = [[S11, S12], [S12', S22]] (n x n
/// blocks), the paper's Schur form; NaN when S11 is not negative definite.
double schur_condition(CMatRef S);

}  // namespace contrail
