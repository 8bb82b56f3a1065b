#pragma once
/// @file
/// The robots shipped in robots/ (every *.urdf, sorted), for the tests that
/// check each of them against an independent library (KDL, MuJoCo).
/// CONTRAIL_SOURCE_DIR is the source tree (a compile definition of the test).

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace contrail::testing {

inline std::vector<std::string> shipped_robots() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(CONTRAIL_SOURCE_DIR) / "robots"))
    if (e.path().extension() == ".urdf") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace contrail::testing
