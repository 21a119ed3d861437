// What `scaratune identify` writes and prints: identification.json
// (schema/identification.schema.json, docs/reference/output-files.md) and a
// console table of the base parameters.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "scaratune/identification/identify.h"
#include "scaratune/study/spec.h"

namespace scaratune {

// The whole identification.json document.
nlohmann::json IdentificationReportJson(const Study& study, const IdentificationResult& result);

// Writes DIR/identification.json (created with its parents, the file
// written to a temporary name and renamed). Returns its path.
std::string WriteIdentificationOutputs(const Study& study, const IdentificationResult& result, const std::string& dir);

// One line per base parameter (estimate, standard error, relative error,
// combination), then the condition number, residual RMS and the warnings.
std::string IdentificationTable(const IdentificationResult& result);

}  // namespace scaratune
