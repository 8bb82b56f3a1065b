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

}  // namespace contrail
