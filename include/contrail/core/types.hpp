#pragma once
/// @file
/// Basic linear-algebra aliases used throughout contrail.

#include <Eigen/Core>
#include <Eigen/Dense>

namespace contrail {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using VecRef = Eigen::Ref<Vec>;
using MatRef = Eigen::Ref<Mat>;
using CVecRef = Eigen::Ref<const Vec>;
using CMatRef = Eigen::Ref<const Mat>;

/// Largest number of degrees of freedom that the templated model helpers
/// (LagrangianModel) evaluate on the stack without allocating. Models with more
/// degrees of freedom implement the Model interface directly.
inline constexpr int kMaxDof = 12;

/// Fixed-capacity, dynamic-size vector and matrix: sized at run time, stored
/// on the stack, never allocated. Used for scratch in hot paths.
template <class S>
using SVec = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
template <class S>
using SMat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;

}  // namespace contrail
