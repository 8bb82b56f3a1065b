#pragma once
/// @file
/// A known scalar function of time, f(t): a time-varying parameter of the true
/// plant (models/true_plant.hpp) or of the declared uncertainty set
/// (models/uncertainty.hpp). The core takes any copyable callable; the scenario
/// reader passes its expressions (contrail/expr/expression.hpp, muParser).
///
/// The callable need not be thread-safe (an Expression is not): objects that
/// hold one are copied per thread, and a copy must give an independent
/// evaluator. A TimeFunction copies the callable it holds, so a callable held
/// by value (an Expression, a lambda capturing one by value) satisfies this;
/// one that shares mutable state (e.g. captures a shared_ptr) must not.

#include <functional>

namespace contrail {

using TimeFunction = std::function<double(double)>;

}  // namespace contrail
