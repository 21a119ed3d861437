// Files of a tuning study and of a comparison of two studies. Every file is
// written atomically (report.h).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/cost.h"
#include "scaratune/report.h"
#include "scaratune/tuner.h"

namespace scaratune {

nlohmann::json ToJson(const CostResult& cost);

// "N failed evaluations (diverged 3, rejected 1), ..." for the console; "" if none failed.
std::string FailureLine(const std::map<std::string, long>& failures, double failure_cost);
nlohmann::json ToJson(const OptimizerOptions& optimizer, const TuningOptions& tuning);

// result.json (status "complete" or "interrupted"), best_spec.json (the input
// spec with the best parameters written in), history.csv, history.png.
std::vector<std::string> WriteTuningOutputs(const Study& study, const TuningResult& result, const std::string& status,
                                            const std::string& dir, std::string* warnings);

// Baseline vs best, per objective term, for the console.
std::string TuningTable(const Study& study, const TuningResult& result);

// Simulates two studies on their common runs (matched by scenario and
// controller name, else by scenario name and controller position) and
// returns {"a", "b", "runs": [{"scenario", "controller_a", "controller_b",
// "status_a", "status_b", "metrics": {metric: {"joint_1": {"a","b","diff"}, ...}}}]}.
// Throws SpecError if the studies share no scenario.
nlohmann::json CompareStudies(const Study& a, const Study& b, std::vector<RunRecord>* runs_a,
                              std::vector<RunRecord>* runs_b);
std::string CompareTable(const nlohmann::json& comparison);
std::vector<std::string> WriteComparison(const Study& a, const Study& b, const std::vector<RunRecord>& runs_a,
                                         const std::vector<RunRecord>& runs_b, const nlohmann::json& comparison,
                                         const std::string& dir, std::string* warnings);

}  // namespace scaratune
