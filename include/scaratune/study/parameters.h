// The tuned parameters: JSON pointers into the resolved study, each with
// bounds and a scale. Optimizers work on the unit cube u ∈ [0, 1]^n:
//   linear: value = lower + u (upper − lower)
//   log:    value = lower (upper/lower)^u
// Floating point does not invert these maps exactly (1000 on [10, 1e7] log
// comes back as 999.99999999999977), so the unit point of each initial value
// maps back to the initial value itself: an optimizer started at
// Units(InitialValues()) evaluates the spec's own point, bit for bit.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/study/spec.h"

namespace scaratune {

class ParameterSpace {
 public:
  explicit ParameterSpace(std::vector<ParameterOptions> parameters);

  std::size_t size() const { return parameters_.size(); }
  const ParameterOptions& operator[](std::size_t i) const { return parameters_[i]; }

  template <typename T>
  T ToValue(std::size_t i, const T& u) const {
    using std::exp;
    const ParameterOptions& p = parameters_[i];
    if (p.scale == ParameterScale::kLog) return p.lower * exp(u * std::log(p.upper / p.lower));
    return p.lower + u * (p.upper - p.lower);
  }
  double ToUnit(std::size_t i, double value) const;

  std::vector<double> Values(const std::vector<double>& unit) const;
  std::vector<double> Units(const std::vector<double>& values) const;
  std::vector<double> InitialValues() const;
  // -1 if value lies within `fraction` of the range from the lower bound (on
  // a log scale: of the log range), +1 near the upper bound, else 0.
  int NearBound(std::size_t i, double value, double fraction = 0.01) const;

  // {pointer: value}
  nlohmann::json ValuesJson(const std::vector<double>& values) const;
  // Writes the values into a document that holds every pointer.
  void Apply(const std::vector<double>& values, nlohmann::json* resolved) const;
  // The source document with the values written in; containers the source
  // left to defaults are copied from `resolved` first.
  nlohmann::json WriteInto(const nlohmann::json& source, const nlohmann::json& resolved,
                           const std::vector<double>& values) const;

 private:
  std::vector<ParameterOptions> parameters_;
  std::vector<double> initial_unit_;  // ToUnit of each initial value
};

}  // namespace scaratune
