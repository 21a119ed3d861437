#include "scaratune/study/uncertainty_options.h"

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

}  // namespace scaratune
