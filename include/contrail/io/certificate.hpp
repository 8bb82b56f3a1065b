#pragma once
/// @file
/// `contrail certify`'s files: the certify study (studies/certify.hpp) on a
/// scenario, written as certificate.json and figures (certificate_rate,
/// certificate_condition), atomically.

#include <string>

#include "contrail/io/output.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/studies/certify.hpp"

namespace contrail {

/// What certify_scenario(scenario, options, DIR) would write: per controller
/// the along-run data (every options.stride-th of the output_rows() samples:
/// t and beta(t); t, lambda_max and the Schur form) and its figures, and
/// certificate.json (no file per region sample). See io/output.hpp.
OutputEstimate estimate_certificate_output(const Scenario& scenario, const CertifyOptions& options);

/// certificate.json's text for a certificate (without figure notes when
/// `figure_notes` is empty); NaN and infinities become null. With `search`, a
/// find_region section: per controller the largest certified scale of the
/// e / de box, the steps tried and the certificate at that scale.
std::string certificate_json(const Certificate& certificate, const std::vector<std::string>& figure_notes,
                             const std::vector<RegionSearchResult>* search = nullptr);

/// Certifies every controller of the scenario and writes DIR/certificate.json
/// and DIR/figures; returns the JSON text. Refuses (usage Error, before
/// anything is written) invalid options and an estimate_certificate_output()
/// over scenario.max_output_bytes or the free space. With `search`, also
/// runs find_certified_region() (certify --find-region).
std::string certify_scenario(const Scenario& scenario, const CertifyOptions& options, const std::string& out_dir,
                             const StudyControl& control = {}, const RegionSearchOptions* search = nullptr);

}  // namespace contrail
