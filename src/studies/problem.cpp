#include "contrail/studies/problem.hpp"

#include <algorithm>

namespace contrail {

TruePlant Problem::make_true_plant() const { return *true_plant_prototype; }

std::unique_ptr<Reference> Problem::make_reference() const { return reference_prototype->clone(); }

std::vector<ParameterRange> Problem::complete_uncertainty() const {
  std::vector<ParameterRange> out;
  const auto& info = model->parameters();
  for (std::size_t i = 0; i < info.size(); ++i) {
    const auto it = std::find_if(uncertainty.begin(), uncertainty.end(),
                                 [&](const ParameterRange& u) { return u.name == info[i].name; });
    if (it != uncertainty.end()) {
      out.push_back(*it);
    } else {
      const double v = nominal->theta()[static_cast<Eigen::Index>(i)];
      out.emplace_back(info[i].name, v, v);
    }
  }
  return out;
}

std::vector<std::pair<int, const ParameterRange*>> Problem::ranged_parameters() const {
  std::vector<std::pair<int, const ParameterRange*>> out;
  for (const auto& u : uncertainty)
    if (u.is_range()) out.emplace_back(model->parameter_index(u.name), &u);
  return out;
}

const ControllerSpec* Problem::find_controller(const std::string& name) const {
  for (const auto& c : controllers)
    if (c.name == name) return &c;
  return nullptr;
}

}  // namespace contrail
