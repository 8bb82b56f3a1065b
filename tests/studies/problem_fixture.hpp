#pragma once
// The paper's example as a plain C++ Problem (no scenario file, no expression:
// g = 9.8 + sin t is a lambda, with its interval enclosure), for the studies layer's own tests, which link
// contrail::studies only.
#include <cmath>
#include <memory>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/computed_torque.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail::testing {

inline Vec v2(double a, double b) { return (Vec(2) << a, b).finished(); }

/// Model A, nominal M = 10, m = 1, l = 1, g = 9.8; true plant M = 11, m = 1.1,
/// l = 0.9, g = 9.8 + sin t; declared M in [10, 12], l in [0.8, 1.0], m = 1.1,
/// g = 9.8 + sin t; reference [sin t, 1.5 - cos t]; CBR (J = P = 400 I, eps = 4)
/// and computed torque (Kp = 100 I, Kd = 20 I). `horizon` shortens the run for speed.
inline Problem paper_problem(double horizon = 2.0) {
  Problem p;
  p.name = "paper_in_code";
  p.model = std::make_shared<CartPendulum>();
  const Vec nominal = (Vec(4) << 10, 1, 1, 9.8).finished();
  p.nominal = std::make_shared<Plant>(p.model, nominal);
  // g with its interval enclosure, so that proofs (studies/proof.hpp) can use it.
  const TimeFunction g([](double t) { return 9.8 + std::sin(t); },
                       [](Interval t, Interval* out) {
                         *out = 9.8 + sin(t);
                         return true;
                       });
  std::vector<ParameterSource> src(4);
  src[0].value = 11;
  src[1].value = 1.1;
  src[2].value = 0.9;
  src[3].fn = g;
  p.true_plant_prototype = std::make_shared<TruePlant>(p.model, Mat::Identity(2, 2), ParameterSchedule(src));
  p.uncertainty = {{"M", 10, 12}, {"l", 0.8, 1.0}, {"m", 1.1, 1.1}, {"g", 8.8, 10.8, g, "9.8 + sin(t)"}};
  p.reference_prototype = std::make_shared<SinusoidReference>(v2(0, 1.5), v2(1, 0), v2(0, -1), v2(1, 1));
  p.q0 = v2(2, 1);
  p.dq0 = v2(0.1, 0.1);
  p.simulation.horizon = horizon;
  p.simulation.output_dt = 0.01;
  p.controllers.push_back(
      {"cbr", "cbr_direct",
       std::make_shared<CbrDirect>(p.nominal, 400.0 * Mat::Identity(2, 2), 400.0 * Mat::Identity(2, 2), 4.0)});
  p.controllers.push_back(
      {"ct", "computed_torque",
       std::make_shared<ComputedTorque>(p.nominal, 100.0 * Mat::Identity(2, 2), 20.0 * Mat::Identity(2, 2))});
  return p;
}

}  // namespace contrail::testing
