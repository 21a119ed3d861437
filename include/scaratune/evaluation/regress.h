// Cost regression checks. A regression file names study files and the
// metric values their runs must reproduce, each with its tolerance:
//   {"version": 1, "command": "how it was made", "tolerances": {"rtol", "atol"},
//    "cases": [{"spec": "path relative to this file",
//               "expect": [{"scenario", "controller", "metric", "joint": 1 | 2 | null,
//                           "value": number | null, "rtol", "atol", "drift"}]}]}
// ("drift", optional, documents the measurement an entry's atol was set from).
// A value passes if |got − value| ≤ atol + rtol·|value| (null must stay
// null; a failed run passes nothing).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/runs.h"

namespace scaratune {

struct RegressionExpectation {
  std::string scenario;
  std::string controller;
  std::string metric;
  int joint = 0;  // 1 or 2; 0 for run metrics (control_energy)
  std::optional<double> value;
  double rtol = 0.0;
  double atol = 0.0;
};

struct RegressionCase {
  std::string spec;  // as written in the file
  std::string spec_path;  // resolved against the file's folder
  std::vector<RegressionExpectation> expect;
};

struct RegressionFile {
  std::string file;
  std::vector<RegressionCase> cases;
};

RegressionFile LoadRegressionFile(const std::string& path);  // throws SpecError

struct RegressionRow {
  std::string spec;
  RegressionExpectation expectation;
  std::optional<double> got;
  std::string status;  // of the run
  bool pass = false;
};

// Re-simulates every case and checks each expectation. Throws SpecError if a
// spec is invalid or names an unknown scenario, controller or metric.
std::vector<RegressionRow> RunRegression(const RegressionFile& file);
std::string RegressionTable(const std::vector<RegressionRow>& rows);

// The study with its integrator's rtol and atol divided by `factor`.
Study TightenedStudy(const Study& study, double factor);

// Every metric of every run of a study, with the given tolerances. With
// `tight_runs` (the runs of TightenedStudy) each entry also records its
// "drift" |value − tight value| and gets atol = max(atol, drift_factor·drift,
// the round-off floor of its metric: 1e-14 rad for errors, integrals to match).
nlohmann::json RecordRegression(const Study& study, const std::vector<RunRecord>& runs, const std::string& spec_ref,
                                double rtol, double atol, const std::string& command,
                                const std::vector<RunRecord>* tight_runs = nullptr, double drift_factor = 10.0);

}  // namespace scaratune
