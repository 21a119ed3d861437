#include "scaratune/outputs/tuning_report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "scaratune/core/json_number.h"

namespace scaratune {

using nlohmann::json;

namespace {

json RecordJson(const ParameterSpace& space, const EvaluationRecord& r) {
  json j = ToJson(r.result);
  j["parameters"] = space.ValuesJson(r.values);
  return j;
}

// best_cost of each history entry: least cost so far among feasible candidates
// (among all while none is feasible).
std::vector<double> BestCostSoFar(const std::vector<EvaluationRecord>& history) {
  std::vector<double> out;
  double best = std::numeric_limits<double>::infinity();
  bool best_feasible = false;
  for (const EvaluationRecord& r : history) {
    if ((r.result.feasible && (!best_feasible || r.result.cost < best)) || (!best_feasible && r.result.cost < best)) {
      best = r.result.cost;
      best_feasible = best_feasible || r.result.feasible;
    }
    out.push_back(best);
  }
  return out;
}

}  // namespace

json ToJson(const CostResult& c) {
  json terms = json::array();
  for (double v : c.objective_terms) terms.push_back(NumberOrNull(v));
  json cons = json::array();
  for (double v : c.constraint_values) cons.push_back(NumberOrNull(v));
  json j = {{"cost", NumberOrNull(c.cost)}, {"objective_terms", terms}, {"constraints", cons}, {"feasible", c.feasible}};
  if (!c.uncertain_values.empty()) {
    json values = json::array();
    for (const std::optional<double>& v : c.uncertain_values) values.push_back(NumberOrNull(v));
    j["uncertain_values"] = values;
    j["failed_samples"] = c.failed_samples;
  }
  if (c.failed) {
    j["failure"] = c.failure;
    j["failure_kind"] = c.failure_kind;
  }
  return j;
}

json ToJson(const OptimizerOptions& o, const TuningOptions& t) {
  json j;
  if (o.library == OptimizerLibrary::kCeres) {
    j = {{"library", "ceres"},
         {"max_iterations", o.max_iterations},
         {"residuals", o.quadrature_residuals ? "quadrature" : "samples"},
         {"sample_step", o.sample_step},
         {"torque_weight", o.torque_weight},
         {"function_tolerance", o.function_tolerance},
         {"gradient_tolerance", o.gradient_tolerance},
         {"parameter_tolerance", o.parameter_tolerance}};
  } else if (o.library == OptimizerLibrary::kPagmo) {
    const PagmoOptions& pg = o.pagmo;
    j = {{"library", "pagmo"}, {"algorithm", ToString(pg.algorithm)}, {"population", pg.population},
         {"generations", pg.generations}, {"seed", pg.seed}};
    for (const PagmoOption& option : pg.options) j[option.name] = option.value;
    if (pg.algorithm == PagmoAlgorithm::kMoead) {
      j["weight_generation"] = pg.weight_generation;
      j["decomposition"] = pg.decomposition;
    }
    if (pg.algorithm == PagmoAlgorithm::kNspso) j["diversity_mechanism"] = pg.diversity_mechanism;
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

json TuningResultJson(const Study& study, const TuningResult& result, const std::string& status) {
  const ParameterSpace space(study.tuning->parameters);
  const std::vector<double> best = BestCostSoFar(result.history);
  json history = json::array();
  for (std::size_t k = 0; k < result.history.size(); ++k) {
    const EvaluationRecord& r = result.history[k];
    history.push_back({{"evaluation", r.evaluation}, {"cost", NumberOrNull(r.result.cost)}, {"best_cost", NumberOrNull(best[k])}});
    if (r.result.failed) history.back()["failure"] = r.result.failure;
  }
  json out;
  out["name"] = study.name;
  out["status"] = status;
  out["optimizer"] = ToJson(study.tuning->optimizer, *study.tuning);
  out["optimizer"]["threads_used"] = result.summary.threads;
  out["termination"] = {{"reason", result.summary.termination_reason}, {"message", result.summary.message}};
  out["feasible_found"] = FeasibleFound(result);
  out["evaluations"] = result.summary.evaluations;
  out["failed_evaluations"] = CountFailures(result.history);
  out["baseline"] = RecordJson(space, result.baseline);
  out["best"] = RecordJson(space, result.best);
  out["best"]["evaluation"] = result.best.evaluation;
  out["history"] = history;
  out["wall_time_s"] = result.summary.wall_time_s;
  out["details"] = result.summary.details;
  out["provenance"] = Provenance(study);
  return out;
}

std::vector<std::string> WriteTuningOutputs(const Study& study, const TuningResult& result, const std::string& status,
                                            const std::string& dir, std::string* warnings) {
  EnsureDirectory(dir);
  const ParameterSpace space(study.tuning->parameters);
  std::vector<std::string> written;

  std::ostringstream csv;
  csv << "evaluation,cost,best_cost,feasible";
  for (std::size_t i = 0; i < space.size(); ++i) csv << ",\"" << space[i].path << "\"";
  csv << "\n";
  const std::vector<double> best_so_far = BestCostSoFar(result.history);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < result.history.size(); ++k) {
    const EvaluationRecord& r = result.history[k];
    best = best_so_far[k];
    csv << r.evaluation << ',' << FormatNumber(r.result.cost, "%.17g") << ',' << FormatNumber(best, "%.17g") << ','
        << (r.result.feasible ? 1 : 0);
    for (double v : r.values) csv << ',' << FormatNumber(v, "%.17g");
    csv << "\n";
  }

  const std::string best_spec = dir + "/best_spec.json";
  // Written where the results are: the study's relative paths rewritten to resolve from there.
  const json spec =
      RelocatedDocument(space.WriteInto(study.source, ResolvedJson(study), result.best.values), study.file, best_spec);
  WriteFileAtomic(best_spec, spec.dump(2) + "\n");
  written.push_back(best_spec);
  WriteFileAtomic(dir + "/best_gains.csv", BestGainsCsv(space, result.best.values));
  written.push_back(dir + "/best_gains.csv");
  WriteFileAtomic(dir + "/history.csv", csv.str());
  written.push_back(dir + "/history.csv");
  WriteFileAtomic(dir + "/result.json", TuningResultJson(study, result, status).dump(2) + "\n");
  written.push_back(dir + "/result.json");

  if (!result.history.empty()) {
    std::ostringstream gp;
    gp << "set datafile separator ','\nset grid\nset key top right\nset xlabel 'evaluation'\nset ylabel 'cost'\n"
       << "set title '" << study.name << ": cost per evaluation' noenhanced\n"
       << (best > 0 ? "set logscale y\n" : "")
       << "plot '" << dir << "/history.csv' using 1:2 every ::1 with points pt 7 ps 0.4 lc rgb '#999999' title 'cost', "
       << "'' using 1:3 every ::1 with steps lw 2 lc rgb '#c00000' title '"
       << (FeasibleFound(result) ? "best feasible cost" : "best cost (none feasible)") << "'\n";
    if (RenderPng(gp.str(), dir + "/history.png", warnings)) written.push_back(dir + "/history.png");
  }
  return written;
}

bool FeasibleFound(const TuningResult& result) { return result.best.result.feasible && !result.best.result.failed; }

std::string NoFeasibleMessage(const Study& study, const TuningResult& result) {
  if (FeasibleFound(result)) return "";
  const TuningOptions& t = *study.tuning;
  const long n = result.summary.evaluations + 1;  // with the baseline
  std::string msg = "no feasible point in " + std::to_string(n) + " evaluations (the spec's own point included)";
  // Least violation: the smallest max_i g_i among evaluations that did not fail.
  const EvaluationRecord* least = nullptr;
  double least_g = 0.0;
  std::size_t least_i = 0;
  const auto consider = [&](const EvaluationRecord& r) {
    if (r.result.failed || r.result.constraint_values.empty()) return;
    std::size_t worst = 0;
    for (std::size_t i = 1; i < r.result.constraint_values.size(); ++i) {
      if (r.result.constraint_values[i] > r.result.constraint_values[worst]) worst = i;
    }
    if (!least || r.result.constraint_values[worst] < least_g) {
      least = &r;
      least_g = r.result.constraint_values[worst];
      least_i = worst;
    }
  };
  consider(result.baseline);
  for (const EvaluationRecord& r : result.history) consider(r);
  if (least) {
    const MetricTerm& c = t.constraints[least_i];
    const std::optional<double> v = ConstraintValue(t, least_i, least->result);
    msg += "; least violation " + FormatNumber(least_g) + " (constraint " + std::to_string(least_i + 1) + ", " +
           TermName(study, c) + (v ? " = " + FormatNumber(*v) : std::string()) + ", bound" + BoundText(c) + ") at " +
           (least == &result.baseline ? std::string("the baseline") : "evaluation " + std::to_string(least->evaluation));
  } else {
    msg += "; every evaluation failed";
  }
  const std::string failures = FailureLine(CountFailures(result.history), t.failure_cost);
  if (!failures.empty()) msg += "; " + failures.substr(0, failures.size() - 1);
  return msg;
}

namespace {

std::string StatisticLabel(const MetricTerm& t) {
  switch (t.statistic) {
    case SampleStatistic::kQuantile:
      return "Q(" + FormatNumber(t.q) + ")";
    case SampleStatistic::kCvar:
      return "CVaR(" + FormatNumber(t.q) + ")";
    default:
      return ToString(t.statistic);
  }
}

}  // namespace

std::string TermName(const Study& study, const MetricTerm& t) {
  std::string scenarios;
  for (std::size_t s : t.scenarios) scenarios += (scenarios.empty() ? "" : "+") + study.scenarios[s].name;
  if (t.over_uncertainty && t.statistic == SampleStatistic::kFailureRate) {
    return "failure rate of " + study.controllers[t.controller].name + " on " + scenarios + " over samples";
  }
  if (t.over_uncertainty) {
    MetricTerm nominal = t;
    nominal.over_uncertainty = false;
    return StatisticLabel(t) + " over samples of " + TermName(study, nominal);
  }
  const std::string unit = MetricUnit(t.metric);
  std::string name = t.metric + (unit.empty() ? "" : " [" + unit + "]") + " of " + study.controllers[t.controller].name +
                     " on " + scenarios;
  if (t.scenarios.size() > 1) name += t.aggregate == Aggregate::kWorst ? " (worst)" : " (mean)";
  if (const MetricField<double>* f = FindMetric(t.metric); f && f->per_joint()) {
    name += t.joint == JointSelector::kJoint1   ? ", joint 1"
            : t.joint == JointSelector::kJoint2 ? ", joint 2"
            : t.joint == JointSelector::kMax    ? ", max of joints"
                                                : ", sum of joints";
  }
  return name;
}

std::string BoundText(const MetricTerm& t) {
  std::string b;
  if (t.min) b += " >= " + FormatNumber(*t.min);
  if (t.max) b += std::string(t.min ? " and" : "") + " <= " + FormatNumber(*t.max);
  return b;
}

std::optional<double> TermValueFromMetrics(const MetricTerm& term, const CostResult& r) {
  std::vector<RunRecord> runs;
  for (const auto& [key, metrics] : r.metrics) {
    RunRecord run;
    run.scenario = key.first;
    run.controller = key.second;
    run.metrics = metrics;
    runs.push_back(std::move(run));
  }
  return TermValue(term, runs, 0);
}

std::optional<double> ConstraintValue(const TuningOptions& tuning, std::size_t i, const CostResult& r) {
  const MetricTerm& c = tuning.constraints[i];
  if (!c.over_uncertainty) return TermValueFromMetrics(c, r);
  const std::size_t k = tuning.objective.size() + i;
  return k < r.uncertain_values.size() ? r.uncertain_values[k] : std::nullopt;
}

std::string BestGainsCsv(const ParameterSpace& space, const std::vector<double>& values) {
  std::ostringstream csv;
  csv << "pointer,value,lower,upper,scale,at_bound\n";
  for (std::size_t i = 0; i < space.size(); ++i) {
    const int near = space.NearBound(i, values[i]);
    csv << '"' << space[i].path << "\"," << FormatNumber(values[i], "%.17g") << ',' << FormatNumber(space[i].lower, "%.17g")
        << ',' << FormatNumber(space[i].upper, "%.17g") << ',' << ToString(space[i].scale) << ','
        << (near < 0 ? "lower" : near > 0 ? "upper" : "") << "\n";
  }
  return csv.str();
}

std::string TuningTable(const Study& study, const TuningResult& result) {
  std::ostringstream out;
  const TuningOptions& t = *study.tuning;
  char line[512];
  out << "strategy: " << StrategyDescription(t) << "\n";
  const auto term_value = [](const std::vector<double>& v, std::size_t i) {
    return i < v.size() ? FormatNumber(v[i]) : std::string("-");
  };
  std::snprintf(line, sizeof(line), "%-64s %12s %14s %14s\n", "objective term", "weight/scale", "baseline", "best");
  out << line;
  for (std::size_t i = 0; i < t.objective.size(); ++i) {
    const MetricTerm& term = t.objective[i];
    std::snprintf(line, sizeof(line), " %12s %14s %14s\n", FormatNumber(term.weight / term.scale).c_str(),
                  term_value(result.baseline.result.objective_terms, i).c_str(),
                  term_value(result.best.result.objective_terms, i).c_str());
    out << "  " << PadTo(TermName(study, term), 62) << line;
  }
  std::snprintf(line, sizeof(line), "  %-62s %12s %14s %14s\n", "cost (sum of the terms)", "",
                FormatNumber(result.baseline.result.cost).c_str(), FormatNumber(result.best.result.cost).c_str());
  out << line;
  if (!t.constraints.empty()) {
    std::snprintf(line, sizeof(line), "%-64s %12s %14s %14s\n", "constraint (value)", "bound", "baseline", "best");
    out << line;
    for (std::size_t i = 0; i < t.constraints.size(); ++i) {
      const MetricTerm& c = t.constraints[i];
      const auto value = [&](const EvaluationRecord& r) {
        if (r.result.failed) return std::string("failed");
        const std::optional<double> v = ConstraintValue(t, i, r.result);
        const bool ok = i < r.result.constraint_values.size() && r.result.constraint_values[i] <= 0.0;
        return (v ? FormatNumber(*v) : std::string("-")) + (ok ? "" : " (!)");
      };
      std::snprintf(line, sizeof(line), " %12s %14s %14s\n", BoundText(c).c_str(), value(result.baseline).c_str(),
                    value(result.best).c_str());
      out << "  " << PadTo(TermName(study, c), 62) << line;
    }
    out << "  (!) = violated\n";
  }
  std::snprintf(line, sizeof(line), "%-64s %12s %14s %14s\n", "feasible", "", result.baseline.result.feasible ? "yes" : "no",
                result.best.result.feasible ? "yes" : "no");
  out << line;
  const ParameterSpace space(t.parameters);
  std::snprintf(line, sizeof(line), "%-40s %-24s %12s %14s %14s\n", "parameter", "bounds", "", "baseline", "best");
  out << line;
  bool any_near = false;
  for (std::size_t i = 0; i < space.size(); ++i) {
    const int near = space.NearBound(i, result.best.values[i]);
    any_near = any_near || near != 0;
    const std::string bounds = "[" + FormatNumber(space[i].lower) + ", " + FormatNumber(space[i].upper) + "]" +
                               (space[i].scale == ParameterScale::kLog ? " log" : "");
    std::snprintf(line, sizeof(line), "  %-38s %-24s %12s %14s %14s%s\n", space[i].path.c_str(), bounds.c_str(), "",
                  FormatNumber(result.baseline.values[i]).c_str(), FormatNumber(result.best.values[i]).c_str(),
                  near < 0 ? "  <- at lower bound" : near > 0 ? "  <- at upper bound" : "");
    out << line;
  }
  if (any_near) out << "  (at a bound: within 1 % of the range; of the log range on a log scale)\n";
  const auto& best_metrics = result.best_all_metrics.empty() ? result.best.result.metrics : result.best_all_metrics;
  if (!best_metrics.empty()) {
    out << "best point:\n";
    for (const auto& [key, metrics] : best_metrics) {
      out << "  " << study.scenarios[key.first].name << " x " << study.controllers[key.second].name << ": "
          << MainMetricsLine(study, key.first, metrics) << "\n";
    }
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

void DefaultCompareLabels(const std::string& file_a, const std::string& file_b, std::string* label_a,
                          std::string* label_b) {
  // The file names; where they are the same, the shortest distinct path ends.
  const auto tail = [](const std::string& path, int parts) {
    std::size_t pos = path.size();
    for (int i = 0; i < parts && pos != std::string::npos && pos > 0; ++i) pos = path.find_last_of('/', pos - 1);
    return pos == std::string::npos ? path : path.substr(pos + 1);
  };
  std::string a = tail(file_a, 1), b = tail(file_b, 1);
  for (int parts = 2; a == b && parts < 16; ++parts) {
    a = tail(file_a, parts);
    b = tail(file_b, parts);
    if (a == file_a && b == file_b) break;
  }
  if (a == b) {
    a += " (A)";
    b += " (B)";
  }
  if (label_a->empty()) *label_a = a;
  if (label_b->empty()) *label_b = b;
}

json CompareStudies(const Study& a, const Study& b, const ComparedRuns& runs, const std::string& label_a,
                    const std::string& label_b) {
  json out;
  out["a"] = {{"name", a.name}, {"file", a.file}, {"label", label_a.empty() ? a.file : label_a}};
  out["b"] = {{"name", b.name}, {"file", b.file}, {"label", label_b.empty() ? b.file : label_b}};
  // Each side's own tuning cost (by the code tune uses), where it has a tuning block.
  if (runs.cost_a) out["a"]["tuning_cost"] = ToJson(*runs.cost_a);
  if (runs.cost_b) out["b"]["tuning_cost"] = ToJson(*runs.cost_b);
  json list = json::array();
  for (const auto& [ia, ib] : runs.pairs) {
    const RunRecord* pa = &runs.a[ia];
    const RunRecord* pb = &runs.b[ib];
    json j;
    j["scenario"] = a.scenarios[pa->scenario].name;
    j["controller_a"] = a.controllers[pa->controller].name;
    j["controller_b"] = b.controllers[pb->controller].name;
    j["status_a"] = ToString(pa->result.status);
    j["status_b"] = ToString(pb->result.status);
    json metrics = json::object();
    const auto entry = [](const std::optional<double>& va, const std::optional<double>& vb) {
      json e = {{"a", NumberOrNull(va)}, {"b", NumberOrNull(vb)}};
      e["diff"] = (va && vb) ? NumberOrNull(*vb - *va) : json(nullptr);
      e["relative"] = (va && vb && *va != 0.0) ? NumberOrNull((*vb - *va) / std::abs(*va)) : json(nullptr);
      return e;
    };
    for (const MetricField<double>& f : kMetricTable<double>) {
      if (!f.per_joint()) {
        std::optional<double> ea, eb;
        if (pa->metrics) ea = f.Of(*pa->metrics, 0);
        if (pb->metrics) eb = f.Of(*pb->metrics, 0);
        metrics[f.name] = entry(ea, eb);
        continue;
      }
      json m;
      bool any = false;
      for (int jn = 0; jn < 2; ++jn) {
        std::optional<double> va, vb;
        if (pa->metrics) va = MetricValue(*pa->metrics, f.name, jn);
        if (pb->metrics) vb = MetricValue(*pb->metrics, f.name, jn);
        if (f.disturbance_only() && !(pa->metrics && pa->metrics->has_disturbance)) continue;
        any = true;
        m["joint_" + std::to_string(jn + 1)] = entry(va, vb);
      }
      if (any) metrics[f.name] = m;
    }
    j["metrics"] = metrics;
    list.push_back(j);
  }
  out["runs"] = list;
  return out;
}

std::string CompareTable(const json& c) {
  std::ostringstream out;
  char line[256];
  const auto side = [&](const char* key) {
    const json& x = c[key];
    out << (key[0] == 'a' ? "A" : "B") << " = " << x["label"].get<std::string>() << " (study " << x["name"].get<std::string>()
        << ", " << x["file"].get<std::string>() << ")";
    if (x.contains("tuning_cost")) {
      const json& tc = x["tuning_cost"];
      out << "; tuning cost " << (tc["cost"].is_null() ? std::string("-") : FormatNumber(tc["cost"].get<double>()))
          << (tc["feasible"].get<bool>() ? " (feasible)" : " (infeasible)");
    }
    out << "\n";
  };
  side("a");
  side("b");
  const auto show = [](const json& v) { return v.is_null() ? std::string("-") : FormatNumber(v.get<double>(), "%.6g"); };
  const auto percent = [](const json& v) {
    return v.is_null() ? std::string("-") : FormatNumber(100.0 * v.get<double>(), "%+.3g") + " %";
  };
  for (const json& r : c["runs"]) {
    out << "\n" << r["scenario"].get<std::string>() << ": " << r["controller_a"].get<std::string>() << " (A, "
        << r["status_a"].get<std::string>() << ") vs " << r["controller_b"].get<std::string>() << " (B, "
        << r["status_b"].get<std::string>() << ")\n";
    std::snprintf(line, sizeof(line), "  %-30s %-6s %14s %14s %14s %12s\n", "metric [unit]", "joint", "A", "B", "B - A",
                  "B vs A");
    out << line;
    for (const auto& m : r["metrics"].items()) {
      const std::string unit = MetricUnit(m.key());
      const std::string name = m.key() + (unit.empty() ? "" : " [" + unit + "]");
      if (const MetricField<double>* f = FindMetric(m.key()); f && !f->per_joint()) {
        std::snprintf(line, sizeof(line), " %-6s %14s %14s %14s %12s\n", "-", show(m.value()["a"]).c_str(),
                      show(m.value()["b"]).c_str(), show(m.value()["diff"]).c_str(),
                      percent(m.value()["relative"]).c_str());
        out << "  " << PadTo(name, 30) << line;
        continue;
      }
      for (const auto& jn : m.value().items()) {
        if (jn.value()["a"].is_null() && jn.value()["b"].is_null()) continue;
        std::snprintf(line, sizeof(line), " %-6s %14s %14s %14s %12s\n", jn.key().substr(6).c_str(),
                      show(jn.value()["a"]).c_str(), show(jn.value()["b"]).c_str(), show(jn.value()["diff"]).c_str(),
                      percent(jn.value()["relative"]).c_str());
        out << "  " << PadTo(name, 30) << line;
      }
    }
  }
  return out.str();
}

std::vector<Figure> ComparisonFigures(const Study& a, const Study& b, const RunRecord& run_a, const RunRecord& run_b,
                                      const std::string& csv_a, const std::string& csv_b, const json& comparison) {
  std::vector<Figure> figures;
  const ScenarioOptions& scenario = a.scenarios[run_a.scenario];
  const bool step = scenario.reference.type == ReferenceType::kStep;
  const std::string stem = scenario.name + "__" + a.controllers[run_a.controller].name;
  const std::string label_a = comparison["a"]["label"].get<std::string>();
  const std::string label_b = comparison["b"]["label"].get<std::string>();
  const std::string title_a = "A " + label_a + ": " + a.controllers[run_a.controller].name;
  const std::string title_b = "B " + label_b + ": " + b.controllers[run_b.controller].name;
  const auto quote = [](const std::string& t) {  // gnuplot single-quoted string
    std::string q;
    for (char ch : t) q += ch == '\'' ? std::string("''") : std::string(1, ch);
    return "'" + q + "'";
  };
  for (const char kind : {'q', 'e', 't'}) {
    if (kind == 'e' && step) continue;
    for (int j = 1; j <= 2; ++j) {
      const std::string js = std::to_string(j);
      std::ostringstream gp;
      gp << "set datafile separator ','\nset grid\nset key below\n"
         << (step ? "set logscale x\nset xrange [" + FormatNumber(a.simulation.output_step) + ":" +
                        FormatNumber(a.simulation.duration) + "]\nset xlabel 't [s] (log scale)'\n"
                  : "set xlabel 't [s]'\n")
         << "set title " << quote(scenario.name + ", joint " + js + ": A = " + label_a + ", B = " + label_b)
         << " noenhanced\n";
      std::string col;
      if (kind == 'q') {
        gp << "set ylabel 'q" << js << " [rad]'\n";
        col = std::to_string(1 + j);
      } else if (kind == 'e') {
        gp << "set ylabel 'e" << js << " = q" << js << " - q" << js << "d [rad]'\n";
        col = "($" + std::to_string(1 + j) + "-$" + std::to_string(5 + j) + ")";
      } else {
        gp << "set ylabel 'applied torque tau" << js << " [N m]'\nset offsets graph 0, 0, 0.06, 0.06\n";
        col = std::to_string(7 + j);
      }
      gp << "plot ";
      if (kind == 'q') {
        gp << quote(csv_a) << " using 1:" << 5 + j << " with lines lw 7 lc rgb '#bbbbbb' title 'reference q" << js
           << "d', ";
      }
      gp << quote(csv_a) << " using 1:" << col << " with lines lw 2 lc rgb '#1f77b4' title " << quote(title_a)
         << " noenhanced, " << quote(csv_b) << " using 1:" << col << " with lines lw 1.5 dt 2 lc rgb '#d62728' title "
         << quote(title_b) << " noenhanced";
      if (kind == 't') {
        for (const auto& [study, label] : {std::pair<const Study*, std::string>{&a, "A"}, {&b, "B"}}) {
          const auto& limit = study->scenarios[label == "A" ? run_a.scenario : run_b.scenario].actuator.torque_limit;
          if (!limit) continue;
          const std::string l = FormatNumber((*limit)[j - 1], "%.10g");
          gp << ", " << l << " with lines dt 3 lc rgb '#555555' title 'torque limit " << label << " +-" << l
             << " N m', -" << l << " with lines dt 3 lc rgb '#555555' notitle";
        }
      }
      gp << "\n";
      figures.push_back({stem + (kind == 'q' ? "_q" : kind == 'e' ? "_e" : "_tau") + js + ".png", gp.str()});
    }
  }
  return figures;
}

std::vector<std::string> WriteComparison(const Study& a, const Study& b, const ComparedRuns& runs, const json& comparison,
                                         const std::string& dir, std::string* warnings) {
  EnsureDirectory(dir);
  std::vector<std::string> written;
  for (const auto& [ia, ib] : runs.pairs) {
    const RunRecord& ra = runs.a[ia];
    const RunRecord& rb = runs.b[ib];
    const std::string stem = a.scenarios[ra.scenario].name + "__" + a.controllers[ra.controller].name;
    const std::string csv_a = dir + "/a__" + stem + ".csv";
    const std::string csv_b = dir + "/b__" + stem + ".csv";
    WriteFileAtomic(csv_a, RunCsv(a, ra));
    WriteFileAtomic(csv_b, RunCsv(b, rb));
    written.push_back(csv_a);
    written.push_back(csv_b);
    for (const Figure& f : ComparisonFigures(a, b, ra, rb, csv_a, csv_b, comparison)) {
      if (RenderPng(f.commands, dir + "/" + f.file, warnings)) written.push_back(dir + "/" + f.file);
    }
  }
  WriteFileAtomic(dir + "/compare.json", comparison.dump(2) + "\n");
  written.push_back(dir + "/compare.json");
  return written;
}

}  // namespace scaratune
