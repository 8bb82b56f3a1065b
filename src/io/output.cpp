/// @file
/// Trajectory CSV, summary.json and atomic output folders.

#include "contrail/io/output.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <system_error>

#include "contrail/core/error.hpp"
#include "contrail/core/format.hpp"
#include "io/json_values.hpp"

namespace contrail {

namespace fs = std::filesystem;

void write_trajectory_csv(const std::string& path, const TrajectoryRecorder& trajectory) {
  TextFileWriter out(path);
  out.put(TrajectoryRecorder::csv_header(trajectory.dof(), trajectory.has_applied()));
  out.put('\n');
  std::string rows;
  const std::size_t n = trajectory.rows(), step = 1024;
  for (std::size_t r = 0; r < n; r += step) {
    rows.clear();
    append_trajectory_rows(rows, trajectory, r, std::min(n, r + step));
    out.put(rows);
  }
  out.close();
}

void append_trajectory_rows(std::string& out, const TrajectoryRecorder& trajectory, std::size_t first,
                            std::size_t last) {
  const std::size_t c = static_cast<std::size_t>(trajectory.columns());
  if (last > first) append_trajectory_rows(out, trajectory.data().data() + first * c, last - first, c);
}

void append_trajectory_rows(std::string& out, const double* data, std::size_t rows, std::size_t c) {
  if (c == 0) return;
  // Each row is written in place into room for its longest text (the string
  // grows once per row, not once per number), then trimmed to what it holds.
  const std::size_t room = c * (kMaxDoubleChars + 1);
  for (std::size_t r = 0; r < rows; ++r) {
    const double* row = data + r * c;
    const std::size_t start = out.size();
    out.resize(start + room);
    char* p = out.data() + start;
    for (std::size_t k = 0; k < c; ++k) {
      p = format_double_to(p, row[k]);
      *p++ = ',';
    }
    p[-1] = '\n';
    out.resize(static_cast<std::size_t>(p - out.data()));
  }
}

void write_text_file(const std::string& path, const std::string& text) {
  TextFileWriter out(path);
  out.put(text);
  out.close();
}

namespace {
// One chunk buffer per thread, handed from writer to writer: fresh memory
// costs page faults, which are slow on virtual machines (core/large_buffer.hpp).
thread_local std::string t_spare_chunk;
}  // namespace

TextFileWriter::TextFileWriter(const std::string& path) : path_(path), file_(std::fopen(path.c_str(), "wb")) {
  if (!file_) throw Error(ErrorKind::kIo, "cannot write " + path + ": " + std::strerror(errno));
  std::setvbuf(file_, nullptr, _IONBF, 0);  // our buffer's chunks go to write(2) whole
  buf_.swap(t_spare_chunk);
  buf_.clear();
  buf_.reserve(kChunk + kRowRoom);
}

TextFileWriter::~TextFileWriter() {
  if (file_) std::fclose(file_);
  if (buf_.capacity() > t_spare_chunk.capacity()) {
    buf_.clear();
    buf_.swap(t_spare_chunk);
  }
}

void TextFileWriter::fail(int err) {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  throw Error(ErrorKind::kIo, "cannot write " + path_ + ": " + std::strerror(err));
}

void TextFileWriter::put_chunks(std::string_view text) {
  // Top the buffer up to a whole chunk, write it; whole chunks of the text
  // straight from it; buffer the rest.
  const std::size_t fill = std::min(text.size(), kChunk - std::min(kChunk, buf_.size()));
  buf_.append(text.substr(0, fill));
  text.remove_prefix(fill);
  if (buf_.size() >= kChunk) {
    write_direct(std::string_view(buf_).substr(0, kChunk));
    buf_.erase(0, kChunk);  // nothing, or the few bytes of a number past the chunk
  }
  while (text.size() >= kChunk) {
    write_direct(text.substr(0, kChunk));
    text.remove_prefix(kChunk);
  }
  buf_.append(text);
}

void TextFileWriter::put_rows(const double* data, std::size_t rows, std::size_t columns) {
  // A row is formatted into room for its longest text past the end of the
  // buffer: keep that room inside the capacity, so that the chunk buffer is
  // never reallocated (and copied) near its end.
  const std::size_t room = columns * (kMaxDoubleChars + 1);
  if (buf_.capacity() < kChunk + room) buf_.reserve(kChunk + room);
  for (std::size_t r = 0; r < rows; ++r) {
    append_trajectory_rows(buf_, data + r * columns, 1, columns);
    if (buf_.size() >= kChunk) put_chunks({});
  }
}

void TextFileWriter::write_direct(std::string_view text) {
  if (!file_) throw Error(ErrorKind::kIo, "cannot write " + path_ + ": the file is closed");
  if (!text.empty() && std::fwrite(text.data(), 1, text.size(), file_) != text.size()) fail(errno);
}

void TextFileWriter::close() {
  write_direct(buf_);
  buf_.clear();
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) fail(errno);
}

namespace {

nlohmann::ordered_json num(double v) { return json_values::number(v); }
nlohmann::ordered_json vec(const Vec& v) { return json_values::vector(v); }

nlohmann::ordered_json contraction_json(const RunSummary& s) {
  using J = nlohmann::ordered_json;
  const ContractionMetrics& c = s.metrics.contraction;
  const int stride = s.metrics_options.contraction_stride;
  J j = {
      {"loop", c.sampled ? "sampled" : "continuous"},
      {"period", num(c.period)},
      {"stride", stride},
      {"evaluations", c.evaluations},
      {"failed_evaluations", c.failed},
      {"max_spectral_abscissa", num(c.max_spectral_abscissa)},
      {"max_spectral_abscissa_time", num(c.max_spectral_abscissa_time)},
  };
  if (c.sampled) j["max_spectral_radius"] = num(c.max_spectral_radius);
  j["spectral_bound"] = num(c.evaluations > 0 ? c.spectral_bound() : std::nan(""));
  j["metric_source"] = c.metric_source;
  j["metric"] = c.metric.size() ? json_values::matrix(c.metric) : J(nullptr);
  j["condition_number"] = num(c.condition_number);
  j["rate"] = num(c.rate);
  j["rate_time"] = num(c.rate_time);
  j["distance_rate"] = num(0.5 * c.rate);
  j["rate_of"] = c.sampled
                     ? "dx' M dx over one period h of the zero-order-hold loop: dx+' M dx+ <= exp(-rate h) dx' M dx"
                     : "dx' M dx: d/dt (dx' M dx) <= -rate dx' M dx; distances in M shrink at distance_rate = rate / 2";
  if (!c.synthesis_status.empty()) j["synthesis"] = {{"status", c.synthesis_status}, {"message", c.synthesis_message}};
  return j;
}

}  // namespace

std::string summary_json(const RunSummary& s) {
  using J = nlohmann::ordered_json;
  const Metrics& m = s.metrics;
  J metrics = {
      {"rms_error", vec(m.rms_error)},
      {"max_abs_error", vec(m.max_abs_error)},
      {"settling_time", num(m.settling_time)},
      {"peak_abs_input", vec(m.peak_abs_input)},
      {"total_variation_input", vec(m.total_variation_input)},
      {"control_energy", num(m.control_energy)},
      {"saturated_time", vec(m.saturated_time)},
      {"t_a", num(m.t_a)},
      {"settling_tolerance", num(s.metrics_options.settling_tolerance)},
      {"samples", m.samples},
  };
  const SimulationStats& st = s.result.stats;
  J stats = {
      {"steps", st.steps},
      {"rejected_steps", st.rejected_steps},
      {"rhs_evaluations", st.rhs_evaluations},
      {"controller_evaluations", st.controller_evaluations},
      {"output_samples", st.output_samples},
  };
  const SimulationOptions& o = s.simulation;
  J integrator = {
      {"method", to_string(o.integrator)},
      {"t0", num(o.t0)},
      {"horizon", num(o.horizon)},
      {"dt", num(o.dt)},
      {"rtol", num(o.rtol)},
      {"atol", num(o.atol)},
      {"h_max", num(o.h_max)},
      {"output_dt", num(o.output_dt)},
      {"control_rate", num(o.control_rate)},
      {"output_input", to_string(o.output_input)},
      {"state_bound", num(o.state_bound)},
  };
  J coords = J::array();
  for (std::size_t i = 0; i < s.coordinate_names.size(); ++i)
    coords.push_back({{"name", s.coordinate_names[i]},
                      {"unit", i < s.coordinate_units.size() ? s.coordinate_units[i] : std::string()}});
  J assumptions = {
      {"max_true_inertia_norm", num(s.max_true_inertia_norm)},
      {"min_inertia_ratio", num(s.min_inertia_ratio)},
      {"max_inertia_ratio", num(s.max_inertia_ratio)},
      {"eps", num(s.eps)},
      {"assumption2_holds", std::isnan(s.eps) || std::isnan(s.max_inertia_ratio)
                                ? J(nullptr)
                                : J(s.max_inertia_ratio <= s.eps && s.min_inertia_ratio >= 1.0 / s.eps)},
  };
  J j = {
      {"scenario", s.scenario},
      {"controller", s.controller},
      {"type", s.type},
      {"status", to_string(s.result.status)},
      {"t_end", num(s.result.t_end)},
      {"message", s.result.message},
      {"metrics", metrics},
      {"stats", stats},
      {"integrator", integrator},
      {"eps", num(s.eps)},
      {"coordinates", coords},
      {"assumptions", assumptions},
      {"contraction", contraction_json(s)},
      {"wall_time_s", num(s.wall_time_s)},
  };
  // The engine that integrated the true plant (simulation/engine.hpp): "contrail"
  // (its own integrators, the "integrator" block) or an external one.
  if (s.result.engine.empty()) {
    j["engine"] = {{"name", "contrail"}};
  } else {
    const EngineRunStats& e = s.result.engine_stats;
    j["engine"] = {
        {"name", s.result.engine},
        {"description", s.result.engine_description},
        {"timestep", num(e.timestep)},
        {"steps", e.steps},
        {"saturated_steps", e.saturated_steps},
        {"saturated_time_s", num(e.saturated_time_s)},
        {"max_demand_ratio", num(e.max_demand_ratio)},
        {"joint_limit_steps", e.limit_steps},
    };
  }
  return j.dump(2) + "\n";
}

void write_summary_json(const std::string& path, const RunSummary& s) { write_text_file(path, summary_json(s)); }

std::string format_bytes(double bytes) {
  static const char* const kUnits[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  if (!(bytes >= 1024.0)) return message_number(bytes) + " bytes";
  int u = 0;
  bytes /= 1024.0;
  while (bytes >= 1024.0 && u < 5) bytes /= 1024.0, ++u;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g %s", bytes, kUnits[u]);
  return buf;
}

double available_bytes(const std::string& path) {
  constexpr double kUnknown = std::numeric_limits<double>::infinity();
  std::error_code ec;
  fs::path p = fs::absolute(path.empty() ? fs::path(".") : fs::path(path), ec);
  if (ec) return kUnknown;
  for (;;) {
    if (fs::exists(p, ec)) {
      const fs::space_info info = fs::space(p, ec);
      return ec ? kUnknown : static_cast<double>(info.available);
    }
    const fs::path parent = p.parent_path();
    if (parent.empty() || parent == p) return kUnknown;
    p = parent;
  }
}

void check_output_size(const OutputEstimate& e, const std::string& out_dir, double limit) {
  const double free = e.bytes > limit ? 0.0 : available_bytes(out_dir);
  if (!(e.bytes > limit) && !(e.bytes > free)) return;
  std::string m = (e.location.empty() ? std::string() : e.location + ": ") + e.key + ": " + e.what +
                  " would write about " + message_number(e.rows) + " rows (" + message_number(e.bytes) + " bytes) to " +
                  out_dir;
  if (e.bytes > limit)
    m += ", over the limit of " + format_bytes(limit) + " (" + e.remedy + ", or raise simulation.max_output_bytes)";
  else
    m += ", more than the " + format_bytes(free) + " free on its file system (" + e.remedy + ", or free some space)";
  throw_usage(m);
}

AtomicDirectory::AtomicDirectory(std::string target) : target_(std::move(target)) {
  while (target_.size() > 1 && target_.back() == '/') target_.pop_back();
  if (target_.empty()) throw Error(ErrorKind::kIo, "output folder: empty path");
  staging_ = target_ + ".tmp-" + std::to_string(::getpid());
  std::error_code ec;
  const fs::path parent = fs::path(target_).parent_path();
  if (!parent.empty()) fs::create_directories(parent, ec);
  if (ec) throw Error(ErrorKind::kIo, "cannot create " + parent.string() + ": " + ec.message());
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec)
    throw Error(ErrorKind::kIo, "cannot create " + staging_ + ": " + (ec ? ec.message() : "exists"));
}

AtomicDirectory::~AtomicDirectory() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void AtomicDirectory::commit() {
  std::error_code ec;
  const std::string old = target_ + ".old-" + std::to_string(::getpid());
  const bool had_old = fs::exists(target_, ec);
  if (had_old) {
    fs::remove_all(old, ec);
    fs::rename(target_, old, ec);
    if (ec) throw Error(ErrorKind::kIo, "cannot replace " + target_ + ": " + ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    std::error_code ignored;
    if (had_old) fs::rename(old, target_, ignored);
    throw Error(ErrorKind::kIo, "cannot move " + staging_ + " to " + target_ + ": " + ec.message());
  }
  committed_ = true;
  if (had_old) fs::remove_all(old, ec);
}

}  // namespace contrail
