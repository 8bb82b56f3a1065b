// `mpirun -n 3 contrail montecarlo|sweep` on this machine (Open MPI on
// loopback, oversubscribed): rank 0 writes the files of one process with one
// thread, byte for byte (all but the timing block); a rank killed mid-study
// ends the job without a hang and leaves a journal that --resume completes to
// the same files; what cannot be shared is refused once, with one line.
// Skipped where the build has no MPI (CONTRAIL_MPIEXEC undefined).

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "support/cli.hpp"

#if defined(CONTRAIL_CLI) && defined(CONTRAIL_MPIEXEC)
namespace {

namespace fs = std::filesystem;

using contrail::testing::slurp;
using contrail::testing::without_timing;

fs::path scratch() {
  static const fs::path p = contrail::testing::make_scratch("contrail_test_mpi_cli_");
  return p;
}

contrail::testing::CliResult run(const std::string& args) {
  return contrail::testing::run_cli(CONTRAIL_CLI, scratch(), args);
}

/// `mpirun -n N contrail ARGS` (as root where the tests run as root; more
/// ranks than cores), within a time limit: a hang fails the test.
/// Under the sanitizers, Open MPI's own allocations kept at MPI_Finalize are
/// not contrail's leaks (tests/support/lsan-openmpi.supp; full malloc stacks
/// so that they show Open MPI's libraries).
std::string mpirun(int ranks) {
  std::string env =
      "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 ";
  if (const char* asan = std::getenv("ASAN_OPTIONS"))
    env += std::string("OMPI_MCA_mca_base_component_disable_dlclose=1 ASAN_OPTIONS='") + asan +
           ":fast_unwind_on_malloc=0' LSAN_OPTIONS='suppressions=" + CONTRAIL_SOURCE_DIR +
           "/tests/support/lsan-openmpi.supp' ";
  return env + "timeout 300 '" + CONTRAIL_MPIEXEC + "' -n " + std::to_string(ranks) + " ";
}

contrail::testing::CliResult run_mpi(int ranks, const std::string& args) {
  const fs::path out = scratch() / "stdout.txt", err = scratch() / "stderr.txt";
  const std::string cmd = "cd '" + scratch().string() + "' && " + mpirun(ranks) + "'" + CONTRAIL_CLI + "' " + args +
                          " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

/// Every file of folder a equals b's (the JSON summaries but for their timing).
void expect_same_folders(const fs::path& a, const fs::path& b) {
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(a))
    if (e.is_regular_file()) files.push_back(fs::relative(e.path(), a));
  ASSERT_FALSE(files.empty());
  long count = 0;
  for (const auto& e : fs::recursive_directory_iterator(b))
    if (e.is_regular_file()) ++count;
  EXPECT_EQ(count, static_cast<long>(files.size()));
  for (const auto& f : files) {
    std::string x = slurp(a / f), y = slurp(b / f);
    if (f.extension() == ".json") {
      EXPECT_NE(y.find("\"timing\": {"), std::string::npos) << f;
      x = without_timing(x);
      y = without_timing(y);
    }
    EXPECT_TRUE(x == y) << f << " differs between " << a << " and " << b;
  }
}

const std::string kQuick = " --set simulation.horizon=1 --set metrics.t_a=0.5";

TEST(MpiCli, MonteCarloOnThreeRanksWritesTheFilesOfOneProcess) {
  const std::string study = "montecarlo" + kQuick + " --samples 24 --seed 5";
  ASSERT_EQ(run(study + " --threads 1 --out one").code, 0);
  const auto shared = run_mpi(3, study + " --threads 1 --out three");
  ASSERT_EQ(shared.code, 0) << shared.err;
  EXPECT_NE(shared.err.find("montecarlo: 3 ranks x 1 thread"), std::string::npos) << shared.err;
  EXPECT_NE(shared.err.find("24 of 24 samples written to three"), std::string::npos) << shared.err;
  expect_same_folders(scratch() / "one", scratch() / "three");
  EXPECT_NE(slurp(scratch() / "three" / "summary.json").find("\"ranks\": 3"), std::string::npos);
  EXPECT_FALSE(fs::exists(scratch() / "three.partial"));  // the journal goes once the study is complete
}

TEST(MpiCli, SweepOnThreeRanksWritesTheFilesOfOneProcess) {
  const std::string sweep =
      "sweep" + kQuick + " --grid controllers.cbr.eps=1:8:3 --grid controllers.lbr.lambda=0.5,5 --samples 3 -q";
  ASSERT_EQ(run(sweep + " --threads 1 --out one_sweep").code, 0);
  const auto shared = run_mpi(3, sweep + " --threads 1 --out three_sweep");
  ASSERT_EQ(shared.code, 0) << shared.err;
  expect_same_folders(scratch() / "one_sweep", scratch() / "three_sweep");
}

TEST(MpiCli, AKilledRankEndsTheJobAndTheStudyResumesToTheSameFiles) {
  // Long enough to kill a rank mid-way (fewer samples under the sanitizers, where each costs ~15x).
  const int samples = contrail::testing::kSanitized ? 200 : 600;
  const std::string study = "montecarlo" + kQuick + " --samples " + std::to_string(samples) + " --seed 3 --no-figures";
  ASSERT_EQ(run(study + " --threads 2 --out whole").code, 0);
  // Kill -9 rank 1 once the journal holds 40 samples: the launcher ends the job.
  // Rank 1 is found first (a process named contrail that runs in this folder
  // and whose environment says so; `read` is a shell builtin, so a pass over
  // /proc forks only for the few contrail processes) and killed the moment the
  // journal is long enough. Scanning all of /proc with a few processes each
  // after that point took long enough on a loaded machine for the job to
  // finish all its samples first (seen in about one run in ten under load).
  const std::string job = mpirun(3) + "'" + CONTRAIL_CLI + "' " + study + " --threads 1 --out killed";
  const std::string kill =
      "cd '" + scratch().string() + "' && { " + job + " >job.out 2>job.err & jp=$!; " +
      R"sh(pids=; n=0; while [ -z "$pids" ] && kill -0 $jp 2>/dev/null; do )sh" +
      R"sh(for d in /proc/[0-9]*; do c=; read -r c 2>/dev/null < $d/comm; )sh" +
      R"sh([ "$c" = contrail ] && [ "$(readlink $d/cwd)" = "$PWD" ] && )sh" +
      R"sh(tr '\0' '\n' < $d/environ 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1 && )sh" +
      R"sh(pids="$pids ${d#/proc/}"; done; [ -n "$pids" ] && break; )sh" +
      R"sh(sleep 0.01; n=$((n+1)); [ $n -gt 3000 ] && break; done; )sh" +
      R"sh(n=0; while [ "$(cat killed.partial/journal.csv 2>/dev/null | wc -l)" -lt 40 ] && )sh" +
      R"sh(kill -0 $jp 2>/dev/null; do sleep 0.01; n=$((n+1)); [ $n -gt 6000 ] && break; done; )sh" +
      R"sh([ -n "$pids" ] && kill -9 $pids; wait $jp; echo $? > job.code; })sh";
  std::system(kill.c_str());
  const std::string code = slurp(scratch() / "job.code");
  EXPECT_NE(code, "0\n") << "the job went on as if nothing happened: " << slurp(scratch() / "job.err");
  EXPECT_NE(code, "124\n") << "the job hung after its rank died";
  ASSERT_TRUE(fs::exists(scratch() / "killed.partial" / "journal.csv")) << slurp(scratch() / "job.err");
  EXPECT_FALSE(fs::exists(scratch() / "killed" / "summary.json") &&
               slurp(scratch() / "killed" / "summary.json").find("\"complete\"") != std::string::npos)
      << "a killed job wrote a complete study";
  // The study continues, on two ranks, from what the journal holds.
  const auto resumed = run_mpi(2, study + " --threads 1 --resume killed");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("montecarlo: resuming: "), std::string::npos) << resumed.err;
  expect_same_folders(scratch() / "whole", scratch() / "killed");
  EXPECT_FALSE(fs::exists(scratch() / "killed.partial"));
}

TEST(MpiCli, RefusesWhatItCannotShareWithOneLineAndLeavesNothing) {
  // A command that does not share its work.
  const auto r = run_mpi(2, "run --out r");
  EXPECT_EQ(r.code, 2);
  const std::string line = "contrail: error: contrail run does not share its work among MPI (2 ranks)";
  ASSERT_NE(r.err.find(line), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(line, r.err.find(line) + 1), std::string::npos) << "said more than once: " << r.err;
  EXPECT_FALSE(fs::exists(scratch() / "r"));
  // Ranks that would run different studies (here: different seeds).
  const std::string cmd = "cd '" + scratch().string() + "' && " + mpirun(1) + "'" + CONTRAIL_CLI +
                          "' montecarlo --samples 4 --out m : -n 1 '" + CONTRAIL_CLI +
                          "' montecarlo --samples 4 --seed 2 --out m 2>mismatch.err";
  EXPECT_NE(std::system(cmd.c_str()), 0);
  EXPECT_NE(slurp(scratch() / "mismatch.err").find("rank 1 would run another study than rank 0"), std::string::npos)
      << slurp(scratch() / "mismatch.err");
  EXPECT_FALSE(fs::exists(scratch() / "m"));
  EXPECT_FALSE(fs::exists(scratch() / "m.partial"));  // the start failed: no journal left
  // A bad scenario value: every rank fails alike, rank 0 says it once.
  const auto bad = run_mpi(2, "sweep --grid controllers.cbr.eps=0.5 --out b");
  EXPECT_EQ(bad.code, 2);
  const std::string bad_line = "contrail: error: sweep: point controllers.cbr.eps=0.5: ";
  ASSERT_NE(bad.err.find(bad_line), std::string::npos) << bad.err;
  EXPECT_EQ(bad.err.find(bad_line, bad.err.find(bad_line) + 1), std::string::npos)
      << "said more than once: " << bad.err;
  EXPECT_FALSE(fs::exists(scratch() / "b.partial"));
}

TEST(MpiCli, AMissingTransportModuleIsOneLine) {
  // MPI is in a module loaded only under a launcher (studies/mpi_transport.cpp;
  // Cli.OptionalLibrariesAreLoadedOnlyWhenUsed: a plain command maps no MPI).
  const auto r = run_mpi(2, "montecarlo --samples 2 --out nomod");
  ASSERT_EQ(r.code, 0) << r.err;  // found next to the CLI
  // One that cannot be loaded stops each rank with one line, and writes nothing.
  const std::string cmd = "cd '" + scratch().string() + "' && CONTRAIL_MPI_TRANSPORT=/nonexistent/module.so " +
                          mpirun(2) + "'" + CONTRAIL_CLI + "' montecarlo --samples 2 --out nomod2 2>nomod.err";
  EXPECT_NE(std::system(cmd.c_str()), 0);
  const std::string err = slurp(scratch() / "nomod.err");
  EXPECT_NE(err.find("contrail: error: MPI: the transport module libcontrail_mpi_transport.so cannot be loaded"),
            std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(scratch() / "nomod2"));
}

TEST(MpiCli, TheSlurmScriptRunsItsSweepUnderAStandInForSrun) {
  // examples/slurm/sweep_mpi.sbatch with a small grid, srun replaced by
  // mpirun on SLURM_NTASKS ranks (its own options dropped).
  const fs::path bin = scratch() / "bin";
  fs::create_directories(bin);
  {
    std::ofstream srun(bin / "srun");
    srun << "#!/bin/sh\nwhile [ \"${1#--}\" != \"$1\" ]; do shift; done\nexec " << mpirun(2) << "\"$@\"\n";
  }
  fs::permissions(bin / "srun", fs::perms::owner_all);
  fs::create_symlink(CONTRAIL_CLI, bin / "contrail");
  const std::string cmd =
      "cd '" + scratch().string() + "' && env PATH='" + bin.string() + ":'\"$PATH\" SLURM_NTASKS=2 SCENARIO='" +
      CONTRAIL_SOURCE_DIR +
      "/examples/paper_cart_pendulum.yaml' OUT=slurm SAMPLES=2 GRID='--grid controllers.cbr.eps=2,4 "
      "--grid controllers.cbr.J=100,400' bash '" +
      CONTRAIL_SOURCE_DIR + "/examples/slurm/sweep_mpi.sbatch' 2>slurm.err";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(scratch() / "slurm.err");
  const std::string csv = slurp(scratch() / "slurm" / "sweep.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 4 * 2) << csv;  // 4 points x 2 controllers
  EXPECT_NE(slurp(scratch() / "slurm" / "sweep.json").find("\"ranks\": 2"), std::string::npos);
}

}  // namespace
#else
TEST(MpiCli, NotBuilt) { GTEST_SKIP() << "this build has no MPI (libopenmpi-dev) or no contrail_cli"; }
#endif
