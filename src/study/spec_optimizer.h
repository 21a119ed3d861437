// The reader of the pagmo optimizer block (`"library": "pagmo"`), internal to
// the library: spec.cc calls it for tuning.optimizer and, once the whole study
// is read, CheckPagmoStudy for the rules that need the pareto block too.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/json_reader.h"
#include "scaratune/study/spec.h"

namespace scaratune {

// The pagmo method of a pareto block ("nsga2", "moead", "nspso") if `doc`
// has one, else "": the algorithm of tuning.optimizer when it names none.
std::string PagmoParetoMethod(const nlohmann::json& doc);

// Reads `j` (at pointer `p`) into `o`; `default_algorithm` is used when the
// block names none ("" = sade).
void ReadPagmoOptimizer(const JsonReader& r, const nlohmann::json& j, const std::string& p,
                        const std::string& default_algorithm, PagmoOptions* o);

// Rules across blocks (PagmoStudyRules, study_rules.h): a single-objective
// algorithm for tune, the pareto method's algorithm for pareto. pagmo's own
// checks of the options on the study's dimension, objectives and constraints
// are the backend's (search/study_check.h).
void CheckPagmoStudy(const JsonReader& r, const nlohmann::json& doc, const Study& study);

}  // namespace scaratune
