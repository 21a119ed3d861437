// The tuned parameters: JSON pointers into the resolved study, each with
// bounds and a scale. Optimizers work on the unit cube u ∈ [0, 1]^n:
//   linear: value = lower + u (upper − lower)
//   log:    value = lower (upper/lower)^u
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/spec.h"

namespace scaratune {

class ParameterSpace {
 public:
  explicit ParameterSpace(std::vector<ParameterOptions> parameters) : parameters_(std::move(parameters)) {}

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
};

}  // namespace scaratune
