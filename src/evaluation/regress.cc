#include "scaratune/evaluation/regress.h"

#include "scaratune/core/files.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/json_reader.h"

namespace scaratune {

using nlohmann::json;

RegressionFile LoadRegressionFile(const std::string& path) {
  json doc = ReadJsonFile(path);
  const JsonReader r(path);
  r.CheckObject(doc, "", {"version", "command", "description", "tolerances", "cases"});
  if (doc.contains("version")) r.Integer(doc["version"], "/version", 1, 1);
  if (doc.contains("command")) r.String(doc["command"], "/command");
  if (doc.contains("description")) r.String(doc["description"], "/description");
  RegressionFile file;
  file.file = path;
  double rtol = 1e-6, atol = 1e-9;
  if (doc.contains("tolerances")) {
    json& t = doc["tolerances"];
    r.CheckObject(t, "/tolerances", {"rtol", "atol"});
    if (t.contains("rtol")) rtol = r.NonNegative(t["rtol"], "/tolerances/rtol");
    if (t.contains("atol")) atol = r.NonNegative(t["atol"], "/tolerances/atol");
  }
  if (!doc.contains("cases") || !doc["cases"].is_array() || doc["cases"].empty()) {
    r.Expected("/cases", doc.value("cases", json()), "a non-empty array of cases");
  }
  // Spec paths are relative to the folder of this file.
  for (std::size_t i = 0; i < doc["cases"].size(); ++i) {
    json& c = doc["cases"][i];
    const std::string cp = "/cases/" + std::to_string(i);
    r.CheckObject(c, cp, {"spec", "expect"});
    RegressionCase rc;
    if (!c.contains("spec")) r.Fail(cp + "/spec", "missing; expected the path of a study file");
    rc.spec = r.String(c["spec"], cp + "/spec");
    if (rc.spec.empty()) r.Expected(cp + "/spec", c["spec"], "the path of a study file");
    rc.spec_path = PathBeside(path, rc.spec);
    if (!c.contains("expect") || !c["expect"].is_array()) {
      r.Expected(cp + "/expect", c.value("expect", json()), "an array of expected values");
    }
    for (std::size_t k = 0; k < c["expect"].size(); ++k) {
      json& e = c["expect"][k];
      const std::string ep = cp + "/expect/" + std::to_string(k);
      r.CheckObject(e, ep, {"scenario", "controller", "metric", "joint", "value", "rtol", "atol", "drift"});
      if (e.contains("drift")) r.NonNegative(e["drift"], ep + "/drift");  // the measurement behind atol
      RegressionExpectation x;
      for (const char* key : {"scenario", "controller", "metric"}) {
        if (!e.contains(key)) r.Fail(ep + "/" + key, std::string("missing; expected the ") + key + " name");
      }
      x.scenario = r.String(e["scenario"], ep + "/scenario");
      x.controller = r.String(e["controller"], ep + "/controller");
      x.metric = r.String(e["metric"], ep + "/metric");
      if (e.contains("joint") && !e["joint"].is_null()) {
        const json& jv = e["joint"];
        if (!jv.is_number() || jv.is_boolean() || (jv.get<double>() != 1.0 && jv.get<double>() != 2.0)) {
          r.Expected(ep + "/joint", jv, "1, 2 or null");
        }
        x.joint = static_cast<int>(jv.get<double>());
      }
      if (!e.contains("value")) r.Fail(ep + "/value", "missing; expected a number or null");
      if (!e["value"].is_null()) x.value = r.Number(e["value"], ep + "/value");
      x.rtol = e.contains("rtol") ? r.NonNegative(e["rtol"], ep + "/rtol") : rtol;
      x.atol = e.contains("atol") ? r.NonNegative(e["atol"], ep + "/atol") : atol;
      rc.expect.push_back(x);
    }
    file.cases.push_back(rc);
  }
  return file;
}

std::vector<RegressionRow> RunRegression(const RegressionFile& file) {
  // Every case is read and checked against its study before any is simulated.
  const JsonReader r(file.file);
  std::vector<Study> studies;
  for (std::size_t i = 0; i < file.cases.size(); ++i) {
    const RegressionCase& rc = file.cases[i];
    const std::string cp = "/cases/" + std::to_string(i);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(rc.spec_path, ec)) {
      r.Expected(cp + "/spec", rc.spec, "a study file (relative to this file's folder; resolved to " + rc.spec_path + ")");
    }
    studies.push_back(LoadStudy(rc.spec_path));
    const Study& study = studies.back();
    for (std::size_t k = 0; k < rc.expect.size(); ++k) {
      const RegressionExpectation& x = rc.expect[k];
      const std::string ep = cp + "/expect/" + std::to_string(k);
      if (ScenarioIndex(study, x.scenario) < 0) r.Expected(ep + "/scenario", x.scenario, "a scenario of " + rc.spec);
      if (ControllerIndex(study, x.controller) < 0) r.Expected(ep + "/controller", x.controller, "a controller of " + rc.spec);
      if (!IsMetricName(x.metric)) r.Expected(ep + "/metric", x.metric, "one of " + MetricNameList());
      const MetricField<double>* field = FindMetric(x.metric);
      if (field && field->per_joint() && x.joint == 0) r.Fail(ep + "/joint", "missing; a joint metric needs joint 1 or 2");
    }
  }
  std::vector<RegressionRow> rows;
  for (std::size_t i = 0; i < file.cases.size(); ++i) {
    const RegressionCase& rc = file.cases[i];
    const Study& study = studies[i];
    const std::vector<RunRecord> runs = SimulateStudy(study);
    for (const RegressionExpectation& x : rc.expect) {
      const std::size_t s = static_cast<std::size_t>(ScenarioIndex(study, x.scenario));
      const std::size_t c = static_cast<std::size_t>(ControllerIndex(study, x.controller));
      const RunRecord* run = nullptr;
      for (const RunRecord& rr : runs) {
        if (rr.scenario == s && rr.controller == c) run = &rr;
      }
      RegressionRow row;
      row.spec = rc.spec;
      row.expectation = x;
      row.status = ToString(run->result.status);
      if (run->metrics) {
        row.got = MetricValue(*run->metrics, x.metric, std::max(0, x.joint - 1));
        if (!x.value) {
          row.pass = !row.got;
        } else {
          row.pass = row.got && std::abs(*row.got - *x.value) <= x.atol + x.rtol * std::abs(*x.value);
        }
      }
      rows.push_back(row);
    }
  }
  return rows;
}

std::string RegressionTable(const std::vector<RegressionRow>& rows) {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line), "%-4s %-28s %-12s %-14s %-18s %3s %16s %16s %11s %11s\n", "", "spec", "scenario",
                "controller", "metric", "jnt", "expected", "got", "diff", "tolerance");
  out << line;
  const auto fmt = [](const std::optional<double>& v) {
    char b[32];
    if (!v) return std::string("null");
    std::snprintf(b, sizeof(b), "%.10g", *v);
    return std::string(b);
  };
  for (const RegressionRow& r : rows) {
    const RegressionExpectation& x = r.expectation;
    std::string diff = "-";
    if (r.got && x.value) {
      char b[32];
      std::snprintf(b, sizeof(b), "%.3g", *r.got - *x.value);
      diff = b;
    }
    char tol[32];
    std::snprintf(tol, sizeof(tol), "%.3g", x.value ? x.atol + x.rtol * std::abs(*x.value) : 0.0);
    std::string spec = r.spec.size() > 28 ? "..." + r.spec.substr(r.spec.size() - 25) : r.spec;
    std::snprintf(line, sizeof(line), "%-4s %-28s %-12s %-14s %-18s %3s %16s %16s %11s %11s%s\n", r.pass ? "ok" : "MISS",
                  spec.c_str(), x.scenario.c_str(), x.controller.c_str(), x.metric.c_str(),
                  x.joint ? std::to_string(x.joint).c_str() : "-", fmt(x.value).c_str(),
                  r.status == "ok" ? fmt(r.got).c_str() : r.status.c_str(), diff.c_str(), tol, "");
    out << line;
  }
  return out.str();
}

namespace {

// Round-off floor of a metric's value: e = q − qd is resolved to ~40 ulp of
// |q| ≈ 1 rad at best (1e-14 rad; data/regression/README.md has the measurement),
// so its integrals over [0, T], its square, and overshoot in percent of a unit
// step have floors to match. torque_reversals (sign changes per second) has a
// floor of one count, 1/T: a torque that grazes zero gains or loses a sign
// change under a tolerance-sized difference. Other metrics (times, torques) have rtol.
double RoundingFloor(const MetricField<double>& metric, const JointMetrics& m, double duration) {
  constexpr double kE = 1e-14;
  switch (metric.round_off) {
    case MetricRoundOff::kNone:
      return 0.0;
    case MetricRoundOff::kError:
      return kE;
    case MetricRoundOff::kErrorIntegral:
      return kE * duration;
    case MetricRoundOff::kTimeWeightedIntegral:
      return kE * duration * duration;
    case MetricRoundOff::kSquareIntegral:
      return (2.0 * m.max_abs_error * kE + kE * kE) * duration;
    case MetricRoundOff::kPercentOfStep:
      return 100.0 * kE;
    case MetricRoundOff::kCountPerSecond:
      return 1.0 / duration;
  }
  return 0.0;
}

}  // namespace

Study TightenedStudy(const Study& study, double factor) {
  Study tight = study;
  tight.simulation.integrator.rtol /= factor;
  tight.simulation.integrator.atol /= factor;
  return tight;
}

json RecordRegression(const Study& study, const std::vector<RunRecord>& runs, const std::string& spec_ref, double rtol,
                      double atol, const std::string& command, const std::vector<RunRecord>* tight_runs,
                      double drift_factor) {
  json expect = json::array();
  const auto tight_metrics = [&](const RunRecord& r) -> const RunMetrics* {
    if (!tight_runs) return nullptr;
    for (const RunRecord& t : *tight_runs) {
      if (t.scenario == r.scenario && t.controller == r.controller && t.metrics) return &*t.metrics;
    }
    return nullptr;
  };
  // With tight runs each entry's atol is drift_factor × its drift, the change
  // of its value when the integrator's tolerances are tightened: the size of the
  // solver's error in it at the study's tolerances.
  const auto set_drift = [&](json* e, std::optional<double> v, std::optional<double> v_tight, double floor) {
    if (!tight_runs || !v || !v_tight) return;
    const double drift = std::abs(*v - *v_tight);
    (*e)["drift"] = drift;
    (*e)["atol"] = std::max({atol, floor, drift_factor * drift});
  };
  for (const RunRecord& r : runs) {
    if (!r.metrics) continue;
    const RunMetrics* tight = tight_metrics(r);
    const std::string& s = study.scenarios[r.scenario].name;
    const std::string& c = study.controllers[r.controller].name;
    for (int j = 0; j < 2; ++j) {
      for (std::size_t i = 0; i < kMetricCount; ++i) {
        const MetricField<double>& f = kMetricTable<double>[i];
        if (!f.per_joint() || (f.disturbance_only() && !r.metrics->has_disturbance)) continue;
        const std::optional<double> v = MetricValue(*r.metrics, f.name, j);
        json e = {{"scenario", s}, {"controller", c}, {"metric", f.name}, {"joint", j + 1},
                  {"value", v ? json(*v) : json(nullptr)}};
        if (tight_runs) {
          set_drift(&e, v, tight ? MetricValue(*tight, f.name, j) : std::nullopt,
                    RoundingFloor(f, r.metrics->joints[j], study.simulation.duration));
        } else if (f.round_off == MetricRoundOff::kPercentOfStep) {
          // A percent of the step, max(q − target)/|S| with q ≈ target: it moves
          // with the solver's error on q (≈ rtol·|q|), not with atol.
          e["atol"] = std::max(atol, 100.0 * study.simulation.integrator.rtol);
        }
        expect.push_back(e);
      }
    }
    for (const MetricField<double>& f : kMetricTable<double>) {
      if (f.per_joint()) continue;
      const double v = *f.Of(*r.metrics, 0);
      json e = {{"scenario", s}, {"controller", c}, {"metric", f.name}, {"joint", nullptr}, {"value", v}};
      set_drift(&e, v, tight ? f.Of(*tight, 0) : std::nullopt,
                RoundingFloor(f, r.metrics->joints[0], study.simulation.duration));
      expect.push_back(e);
    }
  }
  return json{{"version", 1},
              {"command", command},
              {"tolerances", {{"rtol", rtol}, {"atol", atol}}},
              {"cases", json::array({{{"spec", spec_ref}, {"expect", expect}}})}};
}

}  // namespace scaratune
