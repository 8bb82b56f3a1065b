#pragma once
// Shared test fixtures: a vector literal helper and the paper's example
// (docs/method.md §11) built in code, so that the tests that need it do not each
// spell it out.
#include <initializer_list>
#include <memory>

#include "contrail/expr/expression.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/models/plant.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/models/uncertainty.hpp"
#include "contrail/references/reference.hpp"

namespace contrail::testing {

inline Vec vec(std::initializer_list<double> v) {
  Vec r(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) r[i++] = x;
  return r;
}

/// Model A with the paper's nominal parameters, true plant, reference,
/// initial state and uncertainty set.
struct PaperExample {
  std::shared_ptr<CartPendulum> model = std::make_shared<CartPendulum>();
  Vec nominal = vec({10, 1, 1, 9.8});
  std::shared_ptr<Plant> plant = std::make_shared<Plant>(model, nominal);
  SinusoidReference ref{vec({0, 1.5}), vec({1, 0}), vec({0, -1}), vec({1, 1})};  // [sin t, 1.5 - cos t]
  Vec q0 = vec({2, 1}), dq0 = vec({0.1, 0.1});

  /// M = 11, m = 1.1, l = 0.9, g = 9.8 + sin t.
  TruePlant true_plant() const {
    std::vector<ParameterSource> src(4);
    src[0].value = 11;
    src[1].value = 1.1;
    src[2].value = 0.9;
    src[3].fn = Expression("9.8 + sin(t)", {"t"}, "g");
    return TruePlant(model, Mat::Identity(2, 2), ParameterSchedule(src));
  }
  /// M in [10, 12], l in [0.8, 1.0], m = 1.1, g = 9.8 + sin t.
  UncertaintySet set() const {
    return UncertaintySet(*model, nominal,
                          {{"M", 10, 12, {}},
                           {"l", 0.8, 1.0, {}},
                           {"m", 1.1, 1.1, {}},
                           {"g", 0, 0, Expression("9.8 + sin(t)", {"t"}, "uncertainty.g")}});
  }
};

}  // namespace contrail::testing
