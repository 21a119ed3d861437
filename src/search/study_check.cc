#include "scaratune/search/study_check.h"

#include <cctype>

#include <nlohmann/json.hpp>

#include "core/json_reader.h"
#include "scaratune/search/gradient.h"
#include "scaratune/search/nlopt_backend.h"
#include "scaratune/search/pagmo_backend.h"

namespace scaratune {

namespace {

void CheckNlopt(const JsonReader& r, const Study& study) {
  const TuningOptions& t = *study.tuning;
  const OptimizerOptions& o = t.optimizer;
  const std::string p = "/tuning/optimizer";
  if (!IsNloptAlgorithm(o.algorithm)) {
    r.Expected(p + "/algorithm", nlohmann::json(o.algorithm),
               "an NLopt algorithm, derivative-free: " + NloptDerivativeFreeAlgorithmList(false) +
                   "; or with gradients: " + NloptGradientAlgorithmList());
  }
  const char c = o.algorithm.size() > 1 ? o.algorithm[1] : ' ';
  if (c == 'D' && !IsNloptGradientAlgorithm(o.algorithm)) {
    r.Fail(p + "/algorithm", "\"" + o.algorithm + "\" is not one of the gradient algorithms taken: " +
                                 NloptGradientAlgorithmList() + "; or use a derivative-free (GN_/LN_) one");
  }
  if (o.local && (!IsNloptAlgorithm(o.local->algorithm) || o.local->algorithm.rfind("LN_", 0) != 0)) {
    r.Expected(p + "/local/algorithm", nlohmann::json(o.local->algorithm),
               "a local derivative-free NLopt algorithm: " + NloptDerivativeFreeAlgorithmList(true));
  }
  if (IsNloptGradientAlgorithm(o.algorithm)) {
    if (study.pareto) {
      r.Fail(p + "/algorithm", "\"" + o.algorithm +
                                   "\": gradient algorithms tune the cost of \"tuning\"; a pareto study "
                                   "needs a derivative-free (GN_/LN_) one");
    }
    if (const auto why = WhyNotDifferentiable(study, t)) {
      r.Fail(why->first, "\"" + o.algorithm + "\" needs the cost's gradient: " + why->second);
    }
  }
}

// pagmo's verdict, at the option its message names (as a whole word), else
// at the population or the algorithm.
void CheckPagmo(const JsonReader& r, const Study& study) {
  const PagmoOptions& o = study.tuning->optimizer.pagmo;
  const std::string p = "/tuning/optimizer";
  const std::size_t objectives = study.pareto ? study.pareto->objectives.size() : 1;
  const std::string verdict = PagmoCheck(o, study.tuning->parameters.size(), objectives, study.tuning->constraints.size());
  if (verdict.empty()) return;
  const auto names = [&](const std::string& word) {
    const auto boundary = [&](std::size_t i) {
      return i >= verdict.size() || !(std::isalnum(static_cast<unsigned char>(verdict[i])) || verdict[i] == '_');
    };
    for (std::size_t at = verdict.find(word); at != std::string::npos; at = verdict.find(word, at + 1)) {
      if ((at == 0 || boundary(at - 1)) && boundary(at + word.size())) return true;
    }
    return false;
  };
  std::string where = names("population") || names("individuals") ? "/population" : "/algorithm";
  for (const PagmoOption& option : o.options) {
    if (option.name.size() > 1 && names(option.name)) where = "/" + option.name;
  }
  r.Fail(p + where, "pagmo rejects " + std::string(ToString(o.algorithm)) + " here: " + verdict);
}

}  // namespace

void CheckSearch(const Study& study, const std::string& file) {
  if (!study.tuning) return;
  const JsonReader r(file);
  switch (study.tuning->optimizer.library) {
    case OptimizerLibrary::kNlopt:
      CheckNlopt(r, study);
      break;
    case OptimizerLibrary::kPagmo:
      CheckPagmo(r, study);
      break;
    case OptimizerLibrary::kCeres:
      break;
  }
}

Study ParseSearchableStudy(const nlohmann::json& document, const std::string& file) {
  Study study = ParseStudy(document, file);
  CheckSearch(study, file);
  return study;
}

Study LoadSearchableStudy(const std::string& path) {
  Study study = LoadStudy(path);
  CheckSearch(study, path);
  return study;
}

}  // namespace scaratune
