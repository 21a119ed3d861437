// Files of a tuning study and of a comparison of two studies. Every file is
// written atomically (report.h).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/compare.h"
#include "scaratune/evaluation/cost.h"
#include "scaratune/outputs/report.h"
#include "scaratune/search/tuner.h"

namespace scaratune {

nlohmann::json ToJson(const CostResult& cost);

// "N failed evaluations (diverged 3, rejected 1), ..." for the console; "" if none failed.
std::string FailureLine(const std::map<std::string, long>& failures, double failure_cost);
nlohmann::json ToJson(const OptimizerOptions& optimizer, const TuningOptions& tuning);

// The result.json document (status "complete" or "interrupted"; "feasible_found").
nlohmann::json TuningResultJson(const Study& study, const TuningResult& result, const std::string& status);

// result.json, best_spec.json (the input spec with the best parameters
// written in), best_gains.csv, history.csv, history.png.
std::vector<std::string> WriteTuningOutputs(const Study& study, const TuningResult& result, const std::string& status,
                                            const std::string& dir, std::string* warnings);

// Strategy, objective terms (scenario, controller, joint reduction) and
// constraints (value and bound) at baseline and best, the parameters with
// the ones at a bound marked, the best point's main metrics; for the console.
std::string TuningTable(const Study& study, const TuningResult& result);

// The best point is feasible (and did not fail).
bool FeasibleFound(const TuningResult& result);
// "" if a feasible point was found; else "no feasible point in N
// evaluations; least violation g (constraint i, ...) at evaluation k".
std::string NoFeasibleMessage(const Study& study, const TuningResult& result);

// "settling_time [s] of hybrid on step, max of joints"; over the uncertainty
// set "Q(0.95) over samples of settling_time [s] of ...", "failure rate of
// hybrid on step over samples".
std::string TermName(const Study& study, const MetricTerm& term);
// " <= 5", " >= 1", " >= 1 and <= 5".
std::string BoundText(const MetricTerm& term);
// A nominal term's value from the metrics a cost result carries (nullopt if a run is missing).
std::optional<double> TermValueFromMetrics(const MetricTerm& term, const CostResult& result);
// Constraint i's value in a cost result: its statistic if it is over the
// uncertainty set, else from the result's metrics.
std::optional<double> ConstraintValue(const TuningOptions& tuning, std::size_t i, const CostResult& result);

// best_gains.csv: pointer,value,lower,upper,scale,at_bound ("lower", "upper" or "").
std::string BestGainsCsv(const ParameterSpace& space, const std::vector<double>& values);

// The comparison of two studies' matched runs (evaluation/compare.h) as
// {"a", "b", "runs": [{"scenario", "controller_a", "controller_b",
// "status_a", "status_b", "metrics": {metric: {"joint_1": {"a","b","diff"}, ...}}}]}.
// "a"/"b" carry "label" (default the file) and, for a study with a tuning
// block, its "tuning_cost"; each metric entry has "relative" = (b − a)/|a|.
nlohmann::json CompareStudies(const Study& a, const Study& b, const ComparedRuns& runs,
                              const std::string& label_a = "", const std::string& label_b = "");
// Fills empty labels with the file names, or the shortest distinct path ends
// where the names are the same.
void DefaultCompareLabels(const std::string& file_a, const std::string& file_b, std::string* label_a,
                          std::string* label_b);
// Per matched run: <scenario>__<controller>_q1/_q2 (with the reference),
// _e1/_e2 (tracking references), _tau1/_tau2 (with the limits) of both sides.
std::vector<Figure> ComparisonFigures(const Study& a, const Study& b, const RunRecord& run_a, const RunRecord& run_b,
                                      const std::string& csv_a, const std::string& csv_b,
                                      const nlohmann::json& comparison);
std::string CompareTable(const nlohmann::json& comparison);
std::vector<std::string> WriteComparison(const Study& a, const Study& b, const ComparedRuns& runs,
                                         const nlohmann::json& comparison, const std::string& dir,
                                         std::string* warnings);

}  // namespace scaratune
