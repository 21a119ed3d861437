// Study files (JSON, version 1) ⇄ plain structs with every default resolved.
// Only this layer knows JSON field names. Input errors throw SpecError, whose
// message names the file, the JSON pointer of the field, the value found and
// what was expected; unknown keys are errors.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/core/spec_error.h"
#include "scaratune/metrics/metrics.h"
#include "scaratune/simulation/simulator.h"
#include "scaratune/study/identification_options.h"
#include "scaratune/study/tuning_options.h"
#include "scaratune/study/uncertainty_options.h"

namespace scaratune {

struct ControllerSpec {
  std::string name;
  ControllerParams<double> params;
};

// The "log" block: `simulate` writes one identification log per run
// (outputs/identification_log.h), the file `identify` reads.
struct LogOptions {
  double rate = 1000.0;  // Hz, log samples per second
  bool dq = true;        // write dq1..dqn (the sensor's velocity reading)

  // rate finite and positive; *field "rate" (*error as ActuatorOptions::IsValid's).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

struct Study {
  int version = 1;
  std::string name;
  std::string file;  // where it was read from ("" if built in memory)
  PlantOptions plant;
  ControllerModel controller_model;  // the hand-coded model or a robot; default: the plant's
  SimulationOptions simulation;
  MetricsOptions metrics;
  std::vector<ScenarioOptions> scenarios;
  std::vector<ControllerSpec> controllers;
  std::optional<TuningOptions> tuning;
  std::optional<ParetoOptions> pareto;  // needs `tuning` for parameters and optimizer
  std::optional<UncertaintyOptions> uncertainty;
  std::optional<LogOptions> log;  // simulate writes identification logs
  std::optional<IdentificationOptions> identification;  // what identify fits
  nlohmann::json source;  // the document as read

  // Every rule of every block, as the study reader applies them: each
  // options struct's IsValid at its block ("scenarios/1/sensor/noise_std/0",
  // "tuning/optimizer/population") and the rules across blocks (parameter
  // paths into the study, the scenarios a term needs, the library a pareto
  // method needs, names usable in file names and unique, ...). *field is the
  // JSON pointer of the field without its leading '/'; *error "<field>:
  // <rule>" in the reader's words. Controller gains are the reader's
  // (ParseController) and the optimizer libraries' verdicts CheckSearch's
  // (search/study_check.h). A study ParseStudy returns keeps them all.
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

// Throws SpecError(study.file, "/<field>", rule) unless study.IsValid: the
// check on entry of the library's functions that take a study (Evaluator,
// Tune, RunPareto, RunRobustness), so that a study built or changed in code
// gets the message the reader gives at that pointer.
void CheckStudy(const Study& study);

// The study with every default written out, in the layout of the input
// (scenario plant overrides stay partial), without "tuning", "pareto" and
// "uncertainty": tuning and uncertain
// parameters are JSON pointers into this document.
nlohmann::json ResolvedJson(const Study& study);
// ResolvedJson with the "tuning", "pareto" and "uncertainty" blocks as the
// study file gives them: what `scaratune resolve` prints, a file that reads
// back as the same study.
nlohmann::json ResolvedDocument(const Study& study);
// `document`, a study document read from `study_file` (its source, a resolved
// document, a tuning result's spec), as it is to be written to `new_file`:
// the paths a study gives relative to its own file ("robot" of the plant, of
// each scenario's plant and of an object "controller_model"; "data" and
// "robot" of "identification"), when relative, rewritten to name the same
// files from new_file's folder (PathFrom, core/files.h). tune's best_spec.json and
// pareto's front/<i>.json, which live in the results folder.
nlohmann::json RelocatedDocument(const nlohmann::json& document, const std::string& study_file,
                                 const std::string& new_file);

// Index of a scenario / controller by name, or -1.
int ScenarioIndex(const Study& study, const std::string& name);
int ControllerIndex(const Study& study, const std::string& name);

// Reads and validates a study file.
Study LoadStudy(const std::string& path);
// Reads controller `index` of a study document by the rules of ParseStudy
// (errors at "/controllers/<index>/..."): a tuning candidate that changes
// only controller gains needs no other field read again.
ControllerSpec ParseController(const nlohmann::json& controller, std::size_t index, const std::string& file);
// Validates a parsed document; `file` is used in messages only.
Study ParseStudy(const nlohmann::json& document, const std::string& file);

// The study name used when the file has no "name": the file's stem with every
// character outside A-Za-z0-9_-. replaced by '_' (no "__", no leading '.', at
// most 64 characters), or "study" if nothing is left.
std::string NameFromFileStem(const std::string& file);

// JSON of results, beside the structs they come from.
nlohmann::json ToJson(const JointMetrics& m);
nlohmann::json ToJson(const RunMetrics& m);
nlohmann::json ToJson(const SolverStats& s);
nlohmann::json ToJson(const ControllerSpec& c);
// The "uncertainty" block as ParseStudy reads it back.
nlohmann::json ToJson(const UncertaintyOptions& u);

}  // namespace scaratune

namespace scaratune {

// Sets the controller gain addressed by `relative` (a JSON pointer below
// "/controllers/<i>", e.g. "/pch/KP/0", "/k1/1", "/T_C") to `value`. Returns
// false if the pointer does not name a differentiable gain of this type.
template <typename T>
bool SetControllerGain(const std::string& relative, const T& value, ControllerParams<T>* c) {
  const auto index = [&](const std::string& prefix, int size, int* i) {
    if (relative.size() != prefix.size() + 2 || relative.compare(0, prefix.size(), prefix) != 0 ||
        relative[prefix.size()] != '/') {
      return false;
    }
    *i = relative.back() - '0';
    return *i >= 0 && *i < size;
  };
  int i = 0;
  const bool hybrid = c->type == ControllerType::kHybrid;
  const std::string bs = hybrid ? "/backstepping" : "";
  const std::string pch = hybrid ? "/pch" : "";
  if (c->type != ControllerType::kPch) {
    if (index(bs + "/k1", 2, &i)) return c->backstepping.k1(i) = value, true;
    if (index(bs + "/k2", 2, &i)) return c->backstepping.k2(i) = value, true;
  }
  if (c->type != ControllerType::kBackstepping) {
    if (index(pch + "/KP", 2, &i)) return c->pch.KP(i) = value, true;
    if (index(pch + "/KD", 2, &i)) return c->pch.KD(i) = value, true;
    if (index(pch + "/a", 3, &i)) return c->pch.a(i) = value, true;
  }
  if (hybrid && relative == "/T_C") return c->T_C = value, true;
  return false;
}

// A pointer "/controllers/<i><relative>" split into i and the pointer below
// the controller (e.g. "/pch/KP/0"); nullopt if it names no controller of
// `controllers` (a malformed index, or one out of range).
inline std::optional<std::pair<std::size_t, std::string>> ControllerPointer(const std::string& path,
                                                                       std::size_t controllers) {
  const std::string prefix = "/controllers/";
  const std::size_t slash = path.find('/', prefix.size());
  if (path.rfind(prefix, 0) != 0 || slash == std::string::npos) return std::nullopt;
  const std::string digits = path.substr(prefix.size(), slash - prefix.size());
  if (digits.empty() || digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  const std::size_t index = std::stoul(digits);
  if (index >= controllers) return std::nullopt;
  return std::make_pair(index, path.substr(slash));
}

}  // namespace scaratune
