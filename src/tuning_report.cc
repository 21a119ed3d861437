#include "scaratune/tuning_report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace scaratune {

using nlohmann::json;

namespace {

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json RecordJson(const ParameterSpace& space, const EvaluationRecord& r) {
  json j = ToJson(r.result);
  j["parameters"] = space.ValuesJson(r.values);
  return j;
}

}  // namespace

json ToJson(const CostResult& c) {
  json terms = json::array();
  for (double v : c.objective_terms) terms.push_back(Number(v));
  json cons = json::array();
  for (double v : c.constraint_values) cons.push_back(Number(v));
  json j = {{"cost", Number(c.cost)}, {"objective_terms", terms}, {"constraints", cons}, {"feasible", c.feasible}};
  if (c.failed) {
    j["failure"] = c.failure;
    j["failure_kind"] = c.failure_kind;
  }
  return j;
}

json ToJson(const OptimizerOptions& o, const TuningOptions& t) {
  json j;
  if (o.library == OptimizerLibrary::kCeres) {
    j = {{"library", "ceres"}, {"max_iterations", o.max_iterations}, {"sample_step", o.sample_step},
         {"torque_weight", o.torque_weight}};
  } else {
    j = {{"library", "nlopt"}, {"algorithm", o.algorithm}, {"max_evaluations", o.max_evaluations},
         {"seed", o.seed}, {"restarts", o.restarts}};
    if (o.max_time_s > 0) j["max_time"] = o.max_time_s;
    if (o.xtol_rel > 0) j["xtol_rel"] = o.xtol_rel;
    if (o.ftol_rel > 0) j["ftol_rel"] = o.ftol_rel;
    if (o.ftol_abs > 0) j["ftol_abs"] = o.ftol_abs;
    if (o.local) j["local"] = {{"algorithm", o.local->algorithm}, {"max_evaluations", o.local->max_evaluations}};
  }
  j["threads"] = t.threads;
  j["failure_cost"] = t.failure_cost;
  return j;
}

std::vector<std::string> WriteTuningOutputs(const Study& study, const TuningResult& result, const std::string& status,
                                            const std::string& dir, std::string* warnings) {
  EnsureDirectory(dir);
  const ParameterSpace space(study.tuning->parameters);
  std::vector<std::string> written;

  json history = json::array();
  std::ostringstream csv;
  csv << "evaluation,cost,best_cost,feasible";
  for (std::size_t i = 0; i < space.size(); ++i) csv << ",\"" << space[i].path << "\"";
  csv << "\n";
  double best = std::numeric_limits<double>::infinity();
  bool best_feasible = false;
  for (const EvaluationRecord& r : result.history) {
    // best_cost: least cost so far among feasible candidates (among all while none is feasible).
    if ((r.result.feasible && (!best_feasible || r.result.cost < best)) || (!best_feasible && r.result.cost < best)) {
      best = r.result.cost;
      best_feasible = best_feasible || r.result.feasible;
    }
    history.push_back({{"evaluation", r.evaluation}, {"cost", Number(r.result.cost)}, {"best_cost", Number(best)}});
    if (r.result.failed) history.back()["failure"] = r.result.failure;
    csv << r.evaluation << ',' << FormatNumber(r.result.cost, "%.17g") << ',' << FormatNumber(best, "%.17g") << ','
        << (r.result.feasible ? 1 : 0);
    for (double v : r.values) csv << ',' << FormatNumber(v, "%.17g");
    csv << "\n";
  }

  json out;
  out["name"] = study.name;
  out["status"] = status;
  out["optimizer"] = ToJson(study.tuning->optimizer, *study.tuning);
  out["optimizer"]["threads_used"] = result.summary.threads;
  out["termination"] = {{"reason", result.summary.termination_reason}, {"message", result.summary.message}};
  out["evaluations"] = result.summary.evaluations;
  out["failed_evaluations"] = CountFailures(result.history);
  out["baseline"] = RecordJson(space, result.baseline);
  out["best"] = RecordJson(space, result.best);
  out["best"]["evaluation"] = result.best.evaluation;
  out["history"] = history;
  out["wall_time_s"] = result.summary.wall_time_s;
  out["details"] = result.summary.details;
  out["provenance"] = Provenance(study);

  const std::string best_spec = dir + "/best_spec.json";
  json spec = space.WriteInto(study.source, ResolvedJson(study), result.best.values);
  WriteFileAtomic(best_spec, spec.dump(2) + "\n");
  written.push_back(best_spec);
  WriteFileAtomic(dir + "/history.csv", csv.str());
  written.push_back(dir + "/history.csv");
  WriteFileAtomic(dir + "/result.json", out.dump(2) + "\n");
  written.push_back(dir + "/result.json");

  if (!result.history.empty()) {
    std::ostringstream gp;
    gp << "set datafile separator ','\nset grid\nset key top right\nset xlabel 'evaluation'\nset ylabel 'cost'\n"
       << "set title '" << study.name << ": cost per evaluation' noenhanced\n"
       << (best > 0 ? "set logscale y\n" : "")
       << "plot '" << dir << "/history.csv' using 1:2 every ::1 with points pt 7 ps 0.4 lc rgb '#999999' title 'cost', "
       << "'' using 1:3 every ::1 with steps lw 2 lc rgb '#c00000' title 'best feasible cost'\n";
    if (RenderPng(gp.str(), dir + "/history.png", warnings)) written.push_back(dir + "/history.png");
  }
  return written;
}

std::string TuningTable(const Study& study, const TuningResult& result) {
  std::ostringstream out;
  const TuningOptions& t = *study.tuning;
  char line[256];
  std::snprintf(line, sizeof(line), "%-44s %14s %14s\n", "objective term", "baseline", "best");
  out << line;
  for (std::size_t i = 0; i < t.objective.size(); ++i) {
    const MetricTerm& term = t.objective[i];
    std::string name = term.metric + " [" + study.controllers[term.controller].name + "]";
    const auto value = [&](const EvaluationRecord& r) {
      return i < r.result.objective_terms.size() ? FormatNumber(r.result.objective_terms[i]) : std::string("-");
    };
    std::snprintf(line, sizeof(line), "%-44s %14s %14s\n", name.c_str(), value(result.baseline).c_str(),
                  value(result.best).c_str());
    out << line;
  }
  std::snprintf(line, sizeof(line), "%-44s %14s %14s\n", "cost", FormatNumber(result.baseline.result.cost).c_str(),
                FormatNumber(result.best.result.cost).c_str());
  out << line;
  std::snprintf(line, sizeof(line), "%-44s %14s %14s\n", "feasible", result.baseline.result.feasible ? "yes" : "no",
                result.best.result.feasible ? "yes" : "no");
  out << line;
  const ParameterSpace space(t.parameters);
  for (std::size_t i = 0; i < space.size(); ++i) {
    std::snprintf(line, sizeof(line), "%-44s %14s %14s\n", space[i].path.c_str(),
                  FormatNumber(result.baseline.values[i]).c_str(), FormatNumber(result.best.values[i]).c_str());
    out << line;
  }
  out << FailureLine(CountFailures(result.history), t.failure_cost);
  return out.str();
}

std::string FailureLine(const std::map<std::string, long>& failures, double failure_cost) {
  const auto total = failures.find("total");
  if (total == failures.end() || total->second == 0) return "";
  std::string line = std::to_string(total->second) + " failed evaluations (";
  bool first = true;
  for (const auto& [kind, n] : failures) {
    if (kind == "total") continue;
    line += (first ? "" : ", ") + kind + " " + std::to_string(n);
    first = false;
  }
  return line + "), each costed failure_cost = " + FormatNumber(failure_cost) + "\n";
}

namespace {

struct Pair {
  const RunRecord* a;
  const RunRecord* b;
};

std::vector<Pair> MatchRuns(const Study& a, const Study& b, const std::vector<RunRecord>& ra,
                            const std::vector<RunRecord>& rb) {
  std::vector<Pair> pairs;
  for (const RunRecord& x : ra) {
    const std::string& sname = a.scenarios[x.scenario].name;
    const std::string& cname = a.controllers[x.controller].name;
    const RunRecord* by_name = nullptr;
    const RunRecord* by_index = nullptr;
    for (const RunRecord& y : rb) {
      if (b.scenarios[y.scenario].name != sname) continue;
      if (b.controllers[y.controller].name == cname) by_name = &y;
      if (y.controller == x.controller) by_index = &y;
    }
    if (by_name || by_index) pairs.push_back({&x, by_name ? by_name : by_index});
  }
  return pairs;
}

}  // namespace

json CompareStudies(const Study& a, const Study& b, std::vector<RunRecord>* runs_a, std::vector<RunRecord>* runs_b) {
  // Checked before simulating: runs pair up only where a scenario name is shared.
  const auto names = [](const Study& s) {
    json list = json::array();
    for (const ScenarioOptions& sc : s.scenarios) list.push_back(sc.name);
    return list;
  };
  bool shared = false;
  for (const ScenarioOptions& sa : a.scenarios) {
    for (const ScenarioOptions& sb : b.scenarios) shared = shared || sa.name == sb.name;
  }
  if (!shared) {
    throw SpecError(b.file, "/scenarios",
                    "shares no scenario name with " + a.file + ": expected one of " + names(a).dump() + ", got " +
                        names(b).dump());
  }
  *runs_a = SimulateStudy(a);
  *runs_b = SimulateStudy(b);
  const std::vector<Pair> pairs = MatchRuns(a, b, *runs_a, *runs_b);
  json out;
  out["a"] = {{"name", a.name}, {"file", a.file}};
  out["b"] = {{"name", b.name}, {"file", b.file}};
  json list = json::array();
  for (const Pair& p : pairs) {
    json j;
    j["scenario"] = a.scenarios[p.a->scenario].name;
    j["controller_a"] = a.controllers[p.a->controller].name;
    j["controller_b"] = b.controllers[p.b->controller].name;
    j["status_a"] = ToString(p.a->result.status);
    j["status_b"] = ToString(p.b->result.status);
    json metrics = json::object();
    const auto entry = [](const std::optional<double>& va, const std::optional<double>& vb) {
      json e = {{"a", va ? Number(*va) : json(nullptr)}, {"b", vb ? Number(*vb) : json(nullptr)}};
      e["diff"] = (va && vb) ? Number(*vb - *va) : json(nullptr);
      return e;
    };
    for (const char* name : JointMetricNames()) {
      json m;
      bool any = false;
      for (int jn = 0; jn < 2; ++jn) {
        std::optional<double> va, vb;
        if (p.a->metrics) va = MetricValue(*p.a->metrics, name, jn);
        if (p.b->metrics) vb = MetricValue(*p.b->metrics, name, jn);
        const bool disturbance = std::string(name) == "peak_deviation" || std::string(name) == "recovery_time" ||
                                 std::string(name) == "iae_after";
        if (disturbance && !(p.a->metrics && p.a->metrics->has_disturbance)) continue;
        any = true;
        m["joint_" + std::to_string(jn + 1)] = entry(va, vb);
      }
      if (any) metrics[name] = m;
    }
    std::optional<double> ea, eb;
    if (p.a->metrics) ea = p.a->metrics->control_energy;
    if (p.b->metrics) eb = p.b->metrics->control_energy;
    metrics["control_energy"] = entry(ea, eb);
    j["metrics"] = metrics;
    list.push_back(j);
  }
  out["runs"] = list;
  return out;
}

std::string CompareTable(const json& c) {
  std::ostringstream out;
  char line[256];
  out << "A = " << c["a"]["name"].get<std::string>() << " (" << c["a"]["file"].get<std::string>() << ")\n"
      << "B = " << c["b"]["name"].get<std::string>() << " (" << c["b"]["file"].get<std::string>() << ")\n";
  const auto show = [](const json& v) { return v.is_null() ? std::string("-") : FormatNumber(v.get<double>(), "%.6g"); };
  for (const json& r : c["runs"]) {
    out << "\n" << r["scenario"].get<std::string>() << ": " << r["controller_a"].get<std::string>() << " (A, "
        << r["status_a"].get<std::string>() << ") vs " << r["controller_b"].get<std::string>() << " (B, "
        << r["status_b"].get<std::string>() << ")\n";
    std::snprintf(line, sizeof(line), "  %-20s %-6s %14s %14s %14s\n", "metric", "joint", "A", "B", "B - A");
    out << line;
    for (const auto& m : r["metrics"].items()) {
      if (m.key() == "control_energy") {
        std::snprintf(line, sizeof(line), "  %-20s %-6s %14s %14s %14s\n", m.key().c_str(), "-",
                      show(m.value()["a"]).c_str(), show(m.value()["b"]).c_str(), show(m.value()["diff"]).c_str());
        out << line;
        continue;
      }
      for (const auto& jn : m.value().items()) {
        if (jn.value()["a"].is_null() && jn.value()["b"].is_null()) continue;
        std::snprintf(line, sizeof(line), "  %-20s %-6s %14s %14s %14s\n", m.key().c_str(), jn.key().substr(6).c_str(),
                      show(jn.value()["a"]).c_str(), show(jn.value()["b"]).c_str(), show(jn.value()["diff"]).c_str());
        out << line;
      }
    }
  }
  return out.str();
}

std::vector<std::string> WriteComparison(const Study& a, const Study& b, const std::vector<RunRecord>& runs_a,
                                         const std::vector<RunRecord>& runs_b, const json& comparison,
                                         const std::string& dir, std::string* warnings) {
  EnsureDirectory(dir);
  std::vector<std::string> written;
  const std::vector<Pair> pairs = MatchRuns(a, b, runs_a, runs_b);
  for (const Pair& p : pairs) {
    const std::string stem = a.scenarios[p.a->scenario].name + "__" + a.controllers[p.a->controller].name;
    const std::string csv_a = dir + "/a__" + stem + ".csv";
    const std::string csv_b = dir + "/b__" + stem + ".csv";
    WriteFileAtomic(csv_a, RunCsv(a, *p.a));
    WriteFileAtomic(csv_b, RunCsv(b, *p.b));
    written.push_back(csv_a);
    written.push_back(csv_b);
    const bool step = a.scenarios[p.a->scenario].reference.type == ReferenceType::kStep;
    for (int j = 1; j <= 2; ++j) {
      std::ostringstream gp;
      gp << "set datafile separator ','\nset grid\nset key top right\n"
         << (step ? "set logscale x\nset xrange [" + FormatNumber(a.simulation.output_step) + ":" + FormatNumber(a.simulation.duration) +
                        "]\nset xlabel 't [s] (log scale)'\n"
                  : "set xlabel 't [s]'\n")
         << "set ylabel 'q" << j << " [rad]'\n"
         << "set title '" << stem << ", joint " << j << ": A = " << a.name << ", B = " << b.name << "' noenhanced\n"
         << "plot '" << csv_a << "' using 1:" << 5 + j << " with lines dt 2 lc 'black' title 'reference', '" << csv_a
         << "' using 1:" << 1 + j << " with lines lw 1.5 title 'A " << a.controllers[p.a->controller].name
         << "' noenhanced, '" << csv_b << "' using 1:" << 1 + j << " with lines lw 1.5 dt 4 title 'B "
         << b.controllers[p.b->controller].name << "' noenhanced\n";
      const std::string png = dir + "/" + stem + "_q" + std::to_string(j) + ".png";
      if (RenderPng(gp.str(), png, warnings)) written.push_back(png);
    }
  }
  WriteFileAtomic(dir + "/compare.json", comparison.dump(2) + "\n");
  written.push_back(dir + "/compare.json");
  return written;
}

}  // namespace scaratune
