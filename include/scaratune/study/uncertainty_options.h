// Plain options of the "uncertainty" block of a study file: uncertain plant,
// scenario and sensor fields addressed by JSON pointer, each with a
// distribution, and how the N samples are drawn. Parsed and validated by
// spec.h; used by uncertainty.h (the sample set).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scaratune/core/integer_range.h"

namespace scaratune {

enum class Sampling { kLhs, kRandom, kSobol };
const char* ToString(Sampling sampling);
bool FromString(const std::string& name, Sampling* sampling);

enum class Distribution { kUniform, kNormal, kLognormal };
const char* ToString(Distribution distribution);
bool FromString(const std::string& name, Distribution* distribution);

struct UncertainParameter {
  std::string path;  // JSON pointer into the resolved study (plant, scenarios, sensors)
  Distribution distribution = Distribution::kUniform;
  // uniform: min, max; normal: mean, std; lognormal: mu, sigma of log(value).
  double a = 0.0;
  double b = 0.0;
  std::optional<double> lower;  // truncation: the distribution conditioned on [lower, upper]
  std::optional<double> upper;
  double nominal = 0.0;  // the value in the spec (or the plant's, for a scenario override)

  // The distribution's parameters (uniform: "max" above "min"; normal and
  // lognormal: "std" / "sigma" ≥ 0), the truncation ("upper" above "lower",
  // and some probability on it). Where the path points is the study's rule
  // (Study::IsValid).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

// Sobol' sampling takes at most this many parameters (uncertainty.h).
constexpr std::size_t kSobolMaxDimensions = 33;

inline constexpr IntegerRange kUncertaintySamplesRange{1, 1000000L};

struct UncertaintyOptions {
  long samples = 100;
  Sampling sampling = Sampling::kLhs;
  std::uint64_t seed = 1;
  std::vector<UncertainParameter> parameters;

  // "samples", "seed", "parameters" (at least one; at most
  // kSobolMaxDimensions for sobol), each parameter's rules
  // ("parameters/0/std") and "parameters/1/path" where a path is listed twice.
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

}  // namespace scaratune
