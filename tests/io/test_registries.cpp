// The lists of names users see (docs/scenario-format.md's tables, the fuzz
// dictionary) are checked against the registries of model and controller
// types, and a type registered at run time is usable from a scenario.

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "contrail/io/scenario.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/models/model.hpp"
#include "io/config_reader.hpp"

namespace contrail {
namespace {

std::string read_source_file(const std::string& relative) {
  std::ifstream in(std::string(CONTRAIL_SOURCE_DIR) + "/" + relative);
  EXPECT_TRUE(in) << relative;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// `code` spans of one Markdown table cell. (No std::regex: GCC 12 reports a
/// false -Wmaybe-uninitialized inside <regex> in the sanitized build.)
std::vector<std::string> code_spans(const std::string& cell) {
  std::vector<std::string> out;
  std::size_t open = cell.find('`');
  while (open != std::string::npos) {
    const std::size_t close = cell.find('`', open + 1);
    if (close == std::string::npos) break;
    if (close > open + 1) out.push_back(cell.substr(open + 1, close - open - 1));
    open = cell.find('`', close + 1);
  }
  return out;
}

/// The cells of a Markdown table row "| a | b | c |" (escaped \| kept inside).
std::vector<std::string> cells(const std::string& row) {
  std::vector<std::string> out;
  std::string cur;
  for (std::size_t i = 1; i < row.size(); ++i) {
    if (row[i] == '|' && row[i - 1] != '\\') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += row[i];
    }
  }
  return out;
}

TEST(Registries, ScenarioFormatDocumentsEveryModelType) {
  const std::string doc = read_source_file("docs/scenario-format.md");
  std::istringstream lines(doc);
  std::string line, row;
  while (std::getline(lines, line))
    if (line.rfind("| `model.type` |", 0) == 0) row = line;
  ASSERT_FALSE(row.empty()) << "docs/scenario-format.md has no model.type row";
  const auto c = cells(row);
  ASSERT_GE(c.size(), 2u);
  const auto listed = code_spans(c[1]);
  const std::set<std::string> documented(listed.begin(), listed.end());
  std::set<std::string> registered;
  for (const auto& t : registered_model_types()) registered.insert(t.name);
  EXPECT_EQ(documented, registered) << "the model.type row of docs/scenario-format.md and the model registry differ";
}

TEST(Registries, ScenarioFormatDocumentsEveryControllerTypeAndKey) {
  const std::string doc = read_source_file("docs/scenario-format.md");
  const std::size_t start = doc.find("### `controllers`");
  ASSERT_NE(start, std::string::npos);
  std::istringstream lines(doc.substr(start));
  std::string line, current;
  std::map<std::string, std::set<std::string>> documented;  // type -> top-level keys
  bool in_table = false;
  while (std::getline(lines, line)) {
    if (line.rfind("| type |", 0) == 0) {
      in_table = true;
      continue;
    }
    if (!in_table || line.rfind("|---", 0) == 0) continue;
    if (line.rfind("|", 0) != 0) break;  // the end of the table
    const auto c = cells(line);
    ASSERT_GE(c.size(), 2u) << line;
    const auto type = code_spans(c[0]);
    if (!type.empty()) current = type[0];
    ASSERT_FALSE(current.empty()) << line;
    for (const auto& key : code_spans(c[1])) documented[current].insert(key.substr(0, key.find('.')));
  }
  const auto types = registered_controller_types();
  ASSERT_FALSE(types.empty());
  for (const auto& t : types) {
    SCOPED_TRACE(t);
    ASSERT_TRUE(documented.count(t)) << "controller type " << t << " is not in docs/scenario-format.md's table";
    for (const auto& key : registered_controller_keys(t))
      EXPECT_TRUE(documented[t].count(key)) << "key " << key << " of " << t << " is not documented";
    for (const auto& key : documented[t]) {
      const auto keys = registered_controller_keys(t);
      EXPECT_NE(std::find(keys.begin(), keys.end(), key), keys.end())
          << "documented key " << key << " is not accepted by " << t;
    }
  }
  for (const auto& [t, keys] : documented)
    EXPECT_NE(std::find(types.begin(), types.end(), t), types.end()) << "documented type " << t << " is not registered";
}

TEST(Registries, FuzzDictionaryNamesEveryType) {
  const std::string dict = read_source_file("fuzz/scenario.dict");
  std::vector<std::string> names = registered_controller_types();
  for (const auto& t : registered_model_types()) names.push_back(t.name);
  for (const auto& n : names)
    EXPECT_NE(dict.find("\"" + n + "\""), std::string::npos) << n << " is missing from fuzz/scenario.dict";
}

TEST(Registries, EveryModelTypeBuildsAModelOfItsName) {
  for (const auto& t : registered_model_types()) {
    SCOPED_TRACE(t.name);
    EXPECT_FALSE(t.description.empty());
    const auto m = make_model(t.name, t.takes_dof ? 3 : 0);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->name(), t.name);
    if (t.takes_dof) {
      EXPECT_EQ(m->dof(), 3);
    }
  }
  try {
    make_model("no_such_model");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    for (const auto& n : builtin_model_names()) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
  }
}

// Every registered controller type builds from an entry with its defaults,
// describes itself under its registry name and computes a finite input: the
// battery of controller tests cannot silently miss a registered type.
TEST(Registries, EveryControllerTypeBuildsWithItsDefaultsAndDescribesItself) {
  for (const auto& type : registered_controller_types()) {
    SCOPED_TRACE(type);
    const Scenario s =
        load_scenario_string(default_scenario_yaml(), "paper.yaml", {"controllers=[{type: " + type + "}]"});
    ASSERT_EQ(s.controllers.size(), 1u);
    const Controller& c = *s.controllers[0].controller;
    EXPECT_EQ(c.type(), type);
    EXPECT_EQ(c.traits().type, type);
    EXPECT_FALSE(c.traits().parameters.empty());
    auto ws = c.make_workspace();
    const Vec q = s.q0, qd = s.dq0;
    Vec qr(2), qrd(2), qrdd(2), u(2);
    s.make_reference()->eval(0.0, qr, qrd, qrdd);
    c.compute(0.0, q, qd, ReferenceSample{qr, qrd, qrdd}, *ws, u);
    EXPECT_TRUE(u.allFinite()) << u.transpose();
  }
}

TEST(Registries, AModelRegisteredAtRunTimeLoadsFromAScenario) {
  register_model_type({"test_chain3", "a three-coordinate linear chain (test)", false,
                       [](int) { return std::make_shared<LinearModel>(3); }});
  const std::string yaml = R"(
name: registered
model:
  type: test_chain3
  parameters: {m1: 1, m2: 2, m3: 3, d1: 0, d2: 0, d3: 0, k1: 1, k2: 1, k3: 1}
reference: {type: sinusoid, sin: [1, 1, 1]}
initial_state: {q: [0, 0, 0], dq: [0, 0, 0]}
simulation: {horizon: 1}
controllers:
  - {type: computed_torque}
)";
  const Scenario s = load_scenario_string(yaml, "registered.yaml", {});
  EXPECT_EQ(s.model->dof(), 3);
  try {
    load_scenario_string(
        yaml.substr(0, yaml.find("test_chain3")) + "test_chian3" + yaml.substr(yaml.find("test_chain3") + 11),
        "registered.yaml", {});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'test_chain3'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace contrail
