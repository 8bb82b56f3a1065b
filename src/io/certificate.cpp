#include "contrail/io/certificate.hpp"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/plot/figures.hpp"
#include "io/json_values.hpp"

namespace contrail {

namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

json num(double v) { return json_values::number(v); }
json vec(CVecRef v) { return json_values::vector(v); }
json mat(CMatRef m) { return json_values::matrix(m); }
json opt(const std::optional<bool>& b) { return b ? json(*b) : json(nullptr); }

json point_json(const RegionPointReport& p) {
  return {{"index", p.index}, {"t", p.t}, {"e", vec(p.e)}, {"de", vec(p.de)}, {"theta", vec(p.theta)}};
}

json condition_metric_json(const ConditionMetric& cm) {
  return {{"source", cm.source},
          {"metric", mat(cm.metric)},
          {"best_beta_along_run", num(cm.best_beta_along_run)},
          {"best_beta_region", num(cm.best_beta_region)},
          {"holds_along_run", cm.holds_along_run()},
          {"holds_over_region", cm.holds_over_region()}};
}

json interval_json(const Interval& x) { return json::array({num(x.lo), num(x.hi)}); }
json interval_vec(const IVec& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(interval_json(v[i]));
  return a;
}

json proof_json(const ProofResult& pr) {
  json j = {{"status", pr.status},
            {"message", pr.message},
            {"beta", num(pr.beta)},
            {"condition", "A' M + M A + beta M <= 0 for every A in each box's interval enclosure of Acl"},
            {"boxes_evaluated", pr.boxes_evaluated},
            {"boxes_proven", pr.boxes_proven},
            {"boxes_open", pr.boxes_open},
            {"proven_fraction", num(pr.proven_fraction)},
            {"max_depth", pr.max_depth},
            {"threads", pr.threads},
            {"budget_s", num(pr.budget_s)},
            {"wall_time_s", num(pr.wall_time_s)}};
  json boxes = json::array();
  for (const ProofBox& b : pr.open_boxes)
    boxes.push_back({{"t", interval_json(b.t)},
                     {"e", interval_vec(b.e)},
                     {"de", interval_vec(b.de)},
                     {"theta", interval_vec(b.theta)},
                     {"depth", b.depth}});
  j["open_boxes"] = boxes;
  if (pr.counterexample) {
    const ProofPoint& c = *pr.counterexample;
    j["counterexample"] = {
        {"t", c.t}, {"e", vec(c.e)}, {"de", vec(c.de)}, {"theta", vec(c.theta)}, {"rate", num(pr.counterexample_rate)}};
  } else {
    j["counterexample"] = nullptr;
  }
  return j;
}

json controller_json(const ControllerCertificate& cc) {
  json cj;
  cj["controller"] = cc.controller;
  cj["type"] = cc.type;
  cj["run_status"] = to_string(cc.run_status);
  cj["certified"] = cc.certified();
  cj["certificate"] = cc.status();
  cj["metric_source"] = cc.metric_source;
  cj["metric"] = mat(cc.metric);
  cj["rate_of"] = "dx' M dx: d/dt (dx' M dx) <= -rate dx' M dx; distances in M shrink at rate / 2";
  cj["along_run"] = {{"min_rate", num(cc.min_rate)},
                     {"time_of_min", num(cc.time_of_min)},
                     {"max_spectral_abscissa", num(cc.max_spectral_abscissa)},
                     {"time_of_max_spectral_abscissa", num(cc.time_of_max_abscissa)},
                     {"evaluations", cc.t.size()}};
  if (cc.paper_condition) {
    const PaperConditionResult& pc = *cc.paper_condition;
    json pj = {{"theorem", pc.theorem}, {"equation", pc.equation()}};
    pj["metric"] = condition_metric_json(pc.used);
    if (pc.synthesised) pj["synthesised_metric"] = condition_metric_json(*pc.synthesised);
    if (pc.along_run_metric) pj["along_run_metric"] = condition_metric_json(*pc.along_run_metric);
    pj["run_max_spectral_abscissa"] = num(pc.run_max_spectral_abscissa);
    pj["region_max_spectral_abscissa"] = num(pc.region_max_spectral_abscissa);
    pj["beta"] = num(pc.beta);
    pj["max_lambda"] = num(pc.max_lambda);
    pj["negative_definite_along_run"] = pc.max_lambda < 0.0;
    pj["first_nonnegative_time"] = num(pc.first_nonnegative_time);
    pj["schur_complement_max"] = num(pc.schur_complement_max);
    pj["schur_note"] = "lambda_max(S22 - S12' S11^-1 S12) at beta; null where S11 is not negative definite";
    cj["paper_condition"] = pj;
  }
  const RegionResult& rg = cc.region;
  cj["region"] = {{"label", "sampled, not proven"},
                  {"scale", rg.scale},
                  {"samples", rg.samples},
                  {"failed_samples", rg.failed_samples},
                  {"worst_rate", num(rg.worst_rate)},
                  {"contracting", rg.contracting()},
                  {"worst_sample", point_json(rg.worst)},
                  {"max_spectral_abscissa", num(rg.max_spectral_abscissa)},
                  {"max_spectral_abscissa_sample", point_json(rg.abscissa_point)}};
  const AssumptionsResult& as = cc.assumptions;
  cj["assumptions"] = {{"eps", num(as.eps)},
                       {"xi", num(as.xi)},
                       {"along_run",
                        {{"max_true_inertia_norm", num(as.run_max_true_norm)},
                         {"min_ratio", num(as.run_min_ratio)},
                         {"max_ratio", num(as.run_max_ratio)}}},
                       {"sampled",
                        {{"max_true_inertia_norm", num(as.sampled_max_true_norm)},
                         {"min_ratio", num(as.sampled_min_ratio)},
                         {"max_ratio", num(as.sampled_max_ratio)},
                         {"samples", as.sampled}}},
                       {"assumption1_holds", opt(as.assumption1_holds)},
                       {"assumption2_holds", opt(as.assumption2_holds)}};
  if (cc.synthesis) {
    const SynthesisReport& sr = *cc.synthesis;
    const MetricSynthesisResult& syn = sr.result;
    json sj = {{"status", to_string(syn.status)},
               {"message", syn.message},
               {"solver", syn.solver},
               {"min_rate", num(sr.min_rate)},
               {"beta", num(syn.beta)},
               {"beta_upper_bound", num(syn.beta_upper)},
               {"spectral_bound", num(syn.beta_spectral_bound)},
               {"condition_number", num(syn.condition_number)},
               {"max_residual_eigenvalue", num(syn.max_residual_eigenvalue)},
               {"bisections", syn.bisections},
               {"solver_calls", syn.solver_calls},
               {"dsdp_calls", syn.dsdp_calls},
               {"solve_time_s", syn.solve_time_s},
               {"samples", sr.samples},
               {"subset", sr.subset_size},
               {"rounds", sr.rounds},
               {"note",
                "the synthesis sees a subset of the region's samples (the worst violators added per round); "
                "min_rate is recomputed in M on every region sample"}};
    if (sr.min_rate > 0.0) {
      if (!std::isnan(sr.tube_radius)) sj["tube_radius"] = num(sr.tube_radius);
      sj["tube_note"] =
          "steady error tube for a disturbance with |effect on xdot| <= d: 2 sqrt(cond(M)) d / min_rate (the rate "
          "of dx' M dx; the distance decays at half of it)";
    } else {
      sj["certificate"] = nullptr;
    }
    cj["synthesis"] = sj;
  }
  cj["proof"] = cc.proof ? proof_json(*cc.proof) : json(nullptr);
  return cj;
}

std::string write_plot(const std::string& dir, const std::string& stem, const std::string& title,
                       const std::string& ylabel, const std::vector<std::pair<std::string, std::string>>& series,
                       double hline, FigureReport& report) {
  std::ostringstream gp;
  gp << gnuplot_script_opening(title + " (generated by contrail certify; edit and rerun: gnuplot " + stem + ".gp)",
                               1200, 700, stem)
     << "  set title \"" << title << "\"\n  set xlabel \"t [s]\"\n  set ylabel \"" << ylabel << "\"\n"
     << "  set grid\n  set key top right box opaque\n"
     << "  set arrow 1 from graph 0, first " << hline << " to graph 1, first " << hline
     << " nohead dt 2 lc rgb \"black\"\n  plot ";
  for (std::size_t k = 0; k < series.size(); ++k)
    gp << (k ? ", " : "") << "\"" << series[k].second << "\" using 1:2 with lines lw 1.5 title \"" << series[k].first
       << "\"";
  gp << "\n  unset output\n}\n";
  write_text_file(dir + "/" + stem + ".gp", gp.str());
  report.written.push_back(dir + "/" + stem + ".gp");
  return render_gnuplot_script(dir, stem + ".gp", stem, report);
}

}  // namespace

OutputEstimate estimate_certificate_output(const Scenario& sc, const CertifyOptions& o) {
  const double n = sc.model ? sc.model->dof() : 1;
  const double runs = static_cast<double>(sc.controllers.size());
  const double evaluations = std::ceil(output_rows(sc.simulation) / std::max(1, o.stride));
  // rate_NAME.dat (2 numbers), condition_NAME.dat (3), each also drawn in an
  // SVG; certificate.json: a few 2n x 2n matrices per controller; the PNGs.
  OutputEstimate e;
  e.what = "a certificate of " + std::to_string(sc.controllers.size()) + " controller" +
           (sc.controllers.size() == 1 ? "" : "s");
  e.rows = runs * evaluations;
  e.bytes = runs * (2.0 * evaluations * 5.0 * kBytesPerNumber + 4.0 * 4.0 * n * n * kBytesPerNumber + 8192.0) +
            2.0 * 1024 * 1024;
  e.key = output_grid_key(sc.simulation);
  e.location = sc.location(e.key);
  e.remedy = e.key == "simulation.output_dt"
                 ? "raise simulation.output_dt or certify.stride, shorten simulation.horizon"
                 : "shorten simulation.horizon, raise simulation.output_dt or certify.stride";
  return e;
}

std::string certificate_json(const Certificate& cert, const std::vector<std::string>& figure_notes,
                             const std::vector<RegionSearchResult>* search) {
  const CertifyOptions& o = cert.options;
  json root;
  root["scenario"] = cert.problem;
  root["label"] =
      "Along-run values are evaluated on the simulated trajectory; the region check and the synthesis use random "
      "samples: sampled, not proven. A controller's certificate is \"proven\" only where its proof (interval "
      "branch and bound over the whole region) passed every box.";
  json settings = {{"metric", o.metric.size() ? mat(o.metric) : json("synthesised per controller")},
                   {"paper_metric", o.paper_metric.size() ? mat(o.paper_metric) : json("synthesised per controller")},
                   {"paper_beta", o.paper_metric.size() ? json(o.paper_beta) : json(nullptr)},
                   {"samples", o.samples},
                   {"seed", o.seed},
                   {"stride", o.stride},
                   {"disturbance_bound", num(o.disturbance_bound)},
                   {"xi", num(o.xi)},
                   {"max_condition", o.synthesis.max_condition}};
  settings["e_box"] = vec(cert.e_box);
  settings["de_box"] = vec(cert.de_box);
  settings["period"] = cert.period;
  settings["region_scale"] = o.region_scale;
  settings["scale_parameters"] = o.scale_parameters;
  settings["prove"] = o.proof.enabled;
  if (o.proof.enabled) {
    settings["proof_budget"] = o.proof.budget_s;
    settings["proof_rate"] = num(o.proof.rate);
    settings["proof_rate_fraction"] = o.proof.rate_fraction;
    settings["proof_threads"] = o.proof.threads;
  }
  root["settings"] = settings;
  if (cert.plant_engine.empty()) {
    root["plant"] = {{"engine", "contrail"}};
  } else {
    root["plant"] = {{"engine", cert.plant_engine},
                     {"covers",
                      "the along-run values follow the engine's trajectory; the region check and the proof are of "
                      "contrail's model of the plant (its parameters, R and disturbances): the engine's own "
                      "additions (joint damping, armature, friction loss, joint and actuator limits) are in "
                      "neither"}};
  }
  json controllers = json::array();
  for (const auto& cc : cert.controllers) controllers.push_back(controller_json(cc));
  root["controllers"] = controllers;
  root["all_sampled_regions_contracting"] = cert.all_sampled_regions_contracting;
  if (search) {
    json fr = json::array();
    for (const RegionSearchResult& rs : *search) {
      json steps = json::array();
      for (const RegionSearchStep& st : rs.steps)
        steps.push_back({{"scale", st.scale}, {"certified", st.certified}, {"rate", num(st.rate)}});
      json j = {{"controller", rs.controller},
                {"scale", rs.scale},
                {"failed_scale", num(rs.failed_scale)},
                {"e_box", vec(rs.scale * cert.e_box)},
                {"de_box", vec(rs.scale * cert.de_box)},
                {"parameters_scaled", o.scale_parameters},
                {"steps", steps}};
      if (rs.certificate) {
        const ControllerCertificate& cc = *rs.certificate;
        j["rate"] = num(cc.region.worst_rate);
        j["tube_radius"] = cc.synthesis ? num(cc.synthesis->tube_radius) : json(nullptr);
        j["certificate"] = controller_json(cc);
      } else {
        j["rate"] = nullptr;
        j["certificate"] = nullptr;
      }
      if (o.proof.enabled) {
        json ps = json::array();
        for (const RegionSearchStep& st : rs.proof_steps)
          ps.push_back({{"scale", st.scale}, {"proven", st.certified}, {"beta", num(st.rate)}});
        j["proven_scale"] = rs.proven_scale;
        j["proof_failed_scale"] = num(rs.proof_failed_scale);
        j["proven_e_box"] = vec(rs.proven_scale * cert.e_box);
        j["proven_de_box"] = vec(rs.proven_scale * cert.de_box);
        j["proof_steps"] = ps;
        j["proven_certificate"] = rs.proven_certificate ? controller_json(*rs.proven_certificate) : json(nullptr);
      }
      fr.push_back(j);
    }
    root["find_region"] = fr;
  }
  root["figure_notes"] = figure_notes;
  root["wall_time_s"] = cert.wall_time_s;
  return root.dump(2) + "\n";
}

std::string certify_scenario(const Scenario& sc, const CertifyOptions& o, const std::string& out_dir,
                             const StudyControl& control, const RegionSearchOptions* search) {
  validate(o, sc.model->dof());
  check_output_size(estimate_certificate_output(sc, o), out_dir, sc.max_output_bytes);  // before anything is written
  const Certificate cert = certify_problem(sc, o, control);
  std::vector<RegionSearchResult> found;
  if (search) found = find_certified_region(sc, o, *search, control);
  AtomicDirectory dir(out_dir);
  const std::string fd = dir.path() + "/figures";
  fs::create_directories(fd);
  std::vector<std::pair<std::string, std::string>> rate_series, cond_series;
  for (const auto& cc : cert.controllers) {
    const std::string rate_file = "rate_" + cc.controller + ".dat", cond_file = "condition_" + cc.controller + ".dat";
    std::ostringstream r, c;
    r << "# t beta(t) in the controller's metric, max Re lambda(Acl(t))\n";
    c << "# t lambda_max(S) schur\n";
    for (std::size_t k = 0; k < cc.t.size(); ++k) {
      r << format_double(cc.t[k]) << " " << format_double(cc.rate[k]) << " " << format_double(cc.abscissa[k]) << "\n";
      if (cc.paper_condition)
        c << format_double(cc.t[k]) << " " << format_double(cc.condition[k]) << " " << format_double(cc.schur[k])
          << "\n";
    }
    write_text_file(fd + "/" + rate_file, r.str());
    rate_series.emplace_back(cc.controller, rate_file);
    if (cc.paper_condition) {
      write_text_file(fd + "/" + cond_file, c.str());
      cond_series.emplace_back(cc.controller + " (" + cc.paper_condition->equation() + ")", cond_file);
    }
  }
  FigureReport figs;
  std::vector<std::string> notes;
  std::string note = write_plot(fd, "certificate_rate", "closed-loop contraction rate beta(t) along the run",
                                "beta(t) [1/s]", rate_series, 0.0, figs);
  if (!note.empty()) notes.push_back(note);
  if (!cond_series.empty()) {
    note = write_plot(fd, "certificate_condition", "paper's condition: lambda_max of (17) / (22) along the run",
                      "lambda_max(S)", cond_series, 0.0, figs);
    if (!note.empty()) notes.push_back(note);
  }
  const std::string text = certificate_json(cert, notes, search ? &found : nullptr);
  write_text_file(dir.path() + "/certificate.json", text);
  dir.commit();
  return text;
}

}  // namespace contrail
