#include "scaratune/uncertainty/uncertainty.h"

#include <numeric>

#include "scaratune/model/sensor.h"
#include "scaratune/study/parameters.h"
#include "scaratune/study/distributions.h"
#include "study/spec_blocks.h"

namespace scaratune {

using nlohmann::json;

namespace {

// Stream tags, so that the plans' hashes never coincide.
constexpr std::uint64_t kRandomTag = 0x52414e44;  // "RAND"
constexpr std::uint64_t kPermTag = 0x5045524d;    // "PERM"
constexpr std::uint64_t kJitterTag = 0x4a495454;  // "JITT"
constexpr std::uint64_t kShiftTag = 0x53484654;   // "SHFT"

// Joe–Kuo new-joe-kuo-6.21201 for dimensions 2..33: degree s, coefficients a,
// initial direction numbers m_1..m_s.
struct SobolPolynomial {
  int s;
  unsigned a;
  unsigned m[7];
};
constexpr SobolPolynomial kSobol[] = {
    {1, 0, {1}},           {2, 1, {1, 3}},          {3, 1, {1, 3, 1}},        {3, 2, {1, 1, 1}},
    {4, 1, {1, 1, 3, 3}},   {4, 4, {1, 3, 5, 13}},   {5, 2, {1, 1, 5, 5, 17}}, {5, 4, {1, 1, 5, 5, 5}},
    {5, 7, {1, 1, 7, 11, 19}}, {5, 11, {1, 1, 5, 1, 1}}, {5, 13, {1, 1, 1, 3, 11}}, {5, 14, {1, 3, 5, 5, 31}},
    {6, 1, {1, 3, 3, 9, 7, 49}}, {6, 13, {1, 1, 1, 15, 21, 21}}, {6, 16, {1, 3, 1, 13, 27, 49}},
    {6, 19, {1, 1, 1, 15, 7, 5}}, {6, 22, {1, 3, 1, 15, 13, 25}}, {6, 25, {1, 1, 5, 5, 19, 61}},
    {7, 1, {1, 3, 7, 11, 23, 15, 103}}, {7, 4, {1, 3, 7, 13, 13, 15, 69}}, {7, 7, {1, 1, 3, 13, 7, 35, 63}},
    {7, 8, {1, 3, 5, 9, 1, 25, 53}}, {7, 14, {1, 3, 1, 13, 9, 35, 107}}, {7, 19, {1, 3, 1, 5, 27, 61, 31}},
    {7, 21, {1, 1, 5, 11, 19, 41, 61}}, {7, 28, {1, 3, 5, 3, 3, 13, 69}}, {7, 31, {1, 1, 7, 13, 1, 19, 1}},
    {7, 32, {1, 3, 7, 5, 13, 19, 59}}, {7, 37, {1, 1, 3, 9, 25, 29, 41}}, {7, 41, {1, 3, 5, 13, 23, 1, 55}},
    {7, 42, {1, 3, 7, 3, 13, 59, 17}}, {7, 50, {1, 3, 1, 3, 5, 53, 69}}};
static_assert(sizeof(kSobol) / sizeof(kSobol[0]) + 1 == kSobolMaxDimensions, "one polynomial per dimension after the first");

// The 32 direction numbers v_k = m_k·2^(32−k) of a dimension (Bratley–Fox recurrence).
std::array<std::uint32_t, 32> Directions(std::size_t dim) {
  std::array<std::uint32_t, 32> v{};
  if (dim == 0) {
    for (int k = 0; k < 32; ++k) v[k] = 1u << (31 - k);
    return v;
  }
  const SobolPolynomial& poly = kSobol[dim - 1];
  const int s = poly.s;
  for (int k = 0; k < s && k < 32; ++k) v[k] = poly.m[k] << (31 - k);
  for (int k = s; k < 32; ++k) {
    v[k] = v[k - s] ^ (v[k - s] >> s);
    for (int i = 1; i < s; ++i) {
      if ((poly.a >> (s - 1 - i)) & 1u) v[k] ^= v[k - i];
    }
  }
  return v;
}

// An index in [0, n) from a hash (Lemire's multiply-shift, no modulo bias worth the name).
std::uint64_t Below(std::uint64_t h, std::uint64_t n) {
  return static_cast<std::uint64_t>((static_cast<unsigned __int128>(h) * n) >> 64);
}

}  // namespace

std::uint32_t SobolInteger(std::uint64_t index, std::size_t dim) {
  const std::array<std::uint32_t, 32> v = Directions(dim);
  std::uint32_t x = 0;
  for (int k = 0; k < 32 && index != 0; ++k, index >>= 1) {
    if (index & 1u) x ^= v[k];
  }
  return x;
}

std::vector<std::vector<double>> UnitSamples(Sampling sampling, long samples, std::size_t dimensions,
                                             std::uint64_t seed) {
  const std::size_t n = static_cast<std::size_t>(samples);
  std::vector<std::vector<double>> u(n, std::vector<double>(dimensions));
  switch (sampling) {
    case Sampling::kRandom:
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t k = 0; k < dimensions; ++k) u[i][k] = UnitFromHash(CounterHash(seed, kRandomTag, i, k));
      }
      break;
    case Sampling::kLhs:
      for (std::size_t k = 0; k < dimensions; ++k) {
        std::vector<std::size_t> perm(n);
        std::iota(perm.begin(), perm.end(), std::size_t{0});
        for (std::size_t m = n; m > 1; --m) {
          std::swap(perm[m - 1], perm[Below(CounterHash(seed, kPermTag, k, m), m)]);
        }
        for (std::size_t i = 0; i < n; ++i) {
          const double jitter = UnitFromHash(CounterHash(seed, kJitterTag, i, k));
          u[i][k] = (static_cast<double>(perm[i]) + jitter) / static_cast<double>(n);
        }
      }
      break;
    case Sampling::kSobol:
      for (std::size_t k = 0; k < dimensions; ++k) {
        const std::array<std::uint32_t, 32> v = Directions(k);
        const std::uint32_t shift = static_cast<std::uint32_t>(CounterHash(seed, kShiftTag, k) >> 32);
        for (std::size_t i = 0; i < n; ++i) {
          std::uint32_t x = 0;
          std::uint64_t index = i;
          for (int b = 0; b < 32 && index != 0; ++b, index >>= 1) {
            if (index & 1u) x ^= v[b];
          }
          u[i][k] = (static_cast<double>(x ^ shift) + 0.5) * 0x1.0p-32;
        }
      }
      break;
  }
  return u;
}

SampleSet::SampleSet(const Study& study) : options_(*study.uncertainty) {
  // A field of a scenario's plant that the scenario does not override: the
  // override is started from the plant field's whole value (both joints of a pair).
  for (const UncertainParameter& p : options_.parameters) {
    const json::json_pointer ptr(p.path);
    std::vector<std::string> tokens;
    for (json::json_pointer q = ptr; !q.empty(); q = q.parent_pointer()) tokens.insert(tokens.begin(), q.back());
    if (tokens.size() < 4 || tokens[0] != "scenarios" || tokens[2] != "plant") continue;
    const std::size_t s = std::stoul(tokens[1]);
    const json::json_pointer key("/scenarios/" + tokens[1] + "/plant/" + PointerToken(tokens[3]));
    plant_fields_.emplace_back(key, PlantJson(study.scenarios[s].plant).at(tokens[3]));
  }
  const std::vector<std::vector<double>> unit =
      UnitSamples(options_.sampling, options_.samples, options_.parameters.size(), options_.seed);
  values_.resize(unit.size());
  for (std::size_t i = 0; i < unit.size(); ++i) {
    for (std::size_t k = 0; k < options_.parameters.size(); ++k) {
      values_[i].push_back(ParameterValue(options_.parameters[k], unit[i][k]));
    }
  }
}

void SampleSet::Apply(std::size_t i, json* document) const {
  std::vector<ParameterOptions> pointers;
  for (const UncertainParameter& p : options_.parameters) {
    ParameterOptions o;
    o.path = p.path;
    pointers.push_back(o);
  }
  for (const auto& [key, value] : plant_fields_) {
    if (!document->contains(key)) (*document)[key] = value;
  }
  ParameterSpace(pointers).Apply(values_[i], document);
}

Study SampleSet::SampleStudy(std::size_t i, const json& base, const std::string& file) const {
  json doc = base;
  Apply(i, &doc);
  Study study = ParseStudy(doc, file);
  for (ScenarioOptions& s : study.scenarios) {
    if (s.sensor) s.sensor->sample_index = i;
  }
  return study;
}

}  // namespace scaratune
