// A program using the library adds a reference, a disturbance and a controller
// type to scenario files through the public headers alone (this file includes
// no internal header of src/ and no yaml-cpp), and loads a scenario that uses
// them: the builders read ConfigNode, whose errors are located like the
// built-in types'.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "contrail/controllers/computed_torque.hpp"
#include "contrail/core/error.hpp"
#include "contrail/io/config.hpp"
#include "contrail/io/registry.hpp"
#include "contrail/io/scenario.hpp"

namespace contrail {
namespace {

/// qr = start + slope t (not periodic).
class RampReference final : public Reference {
 public:
  RampReference(Vec start, Vec slope) : start_(std::move(start)), slope_(std::move(slope)) {}
  int dof() const override { return static_cast<int>(start_.size()); }
  void eval(double t, VecRef qr, VecRef qrd, VecRef qrdd) const override {
    qr = start_ + t * slope_;
    qrd = slope_;
    qrdd.setZero();
  }
  std::unique_ptr<Reference> clone() const override { return std::make_unique<RampReference>(*this); }
  std::string kind() const override { return "test_ramp"; }

 private:
  Vec start_, slope_;
};

void register_test_types() {
  register_reference_type({"test_ramp",
                           "qr = start + slope t (a test type)",
                           {"start", "slope"},
                           [](const ConfigNode& node, const ReferenceBuildContext& ctx) -> std::unique_ptr<Reference> {
                             const Vec start =
                                 node.has("start") ? node.child("start").vector(ctx.dof, true) : Vec::Zero(ctx.dof);
                             const Vec slope = node.child("slope").vector(ctx.dof, true);
                             if (slope.cwiseAbs().maxCoeff() * ctx.simulation->horizon > 100.0)
                               node.child("slope").fail("moves more than 100 over the horizon");
                             return std::make_unique<RampReference>(start, slope);
                           }});
  register_disturbance_type(
      {"test_pulse",
       "F = height until t_off, then nothing; NaN from t_nan on (a test type)",
       {"height", "t_off", "t_nan"},
       [](const ConfigNode& node, const DisturbanceBuildContext& ctx) -> std::unique_ptr<Disturbance> {
         const double t_nan = node.number_or("t_nan", std::numeric_limits<double>::infinity());
         ctx.check_along_reference(node.child_or_self("t_nan"), [t_nan](double t, CVecRef, CVecRef) {
           return t >= t_nan ? std::numeric_limits<double>::quiet_NaN() : 0.0;
         });
         return std::make_unique<ConstantDisturbance>(node.child("height").vector(ctx.dof, true));
       }});
  register_controller_type(
      {"test_pd",
       "PD on the error through computed torque (a test type)",
       {"kp", "kd"},
       [](const ConfigNode& node, const ControllerBuildContext& ctx) -> std::shared_ptr<const Controller> {
         const int n = ctx.nominal->dof();
         const double kp = node.number_or("kp", 100.0);
         if (!(kp > 0)) node.child("kp").fail("must be > 0");
         const Mat Kd = node.spd_matrix_or("kd", n, 20.0);
         std::shared_ptr<const Controller> out;
         node.wrap([&] { out = std::make_shared<ComputedTorque>(ctx.nominal, kp * Mat::Identity(n, n), Kd); });
         return out;
       }});
}

const std::string kScenario = R"(name: extension
model:
  type: cart_pendulum
  parameters: {M: 10, m: 1, l: 1, g: 9.8}
plant:
  disturbance: {type: test_pulse, height: [0.5, 0]}
reference:
  type: test_ramp
  start: [0, 1.5]
  slope: [0.1, 0]
simulation: {horizon: 2}
controllers:
  - name: pd
    type: test_pd
    kp: 50
)";

/// kScenario with its first `find` replaced by `replace`.
std::string edited(const std::string& find, const std::string& replace) {
  std::string s = kScenario;
  const auto at = s.find(find);
  EXPECT_NE(at, std::string::npos) << find;
  if (at != std::string::npos) s.replace(at, find.size(), replace);
  return s;
}

std::string error_of(const std::string& yaml) {
  try {
    load_scenario_string(yaml, "ext.yaml");
  } catch (const Error& e) {
    EXPECT_EQ(static_cast<int>(e.kind()), static_cast<int>(ErrorKind::kUsage)) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

TEST(RegistryExtension, TypesRegisteredThroughThePublicHeadersLoadFromAScenario) {
  register_test_types();
  const Scenario s = load_scenario_string(kScenario, "ext.yaml");
  ASSERT_EQ(s.controllers.size(), 1u);
  EXPECT_EQ(s.controllers[0].type, "test_pd");
  EXPECT_EQ(s.controllers[0].controller->type(), "computed_torque");
  const auto ref = s.make_reference();
  EXPECT_EQ(ref->kind(), "test_ramp");
  EXPECT_TRUE(std::isnan(ref->period()));
  Vec q(2), qd(2), qdd(2);
  ref->eval(1.0, q, qd, qdd);
  EXPECT_DOUBLE_EQ(q[0], 0.1);
  EXPECT_DOUBLE_EQ(q[1], 1.5);
  EXPECT_EQ(s.q0, (Vec(2) << 0.0, 1.5).finished());  // the default: start on the reference
  // Every registry now names them, in its own order.
  const auto refs = registered_reference_types();
  EXPECT_EQ(refs.back(), "test_ramp");
  EXPECT_EQ(registered_reference_keys("test_ramp"), (std::vector<std::string>{"start", "slope"}));
  EXPECT_EQ(registered_disturbance_types().back(), "test_pulse");
  ControllerType found;
  ASSERT_TRUE(find_controller_type("test_pd", &found));
  EXPECT_EQ(found.keys, (std::vector<std::string>{"kp", "kd"}));
  EXPECT_NE(registered_types_text().find("  test_ramp: qr = start + slope t (a test type)\n"), std::string::npos);
}

TEST(RegistryExtension, RegisteredTypesFailWithLocatedMessages) {
  register_test_types();
  // The builder's own checks, located at the key (line 10 of the file).
  EXPECT_EQ(error_of(edited("slope: [0.1, 0]", "slope: [100, 0]")),
            "ext.yaml:10:10: reference.slope: moves more than 100 over the horizon");
  // ConfigNode's checks: sizes, numbers, SPD matrices.
  EXPECT_EQ(error_of(edited("slope: [0.1, 0]", "slope: [0.1, 0, 3]")),
            "ext.yaml:10:10: reference.slope: has 3 entries (expected 2)");
  EXPECT_EQ(error_of(edited("kp: 50", "kp: -1")), "ext.yaml:15:9: controllers.pd.kp: must be > 0");
  EXPECT_EQ(error_of(edited("kp: 50", "kp: fifty")),
            "ext.yaml:15:9: controllers.pd.kp: got 'fifty' (expected a number)");
  const std::string spd = error_of(edited("kp: 50", "kd: [[1, 2], [2, 1]]"));
  EXPECT_EQ(spd.rfind("ext.yaml:15:9: controllers.pd.kd: ", 0), 0u) << spd;
  EXPECT_EQ(error_of(edited("slope: [0.1, 0]", "slope: {a: 1}")),
            "ext.yaml:10:10: reference.slope: got a map (expected a list of 2 numbers or a single number)");
  // The loader's checks apply to registered types too: keys, type names.
  EXPECT_EQ(error_of(edited("kp: 50", "kq: 50")),
            "ext.yaml:15:5: controllers.pd.kq: unknown key 'kq' (did you mean 'kp'?)");
  EXPECT_EQ(error_of(edited("type: test_ramp", "type: test_rmap")),
            "ext.yaml:8:9: reference.type: unknown reference 'test_rmap' (did you mean 'test_ramp'?)");
  EXPECT_EQ(error_of(edited("type: test_pulse", "type: test_puls")),
            "ext.yaml:6:23: plant.disturbance.type: unknown disturbance 'test_puls' (did you mean 'test_pulse'?)");
  // A check along the reference, requested by the disturbance's builder.
  EXPECT_EQ(error_of(edited("height: [0.5, 0]", "height: [0.5, 0], t_nan: 1")),
            "ext.yaml:6:60: plant.disturbance.t_nan: evaluates to nan at t = 1 along the reference (expected a "
            "finite force over the horizon)");
  // --set values are located as such.
  try {
    load_scenario_string(kScenario, "ext.yaml", {"controllers.pd.kp=0"});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "--set controllers.pd.kp: controllers.pd.kp: must be > 0");
  }
}

// A type needs a name and a builder.
TEST(RegistryExtension, ATypeWithoutNameOrBuilderIsRefused) {
  const auto build = [](const ConfigNode&, const ReferenceBuildContext&) -> std::unique_ptr<Reference> {
    return nullptr;
  };
  EXPECT_THROW(register_reference_type({"", "no name", {}, build}), Error);
  EXPECT_THROW(register_disturbance_type({"test_nobuilder", "no builder", {}, {}}), Error);
  EXPECT_THROW(register_controller_type({"test_nobuilder", "no builder", {}, {}}), Error);
  EXPECT_FALSE(find_controller_type("test_nobuilder", nullptr));
  EXPECT_FALSE(find_disturbance_type("test_nobuilder", nullptr));
}

// ConfigNode's navigation: paths of children and entries, absent keys, with_path.
TEST(RegistryExtension, ConfigNodePathsAndPresence) {
  register_test_types();  // kScenario uses them (each test may run in a process of its own)
  const auto seen_ptr = std::make_shared<std::vector<std::string>>();
  register_controller_type(
      {"test_probe",
       "records what its entry looks like (a test type)",
       {"gains", "list", "flag"},
       [seen_ptr](const ConfigNode& node, const ControllerBuildContext& ctx) -> std::shared_ptr<const Controller> {
         std::vector<std::string>& seen = *seen_ptr;
         seen.push_back(node.path() + "|" + ctx.path);
         seen.push_back(std::to_string(node.is_map()) + std::to_string(node.size()));
         const ConfigNode gains = node.child("gains");
         seen.push_back(gains.path() + "|" + std::to_string(gains.is_map()) + "|" + gains.location());
         for (const auto& k : gains.keys()) seen.push_back(k);
         const ConfigNode list = node.child("list");
         seen.push_back(list.entry(1).path() + "=" + list.entry(1).scalar());
         seen.push_back(std::to_string(list.entry(5).defined()) + std::to_string(list.is_list()) +
                        std::to_string(list.size()));
         const ConfigNode absent = node.child("flag");
         seen.push_back(absent.path() + "|" + std::to_string(absent.defined()) + "|" + absent.location());
         seen.push_back(node.child_or_self("flag").path() + "|" + node.child_or_self("flag").location());
         seen.push_back(node.with_path("elsewhere").path());
         seen.push_back(std::to_string(gains.child("kp").integer(0, 10)) + gains.string_or("mode", "fast"));
         const int n = ctx.nominal->dof();
         return std::make_shared<ComputedTorque>(ctx.nominal, Mat::Identity(n, n), Mat::Identity(n, n));
       }});
  const std::string yaml =
      edited("  - name: pd\n    type: test_pd\n    kp: 50\n",
             "  - name: probe\n    type: test_probe\n    gains: {kp: 3, kd: 4}\n    list: [a, b]\n");
  load_scenario_string(yaml, "ext.yaml");
  const std::vector<std::string> expected = {"controllers.probe|controllers.probe",
                                             "14",
                                             "controllers.probe.gains|1|ext.yaml:15:12",
                                             "kp",
                                             "kd",
                                             "controllers.probe.list[1]=b",
                                             "012",
                                             "controllers.probe.flag|0|ext.yaml",
                                             "controllers.probe.flag|ext.yaml:13:5",
                                             "elsewhere",
                                             "3fast"};
  EXPECT_EQ(*seen_ptr, expected);
}

}  // namespace
}  // namespace contrail
