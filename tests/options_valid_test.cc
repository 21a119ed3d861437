// Every options struct checks itself (IsValid), the library's entry points
// call it, and the study reader reports the same rule at the field's pointer.
// Each case plants one bad value twice: through the C++ API (the struct's
// IsValid and Study::IsValid refuse it, naming the field; the entry point
// that takes it throws) and through the study file (ParseStudy throws a
// SpecError at the field's pointer), and the two messages must be the same.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/robustness.h"
#include "scaratune/search/pareto.h"
#include "scaratune/search/tuner.h"
#include "scaratune/simulation/simulator.h"
#include "scaratune/study/spec.h"
#include "scaratune/uncertainty/uncertainty.h"

namespace scaratune {
namespace options_valid_test {

using nlohmann::json;

const char* const kFile = "options.json";

// A study with every block: a sampled step with a disturbance, torque limit,
// sensor and plant override, a cosine tracking scenario, an uncertain plant
// and an NLopt tuning block with a robust term, a constraint and a local optimizer.
json NloptStudy() {
  return json::parse(R"({
    "name": "options_valid",
    "plant": {"viscous_friction": [0.1, 0.1]},
    "simulation": {"duration": 0.5, "output_step": 0.01},
    "metrics": {"settling_band": 0.02},
    "scenarios": [
      {"name": "step", "reference": {"type": "step", "target": [1, 1]},
       "disturbances": [{"joint": 1, "start": 0.2, "end": 0.3, "torque": 1.0}],
       "torque_limit": [50.0, 50.0], "sample_time": 0.001,
       "sensor": {"noise_std": [1e-5, 1e-5]}, "plant": {"inertia_scale": 1.05}},
      {"name": "track", "reference": {"type": "cosine", "omega": 3.0}}
    ],
    "controllers": [{"name": "hybrid", "type": "hybrid"}],
    "uncertainty": {"samples": 4, "parameters": [
      {"path": "/plant/inertia_scale", "distribution": "uniform", "min": 0.9, "max": 1.1}]},
    "tuning": {
      "parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1.0, "scale": "log"},
                     {"path": "/controllers/0/backstepping/k1/0", "lower": 10.0, "upper": 5000.0}],
      "objective": [{"metric": "iae", "scenario": "step", "scale": 1.0},
                    {"metric": "iae", "scenario": "step", "over": "uncertainty", "statistic": "quantile", "q": 0.9}],
      "constraints": [{"metric": "peak_torque", "scenario": "step", "max": 100.0}],
      "optimizer": {"library": "nlopt", "algorithm": "GN_MLSL_LDS", "max_evaluations": 10,
                    "local": {"algorithm": "LN_BOBYQA", "max_evaluations": 5}},
      "failure_cost": 1000.0
    }
  })");
}

json CeresStudy() {
  json doc = NloptStudy();
  doc.erase("uncertainty");
  doc["tuning"] = json::parse(R"({
    "parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1.0}],
    "objective": [{"metric": "ise", "scenario": "track"}],
    "optimizer": {"library": "ceres", "max_iterations": 5, "scenario": "track", "torque_weight": 0.1}
  })");
  return doc;
}

json PagmoStudy() {
  json doc = CeresStudy();
  doc["tuning"]["optimizer"] = {{"library", "pagmo"}, {"algorithm", "sade"}, {"population", 12}, {"generations", 2}};
  return doc;
}

json ParetoStudy() {
  json doc = CeresStudy();
  doc["tuning"].erase("objective");
  doc["tuning"]["optimizer"] = {{"library", "nlopt"}, {"algorithm", "LN_BOBYQA"}, {"max_evaluations", 4}};
  doc["pareto"] = json::parse(R"({"objectives": [{"metric": "iae", "scenario": "step"},
                                                 {"metric": "peak_torque", "scenario": "step"}], "points": 4})");
  return doc;
}

// The entry point a case's study goes to (besides CheckStudy, through the Evaluator).
enum class Entry { kEvaluator, kSimulate, kTune, kPareto, kRobustness };

// A struct's own IsValid on the planted study.
using OwnCheck = std::function<bool(const Study&, std::string*, std::string*)>;

struct Case {
  const char* name;
  json (*base)();
  std::string at;     // where the file gets `value`
  json value;         // the bad value, as the C++ API holds it
  std::function<void(Study*)> plant;  // the same through the C++ API
  std::string pointer;  // where the rule is broken ("" = `at`)
  OwnCheck own;         // the struct's IsValid (null: a rule across blocks, Study::IsValid's)
  std::string own_field;
  Entry entry = Entry::kEvaluator;
  std::size_t scenario = 0;  // for Entry::kSimulate
};

// In gtest's messages, a case by its name.
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

template <typename Get>
OwnCheck Own(Get get) {
  return [get](const Study& s, std::string* error, std::string* field) { return get(s).IsValid(error, field); };
}

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<Case> Cases() {
  std::vector<Case> cases;
  const auto add = [&](Case c) { cases.push_back(std::move(c)); };
  // model/
  add({"ReferenceOmega", NloptStudy, "/scenarios/1/reference/omega", -2.0,
       [](Study* s) { s->scenarios[1].reference.omega = -2.0; }, "",
       Own([](const Study& s) -> const ReferenceOptions& { return s.scenarios[1].reference; }), "omega", Entry::kSimulate, 1});
  add({"PlantCoulombVelocity", NloptStudy, "/plant/coulomb_velocity", -0.5,
       [](Study* s) {
         s->plant.coulomb_velocity = -0.5;
         for (ScenarioOptions& sc : s->scenarios) sc.plant.coulomb_velocity = -0.5;
       },
       "", Own([](const Study& s) -> const PlantOptions& { return s.plant; }), "coulomb_velocity", Entry::kSimulate, 1});
  add({"ActuatorSampleTime", NloptStudy, "/scenarios/0/sample_time", -0.25,
       [](Study* s) { s->scenarios[0].actuator.sample_time = -0.25; }, "",
       Own([](const Study& s) -> const ActuatorOptions& { return s.scenarios[0].actuator; }), "sample_time",
       Entry::kSimulate, 0});
  add({"SensorNoise", NloptStudy, "/scenarios/0/sensor/noise_std/1", -0.5,
       [](Study* s) { s->scenarios[0].sensor->noise_std[1] = -0.5; }, "",
       Own([](const Study& s) -> const SensorOptions& { return *s.scenarios[0].sensor; }), "noise_std/1",
       Entry::kSimulate, 0});
  // simulation/
  add({"DisturbanceEnd", NloptStudy, "/scenarios/0/disturbances/0/end", 0.1,
       [](Study* s) { s->scenarios[0].disturbances[0].end = 0.1; }, "",
       Own([](const Study& s) -> const Disturbance& { return s.scenarios[0].disturbances[0]; }), "end",
       Entry::kSimulate, 0});
  add({"ScenarioSensorWithoutSampleTime", NloptStudy, "/scenarios/0/sample_time", nullptr,
       [](Study* s) { s->scenarios[0].actuator.sample_time.reset(); }, "/scenarios/0/sensor",
       Own([](const Study& s) -> const ScenarioOptions& { return s.scenarios[0]; }), "sensor", Entry::kSimulate, 0});
  add({"IntegratorRtol", NloptStudy, "/simulation/rtol", 2.0, [](Study* s) { s->simulation.integrator.rtol = 2.0; }, "",
       Own([](const Study& s) -> const IntegratorOptions& { return s.simulation.integrator; }), "rtol",
       Entry::kSimulate, 1});
  add({"SimulationOutputStep", NloptStudy, "/simulation/output_step", 5.0,
       [](Study* s) { s->simulation.output_step = 5.0; }, "",
       Own([](const Study& s) -> const SimulationOptions& { return s.simulation; }), "output_step", Entry::kSimulate, 1});
  // metrics/
  add({"MetricsSettlingBand", NloptStudy, "/metrics/settling_band", 1.5, [](Study* s) { s->metrics.settling_band = 1.5; },
       "", Own([](const Study& s) -> const MetricsOptions& { return s.metrics; }), "settling_band"});
  add({"MetricsTorqueReversalBand", NloptStudy, "/metrics/torque_reversal_band", 1.0,
       [](Study* s) { s->metrics.torque_reversal_band = 1.0; }, "",
       Own([](const Study& s) -> const MetricsOptions& { return s.metrics; }), "torque_reversal_band"});
  // study/: tuning
  add({"ParameterBounds", NloptStudy, "/tuning/parameters/1/upper", 5.0,
       [](Study* s) { s->tuning->parameters[1].upper = 5.0; }, "",
       Own([](const Study& s) -> const ParameterOptions& { return s.tuning->parameters[1]; }), "upper", Entry::kTune});
  add({"ParameterLogLower", NloptStudy, "/tuning/parameters/0/lower", -0.5,
       [](Study* s) { s->tuning->parameters[0].lower = -0.5; }, "",
       Own([](const Study& s) -> const ParameterOptions& { return s.tuning->parameters[0]; }), "lower"});
  add({"TermScale", NloptStudy, "/tuning/objective/0/scale", -2.0, [](Study* s) { s->tuning->objective[0].scale = -2.0; },
       "", Own([](const Study& s) -> const MetricTerm& { return s.tuning->objective[0]; }), "scale"});
  add({"TermQuantileLevel", NloptStudy, "/tuning/objective/1/q", 1.5, [](Study* s) { s->tuning->objective[1].q = 1.5; },
       "", Own([](const Study& s) -> const MetricTerm& { return s.tuning->objective[1]; }), "q"});
  add({"TermMetricName", NloptStudy, "/tuning/objective/0/metric", "bogus",
       [](Study* s) { s->tuning->objective[0].metric = "bogus"; }, "",
       Own([](const Study& s) -> const MetricTerm& { return s.tuning->objective[0]; }), "metric"});
  add({"ConstraintMinAboveMax", NloptStudy, "/tuning/constraints/0/min", 200.0,
       [](Study* s) { s->tuning->constraints[0].min = 200.0; }, "",
       Own([](const Study& s) -> const MetricTerm& { return s.tuning->constraints[0]; }), "min"});
  add({"TuningFailureCost", NloptStudy, "/tuning/failure_cost", -1.0, [](Study* s) { s->tuning->failure_cost = -1.0; }, "",
       Own([](const Study& s) -> const TuningOptions& { return *s.tuning; }), "failure_cost", Entry::kTune});
  add({"TuningParameterTwice", NloptStudy, "/tuning/parameters/1",
       json{{"path", "/controllers/0/T_C"}, {"lower", 0.01}, {"upper", 1.0}, {"scale", "log"}},
       [](Study* s) { s->tuning->parameters[1] = s->tuning->parameters[0]; }, "/tuning/parameters/1/path",
       Own([](const Study& s) -> const TuningOptions& { return *s.tuning; }), "parameters/1/path"});
  add({"NloptLocalBudget", NloptStudy, "/tuning/optimizer/local/max_evaluations", 0,
       [](Study* s) { s->tuning->optimizer.local->max_evaluations = 0; }, "",
       Own([](const Study& s) -> const NloptLocalOptions& { return *s.tuning->optimizer.local; }), "max_evaluations"});
  add({"NloptRestarts", NloptStudy, "/tuning/optimizer/restarts", 2000, [](Study* s) { s->tuning->optimizer.restarts = 2000; },
       "", Own([](const Study& s) -> const OptimizerOptions& { return s.tuning->optimizer; }), "restarts", Entry::kTune});
  add({"CeresTorqueWeight", CeresStudy, "/tuning/optimizer/torque_weight", -1.5,
       [](Study* s) { s->tuning->optimizer.torque_weight = -1.5; }, "",
       Own([](const Study& s) -> const OptimizerOptions& { return s.tuning->optimizer; }), "torque_weight", Entry::kTune});
  add({"PagmoPopulation", PagmoStudy, "/tuning/optimizer/population", 5, [](Study* s) { s->tuning->optimizer.pagmo.population = 5; },
       "", Own([](const Study& s) -> const PagmoOptions& { return s.tuning->optimizer.pagmo; }), "population", Entry::kTune});
  add({"PagmoOptionRange", PagmoStudy, "/tuning/optimizer/variant_adptv", 3.5,
       [](Study* s) { s->tuning->optimizer.pagmo.options.push_back({"variant_adptv", 3.5}); }, "",
       Own([](const Study& s) -> const PagmoOptions& { return s.tuning->optimizer.pagmo; }), "variant_adptv"});
  add({"ParetoPoints", ParetoStudy, "/pareto/points", 1, [](Study* s) { s->pareto->points = 1; }, "",
       Own([](const Study& s) -> const ParetoOptions& { return *s.pareto; }), "points", Entry::kPareto});
  // study/: uncertainty
  add({"UncertainUniform", NloptStudy, "/uncertainty/parameters/0/max", 0.5,
       [](Study* s) { s->uncertainty->parameters[0].b = 0.5; }, "",
       Own([](const Study& s) -> const UncertainParameter& { return s.uncertainty->parameters[0]; }), "max",
       Entry::kRobustness});
  add({"UncertaintySamples", NloptStudy, "/uncertainty/samples", 0, [](Study* s) { s->uncertainty->samples = 0; }, "",
       Own([](const Study& s) -> const UncertaintyOptions& { return *s.uncertainty; }), "samples", Entry::kRobustness});
  // Rules across blocks (Study::IsValid's).
  add({"DisturbanceAfterTheRun", NloptStudy, "/scenarios/0/disturbances/0", json{{"joint", 1}, {"start", 0.75}, {"torque", 1.0}},
       [](Study* s) {
         s->scenarios[0].disturbances[0].start = 0.75;
         s->scenarios[0].disturbances[0].end.reset();
       },
       "/scenarios/0/disturbances/0/start", nullptr, ""});
  add({"DuplicateScenarioName", NloptStudy, "/scenarios/1/name", "step", [](Study* s) { s->scenarios[1].name = "step"; }, "",
       nullptr, ""});
  add({"ParameterPathNowhere", NloptStudy, "/tuning/parameters/1/path", "/controllers/0/backstepping/k9/0",
       [](Study* s) { s->tuning->parameters[1].path = "/controllers/0/backstepping/k9/0"; }, "", nullptr, ""});
  add({"TermOverNoUncertainty", NloptStudy, "/uncertainty", nullptr, [](Study* s) { s->uncertainty.reset(); },
       "/tuning/objective/1/over", nullptr, ""});
  // The metric table's step-only and disturbance-only flags (metrics.h).
  add({"TermStepMetricOnTracking", NloptStudy, "/tuning/objective/0",
       json{{"metric", "settling_time"}, {"scenario", "track"}, {"scale", 1.0}},
       [](Study* s) {
         s->tuning->objective[0].metric = "settling_time";
         s->tuning->objective[0].scenarios = {1};
         s->tuning->objective[0].penalty = 2.0 * s->simulation.duration;  // a time's default
       },
       "/tuning/objective/0/metric", nullptr, ""});
  add({"TermDisturbanceMetricWithoutOne", NloptStudy, "/tuning/objective/0",
       json{{"metric", "peak_deviation"}, {"scenario", "track"}, {"scale", 1.0}},
       [](Study* s) {
         s->tuning->objective[0].metric = "peak_deviation";
         s->tuning->objective[0].scenarios = {1};
       },
       "/tuning/objective/0/metric", nullptr, ""});
  add({"CeresConstraints", CeresStudy, "/tuning/constraints", json::array({{{"metric", "iae"}, {"scenario", "track"}, {"max", 1.0}}}),
       [](Study* s) {
         MetricTerm c = s->tuning->objective[0];
         c.metric = "iae";
         c.max = 1.0;
         s->tuning->constraints.push_back(c);
       },
       "", nullptr, "", Entry::kTune});
  add({"PagmoMultiObjectiveForTune", PagmoStudy, "/tuning/optimizer/algorithm", "nsga2",
       [](Study* s) { s->tuning->optimizer.pagmo.algorithm = PagmoAlgorithm::kNsga2; }, "", nullptr, "", Entry::kTune});
  add({"ParetoMethodLibrary", ParetoStudy, "/pareto/method", "nsga2", [](Study* s) { s->pareto->method = ParetoMethod::kNsga2; },
       "/tuning/optimizer/library", nullptr, "", Entry::kPareto});
  return cases;
}

// "<field>: <rule>" (or "<field> ...", a rule that starts with its field) → the rule.
std::string RuleOf(const std::string& error, const std::string& field) {
  const std::string prefix = field + ": ";
  return error.rfind(prefix, 0) == 0 ? error.substr(prefix.size()) : error;
}

class OptionsValid : public ::testing::TestWithParam<Case> {};

TEST_P(OptionsValid, CxxApiAndReaderGiveTheSameRuleAtTheField) {
  const Case& c = GetParam();
  const std::string pointer = c.pointer.empty() ? c.at : c.pointer;
  const Study good = ParseStudy(c.base(), kFile);
  std::string error, field;
  ASSERT_TRUE(good.IsValid(&error, &field)) << field << ": " << error;

  // Through the C++ API.
  Study bad = good;
  c.plant(&bad);
  if (c.own) {
    std::string own_error, own_field;
    EXPECT_FALSE(c.own(bad, &own_error, &own_field)) << "the struct's IsValid takes the bad value";
    EXPECT_EQ(own_field, c.own_field);
    EXPECT_EQ(own_error.rfind(own_field, 0), 0u) << "the message does not start with the field: " << own_error;
    std::string only_error;
    EXPECT_FALSE(c.own(bad, &only_error, nullptr));
    EXPECT_EQ(only_error, own_error) << "IsValid(error) and IsValid(error, field) differ";
  }
  ASSERT_FALSE(bad.IsValid(&error, &field)) << "Study::IsValid takes the bad value";
  EXPECT_EQ("/" + field, pointer) << error;
  EXPECT_EQ(error.rfind(field, 0), 0u) << "the message does not start with the field: " << error;
  const std::string rule = RuleOf(error, field);
  if (c.own) {
    std::string own_error, own_field;
    c.own(bad, &own_error, &own_field);
    EXPECT_EQ(RuleOf(own_error, own_field), rule) << "the study does not report the struct's rule";
  }
  const std::string message = std::string(kFile) + ": " + pointer + ": " + rule;
  try {
    CheckStudy(bad);
    ADD_FAILURE() << "CheckStudy takes the bad value";
  } catch (const SpecError& e) {
    EXPECT_EQ(e.pointer(), pointer);
    EXPECT_EQ(e.what(), message);
  }

  // The entry point that takes it refuses it with the same message.
  const auto expect_spec_error = [&](const std::function<void()>& call, const char* what) {
    try {
      call();
      ADD_FAILURE() << what << " takes the bad value";
    } catch (const SpecError& e) {
      EXPECT_EQ(e.what(), message) << what;
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << " threw a non-SpecError: " << e.what();
    }
  };
  expect_spec_error([&] { Evaluator evaluator(bad); }, "Evaluator");
  switch (c.entry) {
    case Entry::kSimulate:
      try {
        Simulate<double>(bad.controller_model, bad.controllers[0].params, bad.scenarios[c.scenario], bad.simulation);
        // A study's rule (a disturbance after the run) is no simulation's.
        if (c.own) ADD_FAILURE() << "Simulate takes the bad value";
      } catch (const std::invalid_argument& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(rule), std::string::npos) << what;
        EXPECT_NE(what.find(c.own_field), std::string::npos) << what;
      }
      break;
    case Entry::kTune:
      expect_spec_error([&] { Tune(bad); }, "Tune");
      break;
    case Entry::kPareto:
      expect_spec_error([&] { RunPareto(bad); }, "RunPareto");
      break;
    case Entry::kRobustness: {
      Study sampled = good;  // a valid sample set; the study's rules are checked on entry
      expect_spec_error([&] { RunRobustness(bad, SampleSet(sampled), RobustnessOptions()); }, "RunRobustness");
      break;
    }
    case Entry::kEvaluator:
      break;
  }

  // Through the study file.
  json doc = c.base();
  doc[json::json_pointer(c.at)] = c.value;
  try {
    ParseStudy(doc, kFile);
    ADD_FAILURE() << "the reader takes " << c.at << " = " << c.value.dump();
  } catch (const SpecError& e) {
    EXPECT_EQ(e.pointer(), pointer);
    EXPECT_EQ(e.what(), message) << "the reader and IsValid disagree";
  }
}

INSTANTIATE_TEST_SUITE_P(EveryStruct, OptionsValid, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

// What no study file can hold: non-finite numbers and values outside a
// field's type, planted in C++ only.
TEST(OptionsValidCxx, NonFiniteValuesAreRefusedByName) {
  const Study good = ParseStudy(NloptStudy(), kFile);
  const auto expect_fault = [&](const std::function<void(Study*)>& plant, const std::string& field) {
    Study bad = good;
    plant(&bad);
    std::string error, at;
    EXPECT_FALSE(bad.IsValid(&error, &at)) << field;
    EXPECT_EQ(at, field) << error;
    EXPECT_EQ(error.rfind(field, 0), 0u) << error;
  };
  expect_fault([](Study* s) { s->scenarios[0].initial_state[2] = kNaN; }, "scenarios/0/initial_state/2");
  expect_fault([](Study* s) { s->scenarios[1].reference.amplitude[0] = kNaN; }, "scenarios/1/reference/amplitude/0");
  expect_fault([](Study* s) { s->scenarios[0].disturbances[0].joint = 2; }, "scenarios/0/disturbances/0/joint");
  expect_fault([](Study* s) { s->scenarios[0].sensor->seed = 1ULL << 40; }, "scenarios/0/sensor/seed");
  expect_fault([](Study* s) { s->tuning->objective[0].scenarios.clear(); }, "tuning/objective/0/scenario");
  expect_fault([](Study* s) { s->tuning->objective[0].scenarios = {7}; }, "tuning/objective/0/scenario");
  expect_fault([](Study* s) { s->tuning->constraints[0].max.reset(); }, "tuning/constraints/0");
  expect_fault([](Study* s) { s->tuning->optimizer.max_time_s = -1.0; }, "tuning/optimizer/max_time");
  expect_fault([](Study* s) { s->tuning->optimizer.seed = 1ULL << 33; }, "tuning/optimizer/seed");
  expect_fault([](Study* s) { s->uncertainty->parameters[0].lower = kNaN; }, "uncertainty/parameters/0/lower");
  expect_fault([](Study* s) { s->name = "a b"; }, "name");
  // The value is shown as what it is, not as JSON's null.
  Study bad = good;
  bad.simulation.duration = kNaN;
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_EQ(error, "simulation/duration: expected a positive number, got nan");
  bad.simulation.duration = -std::numeric_limits<double>::infinity();
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_EQ(error, "simulation/duration: expected a positive number, got -inf");
}

// The reader shows a rule's value as the file gives it ("got -1" of an integer
// literal, where IsValid on the struct shows the double it holds, "got -1.0").
TEST(OptionsValidCxx, ReaderShowsTheValueAsWritten) {
  // torque_limit 0: one number for both joints, so the pointer is the number's, not "/torque_limit/0".
  for (const auto& [pointer, value, message] :
       {std::tuple<std::string, json, std::string>{"/simulation/duration", -1, "expected a positive number, got -1"},
        {"/scenarios/0/torque_limit", 0, "torque_limit must be positive and finite, got 0"},
        {"/tuning/optimizer/max_time", 0, "expected a positive number, got 0"}}) {
    json bad = NloptStudy();
    bad[json::json_pointer(pointer)] = value;
    try {
      ParseStudy(bad, kFile);
      ADD_FAILURE() << "the reader takes " << pointer;
    } catch (const SpecError& e) {
      EXPECT_EQ(e.what(), std::string(kFile) + ": " + pointer + ": " + message);
    }
  }
  SimulationOptions simulation;
  simulation.duration = -1;
  std::string error;
  EXPECT_FALSE(simulation.IsValid(&error));
  EXPECT_EQ(error, "duration: expected a positive number, got -1.0");
}

TEST(OptionsValidCxx, RobustnessOptionsAreCheckedOnEntry) {
  const Study study = ParseStudy(NloptStudy(), kFile);
  RobustnessOptions options;
  std::string error, field;
  EXPECT_TRUE(options.IsValid(&error, &field));
  options.threads = -1;
  EXPECT_FALSE(options.IsValid(&error, &field));
  EXPECT_EQ(field, "threads");
  EXPECT_EQ(error, "threads must be >= 0 (0: all cores), got -1");
  try {
    RunRobustness(study, SampleSet(study), options);
    ADD_FAILURE() << "RunRobustness takes threads = -1";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "RunRobustness: robustness options: " + error);
  }
}

// Every study the reader accepts keeps every rule of the library: the shipped
// studies and the bases above.
TEST(OptionsValidCxx, ReadStudiesAreValid) {
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(std::string(SCARATUNE_SOURCE_DIR) + "/studies")) {
    if (entry.path().extension() == ".json") files.push_back(entry.path().string());
  }
  ASSERT_GT(files.size(), 15u);
  for (const std::string& file : files) {
    const Study study = LoadStudy(file);
    std::string error, field;
    EXPECT_TRUE(study.IsValid(&error, &field)) << file << ": /" << field << ": " << error;
  }
  for (json (*base)() : {NloptStudy, CeresStudy, PagmoStudy, ParetoStudy}) {
    std::string error, field;
    EXPECT_TRUE(ParseStudy(base(), kFile).IsValid(&error, &field)) << field << ": " << error;
  }
}

}  // namespace options_valid_test
}  // namespace scaratune
