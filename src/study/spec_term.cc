#include "core/json_reader.h"
#include "study/spec_blocks.h"

#include <set>

namespace scaratune {

using nlohmann::json;

namespace {

// A time (in s) takes the default penalty 2·duration where it is null (never settles, never recovers).
bool IsTimeMetric(const std::string& m) {
  const MetricField<double>* field = FindMetric(m);
  return field && std::string(field->unit) == "s";
}

}  // namespace

std::vector<std::size_t> ReadScenarioSelection(const JsonReader& r, const json& j, const std::string& p,
                                               const Study& study) {
  std::vector<std::size_t> out;
  if (j.is_string() && j.get<std::string>() == "all") {
    for (std::size_t i = 0; i < study.scenarios.size(); ++i) out.push_back(i);
    return out;
  }
  const auto one = [&](const json& v, const std::string& q) {
    if (!v.is_string()) r.Expected(q, v, "a scenario name");
    const int i = ScenarioIndex(study, v.get<std::string>());
    if (i < 0) r.Expected(q, v, "the name of a scenario of this study");
    out.push_back(static_cast<std::size_t>(i));
  };
  if (j.is_array()) {
    if (j.empty()) r.Expected(p, j, "a scenario name, a non-empty list of names, or \"all\"");
    for (std::size_t i = 0; i < j.size(); ++i) one(j[i], p + "/" + std::to_string(i));
  } else {
    one(j, p);
  }
  return out;
}

namespace {

// "over", "statistic" and "q" (tuning_options.h): which of them a term may
// give; their values' rules are MetricTerm::IsValid's.
void ReadStatistic(const JsonReader& r, const json& j, const std::string& p, MetricTerm* t) {
  if (JsonReader::Has(j, "over")) {
    const json& over = j["over"];
    if (!over.is_string() || over.get<std::string>() != "uncertainty") r.Expected(p + "/over", over, "\"uncertainty\"");
    t->over_uncertainty = true;
  }
  if (JsonReader::Has(j, "statistic")) {
    if (!t->over_uncertainty) r.Fail(p + "/statistic", "a statistic needs \"over\": \"uncertainty\"");
    t->statistic = r.Choice<SampleStatistic>(j["statistic"], p + "/statistic",
                                             "\"mean\", \"worst\", \"quantile\", \"cvar\", \"failure_rate\"");
  }
  const bool level = t->statistic == SampleStatistic::kQuantile || t->statistic == SampleStatistic::kCvar;
  if (JsonReader::Has(j, "q")) {
    if (!level) r.Fail(p + "/q", "q is the level of a \"quantile\" or \"cvar\" statistic");
    t->q = r.Number(j["q"], p + "/q");
  }
}

}  // namespace

MetricTerm ReadTerm(const JsonReader& r, const json& j, const std::string& p, const Study& study, bool constraint) {
  std::set<std::string> keys{"metric",  "scenario", "controller", "joint", "aggregate",
                              "weight",  "scale",    "penalty",    "over",  "statistic", "q"};
  if (constraint) {
    keys.erase("weight");
    keys.insert("max");
    keys.insert("min");
  }
  r.CheckObject(j, p, keys);
  MetricTerm t;
  ReadStatistic(r, j, p, &t);
  // Which keys a term has; the metric's name is MetricTerm::IsValid's.
  if (t.statistic == SampleStatistic::kFailureRate) {
    if (JsonReader::Has(j, "metric")) {
      r.Fail(p + "/metric", "a failure_rate term counts the samples whose runs fail; it takes no metric");
    }
  } else {
    if (!JsonReader::Has(j, "metric")) r.Fail(p + "/metric", "missing; expected one of " + MetricNameList());
    t.metric = r.String(j["metric"], p + "/metric");
  }
  if (JsonReader::Has(j, "scenario")) {
    t.scenarios = ReadScenarioSelection(r, j["scenario"], p + "/scenario", study);
  } else if (study.scenarios.size() == 1) {
    t.scenarios = {0};
  } else {
    r.Fail(p + "/scenario", "missing; the study has several scenarios: name one, a list, or \"all\"");
  }
  if (JsonReader::Has(j, "controller")) {
    const int c = j["controller"].is_string() ? ControllerIndex(study, j["controller"].get<std::string>()) : -1;
    if (c < 0) r.Expected(p + "/controller", j["controller"], "the name of a controller of this study");
    t.controller = static_cast<std::size_t>(c);
  }
  if (JsonReader::Has(j, "joint")) {
    const json& v = j["joint"];
    if (v.is_string() && v.get<std::string>() == "max") {
      t.joint = JointSelector::kMax;
    } else if (v.is_string() && v.get<std::string>() == "sum") {
      t.joint = JointSelector::kSum;
    } else if (v.is_number() && !v.is_boolean() && (v.get<double>() == 1.0 || v.get<double>() == 2.0)) {
      t.joint = v.get<double>() == 1.0 ? JointSelector::kJoint1 : JointSelector::kJoint2;
    } else {
      r.Expected(p + "/joint", v, "1, 2, \"max\" or \"sum\"");
    }
  }
  if (JsonReader::Has(j, "aggregate")) t.aggregate = r.Choice<Aggregate>(j["aggregate"], p + "/aggregate", "\"mean\", \"worst\"");
  if (JsonReader::Has(j, "weight")) t.weight = r.Number(j["weight"], p + "/weight");
  if (JsonReader::Has(j, "scale")) t.scale = r.Number(j["scale"], p + "/scale");
  t.penalty = IsTimeMetric(t.metric) ? 2.0 * study.simulation.duration : 0.0;
  if (JsonReader::Has(j, "penalty")) t.penalty = r.Number(j["penalty"], p + "/penalty");
  if (constraint) {
    if (JsonReader::Has(j, "max")) t.max = r.Number(j["max"], p + "/max");
    if (JsonReader::Has(j, "min")) t.min = r.Number(j["min"], p + "/min");
  }
  CheckOptions(r, t, j, p);
  CheckRules(r, [&](const OptionsCheck& c) { return TermRules(t, study, c); }, j, p);
  return t;
}

}  // namespace scaratune
