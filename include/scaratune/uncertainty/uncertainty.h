// The sample set of a study's "uncertainty" block: N complete plant +
// scenario + sensor realisations, fixed by the seed (common random numbers:
// a cost over the set is a deterministic function of the gains).
//
// Sample i's unit values are a pure function of (sampling plan, N, seed, i,
// parameter), drawn on the coordinator before any run starts; each maps
// through its parameter's (truncated) inverse CDF (distributions.h). One
// sample = one Study' = the resolved document with the sampled values written
// at their JSON pointers, read back with every rule (a value the rules reject
// makes that sample "rejected"), with every sensor's noise keyed by i.
//
// Plans, for N samples of d parameters:
//   random  u = counter hash of (seed, i, parameter)
//   lhs     u = (π_k(i) + v)/N, π_k a permutation of 0..N−1 per parameter
//           (Fisher–Yates on counter hashes), v a counter-hash jitter
//   sobol   Sobol' points (Joe–Kuo direction numbers, up to kSobolMaxDimensions),
//           digitally shifted by a seed-derived 32-bit word per parameter
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/study/spec.h"
#include "scaratune/study/uncertainty_options.h"

namespace scaratune {

// Point `index` (from 0) of the unshifted Sobol' sequence in dimension `dim`
// (from 0) as a 32-bit fraction: x = SobolInteger(index, dim) / 2^32.
std::uint32_t SobolInteger(std::uint64_t index, std::size_t dim);

// unit[i][k] in (0, 1): sample i, parameter k.
std::vector<std::vector<double>> UnitSamples(Sampling sampling, long samples, std::size_t dimensions,
                                             std::uint64_t seed);

class SampleSet {
 public:
  // `study.uncertainty` must be set.
  explicit SampleSet(const Study& study);

  std::size_t size() const { return values_.size(); }
  const std::vector<UncertainParameter>& parameters() const { return options_.parameters; }
  const UncertaintyOptions& options() const { return options_; }
  // Parameter values of sample i, in the order of parameters().
  const std::vector<double>& values(std::size_t i) const { return values_[i]; }

  // Writes sample i's values into a resolved study document (as ResolvedJson
  // gives, possibly with tuning values written in already).
  void Apply(std::size_t i, nlohmann::json* document) const;
  // The study of sample i on the resolved document `base`; throws SpecError if
  // the rules reject the sampled values. `file` names it in messages, and a
  // robot's URDF path is relative to it.
  Study SampleStudy(std::size_t i, const nlohmann::json& base, const std::string& file) const;

 private:
  UncertaintyOptions options_;
  std::vector<std::vector<double>> values_;
  // Scenario plant fields to copy from the study plant before a value is written into them.
  std::vector<std::pair<nlohmann::json::json_pointer, nlohmann::json>> plant_fields_;
};

}  // namespace scaratune
