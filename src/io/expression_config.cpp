/// @file
/// The `expression` types of scenario files: a reference given by muParser
/// expressions in t (q, dq, ddq, checked for consistency over the horizon)
/// and a disturbance F_i(t, q1..qn, dq1..dqn) (checked finite along the
/// reference once that is loaded).

#include <string>
#include <utility>
#include <vector>

#include "contrail/core/error.hpp"
#include "contrail/expr/expression.hpp"
#include "contrail/expr/expression_disturbance.hpp"
#include "contrail/expr/expression_reference.hpp"
#include "io/builtin_types.hpp"

namespace contrail {

namespace {

std::unique_ptr<Reference> build_expression_reference(const ConfigNode& node, const ReferenceBuildContext& c) {
  const int n = c.dof;
  const std::string& P = node.path();
  std::vector<Expression> e[3];
  const char* keys[3] = {"q", "dq", "ddq"};
  for (int k = 0; k < 3; ++k) {
    const ConfigNode list = node.child(keys[k]);
    const auto src = list.strings(n);
    for (int i = 0; i < n; ++i) {
      const ConfigNode at = list.entry(static_cast<std::size_t>(i));
      at.wrap([&] { e[k].emplace_back(src[i], std::vector<std::string>{"t"}, at.path()); });
    }
  }
  std::unique_ptr<Reference> ref;
  node.wrap([&] { ref = std::make_unique<ExpressionReference>(e[0], e[1], e[2]); });
  try {
    const double t0 = c.simulation->t0;
    check_reference_consistency(*ref, t0, t0 + c.simulation->horizon, 401, 1e-4, P);
  } catch (const Error& err) {
    // Locate the offending component ("reference.dq[0]: ...").
    const std::string msg = err.what();
    const std::string head = msg.substr(0, msg.find(": "));
    ConfigNode where = node;
    for (const char* k : keys) {
      const std::string pre = P + "." + k + "[";
      if (head.rfind(pre, 0) == 0)
        where = node.child(k).entry(static_cast<std::size_t>(std::stoi(head.substr(pre.size()))));
    }
    where.with_path(head).wrap([&] { throw; });
  }
  return ref;
}

std::unique_ptr<Disturbance> build_expression_disturbance(const ConfigNode& node, const DisturbanceBuildContext& c) {
  const int n = c.dof;
  const ConfigNode list = node.child("F");
  const auto src = list.strings(n);
  const auto vars = ExpressionDisturbance::variable_names(n);
  std::vector<Expression> f;
  for (int i = 0; i < n; ++i) {
    const ConfigNode at = list.entry(static_cast<std::size_t>(i));
    at.wrap([&] { f.emplace_back(src[i], vars, at.path()); });
    // Its values along the reference: [t, q1..qn, dq1..dqn].
    std::vector<double> values(1 + 2 * static_cast<std::size_t>(n));
    c.check_along_reference(at, [e = f.back(), values](double t, CVecRef q, CVecRef qd) mutable {
      values[0] = t;
      for (Eigen::Index j = 0; j < q.size(); ++j) {
        values[1 + static_cast<std::size_t>(j)] = q[j];
        values[1 + static_cast<std::size_t>(q.size() + j)] = qd[j];
      }
      return e.eval(values.data());
    });
  }
  return std::make_unique<ExpressionDisturbance>(std::move(f));
}

}  // namespace

ReferenceType expression_reference_type() {
  return {"expression",
          "q, dq, ddq as expressions in t, checked for consistency over [t0, t0 + horizon]",
          {"q", "dq", "ddq"},
          build_expression_reference};
}

DisturbanceType expression_disturbance_type() {
  return {"expression", "F_i = F[i], expressions in t, q1..qn, dq1..dqn", {"F"}, build_expression_disturbance};
}

}  // namespace contrail
