// The pagmo algorithms a study may name and their limits: one table that the
// study reader and the pagmo backend (search/pagmo_backend.cc) both read.
#include "scaratune/study/pagmo_options.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "core/options_check.h"

namespace scaratune {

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

// A bound or an option value as messages show it ("0.5", "1e+04").
std::string Plain(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

std::string QuotedList(const std::vector<std::string>& values) {
  std::string out;
  for (const std::string& v : values) out += (out.empty() ? "\"" : ", \"") + v + "\"";
  return out;
}

// The value of a string-valued option of PagmoOptions.
const std::string& ChoiceValue(const PagmoOptions& o, const std::string& name) {
  if (name == "weight_generation") return o.weight_generation;
  if (name == "decomposition") return o.decomposition;
  return o.diversity_mechanism;
}

}  // namespace

std::vector<PagmoAlgorithm> PagmoAlgorithms() {
  std::vector<PagmoAlgorithm> out;
  for (const AlgorithmName& a : kAlgorithms) out.push_back(a.algorithm);
  return out;
}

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

std::vector<PagmoChoiceInfo> PagmoAlgorithmChoices(PagmoAlgorithm algorithm) {
  std::vector<PagmoChoiceInfo> out;
  for (const ChoiceRow& row : kChoices) {
    if (row.algorithm == algorithm) out.push_back({row.name, {row.values.begin(), row.values.end()}});
  }
  return out;
}

std::string PagmoOptionOwners(const std::string& name) {
  std::string out;
  const auto add = [&](PagmoAlgorithm a) { out += (out.empty() ? "" : ", ") + std::string(ToString(a)); };
  for (const AlgorithmName& a : kAlgorithms) {
    for (const PagmoOptionInfo& info : PagmoAlgorithmOptions(a.algorithm)) {
      if (info.name == name) add(a.algorithm);
    }
  }
  for (const ChoiceRow& row : kChoices) {
    if (row.name == name) add(row.algorithm);
  }
  return out;
}

bool PagmoOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  const std::string name = ToString(algorithm);
  if (!kPagmoPopulationRange.Contains(population)) {
    return check.ExpectedInteger("population", kPagmoPopulationRange.lo, kPagmoPopulationRange.hi, population);
  }
  const long minimum = MinimumPopulation(algorithm);
  if (population < minimum) {
    return check.FailInteger("population", name + " needs a population of at least " + std::to_string(minimum), population);
  }
  if (algorithm == PagmoAlgorithm::kNsga2 && population % 4 != 0) {
    return check.FailInteger("population", "nsga2 needs a population that is a multiple of 4", population);
  }
  if (!kPagmoGenerationsRange.Contains(generations)) {
    return check.ExpectedInteger("generations", kPagmoGenerationsRange.lo, kPagmoGenerationsRange.hi, generations);
  }
  if (seed > static_cast<std::uint64_t>(kSeedRange.hi)) {
    return check.ExpectedInteger("seed", kSeedRange.lo, kSeedRange.hi, static_cast<long long>(seed));
  }
  for (const PagmoOption& option : options) {
    const PagmoOptionInfo* own = nullptr;
    for (const OptionRow& row : kOptions) {
      if (row.algorithm == algorithm && option.name == row.info.name) own = &row.info;
    }
    if (!own) {
      return check.Fail(option.name, "\"" + option.name + "\" is an option of " + PagmoOptionOwners(option.name) +
                                         ", not of " + name);
    }
    const bool in_range = option.value >= own->lower && option.value <= own->upper;
    if (own->integer && !(in_range && std::floor(option.value) == option.value)) {
      // As the reader's type check of an integer option says it (JsonReader::Integer).
      return check.Expected(option.name,
                            "an integer in [" + std::to_string(static_cast<long>(own->lower)) + ", " +
                                std::to_string(static_cast<long>(own->upper)) + "]",
                            option.value);
    }
    if (!in_range) {
      return check.Expected(option.name, "a number in [" + Plain(own->lower) + ", " + Plain(own->upper) + "]",
                            option.value);
    }
  }
  for (const ChoiceRow& row : kChoices) {
    if (row.algorithm != algorithm) continue;
    const std::string& value = ChoiceValue(*this, row.name);
    if (row.values.count(value) == 0) {
      return check.ExpectedString(row.name, "one of " + QuotedList({row.values.begin(), row.values.end()}), value);
    }
  }
  if (algorithm == PagmoAlgorithm::kGaco && Option("ker", 0) > static_cast<double>(population)) {
    return check.Fail("ker", "gaco's kernel ker = " + Plain(Option("ker", 0)) + " exceeds the population " +
                                 std::to_string(population));
  }
  if (algorithm == PagmoAlgorithm::kMoead && Option("neighbours", 0) >= static_cast<double>(population)) {
    return check.Fail("neighbours", "moead's neighbours = " + Plain(Option("neighbours", 0)) +
                                        " must be below the population " + std::to_string(population));
  }
  return true;
}

}  // namespace scaratune
