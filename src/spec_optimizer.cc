#include "spec_optimizer.h"

#include "scaratune/pagmo_backend.h"

#include <cctype>
#include <cstdio>
#include <limits>
#include <set>

namespace scaratune {

using nlohmann::json;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct AlgorithmName {
  PagmoAlgorithm algorithm;
  const char* name;
};
constexpr AlgorithmName kAlgorithms[] = {
    {PagmoAlgorithm::kSade, "sade"},   {PagmoAlgorithm::kDe1220, "de1220"}, {PagmoAlgorithm::kPsoGen, "pso_gen"},
    {PagmoAlgorithm::kGaco, "gaco"},   {PagmoAlgorithm::kCmaes, "cmaes"},   {PagmoAlgorithm::kXnes, "xnes"},
    {PagmoAlgorithm::kNsga2, "nsga2"}, {PagmoAlgorithm::kMoead, "moead"},   {PagmoAlgorithm::kNspso, "nspso"}};

struct OptionRow {
  PagmoAlgorithm algorithm;
  PagmoOptionInfo info;
};
// pagmo 2.18's constructor arguments users may set (its defaults in pagmo_backend.cc).
const OptionRow kOptions[] = {
    {PagmoAlgorithm::kSade, {"variant", true, 1, 18}},
    {PagmoAlgorithm::kSade, {"variant_adptv", true, 1, 2}},
    {PagmoAlgorithm::kDe1220, {"variant_adptv", true, 1, 2}},
    {PagmoAlgorithm::kPsoGen, {"omega", false, 0, 1}},
    {PagmoAlgorithm::kPsoGen, {"eta1", false, 0, 4}},
    {PagmoAlgorithm::kPsoGen, {"eta2", false, 0, 4}},
    {PagmoAlgorithm::kPsoGen, {"max_vel", false, 0, 1}},
    {PagmoAlgorithm::kPsoGen, {"variant", true, 1, 6}},
    {PagmoAlgorithm::kPsoGen, {"neighb_type", true, 1, 4}},
    {PagmoAlgorithm::kPsoGen, {"neighb_param", true, 1, 10000}},
    {PagmoAlgorithm::kGaco, {"ker", true, 1, 10000}},
    {PagmoAlgorithm::kGaco, {"q", false, 0, kInf}},
    {PagmoAlgorithm::kGaco, {"oracle", false, -kInf, kInf}},
    {PagmoAlgorithm::kGaco, {"acc", false, 0, kInf}},
    {PagmoAlgorithm::kGaco, {"n_gen_mark", true, 1, 1000000}},
    {PagmoAlgorithm::kGaco, {"focus", false, 0, kInf}},
    {PagmoAlgorithm::kCmaes, {"cc", false, -1, 1}},
    {PagmoAlgorithm::kCmaes, {"cs", false, -1, 1}},
    {PagmoAlgorithm::kCmaes, {"c1", false, -1, 1}},
    {PagmoAlgorithm::kCmaes, {"cmu", false, -1, 1}},
    {PagmoAlgorithm::kCmaes, {"sigma0", false, 0, 1}},
    {PagmoAlgorithm::kXnes, {"eta_mu", false, -1, 1}},
    {PagmoAlgorithm::kXnes, {"eta_sigma", false, -1, 1}},
    {PagmoAlgorithm::kXnes, {"eta_b", false, -1, 1}},
    {PagmoAlgorithm::kXnes, {"sigma0", false, -1, 1}},
    {PagmoAlgorithm::kNsga2, {"cr", false, 0, 1}},
    {PagmoAlgorithm::kNsga2, {"eta_c", false, 1, 100}},
    {PagmoAlgorithm::kNsga2, {"m", false, 0, 1}},
    {PagmoAlgorithm::kNsga2, {"eta_m", false, 1, 100}},
    {PagmoAlgorithm::kMoead, {"neighbours", true, 2, 10000}},
    {PagmoAlgorithm::kMoead, {"CR", false, 0, 1}},
    {PagmoAlgorithm::kMoead, {"F", false, 0, 1}},
    {PagmoAlgorithm::kMoead, {"eta_m", false, 0, 100}},
    {PagmoAlgorithm::kMoead, {"realb", false, 0, 1}},
    {PagmoAlgorithm::kMoead, {"limit", true, 0, 10000}},
    {PagmoAlgorithm::kNspso, {"omega", false, 0, 1}},
    {PagmoAlgorithm::kNspso, {"c1", false, 0, kInf}},
    {PagmoAlgorithm::kNspso, {"c2", false, 0, kInf}},
    {PagmoAlgorithm::kNspso, {"chi", false, 0, kInf}},
    {PagmoAlgorithm::kNspso, {"v_coeff", false, 0, 1}},
    {PagmoAlgorithm::kNspso, {"leader_selection_range", true, 1, 100}},
};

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
  for (const OptionRow& row : kOptions) {
    if (row.info.name == name) add(row.algorithm);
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

const char* ToString(PagmoAlgorithm algorithm) {
  for (const AlgorithmName& a : kAlgorithms) {
    if (a.algorithm == algorithm) return a.name;
  }
  return "unknown";
}

bool FromString(const std::string& name, PagmoAlgorithm* algorithm) {
  for (const AlgorithmName& a : kAlgorithms) {
    if (name == a.name) {
      *algorithm = a.algorithm;
      return true;
    }
  }
  return false;
}

std::string PagmoAlgorithmList(bool multi_objective) {
  std::string out;
  for (const AlgorithmName& a : kAlgorithms) {
    if (IsMultiObjective(a.algorithm) != multi_objective) continue;
    out += (out.empty() ? "\"" : ", \"") + std::string(a.name) + "\"";
  }
  return out;
}

bool IsMultiObjective(PagmoAlgorithm a) {
  return a == PagmoAlgorithm::kNsga2 || a == PagmoAlgorithm::kMoead || a == PagmoAlgorithm::kNspso;
}

bool TakesBatches(PagmoAlgorithm a) {
  return a == PagmoAlgorithm::kPsoGen || a == PagmoAlgorithm::kGaco || a == PagmoAlgorithm::kNsga2 ||
         a == PagmoAlgorithm::kNspso;
}

bool TakesConstraints(PagmoAlgorithm a) { return a == PagmoAlgorithm::kGaco; }

long MinimumPopulation(PagmoAlgorithm a) {
  switch (a) {
    case PagmoAlgorithm::kSade:
    case PagmoAlgorithm::kDe1220:
      return 7;  // pagmo: mutation variants draw up to 5 others
    case PagmoAlgorithm::kCmaes:
    case PagmoAlgorithm::kXnes:
      return 5;
    case PagmoAlgorithm::kNsga2:
      return 8;  // and a multiple of 4
    case PagmoAlgorithm::kMoead:
      return 3;
    case PagmoAlgorithm::kPsoGen:
    case PagmoAlgorithm::kGaco:
    case PagmoAlgorithm::kNspso:
      return 2;
  }
  return 2;
}

std::vector<PagmoOptionInfo> PagmoAlgorithmOptions(PagmoAlgorithm algorithm) {
  std::vector<PagmoOptionInfo> out;
  for (const OptionRow& row : kOptions) {
    if (row.algorithm == algorithm) out.push_back(row.info);
  }
  return out;
}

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
  std::size_t objectives = 1;
  if (study.pareto) {
    if (method.empty()) {
      r.Fail("/pareto/method", "with \"library\": \"pagmo\" the method is a pagmo algorithm: one of " +
                                   PagmoAlgorithmList(true));
    }
    if (method != name) {
      r.Fail(p + "/algorithm", "the pareto method is \"" + method + "\"; leave \"algorithm\" out or give the same name");
    }
    objectives = study.pareto->objectives.size();
  } else if (IsMultiObjective(o.algorithm)) {
    r.Fail(p + "/algorithm", name + " is multi-objective: use it as the pareto block's \"method\"; for tune use one of " +
                                 PagmoAlgorithmList(false));
  }
  const std::string verdict = PagmoCheck(o, study.tuning->parameters.size(), objectives, study.tuning->constraints.size());
  if (!verdict.empty()) {
    // At the option the message names (as a whole word), else population or algorithm.
    const auto names = [&](const std::string& word) {
      for (std::size_t at = verdict.find(word); at != std::string::npos; at = verdict.find(word, at + 1)) {
        const auto boundary = [&](std::size_t i) { return i >= verdict.size() || !(std::isalnum(static_cast<unsigned char>(verdict[i])) || verdict[i] == '_'); };
        if ((at == 0 || boundary(at - 1)) && boundary(at + word.size())) return true;
      }
      return false;
    };
    std::string where = names("population") || names("individuals") ? "/population" : "/algorithm";
    for (const PagmoOption& option : o.options) {
      if (option.name.size() > 1 && names(option.name)) where = "/" + option.name;
    }
    r.Fail(p + where, "pagmo rejects " + name + " here: " + verdict);
  }
}

}  // namespace scaratune
