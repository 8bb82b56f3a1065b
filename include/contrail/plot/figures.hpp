#pragma once
/// @file
/// The paper's figures (Section V, Figs. 3-6) and the run comparison table,
/// made from a results directory written by `contrail run`.
///
/// A results directory holds one folder per controller run:
///
///     DIR/<run>/summary.json      scenario, controller, type, status, metrics,
///                                 optional "eps" and "coordinates"
///     DIR/<run>/trajectory.csv    t,q_i,dq_i,qr_i,dqr_i,e_i,de_i,u_i (uniform grid)
///     DIR/<run>/assumptions.csv   t,true_inertia_norm,nominal_inertia_norm,ratio
///                                 (optional; Fig. 6)
///
/// Runs are always processed in the byte order of their folder names, so the
/// outputs are deterministic.

#include <string>
#include <vector>

namespace contrail {

/// True when a gnuplot executable can be run: the one named by the environment
/// variable CONTRAIL_GNUPLOT when it is set and non-empty (a path, or a name
/// looked up on PATH), else `gnuplot` on PATH.
bool gnuplot_available();

/// What render_figures() did.
struct FigureReport {
  std::vector<std::string> written;  ///< every file written, as a path
  std::vector<std::string> notes;    ///< one-line remarks: skipped figures or runs, gnuplot failures
  bool gnuplot = false;              ///< whether gnuplot was found (images were attempted)
};

/// Writes the figures of every run under `results_dir` into
/// `results_dir/figures/`:
///
/// - `fig3_tracking`: q_i and the reference qr_i (dashed) against t, one panel
///   per coordinate, one line per run;
/// - `fig4_errors`: e_i against t; `fig5_inputs`: u_i against t. Two panels
///   per coordinate: the full run (left) and, on the right, a zoom on
///   t >= t_zoom = t0 + min(0.5 s, horizon / 4), so CBR's initial input spike
///   (|u| ~ 2e4, then ~10) does not flatten what follows. The zoom's y-range is
///   the min/max over all runs (with headroom for the key) of u after t_zoom
///   (Fig. 5), and of e over the steady-state window t >= t_a (Fig. 4;
///   metrics.t_a of the first run, else the middle of the horizon), the
///   slower decay before it being clipped;
/// - `fig6_inertia_ratio`: ||N^(q(t))|| / ||N(q(t))|| of every run that has an
///   assumptions.csv, with Assumption 2's bounds eps and 1/eps (log y-axis,
///   symmetric about 1). Skipped with a note when no run has the file.
///
/// Each figure is `figN_*.png` (pngcairo) and `figN_*.svg`, made by the
/// gnuplot script `figN.gp` from the plain-text data `data_NN_<run>.dat`
/// (decimated: the first 200 ms at full resolution, then every k-th sample,
/// at most about 4000 points per line). The script and data are kept so a
/// user can restyle and rerun `cd figures && gnuplot figN.gp`.
///
/// Only runs whose status is "ok" are plotted (others are noted), so a
/// diverged run cannot wreck the axes. Without gnuplot the data and scripts
/// are still written and a note says the images were skipped; a gnuplot
/// failure is a note quoting its first stderr line. Every file is written to
/// a temporary name and renamed into place.
///
/// Throws Error(kIo) when `results_dir` is not a directory or an output file
/// cannot be written; an unreadable run is a note, not an error.
FigureReport render_figures(const std::string& results_dir);

/// Writes `results_dir/comparison.csv`: one row per run folder that holds a
/// summary.json, in name order, with the columns
///
///     run,type,status,{rms_error_i,max_abs_error_i,peak_abs_input_i,
///     total_variation_input_i for i = 1..n},settling_time,control_energy,
///     max_spectral_abscissa,contraction_rate
///
/// (the last two from the summary's `contraction` object: max Re lambda(Acl)
/// along the run and the rate in the run's metric, docs/method.md §10.4)
/// where n is the largest coordinate count among the runs. A value that is
/// null, NaN or absent is an empty field (never "nan"). The status column is
/// copied as is, so a diverged run's numbers are not read as results; an
/// unparsable summary.json gives the status "unreadable summary".
/// Throws Error(kIo) when `results_dir` is not a directory or the file cannot
/// be written.
void write_comparison_csv(const std::string& results_dir);

/// The opening every study's figure script shares: `# comment`, the `suffix`
/// default, and a loop over PNG and SVG that sets a white, unenhanced Sans 11
/// terminal of `width` x `height` pixels and the output `"stem".suffix.".".fmt`.
/// The caller writes the plot commands and closes with "  unset output\n}\n".
std::string gnuplot_script_opening(const std::string& comment, int width, int height, const std::string& stem);

/// Runs gnuplot on `script` (a file in `dir`, which sets `suffix` aware
/// outputs STEM.png/STEM.svg like the figure scripts) and moves the images
/// into place. Returns an empty string, or a one-line note on failure (or
/// "gnuplot not found"). Adds the images written to `report`.
std::string render_gnuplot_script(const std::string& dir, const std::string& script, const std::string& stem,
                                  FigureReport& report);

}  // namespace contrail
