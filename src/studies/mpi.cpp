#include "contrail/studies/mpi.hpp"

#include <cstdlib>
#include <string>
#include <vector>

#include "contrail/core/error.hpp"

#ifdef CONTRAIL_WITH_MPI
#include "core/shared_library.hpp"
#endif

namespace contrail {

namespace {

/// A positive integer from the environment, or 0.
int env_int(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return 0;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  return *end == '\0' && x > 0 && x < (1L << 30) ? static_cast<int>(x) : 0;
}

/// This process's rank as the launcher's variables say (0 when they do not).
[[maybe_unused]] int env_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"}) {
    const char* v = std::getenv(name);
    if (v && *v) return std::atoi(v);
  }
  return 0;
}

#ifdef CONTRAIL_WITH_MPI

/// Loads the MPI transport (studies/mpi_transport.cpp, a module linked to MPI)
/// and opens the job's session. Loaded only here, when a launcher started the
/// process, so that a plain `contrail` does not map Open MPI's libraries.
std::unique_ptr<StudyComm> open_transport(int* argc, char*** argv) {
  static constexpr detail::ModuleSpec kTransport{"transport",
                                                 "CONTRAIL_MPI_TRANSPORT",
                                                 CONTRAIL_MPI_TRANSPORT_FILE,
                                                 CONTRAIL_INSTALL_LIBDIR,
                                                 CONTRAIL_MPI_TRANSPORT_INSTALLED,
                                                 CONTRAIL_MPI_TRANSPORT_BUILT,
                                                 "contrail_mpi_transport_open"};
  std::string why;
  using Open = StudyComm* (*)(int*, char***);
  const auto open = reinterpret_cast<Open>(detail::module_entry_point(kTransport, true, &why));
  if (open == nullptr) throw Error(ErrorKind::kInternal, "MPI: " + why);
  return std::unique_ptr<StudyComm>(open(argc, argv));
}

#endif

}  // namespace

bool mpi_available() {
#ifdef CONTRAIL_WITH_MPI
  return true;
#else
  return false;
#endif
}

bool launched_by_mpi(int* ranks) {
  const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_RANK") ||
                        std::getenv("PMI_SIZE");
  if (ranks) {
    *ranks = 0;
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_NTASKS"})
      if (launched && !*ranks) *ranks = env_int(name);
  }
  return launched;
}

std::unique_ptr<StudyComm> mpi_session(int* argc, char*** argv) {
  int ranks = 0;
  if (!launched_by_mpi(&ranks)) return nullptr;
#ifdef CONTRAIL_WITH_MPI
  return open_transport(argc, argv);
#else
  (void)argc;
  (void)argv;
  if (ranks <= 1) return nullptr;
  if (env_rank() != 0) throw StudyAborted(ErrorKind::kUsage);
  throw_usage("this contrail was built without MPI, so its " + std::to_string(ranks) +
              " ranks cannot share a study (each would run all of it): rebuild with libopenmpi-dev installed "
              "(-DCONTRAIL_WITH_MPI=ON), or run it without mpirun");
#endif
}

}  // namespace contrail
