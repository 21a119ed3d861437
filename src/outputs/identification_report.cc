#include "scaratune/outputs/identification_report.h"

#include <cmath>
#include <cstdio>

#include "scaratune/core/files.h"
#include "scaratune/core/json_number.h"
#include "scaratune/outputs/report.h"

namespace scaratune {

using nlohmann::json;

namespace {

// Row k of K as {parameter, coefficient} pairs, the nonzero entries only.
json Combination(const BaseParameters& base, int k) {
  json out = json::array();
  for (int p = 0; p < base.K.cols(); ++p) {
    const double c = base.K(k, p);
    if (c != 0.0) out.push_back({{"parameter", base.standard_names[static_cast<std::size_t>(p)]}, {"coefficient", c}});
  }
  return out;
}

json Vector(const Eigen::VectorXd& v) {
  json out = json::array();
  for (int i = 0; i < v.size(); ++i) out.push_back(NumberOrNull(v(i)));
  return out;
}

}  // namespace

json IdentificationReportJson(const Study& study, const IdentificationResult& r) {
  const IdentificationOptions& o = *study.identification;
  const LeastSquaresResult& fit = r.fit;
  json base = json::array();
  for (int k = 0; k < r.base.rank(); ++k) {
    base.push_back({{"name", r.base.names[static_cast<std::size_t>(k)]},
                    {"estimate", NumberOrNull(fit.estimate(k))},
                    {"standard_error", NumberOrNull(fit.standard_error(k))},
                    {"combination", Combination(r.base, k)}});
  }
  json correlation = json::array();
  for (int k = 0; k < fit.correlation.rows(); ++k) correlation.push_back(Vector(fit.correlation.row(k).transpose()));
  json out;
  out["name"] = study.name;
  out["method"] = ToString(o.method);
  out["robot"] = o.robot_path;
  out["data"] = o.data_path;
  out["joints"] = r.joints;
  out["unknowns"] = r.unknowns;
  out["samples"] = {{"logged", r.samples_logged}, {"used", r.samples_used}, {"edge", r.edge_samples},
                    {"rate_hz", r.sample_rate}};
  out["filter"] = {{"cutoff_hz", r.cutoff_hz}, {"order", r.order}, {"dq", r.dq_logged ? "logged" : "derived"}};
  out["noise"] = {{"model", ToString(r.noise)}, {"sigma", Vector(fit.sigma)}};
  out["base_parameters"] = base;
  out["correlation"] = correlation;
  out["condition_number"] = NumberOrNull(fit.condition_number);
  out["residual_rms"] = Vector(fit.residual_rms);
  out["rank_decision"] = {{"smallest_independent", r.base.smallest_independent},
                          {"largest_dependent", r.base.largest_dependent}};
  out["warnings"] = fit.warnings;
  out["wall_time_s"] = r.wall_time_s;
  out["provenance"] = Provenance(study);
  return out;
}

std::string WriteIdentificationOutputs(const Study& study, const IdentificationResult& result, const std::string& dir) {
  EnsureDirectory(dir);
  const std::string path = dir + "/identification.json";
  WriteFileAtomic(path, IdentificationReportJson(study, result).dump(2) + "\n");
  return path;
}

std::string IdentificationTable(const IdentificationResult& r) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%d base parameters from %d of %d samples (%g Hz, filter %g Hz, q-dot %s):\n",
                r.base.rank(), r.samples_used, r.samples_logged, r.sample_rate, r.cutoff_hz,
                r.dq_logged ? "logged" : "derived");
  out += line;
  std::snprintf(line, sizeof line, "  %14s  %12s  %8s  %s\n", "estimate", "std. error", "rel.", "combination");
  out += line;
  for (int k = 0; k < r.base.rank(); ++k) {
    const double e = r.fit.estimate(k), se = r.fit.standard_error(k);
    std::snprintf(line, sizeof line, "  %14.7g  %12.4g  %7.2g%%  %s\n", e, se, e != 0.0 ? 100.0 * se / std::abs(e) : 0.0,
                  r.base.names[static_cast<std::size_t>(k)].c_str());
    out += line;
  }
  std::snprintf(line, sizeof line, "condition number %.4g; residual RMS per joint:", r.fit.condition_number);
  out += line;
  for (int j = 0; j < r.fit.residual_rms.size(); ++j) {
    std::snprintf(line, sizeof line, " %s %.4g", r.joints[static_cast<std::size_t>(j)].c_str(), r.fit.residual_rms(j));
    out += line;
  }
  out += "\n";
  return out;
}

}  // namespace scaratune
