#pragma once
/// @file
/// Output writers: the trajectory CSV (an Observer that records the uniform
/// output grid), the per-run summary.json, and atomic output folders.
/// Numbers are written in shortest round-trip form, so outputs are
/// deterministic and lossless.

#include <limits>
#include <string>
#include <vector>

#include "contrail/analysis/metrics.hpp"
#include "contrail/simulation/simulate.hpp"

namespace contrail {

/// Shortest decimal text that reads back to exactly `v` ("nan", "inf", "-inf" for non-finite).
std::string format_double(double v);

/// Records every output sample: t, q, dq, qr, dqr, e = q - qr, de = dq - dqr, u.
class TrajectoryRecorder final : public Observer {
 public:
  explicit TrajectoryRecorder(int n);
  void on_sample(const Sample& s) override;

  int dof() const { return n_; }
  /// Values per row: 1 + 7 n, in the order of csv_header().
  int columns() const { return 1 + 7 * n_; }
  std::size_t rows() const { return data_.size() / static_cast<std::size_t>(columns()); }
  /// Row-major samples.
  const std::vector<double>& data() const { return data_; }
  double at(std::size_t row, int column) const { return data_[row * columns() + column]; }

  /// "t,q_1,..,q_n,dq_1,..,dq_n,qr_1,..,dqr_1,..,e_1,..,de_1,..,u_1,..,u_n".
  static std::string csv_header(int n);
  /// Writes header and rows; throws Error(kIo) on failure.
  void write_csv(const std::string& path) const;

 private:
  int n_;
  std::vector<double> data_;
};

/// What summary.json reports about one run.
struct RunSummary {
  std::string scenario;    ///< scenario name
  std::string controller;  ///< controller name
  std::string type;        ///< controller type
  SimulationResult result;
  Metrics metrics;
  MetricsOptions metrics_options;
  SimulationOptions simulation;
  double wall_time_s = 0.0;
  /// The controller's robustness bound eps (Assumption 2), NaN when it has none.
  double eps = std::numeric_limits<double>::quiet_NaN();
  /// Names and units of the generalised coordinates (for plots).
  std::vector<std::string> coordinate_names, coordinate_units;
  /// Assumptions 1 and 2 along the run: max ||N^||, min and max ||N^|| / ||N||.
  double max_true_inertia_norm = std::numeric_limits<double>::quiet_NaN();
  double min_inertia_ratio = std::numeric_limits<double>::quiet_NaN();
  double max_inertia_ratio = std::numeric_limits<double>::quiet_NaN();
};

/// summary.json text (pretty-printed; NaN and infinities become null).
std::string summary_json(const RunSummary& s);
/// Writes summary_json(s) to `path`; throws Error(kIo) on failure.
void write_summary_json(const std::string& path, const RunSummary& s);
/// Writes `text` to `path`; throws Error(kIo, "cannot write PATH: reason").
void write_text_file(const std::string& path, const std::string& text);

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
