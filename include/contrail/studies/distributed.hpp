#pragma once
/// @file
/// Studies shared by several processes (the ranks of an MPI job): the
/// transport a study needs (StudyComm), and the handshake that starts a
/// shared study on every rank.
///
/// How a shared study runs (studies/montecarlo.hpp, studies/sweep.hpp): rank
/// 0 coordinates. Its worker threads run items like every other rank's, and
/// its calling thread hands out item indices on request, a few at a time, so
/// that a rank whose items are cheap takes more (a diverging run costs up to
/// 10x a converging one). The other ranks run their items on their threads and
/// send each result back as bytes; rank 0 takes them in the same way as its
/// own, so its results, and its files, do not depend on the number of ranks
/// or threads. A rank that stops (its own Ctrl-C or SIGTERM) says so, and the
/// items it held go back to the queue; one that fails sends its error, and the
/// study stops on every rank with that message. A rank that dies without a
/// word is the launcher's to notice (mpirun, srun --kill-on-bad-exit): the job
/// then ends, and a journaled study (io/journal.hpp) resumes from its folder.
///
/// The single-process path is the same code with no StudyComm (or one of size
/// 1): the threads only.

#include <memory>
#include <string>
#include <vector>

#include "contrail/core/error.hpp"

namespace contrail {

/// The processes sharing a study. Every call is made from one thread of a
/// process at a time (the study's calling thread), so an MPI implementation
/// needs MPI_THREAD_FUNNELED only.
class StudyComm {
 public:
  /// Where a rank stands: before the handshake, inside a shared study, or
  /// after it ended on every rank (the process may leave cleanly).
  enum class Phase { kIdle, kStudy, kDone };

  virtual ~StudyComm() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Sends `bytes` (copied: returns at once) with `tag` to rank `dest`.
  /// Messages from one rank to another arrive in the order they were sent.
  virtual void send(int dest, int tag, std::string bytes) = 0;
  /// A message that has arrived, without waiting: false when none has.
  virtual bool receive(int* source, int* tag, std::string* bytes) = 0;
  /// Collective: every rank's bytes at `root`, in rank order (an empty list
  /// on the others).
  virtual std::vector<std::string> gather(const std::string& bytes, int root) = 0;
  /// Collective: root's bytes on every rank.
  virtual void broadcast(std::string* bytes, int root) = 0;
  /// Ends every rank of the job now, with exit code `code` (a rank that
  /// cannot leave cleanly: the others may be waiting for it).
  [[noreturn]] virtual void abort(int code) = 0;
  /// A name for messages: "MPI (3 ranks)".
  virtual std::string describe() const = 0;
  /// How many ranks share this rank's machine (to split its cores among them).
  virtual int ranks_on_this_node() const { return 1; }

  Phase phase() const { return phase_; }
  void set_phase(Phase p) { phase_ = p; }

 private:
  Phase phase_ = Phase::kIdle;
};

/// Thrown on a rank other than 0 when a shared study stopped because of
/// another rank (its error, or a failed start): rank 0 reports the reason;
/// the other ranks leave quietly with exit_code().
class StudyAborted : public Error {
 public:
  explicit StudyAborted(ErrorKind kind) : Error(kind, "the study was stopped by rank 0") {}
};

/// The handshake that starts a shared study, on every rank (collective): each
/// rank brings the fingerprint of what it is about to run (the scenario and
/// the options, e.g. a hash of their text) or the error that stopped it
/// before it could start. When every rank is ready and every fingerprint
/// equals rank 0's, the phase becomes kStudy on every rank. Otherwise rank 0
/// throws its own error, or the first other rank's ("rank 2: cannot open
/// ..."), or a mismatch ("rank 2 runs another study: is the scenario file the
/// same on every node?"), and the other ranks throw StudyAborted.
/// Without a comm, or with one of size 1: nothing (a local error is rethrown).
void start_shared_study(StudyComm* comm, const std::string& fingerprint, const Error* local_error = nullptr);

/// A short fingerprint of a text (64-bit FNV-1a, in hex), for start_shared_study.
std::string fingerprint_of(const std::string& text);

/// Rank 0's view of how a shared study used its workers.
struct StudyEffort {
  int ranks = 1;
  int threads = 1;      ///< per rank
  double busy_s = 0.0;  ///< the sum over every rank and thread of the time spent running items
  long items_run = 0;   ///< items run (on every rank)
};

}  // namespace contrail
