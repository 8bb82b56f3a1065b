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
/// A read-only view of contiguous doubles. Unlike CVecRef it holds no fallback
/// copy, so making and dropping one costs nothing (Sample's fields: the
/// simulation makes millions of them).
using CVecMap = Eigen::Map<const Vec>;

/// The whole of `v` as a CVecMap.
inline CVecMap view(const Vec& v) { return {v.data(), v.size()}; }

}  // namespace contrail
