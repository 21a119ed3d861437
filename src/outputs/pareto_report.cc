#include "scaratune/outputs/pareto_report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace scaratune {

using nlohmann::json;

namespace {

std::string ObjectiveName(const Study& study, const MetricTerm& t) {
  std::string joint = t.joint == JointSelector::kJoint1   ? "1"
                      : t.joint == JointSelector::kJoint2 ? "2"
                      : t.joint == JointSelector::kMax    ? "max"
                                                          : "sum";
  std::string scenarios;
  for (std::size_t s : t.scenarios) scenarios += (scenarios.empty() ? "" : "+") + study.scenarios[s].name;
  std::string name = t.metric;
  if (const MetricField<double>* f = FindMetric(t.metric); f && f->per_joint()) name += "[" + joint + "]";
  name += " " + std::string(t.aggregate == Aggregate::kWorst ? "worst " : "") + scenarios;
  if (t.over_uncertainty) {
    name = t.statistic == SampleStatistic::kFailureRate ? "failure_rate " + scenarios
           : t.statistic == SampleStatistic::kQuantile  ? "Q" + FormatNumber(t.q) + " " + name
           : t.statistic == SampleStatistic::kCvar      ? "CVaR" + FormatNumber(t.q) + " " + name
                                                        : std::string(ToString(t.statistic)) + " " + name;
  }
  if (t.weight != 1.0 || t.scale != 1.0) name += " x" + FormatNumber(t.weight / t.scale);
  return name;
}

json ObjectiveNames(const Study& study) {
  json names = json::array();
  for (const MetricTerm& t : study.pareto->objectives) names.push_back(ObjectiveName(study, t));
  return names;
}

json MetricsJson(const Study& study, const CostResult& r) {
  json m = json::object();
  for (const auto& [key, metrics] : r.metrics) {
    m[study.scenarios[key.first].name + "/" + study.controllers[key.second].name] = ToJson(metrics);
  }
  return m;
}

}  // namespace

json ParetoResultJson(const Study& study, const ParetoResult& result) {
  const ParameterSpace space(study.tuning->parameters);
  json front = json::array();
  for (const EvaluationRecord& e : result.front) {
    front.push_back({{"parameters", space.ValuesJson(e.values)},
                     {"objectives", e.result.objective_terms},
                     {"evaluation", e.evaluation},
                     {"metrics", MetricsJson(study, e.result)}});
  }
  json baseline = ToJson(result.baseline.result);
  baseline["parameters"] = space.ValuesJson(result.baseline.values);
  baseline["objectives"] = result.baseline.result.objective_terms;
  baseline["dominated_by_front"] = result.baseline_dominated;
  baseline["additive_epsilon"] = result.baseline_epsilon;
  baseline["dominating_point"] = result.dominating_point;
  baseline["relative_improvement"] = result.relative_improvement;
  return {{"name", study.name},
          {"status", result.status},
          {"method", ToString(study.pareto->method)},
          {"objectives", ObjectiveNames(study)},
          {"reference_point", result.reference_point},
          {"reference_point_source", result.reference_given ? "given" : "derived from the baseline and the front"},
          {"hypervolume", result.hypervolume},
          {"feasible_found", !result.front.empty()},
          {"front", front},
          {"knee", result.knee},
          {"evaluations", result.evaluations},
          {"failed_evaluations", result.failures},
          {"baseline", baseline},
          {"sub_runs", result.sub_runs},
          {"wall_time_s", result.wall_time_s},
          {"provenance", Provenance(study)}};
}

std::vector<std::string> WriteParetoOutputs(const Study& study, const ParetoResult& result, const std::string& dir,
                                            std::string* warnings) {
  EnsureDirectory(dir);
  EnsureDirectory(dir + "/front");
  const ParameterSpace space(study.tuning->parameters);
  const json resolved = ResolvedJson(study);
  std::vector<std::string> written;
  const std::size_t m = study.pareto->objectives.size();

  const json objectives = ObjectiveNames(study);
  std::ostringstream csv;
  csv << "index";
  for (std::size_t k = 0; k < m; ++k) csv << ",f" << k + 1;
  for (std::size_t i = 0; i < space.size(); ++i) csv << ",\"" << space[i].path << "\"";
  csv << "\n";
  for (std::size_t i = 0; i < result.front.size(); ++i) {
    const EvaluationRecord& e = result.front[i];
    csv << i;
    for (double v : e.result.objective_terms) csv << ',' << FormatNumber(v, "%.17g");
    for (double v : e.values) csv << ',' << FormatNumber(v, "%.17g");
    csv << "\n";
    const std::string spec = dir + "/front/" + std::to_string(i) + ".json";
    WriteFileAtomic(spec,
                    RelocatedDocument(space.WriteInto(study.source, resolved, e.values), study.file, spec).dump(2) + "\n");
    written.push_back(spec);
  }
  WriteFileAtomic(dir + "/front.csv", csv.str());
  written.push_back(dir + "/front.csv");
  WriteFileAtomic(dir + "/pareto.json", ParetoResultJson(study, result).dump(2) + "\n");
  written.push_back(dir + "/pareto.json");

  if (!result.front.empty()) {
    // Baseline and knee as inline data blocks.
    std::ostringstream gp;
    const auto point = [&](const std::vector<double>& f, std::size_t a, std::size_t b) {
      return FormatNumber(f[a], "%.17g") + "," + FormatNumber(f[b], "%.17g");
    };
    const std::vector<double>& base = result.baseline.result.objective_terms;
    const std::vector<double>& knee = result.front[result.knee].result.objective_terms;
    std::vector<std::pair<std::size_t, std::size_t>> panels = {{0, 1}};
    if (m == 3) panels = {{0, 1}, {0, 2}, {1, 2}};
    gp << "set datafile separator ','\nset grid\nset key top right\n";
    if (m == 3) gp << "set multiplot layout 1,3 title '" << study.name << ": Pareto front (pairwise)' noenhanced\n";
    // Log axes where an objective spans more than two decades.
    const auto wide = [&](std::size_t k) {
      double lo = INFINITY, hi = 0.0;
      for (const EvaluationRecord& e : result.front) {
        lo = std::min(lo, e.result.objective_terms[k]);
        hi = std::max(hi, e.result.objective_terms[k]);
      }
      return lo > 0.0 && hi / lo > 100.0;
    };
    for (const auto& [a, b] : panels) {
      gp << (wide(a) ? "set logscale x\n" : "unset logscale x\n") << (wide(b) ? "set logscale y\n" : "unset logscale y\n");
      gp << "set xlabel '" << objectives[a].get<std::string>() << "' noenhanced\n"
         << "set ylabel '" << objectives[b].get<std::string>() << "' noenhanced\n";
      if (m == 2) gp << "set title '" << study.name << ": Pareto front' noenhanced\n";
      gp << "$base << EOD\n" << (result.baseline.result.failed ? std::string("nan,nan") : point(base, a, b)) << "\nEOD\n"
         << "$knee << EOD\n" << point(knee, a, b) << "\nEOD\n"
         << "plot '" << dir << "/front.csv' every ::1 using " << a + 2 << ":" << b + 2
         << " with points pt 7 ps 0.8 lc rgb '#1f77b4' title 'front', "
         << "$knee using 1:2 with points pt 6 ps 2 lw 2 lc rgb '#2ca02c' title 'knee', "
         << "$base using 1:2 with points pt 9 ps 2 lc rgb '#d62728' title 'baseline (spec gains)'\n";
    }
    if (m == 3) gp << "unset multiplot\n";
    if (RenderPng(gp.str(), dir + "/front.png", warnings, m == 3 ? 1500 : 900, m == 3 ? 500 : 540)) written.push_back(dir + "/front.png");
  }
  return written;
}

std::string ParetoTable(const Study& study, const ParetoResult& result) {
  std::ostringstream out;
  const std::size_t m = study.pareto->objectives.size();
  out << "front: " << result.front.size() << " points, hypervolume " << FormatNumber(result.hypervolume) << " (reference";
  for (double r : result.reference_point) out << " " << FormatNumber(r);
  out << "), " << result.evaluations << " evaluations, " << FormatNumber(result.wall_time_s, "%.1f") << " s\n";
  out << FailureLine(result.failures, study.tuning->failure_cost);
  for (std::size_t k = 0; k < m; ++k) out << "  f" << k + 1 << " = " << ObjectiveName(study, study.pareto->objectives[k]) << "\n";
  const auto row = [&](const std::string& label, const std::vector<double>& f) {
    out << "  " << label;
    for (double v : f) out << " " << FormatNumber(v, "%14.6g");
    out << "\n";
  };
  for (std::size_t i = 0; i < result.front.size(); ++i) {
    row((i == result.knee ? "knee " : "     ") + FormatNumber(static_cast<double>(i), "%4.0f"), result.front[i].result.objective_terms);
  }
  if (result.baseline.result.failed) {
    out << "baseline (the spec's gains) failed: " << result.baseline.result.failure << "\n";
    return out.str();
  }
  row("baseline ", result.baseline.result.objective_terms);
  out << "baseline (the spec's gains) is " << (result.baseline_dominated ? "" : "not ")
      << "dominated by the front; additive epsilon " << FormatNumber(result.baseline_epsilon)
      << " of the front's range (negative: some front point is better in every objective by that much)\n";
  if (result.dominating_point >= 0) {
    out << "front point " << result.dominating_point << " dominates it, better by";
    for (double r : result.relative_improvement) out << " " << FormatNumber(100.0 * r, "%.3g") << " %";
    out << " (per objective, relative to the baseline)\n";
  }
  return out.str();
}

}  // namespace scaratune
