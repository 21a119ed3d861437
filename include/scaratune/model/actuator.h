// Actuator between controller and plant: optional per-joint torque limit
// (saturation) and optional zero-order hold at a sample time (the controller
// is evaluated at the sample instants k·sample_time and held in between).
#pragma once

#include <array>
#include <optional>
#include <string>

#include "scaratune/core/scalar.h"

namespace scaratune {

struct ActuatorOptions {
  std::optional<std::array<double, 2>> torque_limit;  // N·m per joint, > 0
  std::optional<double> sample_time;                  // s, > 0

  // The one rule (Simulate checks it, the spec reader reports it); *field
  // "torque_limit/<j>" or "sample_time", *error "<field>: <rule>, got <value>"
  // (every IsValid of the library reports so: the field's path below the
  // struct, in the study file's keys, and the rule in the reader's words).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

template <typename T>
Vec2<T> Saturate(const ActuatorOptions& actuator, const Vec2<T>& tau) {
  if (!actuator.torque_limit) return tau;
  Vec2<T> out;
  for (int j = 0; j < 2; ++j) {
    const double limit = (*actuator.torque_limit)[j];
    out(j) = Clamp(tau(j), -limit, limit);
  }
  return out;
}

}  // namespace scaratune
