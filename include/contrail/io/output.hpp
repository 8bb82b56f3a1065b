#pragma once
/// @file
/// Output writers: the trajectory CSV, the per-run summary.json (the run
/// study's results, studies/run.hpp), output-size estimates and atomic output
/// folders.
/// Numbers are written in shortest round-trip form, so outputs are
/// deterministic and lossless.

#include <cstdio>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "contrail/core/format.hpp"
#include "contrail/studies/run.hpp"

namespace contrail {

/// Writes the recorded trajectory as CSV: the header
/// TrajectoryRecorder::csv_header(n), then one row per output sample; throws
/// Error(kIo) on failure.
void write_trajectory_csv(const std::string& path, const TrajectoryRecorder& trajectory);

/// Appends rows [first, last) of the trajectory as write_trajectory_csv
/// writes them (each ending in a newline), so that row ranges can be
/// formatted in parallel and appended in order to the header line.
void append_trajectory_rows(std::string& out, const TrajectoryRecorder& trajectory, std::size_t first,
                            std::size_t last);
/// The same for `rows` rows of `columns` values each, row-major, at `data`
/// (TrajectoryRecorder::data()'s layout).
void append_trajectory_rows(std::string& out, const double* data, std::size_t rows, std::size_t columns);

/// summary.json text (pretty-printed; NaN and infinities become null).
std::string summary_json(const RunSummary& s);
/// Writes summary_json(s) to `path`; throws Error(kIo) on failure.
void write_summary_json(const std::string& path, const RunSummary& s);
/// Writes `text` to `path`; throws Error(kIo, "cannot write PATH: reason").
void write_text_file(const std::string& path, const std::string& text);

/// A text file written in chunks: text and numbers (format_double's form) are
/// appended to a buffer that goes to disk in writes of exactly kChunk bytes
/// (the last one shorter), so a large CSV never exists in memory whole and is
/// formatted while it is written. The chunk is 32 KiB: a fresh page of memory
/// costs about 10 us on this project's VM (a page fault), and the buffer is
/// fresh memory in each worker thread, so a 256 KiB buffer cost 64 faults a
/// file where this one costs 9; the writes themselves take the same time from
/// 32 KiB up (a 2.9 MB file: 0.95 ms in 32 KiB writes, 1.0 ms in 64 and
/// 128 KiB ones, 1.6 ms from a fresh 256 KiB buffer; bench/RESULTS.md,
/// session 24). Errors throw Error(kIo, "cannot write PATH:
/// reason"); a writer destroyed without close() (an exception on the way)
/// closes the file silently, and the caller's atomic folder discards it.
class TextFileWriter {
 public:
  static constexpr std::size_t kChunk = 1 << 15;
  /// Room past a chunk in the buffer: a row of put_rows of up to 83 numbers
  /// fits without a reallocation.
  static constexpr std::size_t kRowRoom = 4096;
  explicit TextFileWriter(const std::string& path);
  ~TextFileWriter();
  TextFileWriter(const TextFileWriter&) = delete;
  TextFileWriter& operator=(const TextFileWriter&) = delete;

  /// Appends `text`.
  void put(std::string_view text) {
    if (buf_.size() + text.size() < kChunk) {
      buf_ += text;
      return;
    }
    put_chunks(text);
  }
  void put(char c) {
    buf_ += c;
    if (buf_.size() >= kChunk) put_chunks({});
  }
  /// Appends format_double(v).
  void put_double(double v) {
    append_double(buf_, v);
    if (buf_.size() >= kChunk) put_chunks({});
  }
  /// Appends `rows` rows of `columns` numbers from `data` (row-major) as CSV
  /// text, as append_trajectory_rows does, formatted in place in the chunk
  /// buffer: no intermediate string (whose fresh pages cost faults).
  void put_rows(const double* data, std::size_t rows, std::size_t columns);
  /// Writes what is buffered and closes the file; throws on any write error.
  void close();

 private:
  void put_chunks(std::string_view text);  ///< buffer + text: whole chunks written, the rest buffered
  void write_direct(std::string_view text);
  [[noreturn]] void fail(int err);
  std::string path_;
  std::FILE* file_ = nullptr;
  std::string buf_;
};

/// Bytes counted per number written as text in an output estimate: the
/// longest shortest-round-trip double ("-2.2250738585072014e-308", 24
/// characters) and its separator.
inline constexpr double kBytesPerNumber = 25.0;

/// What a command is about to write, estimated from the horizon, the output
/// grid and the number of runs before anything is written.
struct OutputEstimate {
  std::string what;      ///< who writes, for the message: "a run of 2 controllers"
  double rows = 0.0;     ///< data rows (trajectory, samples, plot data) in all
  double bytes = 0.0;    ///< bytes in all, scratch files included (an upper estimate)
  std::string key;       ///< the key path to change: "simulation.output_dt", "--samples"
  std::string location;  ///< where that key was given ("FILE:LINE:COL", "--set K"); empty for an option
  std::string remedy;    ///< "raise simulation.output_dt, shorten simulation.horizon" (", or ..." follows)
};

/// Refuses an output larger than `limit` bytes, or than the free space of the
/// file system that would hold `out_dir`, with a usage Error (nothing is
/// written): "LOCATION: KEY: WHAT would write about R rows (B bytes) to
/// OUT_DIR, over the limit of 2 GiB (REMEDY, or raise simulation.max_output_bytes)".
void check_output_size(const OutputEstimate& e, const std::string& out_dir, double limit);
/// Bytes this process may still write on the file system of `path`, or of its
/// nearest existing parent; +infinity when that cannot be found out.
double available_bytes(const std::string& path);
/// A byte count for a message: "100 bytes", "1.5 KiB", "2 GiB".
std::string format_bytes(double bytes);

/// An output folder that appears complete or not at all. Everything is
/// written into the staging folder `TARGET.tmp-<pid>`; commit() renames it to
/// TARGET (an existing TARGET is renamed away first, then removed). Without
/// commit(), the destructor removes the staging folder.
class AtomicDirectory {
 public:
  /// Creates the (empty) staging folder; throws Error(kIo) on failure.
  explicit AtomicDirectory(std::string target);
  ~AtomicDirectory();
  AtomicDirectory(const AtomicDirectory&) = delete;
  AtomicDirectory& operator=(const AtomicDirectory&) = delete;

  /// The staging folder to write into.
  const std::string& path() const { return staging_; }
  const std::string& target() const { return target_; }
  /// Moves the staging folder into place. Throws Error(kIo) on failure.
  void commit();

 private:
  std::string target_, staging_;
  bool committed_ = false;
};

}  // namespace contrail
