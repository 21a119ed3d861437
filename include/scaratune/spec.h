// Study files (JSON, version 1) ⇄ plain structs with every default resolved.
// Only this layer knows JSON field names. Input errors throw SpecError, whose
// message names the file, the JSON pointer of the field, the value found and
// what was expected; unknown keys are errors.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/metrics.h"
#include "scaratune/simulator.h"

namespace scaratune {

class SpecError : public std::runtime_error {
 public:
  SpecError(const std::string& file, const std::string& pointer, const std::string& message);
  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }

 private:
  std::string file_;
  std::string pointer_;
};

struct ControllerSpec {
  std::string name;
  ControllerParams<double> params;
};

struct Study {
  int version = 1;
  std::string name;
  std::string file;  // where it was read from ("" if built in memory)
  PlantOptions plant;
  ModelType controller_model = ModelType::kPaper;
  SimulationOptions simulation;
  MetricsOptions metrics;
  std::vector<ScenarioOptions> scenarios;
  std::vector<ControllerSpec> controllers;
  nlohmann::json source;  // the document as read
};

// Reads and validates a study file.
Study LoadStudy(const std::string& path);
// Validates a parsed document; `file` is used in messages only.
Study ParseStudy(const nlohmann::json& document, const std::string& file);

// JSON of results, beside the structs they come from.
nlohmann::json ToJson(const JointMetrics& m);
nlohmann::json ToJson(const RunMetrics& m);
nlohmann::json ToJson(const SolverStats& s);
nlohmann::json ToJson(const ControllerSpec& c);

}  // namespace scaratune
