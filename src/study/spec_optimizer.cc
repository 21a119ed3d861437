#include "study/spec_optimizer.h"

#include <algorithm>
#include <set>

#include "study/spec_blocks.h"

namespace scaratune {

using nlohmann::json;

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
  for (PagmoAlgorithm a : PagmoAlgorithms()) {
    for (const PagmoOptionInfo& info : PagmoAlgorithmOptions(a)) keys.insert(info.name);
    for (const PagmoChoiceInfo& choice : PagmoAlgorithmChoices(a)) keys.insert(choice.name);
  }
  r.CheckObject(j, p, keys);
  if (JsonReader::Has(j, "algorithm")) {
    o->algorithm = r.Choice<PagmoAlgorithm>(j["algorithm"], p + "/algorithm",
                                            PagmoAlgorithmList(false) + " or " + PagmoAlgorithmList(true));
  } else if (!default_algorithm.empty()) {
    FromString(default_algorithm, &o->algorithm);
  }
  if (JsonReader::Has(j, "population")) o->population = r.Integer(j["population"], p + "/population", kPagmoPopulationRange);
  if (JsonReader::Has(j, "generations")) {
    o->generations = r.Integer(j["generations"], p + "/generations", kPagmoGenerationsRange);
  }
  if (JsonReader::Has(j, "seed")) o->seed = static_cast<std::uint64_t>(r.Integer(j["seed"], p + "/seed", kSeedRange));

  // Which keys this algorithm has is a rule of the block's keys (a key of
  // another algorithm is an error whatever its value); the values' rules are
  // PagmoOptions::IsValid's.
  const std::vector<PagmoOptionInfo> own = PagmoAlgorithmOptions(o->algorithm);
  const std::vector<PagmoChoiceInfo> choices = PagmoAlgorithmChoices(o->algorithm);
  o->options.clear();
  for (const auto& [key, value] : j.items()) {
    if (keys.count(key) == 0 || key == "library" || key == "algorithm" || key == "population" ||
        key == "generations" || key == "seed" || value.is_null()) {
      continue;
    }
    const std::string kp = p + "/" + PointerToken(key);
    const std::string& name = key;  // C++17 lambdas cannot capture a structured binding (clang refuses)
    const auto info = std::find_if(own.begin(), own.end(), [&](const PagmoOptionInfo& i) { return name == i.name; });
    const bool choice = std::any_of(choices.begin(), choices.end(), [&](const PagmoChoiceInfo& c) { return name == c.name; });
    if (info == own.end() && !choice) {
      r.Fail(kp, "\"" + key + "\" is an option of " + PagmoOptionOwners(key) + ", not of " + ToString(o->algorithm));
    }
    if (choice) {
      const std::string v = r.String(value, kp);
      if (key == "weight_generation") o->weight_generation = v;
      if (key == "decomposition") o->decomposition = v;
      if (key == "diversity_mechanism") o->diversity_mechanism = v;
      continue;
    }
    // An integer option's type check names its range (JsonReader::Integer).
    const double v = info->integer ? static_cast<double>(r.Integer(value, kp, static_cast<long>(info->lower),
                                                                    static_cast<long>(info->upper)))
                                   : r.Number(value, kp);
    o->options.push_back({key, v});
  }
  CheckOptions(r, *o, j, p);
}

void CheckPagmoStudy(const JsonReader& r, const json& doc, const Study& study) {
  CheckRules(r, [&](const OptionsCheck& c) { return PagmoStudyRules(study, c); }, doc, "");
}

}  // namespace scaratune
