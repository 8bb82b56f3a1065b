// `contrail montecarlo --resume`: a study killed with kill -9 mid-way
// continues from its journal (OUT.partial/) to the files of an uninterrupted
// study, figures and error envelope included; what cannot be resumed is
// refused with one line.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "support/cli.hpp"

#ifdef CONTRAIL_CLI
namespace {

namespace fs = std::filesystem;

using contrail::testing::slurp;
using contrail::testing::without_timing;

fs::path scratch() {
  static const fs::path p = contrail::testing::make_scratch("contrail_test_resume_cli_");
  return p;
}

contrail::testing::CliResult run(const std::string& args) {
  return contrail::testing::run_cli(CONTRAIL_CLI, scratch(), args);
}

// Long enough to be killed twice mid-way (fewer samples under the sanitizers, where each costs ~15x).
const int kSamples = contrail::testing::kSanitized ? 300 : 1000;
const std::string kSettings =
    "montecarlo --set simulation.horizon=1 --set metrics.t_a=0.5 --samples " + std::to_string(kSamples);
const std::string kStudy = kSettings + " --seed 4";

TEST(ResumeCli, AKilledMonteCarloResumesToTheFilesOfAnUninterruptedOne) {
  ASSERT_EQ(run(kStudy + " --threads 2 --out whole").code, 0);
  // Kill -9 once the journal holds 40 samples and the envelope has a checkpoint.
  const std::string kill = "cd '" + scratch().string() + "' && { '" + CONTRAIL_CLI + "' " + kStudy +
                           " --threads 1 --out killed 2>/dev/null & pid=$!; n=0; " +
                           R"sh(while [ ! -f killed.partial/envelope.bin ] || )sh" +
                           R"sh([ "$(cat killed.partial/journal.csv | wc -l)" -lt 40 ]; do )sh" +
                           R"sh(sleep 0.02; n=$((n+1)); [ $n -gt 3000 ] && break; done; kill -9 $pid; wait $pid; })sh";
  std::system(kill.c_str());
  ASSERT_TRUE(fs::exists(scratch() / "killed.partial" / "envelope.bin"));
  EXPECT_FALSE(fs::exists(scratch() / "killed"));
  // Without --resume the unfinished study is not overwritten; another study cannot resume it.
  const auto refused = run(kStudy + " --out killed");
  EXPECT_EQ(refused.code, 2);
  EXPECT_NE(refused.err.find("add --resume killed"), std::string::npos) << refused.err;
  const auto other = run(kSettings + " --seed 5 --resume killed");
  EXPECT_EQ(other.code, 2);
  EXPECT_NE(other.err.find("of another scenario or study"), std::string::npos) << other.err;
  // Killed again while resuming: the second resume continues from the first's journal.
  const std::string again = "cd '" + scratch().string() + "' && { '" + CONTRAIL_CLI + "' " + kStudy +
                            " --threads 1 --resume killed 2>/dev/null & pid=$!; n=0; " +
                            "while [ \"$(cat killed.partial/journal.csv | wc -l)\" -lt " +
                            std::to_string(kSamples / 2) + " ]; do " +
                            R"sh(sleep 0.02; n=$((n+1)); [ $n -gt 3000 ] && break; done; kill -9 $pid; wait $pid; })sh";
  std::system(again.c_str());
  ASSERT_TRUE(fs::exists(scratch() / "killed.partial" / "journal.csv"));
  const auto resumed = run(kStudy + " --threads 2 --resume killed");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("montecarlo: resuming: "), std::string::npos) << resumed.err;
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(scratch() / "whole"))
    if (e.is_regular_file()) files.push_back(fs::relative(e.path(), scratch() / "whole"));
  ASSERT_GT(files.size(), 10u);  // samples.csv, summary.json, the figures and their data
  for (const auto& f : files) {
    std::string a = slurp(scratch() / "whole" / f), b = slurp(scratch() / "killed" / f);
    if (f == "summary.json") a = without_timing(a), b = without_timing(b);
    EXPECT_TRUE(a == b) << f << " differs after the resume";
  }
  EXPECT_FALSE(fs::exists(scratch() / "killed.partial"));
  EXPECT_EQ(run(kStudy + " --resume killed").code, 2);  // nothing left to resume
}

TEST(ResumeCli, AnInterruptedMonteCarloKeepsItsJournalAndSaysHowToContinue) {
  // SIGINT: the samples finished so far are written (partial) and the journal stays.
  const std::string stop =
      "cd '" + scratch().string() + "' && { '" + CONTRAIL_CLI + "' " + kStudy +
      " --out stopped 2>stopped.err & pid=$!; n=0; " +
      R"sh(while [ "$(cat stopped.partial/journal.csv 2>/dev/null | wc -l)" -lt 20 ]; do )sh" +
      R"sh(sleep 0.02; n=$((n+1)); [ $n -gt 3000 ] && break; done; kill -INT $pid; wait $pid; )sh" +
      "echo $? >stopped.code; }";
  std::system(stop.c_str());
  EXPECT_EQ(slurp(scratch() / "stopped.code"), "3\n");
  EXPECT_NE(slurp(scratch() / "stopped" / "summary.json").find("\"status\": \"partial\""), std::string::npos);
  EXPECT_NE(slurp(scratch() / "stopped.err").find("continue with --resume stopped"), std::string::npos)
      << slurp(scratch() / "stopped.err");
  ASSERT_TRUE(fs::exists(scratch() / "stopped.partial" / "journal.csv"));
  const auto resumed = run(kStudy + " --resume stopped");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(slurp(scratch() / "stopped" / "summary.json").find("\"status\": \"complete\""), std::string::npos);
}

}  // namespace
#else
TEST(ResumeCli, NotBuilt) { GTEST_SKIP() << "contrail_cli is not part of this build"; }
#endif
