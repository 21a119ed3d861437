// The pagmo algorithms a study may name and their limits: one table that the
// study reader and the pagmo backend (search/pagmo_backend.cc) both read.
#include "scaratune/study/pagmo_options.h"

#include <limits>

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

}  // namespace scaratune
