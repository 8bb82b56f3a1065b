#include "contrail/io/montecarlo.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/io/output.hpp"
#include "contrail/io/progress.hpp"
#include "contrail/io/run.hpp"
#include "contrail/plot/figures.hpp"
#include "io/journal.hpp"
#include "io/json_values.hpp"

namespace contrail {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string hex(std::uint64_t v) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string field(double v) { return std::isfinite(v) ? format_double(v) : std::string(); }

/// Streams metric values per (controller, column) into binary files (doubles
/// in index order), read back one at a time for the statistics.
class ColumnStore {
 public:
  ColumnStore(const std::string& dir, std::size_t controllers, std::size_t columns) : dir_(dir), cols_(columns) {
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec) throw Error(ErrorKind::kIo, "cannot create " + dir_ + ": " + ec.message());
    for (std::size_t c = 0; c < controllers; ++c) {
      files_.emplace_back();
      for (std::size_t k = 0; k < columns + 1; ++k) {
        files_.back().emplace_back(path(c, k), std::ios::binary);
        if (!files_.back().back()) throw Error(ErrorKind::kIo, "cannot write " + path(c, k));
      }
    }
  }
  ~ColumnStore() { close(); }
  /// Removes the scratch files (before the output folder is committed).
  void close() {
    files_.clear();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  /// Column `columns` (the last) holds 1 for ok, 0 otherwise.
  void append(std::size_t c, const std::vector<double>& v, bool ok) {
    for (std::size_t k = 0; k < cols_; ++k) files_[c][k].write(reinterpret_cast<const char*>(&v[k]), sizeof(double));
    const double okd = ok ? 1.0 : 0.0;
    files_[c][cols_].write(reinterpret_cast<const char*>(&okd), sizeof(double));
  }
  /// Calls f(row, values) for every row of controller c, with values[j] the
  /// row's entry of column cols[j], reading the files in lockstep chunks:
  /// memory does not depend on the number of samples.
  template <class F>
  void scan(std::size_t c, const std::vector<std::size_t>& cols, F&& f) {
    constexpr std::size_t kChunk = 4096;
    std::vector<std::ifstream> in;
    for (std::size_t k : cols) {
      files_[c][k].flush();
      in.emplace_back(path(c, k), std::ios::binary);
    }
    std::vector<std::vector<double>> buf(cols.size(), std::vector<double>(kChunk));
    std::vector<double> row(cols.size());
    for (std::size_t base = 0;; base += kChunk) {
      std::size_t got = kChunk;
      for (std::size_t j = 0; j < cols.size(); ++j) {
        in[j].read(reinterpret_cast<char*>(buf[j].data()), static_cast<std::streamsize>(kChunk * sizeof(double)));
        got = std::min(got, static_cast<std::size_t>(in[j].gcount()) / sizeof(double));
      }
      for (std::size_t r = 0; r < got; ++r) {
        for (std::size_t j = 0; j < cols.size(); ++j) row[j] = buf[j][r];
        f(base + r, row.data());
      }
      if (got < kChunk) return;
    }
  }
  std::size_t ok_column() const { return cols_; }

 private:
  std::string path(std::size_t c, std::size_t k) const {
    return dir_ + "/c" + std::to_string(c) + "_" + std::to_string(k) + ".bin";
  }
  std::string dir_;
  std::size_t cols_;
  std::vector<std::vector<std::ofstream>> files_;
};

/// Mean, median, p95 and max of column k of controller c over the samples
/// that finished, exactly, with memory independent of the number of samples:
/// one pass for count, sum, min and max; one for a 4096-bin histogram that
/// locates the bins holding the needed order statistics; one collecting just
/// those bins' values. (Sums in index order: deterministic.)
json column_stats(ColumnStore& store, std::size_t c, std::size_t k) {
  const std::vector<std::size_t> cols{k, store.ok_column()};
  long m = 0;
  double sum = 0.0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
  store.scan(c, cols, [&](std::size_t, const double* v) {
    if (v[1] < 0.5 || !std::isfinite(v[0])) return;
    ++m;
    sum += v[0];
    lo = std::min(lo, v[0]);
    hi = std::max(hi, v[0]);
  });
  if (m == 0) return {{"count", 0}, {"mean", nullptr}, {"median", nullptr}, {"p95", nullptr}, {"max", nullptr}};
  // The j-th smallest finished value (0-based), by histogram refinement: a
  // 4096-bin histogram over [blo, bhi] locates the bin holding rank j; when
  // that bin holds few values (or they are all equal) they are collected and
  // sorted, else the search narrows to the bin. Memory stays bounded even
  // when many samples share one value.
  const auto order_stat = [&](long j) {
    constexpr int kBins = 4096;
    constexpr long kCollect = 65536;
    double blo = lo, bhi = hi;
    long below = 0;  // finished values < blo
    for (;;) {
      if (!(bhi > blo)) return blo;
      const double width = (bhi - blo) / kBins;
      const auto bin = [&](double x) { return std::min(kBins - 1, static_cast<int>((x - blo) / width)); };
      std::vector<long> counts(kBins, 0);
      store.scan(c, cols, [&](std::size_t, const double* v) {
        if (v[1] >= 0.5 && std::isfinite(v[0]) && v[0] >= blo && v[0] <= bhi)
          ++counts[static_cast<std::size_t>(bin(v[0]))];
      });
      long cum = below;
      int b = 0;
      while (b < kBins - 1 && cum + counts[static_cast<std::size_t>(b)] <= j)
        cum += counts[static_cast<std::size_t>(b++)];
      const double nlo = blo + b * width, nhi = b == kBins - 1 ? bhi : blo + (b + 1) * width;
      if (counts[static_cast<std::size_t>(b)] <= kCollect || !(nhi > nlo) || (nlo == blo && nhi == bhi)) {
        std::vector<double> vals;
        store.scan(c, cols, [&](std::size_t, const double* v) {
          if (v[1] >= 0.5 && std::isfinite(v[0]) && v[0] >= blo && v[0] <= bhi && bin(v[0]) == b) vals.push_back(v[0]);
        });
        std::sort(vals.begin(), vals.end());
        return vals[static_cast<std::size_t>(std::clamp<long>(j - cum, 0, static_cast<long>(vals.size()) - 1))];
      }
      below = cum;
      blo = nlo;
      bhi = std::nextafter(nhi, -std::numeric_limits<double>::infinity());  // the bin is [nlo, nhi)
      if (!(bhi >= blo)) bhi = blo;
    }
  };
  std::vector<double> at;
  for (double p : {0.5, 0.95}) {
    const double pos = p * static_cast<double>(m - 1);
    const long r = static_cast<long>(std::floor(pos));
    at.push_back(order_stat(r));
    at.push_back(order_stat(std::min(m - 1, r + 1)));
  }
  auto interp = [&](double p, std::size_t i) {
    const double pos = p * static_cast<double>(m - 1);
    const double f = pos - std::floor(pos);
    return at[i] * (1.0 - f) + at[i + 1] * f;
  };
  return {{"count", m},
          {"mean", sum / static_cast<double>(m)},
          {"median", interp(0.5, 0)},
          {"p95", interp(0.95, 2)},
          {"max", hi}};
}

std::string replay_command(const std::string& scenario_arg, const MonteCarloOptions& o, long k) {
  std::ostringstream c;
  c << "contrail montecarlo " << (scenario_arg.empty() ? "" : scenario_arg + " ") << "--samples " << o.samples
    << " --seed " << o.seed;
  if (o.distribution != Distribution::kUniform) c << " --distribution " << to_string(o.distribution);
  if (o.q0_spread.size() || o.dq0_spread.size()) c << " (with the same --q0-spread/--dq0-spread)";
  c << " --replay " << k;
  return c.str();
}

void write_histograms_and_envelope(const std::string& dir, const std::vector<std::string>& names, ColumnStore& store,
                                   int n, const std::vector<ErrorEnvelope>* env, json& notes) {
  FigureReport rep;
  fs::create_directories(dir + "/figures");
  // Histograms of three headline metrics (per controller, overlaid): the
  // steady-state error (norm over coordinates of the RMS), the peak input and
  // the input's total variation (sum over inputs).
  struct Headline {
    const char* stem;
    const char* label;
    std::size_t first;  // first column of the group (n columns), combined by `how`
    int how;            // 0: sqrt of sum of squares, 1: max, 2: sum
  };
  const Headline heads[] = {
      {"mc_hist_rms_error", "RMS of norm(e) over [t_a, T]", 0, 0},
      {"mc_hist_peak_input", "max abs(u_i) over the run", static_cast<std::size_t>(2 * n), 1},
      {"mc_hist_total_variation", "total variation of u over [t_a, T]", static_cast<std::size_t>(3 * n), 2}};
  for (const auto& h : heads) {
    // Two streaming passes (range, then counts): memory independent of N.
    std::vector<std::size_t> cols{store.ok_column()};
    for (int i = 0; i < n; ++i) cols.push_back(h.first + static_cast<std::size_t>(i));
    const auto combined = [&](const double* v) {
      double x = 0.0;
      for (int i = 1; i <= n; ++i) x = h.how == 0 ? x + v[i] * v[i] : (h.how == 1 ? std::max(x, v[i]) : x + v[i]);
      return h.how == 0 ? std::sqrt(x) : x;
    };
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t c = 0; c < names.size(); ++c) {
      store.scan(c, cols, [&](std::size_t, const double* v) {
        const double x = combined(v);
        if (v[0] < 0.5 || !std::isfinite(x) || !(x > 0)) return;
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      });
    }
    if (!std::isfinite(lo)) continue;
    // Log-spaced bins when the values span more than a decade.
    const bool logx = hi > 10.0 * lo;
    const int bins = 30;
    std::ostringstream gp;
    gp << gnuplot_script_opening(std::string(h.label) + ": histogram per controller (generated by contrail montecarlo)",
                                 1100, 650, h.stem)
       << "  set title \"Monte Carlo: " << h.label << "\"\n  set xlabel \"" << h.label
       << "\"\n  set ylabel \"samples\"\n  set grid\n  set style fill transparent solid 0.45 noborder\n"
       << (logx ? "  set logscale x\n" : "") << "  plot ";
    for (std::size_t c = 0; c < names.size(); ++c) {
      std::vector<long> counts(bins, 0);
      store.scan(c, cols, [&](std::size_t, const double* v) {
        const double x = combined(v);
        if (v[0] < 0.5 || !std::isfinite(x) || !(x > 0)) return;
        const double f = logx ? std::log(x / lo) / std::log(hi / lo) : (hi > lo ? (x - lo) / (hi - lo) : 0.0);
        counts[static_cast<std::size_t>(std::clamp(static_cast<int>(f * bins), 0, bins - 1))]++;
      });
      std::ostringstream dat;
      for (int b = 0; b < bins; ++b) {
        const double a = (b + 0.5) / bins;
        const double x = logx ? lo * std::pow(hi / lo, a) : lo + a * (hi - lo);
        dat << format_double(x) << " " << counts[static_cast<std::size_t>(b)] << "\n";
      }
      const std::string file = std::string(h.stem) + "_" + names[c] + ".dat";
      write_text_file(dir + "/figures/" + file, dat.str());
      gp << (c ? ", " : "") << "\"" << file << "\" using 1:2 with boxes title \"" << names[c] << "\"";
    }
    gp << "\n  unset output\n}\n";
    write_text_file(dir + "/figures/" + h.stem + ".gp", gp.str());
    const std::string note = render_gnuplot_script(dir + "/figures", std::string(h.stem) + ".gp", h.stem, rep);
    if (!note.empty()) notes.push_back(note);
  }
  if (env) {
    std::ostringstream gp;
    gp << gnuplot_script_opening(
              "Error envelope: min and max of e_i(t) over the finished samples (generated by contrail montecarlo)",
              1200, 380 * n, "mc_error_envelope")
       << "  set multiplot layout " << n << ",1 title \"Monte Carlo: error envelope over the samples\"\n"
       << "  set grid\n  set xlabel \"t [s]\"\n  set style fill transparent solid 0.35 noborder\n";
    for (int i = 0; i < n; ++i) {
      gp << "  set ylabel \"e_" << i + 1 << "\"\n  plot ";
      for (std::size_t c = 0; c < names.size(); ++c) {
        const ErrorEnvelope& e = (*env)[c];
        std::ostringstream dat;
        for (std::size_t k = 0; k < e.t.size(); ++k)
          if (std::isfinite(e.lo[k][i]))
            dat << format_double(e.t[k]) << " " << format_double(e.lo[k][i]) << " " << format_double(e.hi[k][i])
                << "\n";
        const std::string file = "mc_envelope_" + names[c] + "_" + std::to_string(i + 1) + ".dat";
        write_text_file(dir + "/figures/" + file, dat.str());
        gp << (c ? ", " : "") << "\"" << file << "\" using 1:2:3 with filledcurves title \"" << names[c] << "\"";
      }
      gp << "\n";
    }
    gp << "  unset multiplot\n  unset output\n}\n";
    write_text_file(dir + "/figures/mc_error_envelope.gp", gp.str());
    const std::string note = render_gnuplot_script(dir + "/figures", "mc_error_envelope.gp", "mc_error_envelope", rep);
    if (!note.empty()) notes.push_back(note);
  }
}

/// summary.json from the column store (bounded memory; see column_stats).
/// Row s of the store is sample index_of(s).
template <class IndexOf>
json summarize(const std::vector<std::string>& names, const std::vector<std::string>& columns, ColumnStore& store,
               IndexOf index_of, const std::string& scenario_arg, const MonteCarloOptions& o) {
  json per = json::object();
  std::vector<std::size_t> worst_cols{store.ok_column()};  // ok, then the max_abs_error_i columns
  for (std::size_t k = 0; k < columns.size(); ++k)
    if (columns[k].rfind("max_abs_error_", 0) == 0) worst_cols.push_back(k);
  for (std::size_t c = 0; c < names.size(); ++c) {
    json m = json::object();
    for (std::size_t k = 0; k < columns.size(); ++k) m[columns[k]] = column_stats(store, c, k);
    // Worst sample: the first that did not finish, else the largest steady-state max |e_i|.
    long rows = 0, ok = 0, worst = -1, first_failed = -1;
    double worst_v = -1.0;
    store.scan(c, worst_cols, [&](std::size_t s, const double* v) {
      ++rows;
      if (v[0] < 0.5) {
        if (first_failed < 0) first_failed = index_of(s);
        return;
      }
      ++ok;
      double e = 0.0;
      for (std::size_t j = 1; j < worst_cols.size(); ++j) e = std::max(e, v[j]);
      if (e > worst_v) worst_v = e, worst = index_of(s);
    });
    if (first_failed >= 0) worst = first_failed;
    per[names[c]] = {{"samples", rows},
                     {"ok", ok},
                     {"success_rate", rows == 0 ? json(nullptr) : json(static_cast<double>(ok) / rows)},
                     {"metrics", m},
                     {"worst_sample",
                      {{"index", worst},
                       {"criterion", "the first sample that did not finish, else the largest max_abs_error_i"},
                       {"replay", worst >= 0 ? json(replay_command(scenario_arg, o, worst)) : json(nullptr)}}}};
  }
  return per;
}

}  // namespace

Distribution parse_distribution(const std::string& name) {
  if (name == "uniform") return Distribution::kUniform;
  if (name == "truncated_normal") return Distribution::kTruncatedNormal;
  throw_usage("--distribution: unknown distribution '" + name + "' (expected uniform or truncated_normal)");
}

OutputEstimate estimate_montecarlo_output(const Scenario& s, const MonteCarloOptions& o) {
  const double n = s.model ? s.model->dof() : 1;
  const double first = static_cast<double>(std::max(0L, o.first));
  const double last = o.count < 0 ? static_cast<double>(o.samples)
                                  : std::min(static_cast<double>(o.samples), first + static_cast<double>(o.count));
  const double k = std::max(0.0, last - first), runs = static_cast<double>(s.controllers.size());
  const double metrics = 4.0 * n + 3.0;
  // samples.csv: index, t_end, the drawn parameters and initial state, the
  // metrics; the generator state (18 characters), the name and the status.
  const double numbers = 2.0 + static_cast<double>(s.ranged_parameters().size()) + (o.q0_spread.size() ? n : 0.0) +
                         (o.dq0_spread.size() ? n : 0.0) + metrics;
  double names = 0.0;
  for (const auto& c : s.controllers) names += static_cast<double>(c.name.size());
  const double csv = k * (runs * (numbers * kBytesPerNumber + 18.0 + 16.0) + names);
  const double scratch = k * runs * (metrics + 1.0) * 8.0;                      // .columns, removed before the commit
  const double journal = k * (runs * (metrics + 2.0) * kBytesPerNumber + 8.0);  // OUT.partial/, removed at the end
  double figures = 0.0, envelope_rows = 0.0;
  if (o.figures) {
    // Histograms (30 bins), the error envelope every 10 ms (Envelope::init),
    // its SVG drawing the same points, the PNGs.
    envelope_rows = runs * n * (std::floor(s.simulation.horizon / 0.01 + 1e-9) + 1.0);
    figures =
        3.0 * runs * 30.0 * 2.0 * kBytesPerNumber + 2.0 * envelope_rows * 3.0 * kBytesPerNumber + 4.0 * 1024 * 1024;
  }
  OutputEstimate e;
  e.rows = k * runs + envelope_rows;
  e.bytes = csv + scratch + journal + figures + runs * metrics * 256.0 + 8192.0;  // and summary.json
  e.what = "a study of " + message_number(k) + " sample" + (k == 1.0 ? "" : "s") + " x " +
           std::to_string(s.controllers.size()) + " controller" + (s.controllers.size() == 1 ? "" : "s");
  if (csv + scratch >= figures) {
    e.key = "--samples";
    e.remedy = "lower --samples, split the study with --first/--count";
  } else {
    e.key = "simulation.horizon";
    e.location = s.location(e.key);
    e.remedy = "shorten simulation.horizon (the error envelope has a row every 10 ms of it)";
  }
  return e;
}

namespace {

/// Writes each finished sample's rows to samples.csv and its metric values to
/// the column store (in index order: the study delivers them so).
class CsvSink final : public SampleSink {
 public:
  CsvSink(std::ostream& csv, ColumnStore& store, const Scenario& s, const MonteCarloOptions& o)
      : csv_(csv), store_(store), s_(s), o_(o), ranged_(s.ranged_parameters()), n_(s.model->dof()) {}
  void on_sample(const SampleResult& r) override {
    const SampleDraw& d = r.draw;
    for (std::size_t c = 0; c < r.runs.size(); ++c) {
      const SampleRun& run = r.runs[c];
      std::ostringstream row;
      row << d.index << "," << hex(d.state) << "," << s_.controllers[c].name;
      for (const auto& [i, u] : ranged_) row << "," << format_double(d.theta[i]);
      if (o_.q0_spread.size())
        for (int i = 0; i < n_; ++i) row << "," << format_double(d.q0[i]);
      if (o_.dq0_spread.size())
        for (int i = 0; i < n_; ++i) row << "," << format_double(d.dq0[i]);
      row << "," << to_string(run.status) << "," << format_double(run.t_end);
      // A sample that did not finish keeps its status; its metrics (partial) are not results.
      for (double v : run.metrics) row << "," << (run.ok() ? field(v) : std::string());
      csv_ << row.str() << "\n";
      store_.append(c, run.metrics, run.ok());
    }
  }

 private:
  std::ostream& csv_;
  ColumnStore& store_;
  const Scenario& s_;
  const MonteCarloOptions& o_;
  std::vector<std::pair<int, const ParameterRange*>> ranged_;
  int n_;
};

}  // namespace

namespace {

/// What identifies a Monte Carlo study for a resume (OUT.partial/study.json).
std::string montecarlo_identity(const Scenario& s, const MonteCarloOptions& o) {
  const int n = s.model->dof();
  const auto vec = [n](const Vec& v) {
    return v.size() ? json(std::vector<double>(v.data(), v.data() + n)) : json(nullptr);
  };
  const json j = {{"command", "montecarlo"},
                  {"scenario_yaml", s.yaml},
                  {"source", s.source},
                  {"samples", o.samples},
                  {"seed", o.seed},
                  {"distribution", to_string(o.distribution)},
                  {"sigma_fraction", o.sigma_fraction},
                  {"q0_spread", vec(o.q0_spread)},
                  {"dq0_spread", vec(o.dq0_spread)},
                  {"first", o.first},
                  {"count", o.count},
                  {"envelope", o.figures}};
  return j.dump(2) + "\n";
}

/// One journal line: the index, then per controller the status (an
/// integer), t_end and the metrics, exact to the bit. The draw is not kept:
/// it is a function of (seed, index).
std::string journal_line(const SampleResult& r) {
  std::string line = std::to_string(r.draw.index);
  for (const SampleRun& run : r.runs) {
    line += ',';
    line += std::to_string(static_cast<int>(run.status));
    line += ',';
    append_double(line, run.t_end);
    for (double v : run.metrics) {
      line += ',';
      append_double(line, v);
    }
  }
  return line;
}

/// The journaled samples (a malformed line is left out: that sample runs again).
std::vector<SampleResult> read_journal(const std::vector<std::string>& lines, const Scenario& s,
                                       const MonteCarloOptions& o) {
  const std::size_t controllers = s.controllers.size(), metrics = sample_metric_columns(s.model->dof()).size();
  const long last = o.count < 0 ? o.samples : std::min(o.samples, o.first + o.count);
  std::vector<SampleResult> out;
  for (const std::string& line : lines) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    if (f.size() != 1 + controllers * (2 + metrics)) continue;
    char* end = nullptr;
    const long index = std::strtol(f[0].c_str(), &end, 10);
    bool good = *end == '\0' && index >= o.first && index < last;
    SampleResult r;
    std::size_t k = 1;
    for (std::size_t c = 0; c < controllers && good; ++c) {
      SampleRun run;
      const long st = std::strtol(f[k++].c_str(), &end, 10);
      good = *end == '\0' && st >= 0 && st < static_cast<long>(RunStatus::kInterrupted);
      run.status = static_cast<RunStatus>(st);
      run.t_end = std::strtod(f[k++].c_str(), &end);
      good = good && *end == '\0';
      for (std::size_t j = 0; j < metrics && good; ++j) {
        run.metrics.push_back(std::strtod(f[k++].c_str(), &end));
        good = *end == '\0';
      }
      r.runs.push_back(std::move(run));
    }
    if (!good) continue;
    r.draw = draw_sample(s, o, index);
    out.push_back(std::move(r));
  }
  return out;
}

/// The envelope checkpoint (OUT.partial/envelope.bin): the journal's length it
/// covers, then per controller lo and hi at every grid time.
std::string envelope_checkpoint(std::size_t journal_bytes, const std::vector<ErrorEnvelope>& env) {
  std::string out;
  const auto put = [&out](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  const std::uint64_t bytes = journal_bytes, controllers = env.size();
  put(&bytes, 8);
  put(&controllers, 8);
  for (const ErrorEnvelope& e : env) {
    const std::uint64_t k = e.t.size(), n = e.lo.empty() ? 0 : static_cast<std::uint64_t>(e.lo[0].size());
    put(&k, 8);
    put(&n, 8);
    for (std::size_t i = 0; i < e.t.size(); ++i) {
      put(e.lo[i].data(), n * 8);
      put(e.hi[i].data(), n * 8);
    }
  }
  return out;
}

/// Reads envelope_checkpoint() into envelopes shaped like `shape` (false when
/// it is missing or of another shape: the journal is then not used).
bool read_envelope_checkpoint(const std::string& data, const ErrorEnvelope& shape, std::size_t controllers,
                              std::size_t* journal_bytes, std::vector<ErrorEnvelope>* env) {
  std::size_t pos = 0;
  const auto get = [&](void* p, std::size_t n) {
    if (n > data.size() - pos) return false;
    std::memcpy(p, data.data() + pos, n);
    pos += n;
    return true;
  };
  std::uint64_t bytes = 0, count = 0;
  if (!get(&bytes, 8) || !get(&count, 8) || count != controllers) return false;
  env->assign(controllers, shape);
  for (ErrorEnvelope& e : *env) {
    std::uint64_t k = 0, n = 0;
    if (!get(&k, 8) || !get(&n, 8) || k != e.t.size() || (k && n != static_cast<std::uint64_t>(e.lo[0].size())))
      return false;
    for (std::size_t i = 0; i < e.t.size(); ++i)
      if (!get(e.lo[i].data(), n * 8) || !get(e.hi[i].data(), n * 8)) return false;
  }
  *journal_bytes = static_cast<std::size_t>(bytes);
  return pos == data.size();
}

}  // namespace

MonteCarloReport run_montecarlo(const Scenario& s, const std::string& scenario_arg, const MonteCarloOptions& o,
                                const std::string& out_dir) {
  const auto t_start = std::chrono::steady_clock::now();
  const int n = s.model->dof();
  if (o.samples < 1) throw_usage("--samples: must be >= 1 (got " + std::to_string(o.samples) + ")");
  if (o.threads < 1) throw_usage("--threads: must be >= 1 (got " + std::to_string(o.threads) + ")");
  if (s.ranged_parameters().empty())
    throw_usage(s.source +
                ": uncertainty: a Monte Carlo study needs a declared uncertainty set with at least one "
                "range [lo, hi] (see docs/scenario-format.md)");
  if (o.first < 0 || o.first >= o.samples)
    throw_usage("--first: must be in [0, " + std::to_string(o.samples - 1) + "] (got " + std::to_string(o.first) + ")");
  for (const Vec* v : {&o.q0_spread, &o.dq0_spread})
    if (v->size() != 0 && v->size() != n)
      throw_usage("initial-state spread: expected " + std::to_string(n) + " values");
  StudyComm* comm = o.comm && o.comm->size() > 1 ? o.comm : nullptr;
  const bool coordinator = !comm || comm->rank() == 0;
  MonteCarloStudyOptions study = o;
  study.comm = comm;
  study.envelope = o.figures;
  const std::string identity = montecarlo_identity(s, o);
  MonteCarloReport rep;
  if (!coordinator) {  // a rank that only runs samples: rank 0 has the files
    start_shared_study(comm, fingerprint_of(identity));
    struct : SampleSink {
      void on_sample(const SampleResult&) override {}
    } none;
    run_montecarlo_study(s, study, none, sample_progress(nullptr, false, o.cancel));
    return rep;
  }
  check_output_size(estimate_montecarlo_output(s, o), out_dir, s.max_output_bytes);
  // The journal: every finished sample, for --resume.
  detail::StudyJournal journal(out_dir, identity, o.resume, "montecarlo",
                               "scenario or study (--samples, --seed, --distribution, spreads, --first/--count, "
                               "--no-figures)");
  ErrorEnvelope shape;
  if (o.figures) shape.init(s.simulation.t0, s.simulation.horizon, n);
  if (o.resume) {
    std::size_t covered = static_cast<std::size_t>(-1);
    if (o.figures) {
      // The samples the envelope checkpoint covers; the rest run again.
      covered = 0;
      if (!read_envelope_checkpoint(journal.read_checkpoint("envelope.bin"), shape, s.controllers.size(), &covered,
                                    &study.completed_envelopes)) {
        covered = 0;
        study.completed_envelopes.clear();
      }
    }
    study.completed = read_journal(journal.take_lines(covered), s, o);
    rep.resumed = static_cast<long>(study.completed.size());
    if (o.log && rep.resumed > 0) *o.log << "montecarlo: resuming: " << rep.resumed << " samples done before\n";
  }
  auto last_checkpoint = std::chrono::steady_clock::now();
  study.on_result = [&](const SampleResult& r, const std::vector<ErrorEnvelope>& env) {
    journal.append(journal_line(r));
    const auto now = std::chrono::steady_clock::now();
    if (o.figures && now - last_checkpoint > std::chrono::seconds(1)) {
      journal.write_checkpoint("envelope.bin", envelope_checkpoint(journal.bytes(), env));
      last_checkpoint = now;
    }
  };
  try {
    start_shared_study(comm, fingerprint_of(identity));
  } catch (...) {
    journal.discard();
    throw;
  }
  if (o.log) {
    if (comm)
      *o.log << "montecarlo: " << comm->size() << " ranks x " << o.threads << " thread" << (o.threads == 1 ? "" : "s")
             << "\n";
    *o.log << "montecarlo: journaled in " << journal.dir() << " (stopped, it continues with --resume " << out_dir
           << ")\n";
  }

  detail::remove_stale_staging(out_dir);
  AtomicDirectory dir(out_dir);
  const std::vector<std::string> columns = sample_metric_columns(n);
  std::vector<std::string> names;
  for (const auto& c : s.controllers) names.push_back(c.name);
  // samples.csv header.
  std::ofstream csv(dir.path() + "/samples.csv");
  csv << "index,state,controller";
  for (const auto& [i, u] : s.ranged_parameters()) csv << "," << u->name;
  if (o.q0_spread.size())
    for (int i = 1; i <= n; ++i) csv << ",q0_" << i;
  if (o.dq0_spread.size())
    for (int i = 1; i <= n; ++i) csv << ",dq0_" << i;
  csv << ",status,t_end";
  for (const auto& c : columns) csv << "," << c;
  csv << "\n";
  ColumnStore store(dir.path() + "/.columns", names.size(), columns.size());

  CsvSink sink(csv, store, s, o);
  const bool tty = o.log && ::isatty(STDERR_FILENO);
  const MonteCarloResult res = run_montecarlo_study(s, study, sink, sample_progress(o.log, tty, o.cancel));
  if (o.figures && res.partial)
    journal.write_checkpoint("envelope.bin", envelope_checkpoint(journal.bytes(), res.envelopes));
  csv.close();
  if (!csv) throw Error(ErrorKind::kIo, "cannot write " + dir.path() + "/samples.csv");
  const long last = res.last;
  const long written = res.completed;
  rep.completed = written;
  rep.requested = res.requested;
  rep.partial = res.partial;
  rep.out_dir = dir.target();
  json summary;
  summary["scenario"] = s.name;
  summary["status"] = rep.partial ? "partial" : "complete";
  summary["study"] = {
      {"samples", o.samples},
      {"first", o.first},
      {"last", last - 1},
      {"completed", written},
      {"seed", o.seed},
      {"distribution", to_string(o.distribution)},
      {"sigma_fraction", o.sigma_fraction},
      {"scenario_arg", scenario_arg},
      {"q0_spread",
       o.q0_spread.size() ? json(std::vector<double>(o.q0_spread.data(), o.q0_spread.data() + n)) : json(nullptr)},
      {"dq0_spread",
       o.dq0_spread.size() ? json(std::vector<double>(o.dq0_spread.data(), o.dq0_spread.data() + n)) : json(nullptr)},
      {"parameters", [&] {
         json p = json::array();
         for (const auto& [i, u] : s.ranged_parameters())
           p.push_back({{"name", u->name}, {"lo", u->lo}, {"hi", u->hi}});
         return p;
       }()}};
  // Rows are written in index order from `first`: row s is sample first + s.
  summary["controllers"] = summarize(
      names, columns, store, [&](std::size_t r) { return o.first + static_cast<long>(r); }, scenario_arg, o);
  // The metric of every sample's contraction_rate, per controller.
  json cm = json::object();
  for (std::size_t c = 0; c < s.controllers.size(); ++c) {
    if (s.metrics.metric.size() != 0) {
      cm[s.controllers[c].name] = {{"source", "user"}, {"metric", json_values::matrix(s.metrics.metric)}};
    } else if (c < res.metrics.size() && res.metrics[c].size() != 0) {
      cm[s.controllers[c].name] = {{"source", "synthesised along the scenario's own run"},
                                   {"metric", json_values::matrix(res.metrics[c])}};
    } else {
      cm[s.controllers[c].name] = nullptr;
    }
  }
  summary["contraction_metrics"] = cm;
  json notes = json::array();
  // An interrupted study must stop within a second: no figure rendering then.
  if (o.figures && !rep.partial) write_histograms_and_envelope(dir.path(), names, store, n, &res.envelopes, notes);
  if (rep.partial) notes.push_back("interrupted: figures skipped");
  summary["figure_notes"] = notes;
  summary["timing"] = json_values::study_timing(
      res.wall_time_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count(), res.effort);
  write_text_file(dir.path() + "/summary.json", summary.dump(2) + "\n");
  store.close();
  dir.commit();
  if (!rep.partial) {
    journal.finish();
  } else if (o.log) {
    *o.log << "montecarlo: interrupted after " << rep.completed << " of " << rep.requested
           << " samples; continue with --resume " << out_dir << "\n";
  }
  return rep;
}

void replay_sample(const Scenario& s, const MonteCarloOptions& o, long index, const std::string& out_dir) {
  if (index < 0 || index >= o.samples)
    throw_usage("--replay: sample " + std::to_string(index) + " is out of range (the study has samples 0.." +
                std::to_string(o.samples - 1) + ")");
  if (s.ranged_parameters().empty()) throw_usage(s.source + ": uncertainty: no declared ranges to draw from");
  Scenario sk = s;
  static_cast<Problem&>(sk) = sample_problem(s, draw_sample(s, o, index));
  RunOptions ro;
  ro.keep_trajectories = false;  // the files alone
  run_scenario(sk, out_dir, ro);
}

void merge_montecarlo(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty()) throw_usage("merge: no study folders given");
  std::string header;
  std::map<std::pair<long, std::string>, std::string> rows;
  json study;
  for (const auto& d : dirs) {
    std::ifstream in(d + "/samples.csv");
    if (!in) throw Error(ErrorKind::kIo, "cannot open " + d + "/samples.csv");
    std::string h, line;
    std::getline(in, h);
    if (header.empty()) header = h;
    if (h != header) throw_usage("merge: " + d + "/samples.csv has a different header (another scenario?)");
    while (std::getline(in, line)) {
      const auto c1 = line.find(','), c2 = line.find(',', c1 + 1), c3 = line.find(',', c2 + 1);
      rows[{std::stol(line.substr(0, c1)), line.substr(c2 + 1, c3 - c2 - 1)}] = line;
    }
    std::ifstream js(d + "/summary.json");
    if (js && study.is_null()) study = json::parse(js, nullptr, false);
  }
  AtomicDirectory dir(out_dir);
  std::ofstream csv(dir.path() + "/samples.csv");
  csv << header << "\n";
  // Columns after status,t_end are the metrics.
  std::vector<std::string> hcols;
  {
    std::stringstream ss(header);
    std::string c;
    while (std::getline(ss, c, ',')) hcols.push_back(c);
  }
  const auto st = std::find(hcols.begin(), hcols.end(), "status");
  const std::size_t first_metric = static_cast<std::size_t>(st - hcols.begin()) + 2;
  const std::vector<std::string> columns(hcols.begin() + static_cast<long>(first_metric), hcols.end());
  std::vector<std::string> names;
  for (const auto& [key, line] : rows)
    if (std::find(names.begin(), names.end(), key.second) == names.end()) names.push_back(key.second);
  ColumnStore store(dir.path() + "/.columns", names.size(), columns.size());
  std::vector<long> indices;
  for (const auto& [key, line] : rows) {
    csv << line << "\n";
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) f.push_back(c);
    f.resize(hcols.size());
    std::vector<double> v;
    for (std::size_t k = first_metric; k < hcols.size(); ++k) v.push_back(f[k].empty() ? kNaN : std::stod(f[k]));
    const std::size_t ci = static_cast<std::size_t>(std::find(names.begin(), names.end(), key.second) - names.begin());
    store.append(ci, v, f[first_metric - 2] == "ok");
    if (ci == 0) indices.push_back(key.first);
  }
  csv.close();
  MonteCarloOptions o;
  if (study.is_object() && study.contains("study")) {
    o.samples = study["study"].value("samples", 0L);
    o.seed = study["study"].value("seed", 1ULL);
    o.distribution = parse_distribution(study["study"].value("distribution", std::string("uniform")));
  }
  json summary;
  summary["scenario"] = study.is_object() ? study.value("scenario", std::string()) : std::string();
  summary["status"] = static_cast<long>(indices.size()) == o.samples ? "complete" : "partial";
  summary["merged_from"] = dirs;
  summary["study"] = study.is_object() && study.contains("study") ? study["study"] : json(nullptr);
  summary["controllers"] = summarize(
      names, columns, store, [&](std::size_t r) { return indices[r]; },
      study.is_object() && study.contains("study") ? study["study"].value("scenario_arg", std::string())
                                                   : std::string(),
      o);
  json notes = json::array();
  const int n = static_cast<int>(std::count_if(columns.begin(), columns.end(),
                                               [](const std::string& c) { return c.rfind("rms_error_", 0) == 0; }));
  write_histograms_and_envelope(dir.path(), names, store, n, nullptr, notes);
  notes.push_back("merged study: no error envelope (per-sample trajectories are not kept)");
  summary["figure_notes"] = notes;
  write_text_file(dir.path() + "/summary.json", summary.dump(2) + "\n");
  store.close();
  dir.commit();
}

}  // namespace contrail
