#include "scaratune/study/parameters.h"

#include <algorithm>

namespace scaratune {

using nlohmann::json;

ParameterSpace::ParameterSpace(std::vector<ParameterOptions> parameters) : parameters_(std::move(parameters)) {
  for (std::size_t i = 0; i < parameters_.size(); ++i) initial_unit_.push_back(ToUnit(i, parameters_[i].initial));
}

double ParameterSpace::ToUnit(std::size_t i, double value) const {
  const ParameterOptions& p = parameters_[i];
  const double u = p.scale == ParameterScale::kLog ? std::log(value / p.lower) / std::log(p.upper / p.lower)
                                                   : (value - p.lower) / (p.upper - p.lower);
  return std::clamp(u, 0.0, 1.0);
}

std::vector<double> ParameterSpace::Values(const std::vector<double>& unit) const {
  std::vector<double> v(unit.size());
  for (std::size_t i = 0; i < unit.size(); ++i) {
    // Ends map exactly onto the bounds (no rounding outside them).
    if (unit[i] == initial_unit_[i]) {
      v[i] = parameters_[i].initial;
    } else {
      v[i] = unit[i] <= 0.0 ? parameters_[i].lower : unit[i] >= 1.0 ? parameters_[i].upper : ToValue(i, unit[i]);
    }
  }
  return v;
}

std::vector<double> ParameterSpace::Units(const std::vector<double>& values) const {
  std::vector<double> u(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) u[i] = ToUnit(i, values[i]);
  return u;
}

int ParameterSpace::NearBound(std::size_t i, double value, double fraction) const {
  const double u = ToUnit(i, value);
  if (u <= fraction) return -1;
  if (u >= 1.0 - fraction) return 1;
  return 0;
}

std::vector<double> ParameterSpace::InitialValues() const {
  std::vector<double> v;
  for (const ParameterOptions& p : parameters_) v.push_back(p.initial);
  return v;
}

json ParameterSpace::ValuesJson(const std::vector<double>& values) const {
  json j = json::object();
  for (std::size_t i = 0; i < values.size(); ++i) j[parameters_[i].path] = values[i];
  return j;
}

void ParameterSpace::Apply(const std::vector<double>& values, json* resolved) const {
  for (std::size_t i = 0; i < values.size(); ++i) (*resolved)[json::json_pointer(parameters_[i].path)] = values[i];
}

json ParameterSpace::WriteInto(const json& source, const json& resolved, const std::vector<double>& values) const {
  json out = source;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const json::json_pointer target(parameters_[i].path);
    // Find the deepest prefix the source already has; copy the rest from the resolved document.
    json::json_pointer prefix = target;
    while (!prefix.empty() && !(out.contains(prefix) && !out.at(prefix).is_null())) prefix = prefix.parent_pointer();
    if (prefix != target) {
      json::json_pointer child = target;
      while (child.parent_pointer() != prefix) child = child.parent_pointer();
      out[child] = resolved.at(child);
    }
    out[target] = values[i];
  }
  return out;
}

}  // namespace scaratune
