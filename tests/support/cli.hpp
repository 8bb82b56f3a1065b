#pragma once
// Shared test helper: runs the built CLI in a scratch folder and captures what
// it prints (tests/cli/).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace contrail::testing {

/// True in a sanitizer build (scripts/sanitize.sh, scripts/fuzz.sh), where a
/// closed-loop run costs about 15x: a study that only has to last long enough
/// to be killed mid-way runs fewer samples there.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif
#else
inline constexpr bool kSanitized = false;
#endif

struct CliResult {
  int code;
  std::string out, err;
};

/// A fresh folder under the system's temporary directory, `prefix` + the process id.
inline std::filesystem::path make_scratch(const std::string& prefix) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// The whole text of a file ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Runs `CLI ARGS` (ARGS a shell-quoted string) in folder `dir`; its exit code, stdout and stderr.
inline CliResult run_cli(const std::string& cli, const std::filesystem::path& dir, const std::string& args) {
  const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd =
      "cd '" + dir.string() + "' && '" + cli + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

/// A JSON text without its "timing" block (montecarlo's summary.json, sweep.json:
/// wall times, ranks and threads, the only part that depends on how a study ran).
inline std::string without_timing(const std::string& json) {
  const auto at = json.find("\"timing\": {");
  return at == std::string::npos ? json : json.substr(0, at) + json.substr(json.find('}', at) + 1);
}

}  // namespace contrail::testing
