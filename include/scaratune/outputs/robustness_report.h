// Result files of `scaratune robustness` (docs/reference/output-files.md):
//   robustness.json  per scenario × controller: failures by kind, failure rate,
//                    constraint yield, statistics of every metric over the
//                    samples that did not fail, and sensitivities (Spearman's
//                    rank correlation and the standardized regression
//                    coefficient of each metric on the uncertain parameters);
//   samples.csv      one row per sample × run: the sampled values and every metric;
//   dist_<metric>.png  each run's distribution side by side (box plots);
//   tornado_<scenario>__<controller>.png  its largest sensitivities.
// And the comparison of two robustness.json files (`scaratune compare`).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/robustness.h"

namespace scaratune {

nlohmann::json RobustnessJson(const Study& study, const SampleSet& samples, const RobustnessResult& result);
std::string SamplesCsv(const Study& study, const SampleSet& samples, const RobustnessResult& result);

// Writes robustness.json, samples.csv and (with gnuplot) the figures, those
// rendered `threads` at a time (0: all cores); returns the files.
std::vector<std::string> WriteRobustnessOutputs(const Study& study, const SampleSet& samples,
                                                const RobustnessResult& result, const std::string& dir,
                                                std::string* warnings, int threads = 1);

// Console table: p50 and p95 of the main metrics and the failure rate per run.
std::string RobustnessTable(const nlohmann::json& robustness);

// True (and the document in *out) if `path` holds a robustness.json; false for
// any other JSON document. Throws SpecError if the file cannot be read or parsed.
bool ReadRobustnessResult(const std::string& path, nlohmann::json* out);

// Runs of `a` and `b` matched by scenario and controller name: p50, p95 and
// failure rate per metric side by side.
nlohmann::json CompareRobustness(const nlohmann::json& a, const nlohmann::json& b);
std::string CompareRobustnessTable(const nlohmann::json& comparison);

}  // namespace scaratune
