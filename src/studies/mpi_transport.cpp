/// @file
/// The MPI transport of shared studies (studies/mpi.hpp): the one file that
/// includes MPI. It is built as a module of its own (libcontrail_mpi_transport.so,
/// linked to Open MPI) that studies/mpi.cpp loads only when an MPI launcher
/// started the process, so that every other `contrail` command starts without
/// mapping MPI's eight libraries (about 0.7 ms a process, bench/RESULTS.md,
/// session 14). It uses only header-only parts of contrail (StudyComm, Error).
#include <cstdlib>
#include <list>
#include <string>
#include <vector>

#include "contrail/core/error.hpp"
#include "contrail/studies/distributed.hpp"

// The C API only: not the deprecated MPI-2 C++ bindings (another library).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

namespace contrail {

namespace {

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) {
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, text, &len);
    throw Error(ErrorKind::kInternal,
                std::string("MPI: ") + what + ": " + std::string(text, static_cast<std::size_t>(len)));
  }
}

class MpiComm final : public StudyComm {
 public:
  MpiComm(int* argc, char*** argv) {
    int provided = 0;
    check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    // Errors come back as codes (check() turns them into messages), not as aborts.
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    if (provided < MPI_THREAD_FUNNELED) {
      MPI_Finalize();
      throw Error(ErrorKind::kInternal, "MPI: the library does not provide MPI_THREAD_FUNNELED");
    }
    MPI_Comm node;
    if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node) == MPI_SUCCESS) {
      MPI_Comm_size(node, &local_);
      MPI_Comm_free(&node);
    }
  }
  ~MpiComm() override {
    if (phase() == Phase::kStudy) abort(static_cast<int>(ErrorKind::kInternal));
    complete_sends(true);
    MPI_Finalize();
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  int ranks_on_this_node() const override { return local_; }
  std::string describe() const override { return "MPI (" + std::to_string(size_) + " ranks)"; }

  void send(int dest, int tag, std::string bytes) override {
    complete_sends(false);
    pending_.push_back({std::move(bytes), MPI_REQUEST_NULL});
    Pending& p = pending_.back();
    check(MPI_Isend(p.bytes.data(), static_cast<int>(p.bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD, &p.request),
          "MPI_Isend");
  }
  bool receive(int* source, int* tag, std::string* bytes) override {
    complete_sends(false);
    int flag = 0;
    MPI_Status st;
    check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
    if (!flag) return false;
    int count = 0;
    MPI_Get_count(&st, MPI_BYTE, &count);
    bytes->assign(static_cast<std::size_t>(count), '\0');
    check(MPI_Recv(bytes->data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
          "MPI_Recv");
    *source = st.MPI_SOURCE;
    *tag = st.MPI_TAG;
    return true;
  }
  std::vector<std::string> gather(const std::string& bytes, int root) override {
    const int mine = static_cast<int>(bytes.size());
    std::vector<int> sizes(rank_ == root ? static_cast<std::size_t>(size_) : 0);
    check(MPI_Gather(&mine, 1, MPI_INT, sizes.data(), 1, MPI_INT, root, MPI_COMM_WORLD), "MPI_Gather");
    std::vector<int> offsets(sizes.size(), 0);
    int total = 0;
    for (std::size_t r = 0; r < sizes.size(); ++r) {
      offsets[r] = total;
      total += sizes[r];
    }
    std::string all(static_cast<std::size_t>(total), '\0');
    check(MPI_Gatherv(bytes.data(), mine, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, root,
                      MPI_COMM_WORLD),
          "MPI_Gatherv");
    std::vector<std::string> out;
    for (std::size_t r = 0; r < sizes.size(); ++r)
      out.push_back(all.substr(static_cast<std::size_t>(offsets[r]), static_cast<std::size_t>(sizes[r])));
    return out;
  }
  void broadcast(std::string* bytes, int root) override {
    unsigned long long n = bytes->size();
    check(MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, root, MPI_COMM_WORLD), "MPI_Bcast");
    bytes->resize(static_cast<std::size_t>(n));
    check(MPI_Bcast(bytes->data(), static_cast<int>(n), MPI_BYTE, root, MPI_COMM_WORLD), "MPI_Bcast");
  }
  [[noreturn]] void abort(int code) override {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);
  }

 private:
  struct Pending {
    std::string bytes;
    MPI_Request request;
  };
  /// Frees the buffers of the sends that completed (all of them, waiting).
  void complete_sends(bool wait) {
    for (auto it = pending_.begin(); it != pending_.end();) {
      int done = 0;
      if (wait)
        MPI_Wait(&it->request, MPI_STATUS_IGNORE), done = 1;
      else
        MPI_Test(&it->request, &done, MPI_STATUS_IGNORE);
      it = done ? pending_.erase(it) : std::next(it);
    }
  }
  int rank_ = 0, size_ = 1, local_ = 1;
  std::list<Pending> pending_;
};

}  // namespace

}  // namespace contrail

/// The module's entry point (studies/mpi.cpp looks it up by name): joins the
/// job (MPI_Init_thread) and returns its session, owned by the caller.
extern "C" __attribute__((visibility("default"))) contrail::StudyComm* contrail_mpi_transport_open(int* argc,
                                                                                                   char*** argv) {
  return new contrail::MpiComm(argc, argv);
}
