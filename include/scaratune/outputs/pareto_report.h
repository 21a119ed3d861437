// Files of a Pareto study: pareto.json, front.csv, front.png, front/<i>.json.
#pragma once

#include <string>
#include <vector>

#include "scaratune/outputs/tuning_report.h"
#include "scaratune/search/pareto.h"

namespace scaratune {

// The pareto.json document.
nlohmann::json ParetoResultJson(const Study& study, const ParetoResult& result);

std::vector<std::string> WriteParetoOutputs(const Study& study, const ParetoResult& result, const std::string& dir,
                                            std::string* warnings);
std::string ParetoTable(const Study& study, const ParetoResult& result);

}  // namespace scaratune
