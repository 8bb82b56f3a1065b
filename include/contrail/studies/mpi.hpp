#pragma once
/// @file
/// MPI as the transport of shared studies (studies/distributed.hpp): the
/// library contrail::mpi, which only the programs that launch studies link
/// (the `contrail` tool). Built with MPI when CMake finds it
/// (-DCONTRAIL_WITH_MPI=ON, Debian's Open MPI: libopenmpi-dev); without it the
/// same functions exist, and a launch of several ranks is refused with a
/// clear message instead of every rank running the whole study.

#include <memory>

#include "contrail/studies/distributed.hpp"

namespace contrail {

/// Whether this build has MPI.
bool mpi_available();

/// Whether this process was started by an MPI launcher (mpirun/mpiexec or
/// srun: read from the variables they set, OMPI_COMM_WORLD_SIZE, PMIX_RANK,
/// PMI_RANK, PMI_SIZE), and with how many ranks (0 when it cannot tell).
bool launched_by_mpi(int* ranks = nullptr);

/// The job's MPI session when launched by an MPI launcher, else nullptr
/// (no MPI call is made then: a plain run pays nothing). Initialises MPI
/// with the thread level MPI_THREAD_FUNNELED (the studies call it from their
/// calling thread only) and finalises it when destroyed; destroyed inside a
/// shared study (phase kStudy: other ranks may wait for this one), it aborts
/// the job instead. Without MPI in the build, a launch of more than one rank
/// throws a usage Error on rank 0 and StudyAborted on the others.
std::unique_ptr<StudyComm> mpi_session(int* argc, char*** argv);

}  // namespace contrail
