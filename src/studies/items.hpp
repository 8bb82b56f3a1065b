#pragma once
/// @file
/// The item pool of the studies (internal to src/studies): a list of item
/// indices run on the threads of this process and, with a StudyComm, of every
/// rank (the protocol is in studies/distributed.hpp), each result handed to
/// the coordinator (rank 0) as bytes. And the byte writer and reader those
/// results are made with: exact (doubles as their 8 bytes), little framing.

#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "contrail/core/error.hpp"
#include "contrail/core/types.hpp"
#include "contrail/studies/control.hpp"
#include "contrail/studies/distributed.hpp"

namespace contrail::detail {

struct ItemPlan {
  /// Coordinator: the items to run, in the order they are handed out (the
  /// other ranks get theirs from it).
  std::vector<long> todo;
  int threads = 1;  ///< worker threads on this rank, >= 1
  /// Runs one item on a worker thread (any rank): writes its result and
  /// returns true, or returns false when the run was interrupted (no result).
  /// May throw: the study then stops on every rank with that error.
  std::function<bool(long item, std::string* result)> run;
  /// Coordinator only, one call at a time: a finished item's result, from
  /// this rank or another. May throw (the study stops).
  std::function<void(long item, std::string&& result)> complete;
};

/// Runs the plan (every rank of `comm` calls it; nullptr: this process
/// alone). Returns when every item is complete, or the study was cancelled
/// (control.cancel, on any rank: its items are left undone). Rethrows the
/// first failure: on rank 0 any rank's, on the others StudyAborted. Sets the
/// comm's phase to kDone when every rank has finished cleanly.
StudyEffort run_items(const ItemPlan& plan, const StudyControl& control, StudyComm* comm);

/// Appends values as bytes.
class ByteWriter {
 public:
  explicit ByteWriter(std::string* out) : out_(out) {}
  template <class T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const char* p = reinterpret_cast<const char*>(&v);
    out_->append(p, sizeof(T));
  }
  void put_doubles(const double* v, std::size_t n) {
    put<std::uint64_t>(n);
    out_->append(reinterpret_cast<const char*>(v), n * sizeof(double));
  }
  void put_doubles(const std::vector<double>& v) { put_doubles(v.data(), v.size()); }
  void put_vec(const Vec& v) { put_doubles(v.data(), static_cast<std::size_t>(v.size())); }
  void put_mat(const Mat& m) {
    put<std::int64_t>(m.rows());
    put<std::int64_t>(m.cols());
    out_->append(reinterpret_cast<const char*>(m.data()), static_cast<std::size_t>(m.size()) * sizeof(double));
  }
  void put_string(const std::string& s) {
    put<std::uint64_t>(s.size());
    out_->append(s);
  }

 private:
  std::string* out_;
};

/// Reads what a ByteWriter wrote; throws an internal Error past the end.
class ByteReader {
 public:
  explicit ByteReader(const std::string& in) : in_(in) {}
  template <class T>
  T get() {
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }
  std::vector<double> get_doubles() {
    const auto n = get<std::uint64_t>();
    std::vector<double> v(n);
    if (n) std::memcpy(v.data(), take(n * sizeof(double)), n * sizeof(double));
    return v;
  }
  Vec get_vec() {
    const std::vector<double> d = get_doubles();
    Vec v(static_cast<Eigen::Index>(d.size()));
    for (std::size_t i = 0; i < d.size(); ++i) v[static_cast<Eigen::Index>(i)] = d[i];
    return v;
  }
  Mat get_mat() {
    const auto r = get<std::int64_t>(), c = get<std::int64_t>();
    if (r < 0 || c < 0) throw Error(ErrorKind::kInternal, "study message: a matrix of negative size");
    Mat m(r, c);
    if (m.size()) std::memcpy(m.data(), take(static_cast<std::size_t>(m.size()) * sizeof(double)), m.size() * 8);
    return m;
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    return std::string(take(n), n);
  }
  bool at_end() const { return pos_ == in_.size(); }

 private:
  const char* take(std::size_t n) {
    if (n > in_.size() - pos_) throw Error(ErrorKind::kInternal, "study message: shorter than expected");
    const char* p = in_.data() + pos_;
    pos_ += n;
    return p;
  }
  const std::string& in_;
  std::size_t pos_ = 0;
};

}  // namespace contrail::detail
