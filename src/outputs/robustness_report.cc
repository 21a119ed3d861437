#include "scaratune/outputs/robustness_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <omp.h>

#include "core/json_reader.h"
#include "scaratune/core/json_number.h"
#include "scaratune/evaluation/cost.h"
#include "scaratune/outputs/report.h"
#include "scaratune/uncertainty/statistics.h"
#include "study/spec_blocks.h"

namespace scaratune {

using nlohmann::json;

namespace {

// Every metric name: the per-joint ones, then those of the run.
std::vector<std::string> MetricNames() {
  std::vector<std::string> names(JointMetricNames().begin(), JointMetricNames().end());
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (!f.per_joint()) names.push_back(f.name);
  }
  return names;
}

int Joints(const std::string& metric) {
  const MetricField<double>* f = FindMetric(metric);
  return f && !f->per_joint() ? 1 : 2;
}

// Metric values of one run, joint j, over the samples that did not fail; `index` gets their sample numbers.
std::vector<double> Values(const RobustnessRun& run, const std::string& metric, int joint,
                           std::vector<std::size_t>* index = nullptr) {
  std::vector<double> out;
  for (std::size_t i = 0; i < run.samples.size(); ++i) {
    const SampleOutcome& s = run.samples[i];
    if (s.status != "ok" || !s.metrics) continue;
    const std::optional<double> v = MetricValue(*s.metrics, metric, joint);
    if (!v || !std::isfinite(*v)) continue;
    out.push_back(*v);
    if (index) index->push_back(i);
  }
  return out;
}

json StatisticsJson(const std::vector<double>& values) {
  if (values.empty()) return nullptr;
  const SampleStatistics s = Summarize(values);
  return json{{"count", s.count}, {"mean", NumberOrNull(s.mean)}, {"std", NumberOrNull(s.std)}, {"min", NumberOrNull(s.min)},
              {"p5", NumberOrNull(s.p5)}, {"p50", NumberOrNull(s.p50)}, {"p95", NumberOrNull(s.p95)}, {"max", NumberOrNull(s.max)}};
}

// Fraction of samples whose run meets every constraint of the tuning block that names this run.
json ConstraintYield(const Study& study, const RobustnessRun& run) {
  if (!study.tuning) return nullptr;
  std::vector<MetricTerm> terms;
  for (const MetricTerm& t : study.tuning->constraints) {
    if (t.controller != run.controller || t.metric.empty()) continue;  // failure_rate: no per-sample bound
    if (std::find(t.scenarios.begin(), t.scenarios.end(), run.scenario) == t.scenarios.end()) continue;
    MetricTerm one = t;
    one.scenarios = {run.scenario};
    terms.push_back(one);
  }
  if (terms.empty() || run.samples.empty()) return nullptr;
  long met = 0;
  for (const SampleOutcome& s : run.samples) {
    if (s.status != "ok" || !s.metrics) continue;
    std::vector<RunRecord> records(1);
    records[0].scenario = run.scenario;
    records[0].controller = run.controller;
    records[0].metrics = s.metrics;
    bool ok = true;
    for (const MetricTerm& t : terms) {
      const std::optional<double> v = TermValue(t, records, study.controllers.size());
      ok = ok && v && std::isfinite(*v) && (!t.max || *v <= *t.max) && (!t.min || *v >= *t.min);
    }
    met += ok ? 1 : 0;
  }
  return static_cast<double>(met) / static_cast<double>(run.samples.size());
}

json SensitivityJson(const SampleSet& samples, const RobustnessRun& run) {
  json out = json::array();
  for (const std::string& metric : MetricNames()) {
    for (int j = 0; j < Joints(metric); ++j) {
      std::vector<std::size_t> index;
      const std::vector<double> y = Values(run, metric, j, &index);
      if (y.size() < 3) continue;
      std::vector<std::vector<double>> x;
      for (std::size_t i : index) x.push_back(samples.values(i));
      const std::vector<std::optional<double>> src = StandardizedRegression(x, y);
      for (std::size_t k = 0; k < samples.parameters().size(); ++k) {
        std::vector<double> xk;
        for (const auto& row : x) xk.push_back(row[k]);
        json e = {{"parameter", samples.parameters()[k].path}, {"metric", metric},
                  {"joint", Joints(metric) == 1 ? json(nullptr) : json(j + 1)},
                  {"spearman", NumberOrNull(Spearman(xk, y))}, {"src", NumberOrNull(src[k])}};
        out.push_back(e);
      }
    }
  }
  return out;
}

std::string RunName(const Study& study, const RobustnessRun& run) {
  return study.scenarios[run.scenario].name + "__" + study.controllers[run.controller].name;
}

std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("'") : std::string(1, c);
  return out + "\"";
}

std::string DistributionPlot(const Study& study, const RobustnessResult& result, const std::string& metric) {
  std::vector<std::string> labels;
  std::vector<std::vector<double>> columns;
  double lo = INFINITY, hi = -INFINITY;
  for (const RobustnessRun& run : result.runs) {
    for (int j = 0; j < Joints(metric); ++j) {
      std::vector<double> v = Values(run, metric, j);
      if (v.empty()) continue;
      for (double x : v) lo = std::min(lo, x), hi = std::max(hi, x);
      labels.push_back(study.scenarios[run.scenario].name + " " + study.controllers[run.controller].name +
                       (Joints(metric) == 2 ? " j" + std::to_string(j + 1) : ""));
      columns.push_back(std::move(v));
    }
  }
  if (columns.empty()) return "";
  std::size_t rows = 0;
  for (const auto& c : columns) rows = std::max(rows, c.size());
  std::ostringstream gp;
  gp << "set termoption noenhanced\nset datafile missing 'NaN'\nset style fill solid 0.3 border -1\nset style boxplot outliers pointtype 7\n"
     << "set pointsize 0.3\nset grid ytics\nset key off\nset title " << Quoted(metric) << "\nset xtics rotate by -30 (";
  for (std::size_t c = 0; c < labels.size(); ++c) gp << (c ? ", " : "") << Quoted(labels[c]) << " " << c + 1;
  gp << ")\nset xrange [0.5:" << labels.size() + 0.5 << "]\n";
  if (lo > 0.0 && hi / lo > 1e3) gp << "set logscale y\n";
  if (hi == lo) gp << "set yrange [" << lo - 0.1 * std::abs(lo) - 1e-12 << ":" << hi + 0.1 * std::abs(hi) + 1e-12 << "]\n";
  gp << "$d << EOD\n";
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      gp << (c ? " " : "") << (r < columns[c].size() ? FormatNumber(columns[c][r], "%.9g") : std::string("NaN"));
    }
    gp << "\n";
  }
  gp << "EOD\nplot for [c=1:" << columns.size() << "] $d using (c):(column(c)) with boxplot lc c\n";
  return gp.str();
}

std::string TornadoPlot(const Study& study, const RobustnessRun& run, const json& sensitivity) {
  std::vector<std::pair<double, std::string>> bars;
  for (const json& e : sensitivity) {
    if (e["spearman"].is_null()) continue;
    std::string label = e["parameter"].get<std::string>() + " : " + e["metric"].get<std::string>();
    if (!e["joint"].is_null()) label += " j" + std::to_string(e["joint"].get<int>());
    bars.emplace_back(e["spearman"].get<double>(), label);
  }
  if (bars.empty()) return "";
  std::sort(bars.begin(), bars.end(), [](const auto& a, const auto& b) { return std::abs(a.first) > std::abs(b.first); });
  if (bars.size() > 16) bars.resize(16);
  std::reverse(bars.begin(), bars.end());  // largest at the top
  std::ostringstream gp;
  gp << "set termoption noenhanced\nset title " << Quoted(RunName(study, run) + ": Spearman rank correlation")
     << "\nset key off\n"
     << "set xrange [-1:1]\nset yrange [-0.6:" << bars.size() - 0.4 << "]\nset grid xtics\nset style fill solid 0.5\n"
     << "set xzeroaxis\nset lmargin 48\n$t << EOD\n";
  for (const auto& [v, label] : bars) gp << Quoted(label) << " " << FormatNumber(v, "%.6g") << "\n";
  gp << "EOD\nplot $t using ($2/2):0:($2<0?$2:0):($2<0?0:$2):($0-0.35):($0+0.35):ytic(1) with boxxyerror lc rgb '#4060a0'\n";
  return gp.str();
}

std::string Cell(const json& stats, const char* key) {
  if (!stats.is_object() || stats[key].is_null()) return "-";
  return FormatNumber(stats[key].get<double>(), "%.4g");
}

// "a / b" for a per-joint metric, "a" for control_energy.
std::string Pair(const json& metric_stats, const char* key) {
  if (metric_stats.is_array()) return Cell(metric_stats[0], key) + " / " + Cell(metric_stats[1], key);
  return Cell(metric_stats, key);
}

const char* kTableMetrics[] = {"settling_time", "overshoot", "steady_state_error", "peak_torque", "iae", "control_energy"};

}  // namespace

json RobustnessJson(const Study& study, const SampleSet& samples, const RobustnessResult& result) {
  json out;
  out["name"] = study.name;
  out["samples"] = samples.size();
  out["sampling"] = ToString(samples.options().sampling);
  out["seed"] = samples.options().seed;
  json paths = json::array();
  for (const UncertainParameter& p : samples.parameters()) paths.push_back(p.path);
  out["parameters"] = paths;
  out["uncertainty"] = UncertaintyJson(samples.options());
  json runs = json::array();
  for (const RobustnessRun& run : result.runs) {
    json failures = {{"total", 0}, {"rejected", 0}, {"diverged", 0}, {"max_steps", 0}};
    for (const SampleOutcome& s : run.samples) {
      if (s.status == "ok") continue;
      failures["total"] = failures["total"].get<long>() + 1;
      failures[s.status] = failures.value(s.status, 0L) + 1;
    }
    json stats = json::object();
    for (const std::string& metric : MetricNames()) {
      if (Joints(metric) == 1) {
        const json s = StatisticsJson(Values(run, metric, 0));
        if (!s.is_null()) stats[metric] = s;
        continue;
      }
      const json s1 = StatisticsJson(Values(run, metric, 0)), s2 = StatisticsJson(Values(run, metric, 1));
      if (!s1.is_null() || !s2.is_null()) stats[metric] = json::array({s1, s2});
    }
    const double n = static_cast<double>(run.samples.size());
    runs.push_back({{"scenario", study.scenarios[run.scenario].name},
                    {"controller", study.controllers[run.controller].name},
                    {"failures", failures},
                    {"failure_rate", n > 0 ? failures["total"].get<double>() / n : 0.0},
                    {"constraint_yield", ConstraintYield(study, run)},
                    {"statistics", stats},
                    {"sensitivity", SensitivityJson(samples, run)}});
  }
  out["runs"] = runs;
  out["simulations"] = result.simulations;
  out["wall_time_s"] = result.wall_time_s;
  out["provenance"] = Provenance(study);
  return out;
}

std::string SamplesCsv(const Study& study, const SampleSet& samples, const RobustnessResult& result) {
  std::ostringstream out;
  out << "sample,scenario,controller,status";
  for (const UncertainParameter& p : samples.parameters()) out << ',' << p.path;
  const std::vector<std::string> names = MetricNames();
  for (const std::string& m : names) {
    if (Joints(m) == 1) {
      out << ',' << m;
    } else {
      out << ',' << m << "_1," << m << "_2";
    }
  }
  out << '\n';
  for (std::size_t i = 0; i < samples.size(); ++i) {
    for (const RobustnessRun& run : result.runs) {
      const SampleOutcome& s = run.samples[i];
      out << i << ',' << study.scenarios[run.scenario].name << ',' << study.controllers[run.controller].name << ','
          << s.status;
      for (double v : samples.values(i)) out << ',' << FormatNumber(v, "%.17g");
      for (const std::string& m : names) {
        for (int j = 0; j < Joints(m); ++j) {
          out << ',';
          if (!s.metrics) continue;
          const std::optional<double> v = MetricValue(*s.metrics, m, j);
          if (v && std::isfinite(*v)) out << FormatNumber(*v, "%.10g");
        }
      }
      out << '\n';
    }
  }
  return out.str();
}

std::vector<std::string> WriteRobustnessOutputs(const Study& study, const SampleSet& samples,
                                                const RobustnessResult& result, const std::string& dir,
                                                std::string* warnings, int threads) {
  EnsureDirectory(dir);
  std::vector<std::string> written;
  const json doc = RobustnessJson(study, samples, result);
  WriteFileAtomic(dir + "/robustness.json", doc.dump(2) + "\n");
  written.push_back(dir + "/robustness.json");
  WriteFileAtomic(dir + "/samples.csv", SamplesCsv(study, samples, result));
  written.push_back(dir + "/samples.csv");
  struct Figure {
    std::string commands, png, warnings;
    bool ok = false;
  };
  std::vector<Figure> figures;
  for (const std::string& metric : MetricNames()) {
    Figure f{DistributionPlot(study, result, metric), dir + "/dist_" + metric + ".png", "", false};
    if (!f.commands.empty()) figures.push_back(std::move(f));
  }
  for (std::size_t r = 0; r < result.runs.size(); ++r) {
    Figure f{TornadoPlot(study, result.runs[r], doc["runs"][r]["sensitivity"]),
             dir + "/tornado_" + RunName(study, result.runs[r]) + ".png", "", false};
    if (!f.commands.empty()) figures.push_back(std::move(f));
  }
  // gnuplot takes 0.1-0.2 s a figure: a serial tail as long as the batch's unless rendered side by side.
  const int n = static_cast<int>(figures.size());
  const int workers = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(workers) if (workers > 1 && n > 1)
  for (int i = 0; i < n; ++i) {
    Figure& f = figures[static_cast<std::size_t>(i)];
    f.ok = RenderPng(f.commands, f.png, &f.warnings, 1000, 560);
  }
  for (const Figure& f : figures) {
    if (f.ok) written.push_back(f.png);
    // Without gnuplot, one warning rather than one per figure.
    if (f.warnings.find("gnuplot not found") == std::string::npos || warnings->find("gnuplot not found") == std::string::npos) {
      *warnings += f.warnings;
    }
  }
  return written;
}

std::string RobustnessTable(const json& doc) {
  std::ostringstream out;
  out << doc["samples"].get<long>() << " samples (" << doc["sampling"].get<std::string>() << ", seed "
      << doc["seed"].get<std::uint64_t>() << "); joint 1 / joint 2\n";
  char line[256];
  for (const json& run : doc["runs"]) {
    std::snprintf(line, sizeof(line), "%s x %s: failure rate %.4g (%ld of %ld)", run["scenario"].get<std::string>().c_str(),
                  run["controller"].get<std::string>().c_str(), run["failure_rate"].get<double>(),
                  run["failures"]["total"].get<long>(), doc["samples"].get<long>());
    out << line;
    if (!run["constraint_yield"].is_null()) out << ", constraint yield " << FormatNumber(run["constraint_yield"].get<double>(), "%.4g");
    out << "\n";
    std::snprintf(line, sizeof(line), "  %-20s %-25s %-25s\n", "metric", "p50", "p95");
    out << line;
    for (const char* m : kTableMetrics) {
      if (!run["statistics"].contains(m)) continue;
      const json& s = run["statistics"][m];
      std::snprintf(line, sizeof(line), "  %-20s %-25s %-25s\n", m, Pair(s, "p50").c_str(), Pair(s, "p95").c_str());
      out << line;
    }
  }
  return out.str();
}

bool ReadRobustnessResult(const std::string& path, json* out) {
  json doc = ReadJsonFile(path);
  if (!doc.is_object() || !doc.contains("runs") || !doc.contains("sampling") || !doc.contains("samples") ||
      !doc["runs"].is_array()) {
    return false;
  }
  const JsonReader r(path);
  for (std::size_t i = 0; i < doc["runs"].size(); ++i) {
    const json& run = doc["runs"][i];
    const std::string p = "/runs/" + std::to_string(i);
    if (!run.is_object() || !run.contains("scenario") || !run["scenario"].is_string() || !run.contains("controller") ||
        !run["controller"].is_string() || !run.contains("statistics") || !run["statistics"].is_object() ||
        !run.contains("failure_rate") || !run["failure_rate"].is_number()) {
      r.Fail(p, "not a run of a robustness result (needs scenario, controller, failure_rate, statistics)");
    }
  }
  *out = std::move(doc);
  return true;
}

json CompareRobustness(const json& a, const json& b) {
  json rows = json::array();
  for (const json& ra : a["runs"]) {
    for (const json& rb : b["runs"]) {
      if (ra["scenario"] != rb["scenario"] || ra["controller"] != rb["controller"]) continue;
      json metrics = json::object();
      for (const char* m : kTableMetrics) {
        if (!ra["statistics"].contains(m) && !rb["statistics"].contains(m)) continue;
        const json sa = ra["statistics"].value(m, json()), sb = rb["statistics"].value(m, json());
        metrics[m] = {{"a", {{"p50", Pair(sa, "p50")}, {"p95", Pair(sa, "p95")}}},
                      {"b", {{"p50", Pair(sb, "p50")}, {"p95", Pair(sb, "p95")}}}};
      }
      rows.push_back({{"scenario", ra["scenario"]}, {"controller", ra["controller"]},
                      {"failure_rate", {{"a", ra["failure_rate"]}, {"b", rb["failure_rate"]}}}, {"metrics", metrics}});
    }
  }
  return json{{"a", a.value("name", "")}, {"b", b.value("name", "")}, {"runs", rows}};
}

std::string CompareRobustnessTable(const json& c) {
  std::ostringstream out;
  char line[320];
  out << "A = " << c["a"].get<std::string>() << ", B = " << c["b"].get<std::string>() << "; joint 1 / joint 2\n";
  if (c["runs"].empty()) out << "no run (scenario x controller) in common\n";
  for (const json& run : c["runs"]) {
    out << run["scenario"].get<std::string>() << " x " << run["controller"].get<std::string>() << ": failure rate A "
        << FormatNumber(run["failure_rate"]["a"].get<double>(), "%.4g") << ", B "
        << FormatNumber(run["failure_rate"]["b"].get<double>(), "%.4g") << "\n";
    std::snprintf(line, sizeof(line), "  %-20s %-23s %-23s %-23s %-23s\n", "metric", "A p50", "B p50", "A p95", "B p95");
    out << line;
    for (const auto& [m, v] : run["metrics"].items()) {
      std::snprintf(line, sizeof(line), "  %-20s %-23s %-23s %-23s %-23s\n", m.c_str(),
                    v["a"]["p50"].get<std::string>().c_str(), v["b"]["p50"].get<std::string>().c_str(),
                    v["a"]["p95"].get<std::string>().c_str(), v["b"]["p95"].get<std::string>().c_str());
      out << line;
    }
  }
  return out.str();
}

}  // namespace scaratune
