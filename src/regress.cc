#include "scaratune/regress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace scaratune {

using nlohmann::json;

namespace {

[[noreturn]] void Fail(const std::string& file, const std::string& pointer, const std::string& message) {
  throw SpecError(file, pointer, message);
}

double NumberAt(const std::string& file, const json& j, const std::string& p) {
  if (!j.is_number() || j.is_boolean() || !std::isfinite(j.get<double>())) {
    Fail(file, p, "expected a finite number, got " + j.dump());
  }
  return j.get<double>();
}

std::string StringAt(const std::string& file, const json& j, const std::string& key, const std::string& p) {
  if (!j.contains(key) || !j[key].is_string()) Fail(file, p + "/" + key, "expected a string");
  return j[key].get<std::string>();
}

void OnlyKeys(const std::string& file, const json& j, const std::string& p, std::initializer_list<const char*> keys) {
  if (!j.is_object()) Fail(file, p, "expected an object, got " + j.dump().substr(0, 60));
  for (const auto& item : j.items()) {
    bool ok = false;
    for (const char* k : keys) ok = ok || item.key() == k;
    if (!ok) Fail(file, p + "/" + item.key(), "unknown key \"" + item.key() + "\"");
  }
}

}  // namespace

RegressionFile LoadRegressionFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail(path, "", "cannot open the file");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {
    Fail(path, "", std::string("invalid JSON: ") + e.what());
  }
  OnlyKeys(path, doc, "", {"version", "command", "description", "tolerances", "cases"});
  RegressionFile file;
  file.file = path;
  double rtol = 1e-6, atol = 1e-9;
  if (doc.contains("tolerances")) {
    OnlyKeys(path, doc["tolerances"], "/tolerances", {"rtol", "atol"});
    if (doc["tolerances"].contains("rtol")) rtol = NumberAt(path, doc["tolerances"]["rtol"], "/tolerances/rtol");
    if (doc["tolerances"].contains("atol")) atol = NumberAt(path, doc["tolerances"]["atol"], "/tolerances/atol");
  }
  if (!doc.contains("cases") || !doc["cases"].is_array() || doc["cases"].empty()) {
    Fail(path, "/cases", "expected a non-empty array of cases");
  }
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  for (std::size_t i = 0; i < doc["cases"].size(); ++i) {
    const json& c = doc["cases"][i];
    const std::string cp = "/cases/" + std::to_string(i);
    OnlyKeys(path, c, cp, {"spec", "expect"});
    RegressionCase rc;
    rc.spec = StringAt(path, c, "spec", cp);
    rc.spec_path = (!rc.spec.empty() && rc.spec[0] == '/') ? rc.spec : dir + "/" + rc.spec;
    if (!c.contains("expect") || !c["expect"].is_array()) Fail(path, cp + "/expect", "expected an array");
    for (std::size_t k = 0; k < c["expect"].size(); ++k) {
      const json& e = c["expect"][k];
      const std::string ep = cp + "/expect/" + std::to_string(k);
      OnlyKeys(path, e, ep, {"scenario", "controller", "metric", "joint", "value", "rtol", "atol"});
      RegressionExpectation x;
      x.scenario = StringAt(path, e, "scenario", ep);
      x.controller = StringAt(path, e, "controller", ep);
      x.metric = StringAt(path, e, "metric", ep);
      if (e.contains("joint") && !e["joint"].is_null()) {
        const double j = NumberAt(path, e["joint"], ep + "/joint");
        if (j != 1.0 && j != 2.0) Fail(path, ep + "/joint", "expected 1, 2 or null");
        x.joint = static_cast<int>(j);
      }
      if (!e.contains("value")) Fail(path, ep + "/value", "missing; expected a number or null");
      if (!e["value"].is_null()) x.value = NumberAt(path, e["value"], ep + "/value");
      x.rtol = e.contains("rtol") ? NumberAt(path, e["rtol"], ep + "/rtol") : rtol;
      x.atol = e.contains("atol") ? NumberAt(path, e["atol"], ep + "/atol") : atol;
      if (x.rtol < 0 || x.atol < 0) Fail(path, ep, "tolerances must be non-negative");
      rc.expect.push_back(x);
    }
    file.cases.push_back(rc);
  }
  return file;
}

std::vector<RegressionRow> RunRegression(const RegressionFile& file) {
  std::vector<RegressionRow> rows;
  for (std::size_t i = 0; i < file.cases.size(); ++i) {
    const RegressionCase& rc = file.cases[i];
    const Study study = LoadStudy(rc.spec_path);
    const std::vector<RunRecord> runs = SimulateStudy(study);
    for (std::size_t k = 0; k < rc.expect.size(); ++k) {
      const RegressionExpectation& x = rc.expect[k];
      const std::string ep = "/cases/" + std::to_string(i) + "/expect/" + std::to_string(k);
      const int s = ScenarioIndex(study, x.scenario);
      const int c = ControllerIndex(study, x.controller);
      if (s < 0) Fail(file.file, ep + "/scenario", "no scenario \"" + x.scenario + "\" in " + rc.spec);
      if (c < 0) Fail(file.file, ep + "/controller", "no controller \"" + x.controller + "\" in " + rc.spec);
      if (x.metric != "control_energy" && x.joint == 0) Fail(file.file, ep + "/joint", "a joint metric needs joint 1 or 2");
      const RunRecord* run = nullptr;
      for (const RunRecord& r : runs) {
        if (r.scenario == static_cast<std::size_t>(s) && r.controller == static_cast<std::size_t>(c)) run = &r;
      }
      RegressionRow row;
      row.spec = rc.spec;
      row.expectation = x;
      row.status = ToString(run->result.status);
      if (run->metrics) {
        RunMetrics m = *run->metrics;
        bool known = x.metric == "control_energy";
        for (const char* n : JointMetricNames()) known = known || x.metric == n;
        if (!known) Fail(file.file, ep + "/metric", "unknown metric \"" + x.metric + "\"");
        row.got = MetricValue(m, x.metric, std::max(0, x.joint - 1));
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

json RecordRegression(const Study& study, const std::vector<RunRecord>& runs, const std::string& spec_ref, double rtol,
                      double atol, const std::string& command) {
  json expect = json::array();
  for (const RunRecord& r : runs) {
    if (!r.metrics) continue;
    const std::string& s = study.scenarios[r.scenario].name;
    const std::string& c = study.controllers[r.controller].name;
    for (int j = 0; j < 2; ++j) {
      for (const char* name : JointMetricNames()) {
        const std::string n = name;
        const bool disturbance = n == "peak_deviation" || n == "recovery_time" || n == "iae_after";
        if (disturbance && !r.metrics->has_disturbance) continue;
        const std::optional<double> v = MetricValue(*r.metrics, n, j);
        json e = {{"scenario", s}, {"controller", c}, {"metric", n}, {"joint", j + 1},
                  {"value", v ? json(*v) : json(nullptr)}};
        // Overshoot is max(q − target) in percent of the step, with q ≈ target: it
        // moves with the solver's error on q (≈ rtol·|q|), not with atol.
        if (n == "overshoot") e["atol"] = std::max(atol, 100.0 * study.simulation.integrator.rtol);
        expect.push_back(e);
      }
    }
    expect.push_back({{"scenario", s}, {"controller", c}, {"metric", "control_energy"}, {"joint", nullptr},
                      {"value", r.metrics->control_energy}});
  }
  return json{{"version", 1},
              {"command", command},
              {"tolerances", {{"rtol", rtol}, {"atol", atol}}},
              {"cases", json::array({{{"spec", spec_ref}, {"expect", expect}}})}};
}

}  // namespace scaratune
