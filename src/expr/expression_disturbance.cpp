#include "contrail/expr/expression_disturbance.hpp"

#include <string>

#include "contrail/core/error.hpp"

namespace contrail {

std::vector<std::string> ExpressionDisturbance::variable_names(int n) {
  std::vector<std::string> v{"t"};
  // Appended, not `"q" + std::to_string(i)`: see Model::coordinate_names (GCC bug 105329).
  for (int i = 1; i <= n; ++i) v.push_back(std::string("q").append(std::to_string(i)));
  for (int i = 1; i <= n; ++i) v.push_back(std::string("dq").append(std::to_string(i)));
  return v;
}

void ExpressionDisturbance::add(double t, CVecRef q, CVecRef qd, VecRef F) const {
  const Eigen::Index n = F.size();
  if (static_cast<std::size_t>(n) != f_.size())
    throw Error(ErrorKind::kInternal, std::string("ExpressionDisturbance: ")
                                          .append(std::to_string(f_.size()))
                                          .append(" components for a plant with ")
                                          .append(std::to_string(n))
                                          .append(" degrees of freedom"));
  double* vals = vals_.data();
  vals[0] = t;
  for (Eigen::Index i = 0; i < n; ++i) {
    vals[1 + i] = q[i];
    vals[1 + n + i] = qd[i];
  }
  for (Eigen::Index i = 0; i < n; ++i) F[i] += f_[static_cast<std::size_t>(i)].eval(vals);
}

}  // namespace contrail
