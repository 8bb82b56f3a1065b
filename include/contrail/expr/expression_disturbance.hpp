#pragma once
/// @file
/// A disturbance of the true plant given by user expressions (scenario files:
/// `true_plant.disturbances`, kind `expression`). Application layer: the core's
/// Disturbance interface (models/true_plant.hpp) given by expressions (expr/expression.hpp).

#include <memory>
#include <string>
#include <vector>

#include "contrail/expr/expression.hpp"
#include "contrail/models/true_plant.hpp"

namespace contrail {

/// F_i = expr_i(t, q1..qn, dq1..dqn) (user expressions). Not thread-safe (the
/// expressions and the argument buffer): copies re-compile, one per thread.
class ExpressionDisturbance final : public Disturbance {
 public:
  /// Variable order of each expression: t, q1..qn, dq1..dqn; n = components.size().
  explicit ExpressionDisturbance(std::vector<Expression> components)
      : f_(std::move(components)), vals_(1 + 2 * f_.size()) {}
  static std::vector<std::string> variable_names(int n);
  void add(double t, CVecRef q, CVecRef qd, VecRef F) const override;
  std::unique_ptr<Disturbance> clone() const override { return std::make_unique<ExpressionDisturbance>(*this); }
  std::string kind() const override { return "expression"; }

 private:
  std::vector<Expression> f_;
  mutable std::vector<double> vals_;  // t, q, qd: the expressions' arguments, sized once
};

}  // namespace contrail
