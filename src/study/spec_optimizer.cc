#include "study/spec_optimizer.h"


#include <cctype>
#include <cstdio>
#include <limits>
#include <set>

namespace scaratune {

using nlohmann::json;

namespace {

struct ChoiceRow {
  PagmoAlgorithm algorithm;
  const char* name;
  std::set<std::string> values;
};
const ChoiceRow kChoices[] = {
    {PagmoAlgorithm::kMoead, "weight_generation", {"grid", "low discrepancy", "random"}},
    {PagmoAlgorithm::kMoead, "decomposition", {"tchebycheff", "weighted", "bi"}},
    {PagmoAlgorithm::kNspso, "diversity_mechanism", {"crowding distance", "niche count", "max min"}},
};

// "sade, de1220" for the algorithms that have option `name`.
std::string OwnersOf(const std::string& name) {
  std::string out;
  const auto add = [&](PagmoAlgorithm a) { out += (out.empty() ? "" : ", ") + std::string(ToString(a)); };
  for (PagmoAlgorithm a : PagmoAlgorithms()) {
    for (const PagmoOptionInfo& info : PagmoAlgorithmOptions(a)) {
      if (info.name == name) add(a);
    }
  }
  for (const ChoiceRow& row : kChoices) {
    if (row.name == name) add(row.algorithm);
  }
  return out;
}

std::string Plain(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

std::string Quoted(const std::set<std::string>& values) {
  std::string out;
  for (const std::string& v : values) out += (out.empty() ? "\"" : ", \"") + v + "\"";
  return out;
}

}  // namespace

std::string PagmoParetoMethod(const json& doc) {
  if (!doc.is_object() || !JsonReader::Has(doc, "pareto") || !doc["pareto"].is_object()) return "";
  const json& pareto = doc["pareto"];
  if (!JsonReader::Has(pareto, "method") || !pareto["method"].is_string()) return "";
  PagmoAlgorithm a;
  const std::string method = pareto["method"].get<std::string>();
  return FromString(method, &a) && IsMultiObjective(a) ? method : "";
}

void ReadPagmoOptimizer(const JsonReader& r, const json& j, const std::string& p, const std::string& default_algorithm,
                        PagmoOptions* o) {
  std::set<std::string> keys{"library", "algorithm", "population", "generations", "seed"};
  for (const OptionRow& row : kOptions) keys.insert(row.info.name);
  for (const ChoiceRow& row : kChoices) keys.insert(row.name);
  r.CheckObject(j, p, keys);
  if (JsonReader::Has(j, "algorithm")) {
    o->algorithm = r.Choice<PagmoAlgorithm>(j["algorithm"], p + "/algorithm",
                                            PagmoAlgorithmList(false) + " or " + PagmoAlgorithmList(true));
  } else if (!default_algorithm.empty()) {
    FromString(default_algorithm, &o->algorithm);
  }
  const std::string name = ToString(o->algorithm);
  if (JsonReader::Has(j, "population")) o->population = r.Integer(j["population"], p + "/population", 1, 1000);
  if (o->population < MinimumPopulation(o->algorithm)) {
    r.Fail(p + "/population", name + " needs a population of at least " + std::to_string(MinimumPopulation(o->algorithm)) +
                                  ", got " + std::to_string(o->population));
  }
  if (o->algorithm == PagmoAlgorithm::kNsga2 && o->population % 4 != 0) {
    r.Fail(p + "/population", "nsga2 needs a population that is a multiple of 4, got " + std::to_string(o->population));
  }
  if (JsonReader::Has(j, "generations")) o->generations = r.Integer(j["generations"], p + "/generations", 1, 1000000);
  if (JsonReader::Has(j, "seed")) o->seed = static_cast<std::uint64_t>(r.Integer(j["seed"], p + "/seed", 0, 4294967295L));

  o->options.clear();
  for (const auto& [key, value] : j.items()) {
    if (keys.count(key) == 0 || key == "library" || key == "algorithm" || key == "population" ||
        key == "generations" || key == "seed" || value.is_null()) {
      continue;
    }
    const std::string kp = p + "/" + PointerToken(key);
    const OptionRow* own = nullptr;
    for (const OptionRow& row : kOptions) {
      if (row.algorithm == o->algorithm && key == row.info.name) own = &row;
    }
    const ChoiceRow* choice = nullptr;
    for (const ChoiceRow& row : kChoices) {
      if (row.algorithm == o->algorithm && key == row.name) choice = &row;
    }
    if (!own && !choice) r.Fail(kp, "\"" + key + "\" is an option of " + OwnersOf(key) + ", not of " + name);
    if (choice) {
      const std::string v = r.String(value, kp);
      if (choice->values.count(v) == 0) r.Expected(kp, value, "one of " + Quoted(choice->values));
      if (key == "weight_generation") o->weight_generation = v;
      if (key == "decomposition") o->decomposition = v;
      if (key == "diversity_mechanism") o->diversity_mechanism = v;
      continue;
    }
    const PagmoOptionInfo& info = own->info;
    double v = 0.0;
    if (info.integer) {
      v = static_cast<double>(r.Integer(value, kp, static_cast<long>(info.lower), static_cast<long>(info.upper)));
    } else {
      v = r.Number(value, kp);
      if (!(v >= info.lower && v <= info.upper)) {
        r.Expected(kp, value, "a number in [" + Plain(info.lower) + ", " + Plain(info.upper) + "]");
      }
    }
    o->options.push_back({key, v});
  }
  if (o->algorithm == PagmoAlgorithm::kGaco && o->Option("ker", 0) > static_cast<double>(o->population)) {
    r.Fail(p + "/ker", "gaco's kernel ker = " + Plain(o->Option("ker", 0)) + " exceeds the population " +
                           std::to_string(o->population));
  }
  if (o->algorithm == PagmoAlgorithm::kMoead && o->Option("neighbours", 0) >= static_cast<double>(o->population)) {
    r.Fail(p + "/neighbours", "moead's neighbours = " + Plain(o->Option("neighbours", 0)) +
                                  " must be below the population " + std::to_string(o->population));
  }
}

void CheckPagmoStudy(const JsonReader& r, const json& doc, const Study& study) {
  if (!study.tuning || study.tuning->optimizer.library != OptimizerLibrary::kPagmo) return;
  const PagmoOptions& o = study.tuning->optimizer.pagmo;
  const std::string p = "/tuning/optimizer";
  const std::string name = ToString(o.algorithm);
  const std::string method = PagmoParetoMethod(doc);
  if (study.pareto) {
    if (method.empty()) {
      r.Fail("/pareto/method", "with \"library\": \"pagmo\" the method is a pagmo algorithm: one of " +
                                   PagmoAlgorithmList(true));
    }
    if (method != name) {
      r.Fail(p + "/algorithm", "the pareto method is \"" + method + "\"; leave \"algorithm\" out or give the same name");
    }
  } else if (IsMultiObjective(o.algorithm)) {
    r.Fail(p + "/algorithm", name + " is multi-objective: use it as the pareto block's \"method\"; for tune use one of " +
                                 PagmoAlgorithmList(false));
  }
  // pagmo's own verdict on the algorithm (a dry run) is the backend's: search/study_check.h.
}

}  // namespace scaratune
