#include "scaratune/study/uncertainty_options.h"

#include <cmath>

#include "core/options_check.h"
#include "scaratune/study/distributions.h"

namespace scaratune {

const char* ToString(Sampling sampling) {
  return sampling == Sampling::kRandom ? "random" : sampling == Sampling::kSobol ? "sobol" : "lhs";
}

bool FromString(const std::string& name, Sampling* sampling) {
  if (name == "lhs") {
    *sampling = Sampling::kLhs;
  } else if (name == "random") {
    *sampling = Sampling::kRandom;
  } else if (name == "sobol") {
    *sampling = Sampling::kSobol;
  } else {
    return false;
  }
  return true;
}

const char* ToString(Distribution d) {
  return d == Distribution::kNormal ? "normal" : d == Distribution::kLognormal ? "lognormal" : "uniform";
}

bool FromString(const std::string& name, Distribution* d) {
  if (name == "uniform") {
    *d = Distribution::kUniform;
  } else if (name == "normal") {
    *d = Distribution::kNormal;
  } else if (name == "lognormal") {
    *d = Distribution::kLognormal;
  } else {
    return false;
  }
  return true;
}

bool UncertainParameter::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  const char* first = "min";
  const char* second = "max";
  if (distribution == Distribution::kNormal) first = "mean", second = "std";
  if (distribution == Distribution::kLognormal) first = "mu", second = "sigma";
  if (!std::isfinite(a)) return check.Expected(first, "a finite number", a);
  if (distribution == Distribution::kUniform) {
    if (!(b > a) || !std::isfinite(b)) return check.Fail("max", "max " + ShownNumber(b) + " must exceed min " + ShownNumber(a));
  } else if (!(b >= 0.0) || !std::isfinite(b)) {
    return check.Expected(second, "a standard deviation >= 0", b);
  }
  if (lower && !std::isfinite(*lower)) return check.Expected("lower", "a finite number", *lower);
  if (upper && !std::isfinite(*upper)) return check.Expected("upper", "a finite number", *upper);
  if (lower && upper && !(*upper > *lower)) {
    return check.Fail("upper", "upper " + ShownNumber(*upper) + " must exceed lower " + ShownNumber(*lower) +
                                   " (empty truncation)");
  }
  if (!(TruncationMass(*this) > 0.0)) {
    return check.Fail(lower ? "lower" : "upper", "the truncation interval holds no probability of the distribution");
  }
  return true;
}

bool UncertaintyOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!kUncertaintySamplesRange.Contains(samples)) {
    return check.ExpectedInteger("samples", kUncertaintySamplesRange.lo, kUncertaintySamplesRange.hi, samples);
  }
  if (seed > static_cast<std::uint64_t>(kSeedRange.hi)) {
    return check.ExpectedInteger("seed", kSeedRange.lo, kSeedRange.hi, static_cast<long long>(seed));
  }
  if (!check.ParameterList("parameters", parameters, "uncertain parameters")) return false;
  if (sampling == Sampling::kSobol && parameters.size() > kSobolMaxDimensions) {
    return check.FailInteger("parameters", "sobol sampling takes at most " + std::to_string(kSobolMaxDimensions) + " parameters",
                             static_cast<long long>(parameters.size()));
  }
  return true;
}

}  // namespace scaratune
