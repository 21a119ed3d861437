#include "scaratune/model/model.h"

#include <cmath>

#include "scaratune/model/actuator.h"
#include "scaratune/model/controllers.h"
#include "scaratune/model/reference.h"

namespace scaratune {

const char* ToString(ModelType type) { return type == ModelType::kPaper ? "paper" : "consistent"; }

bool FromString(const std::string& name, ModelType* type) {
  if (name == "paper") {
    *type = ModelType::kPaper;
  } else if (name == "consistent") {
    *type = ModelType::kConsistent;
  } else {
    return false;
  }
  return true;
}

const char* ToString(ControllerType type) {
  switch (type) {
    case ControllerType::kBackstepping:
      return "backstepping";
    case ControllerType::kPch:
      return "pch";
    case ControllerType::kHybrid:
      return "hybrid";
  }
  return "unknown";
}

bool FromString(const std::string& name, ControllerType* type) {
  if (name == "backstepping") {
    *type = ControllerType::kBackstepping;
  } else if (name == "pch") {
    *type = ControllerType::kPch;
  } else if (name == "hybrid") {
    *type = ControllerType::kHybrid;
  } else {
    return false;
  }
  return true;
}

const char* ToString(ReferenceType type) { return type == ReferenceType::kStep ? "step" : "cosine"; }

bool FromString(const std::string& name, ReferenceType* type) {
  if (name == "step") {
    *type = ReferenceType::kStep;
  } else if (name == "cosine") {
    *type = ReferenceType::kCosine;
  } else {
    return false;
  }
  return true;
}

bool PlantOptions::IsValid(std::string* error, std::string* field) const {
  const auto fail = [&](const std::string& name, const char* rule) {
    *error = rule;
    if (field) *field = name;
    return false;
  };
  if (!(inertia_scale > 0.0) || !std::isfinite(inertia_scale)) {
    return fail("inertia_scale", "inertia_scale must be a positive finite number");
  }
  for (int j = 0; j < 2; ++j) {
    if (!(viscous_friction[j] >= 0.0) || !std::isfinite(viscous_friction[j])) {
      return fail("viscous_friction/" + std::to_string(j), "friction coefficients must be non-negative and finite");
    }
    if (!(coulomb_friction[j] >= 0.0) || !std::isfinite(coulomb_friction[j])) {
      return fail("coulomb_friction/" + std::to_string(j), "friction coefficients must be non-negative and finite");
    }
  }
  if (!(coulomb_velocity > 0.0) || !std::isfinite(coulomb_velocity)) {
    return fail("coulomb_velocity", "coulomb_velocity must be a positive finite number");
  }
  return true;
}

bool ActuatorOptions::IsValid(std::string* error, std::string* field) const {
  const auto fail = [&](const std::string& name, const char* rule) {
    *error = rule;
    if (field) *field = name;
    return false;
  };
  if (torque_limit) {
    for (int j = 0; j < 2; ++j) {
      const double limit = (*torque_limit)[j];
      if (!(limit > 0.0) || !std::isfinite(limit)) {
        return fail("torque_limit/" + std::to_string(j), "torque_limit must be positive and finite");
      }
    }
  }
  if (sample_time && (!(*sample_time > 0.0) || !std::isfinite(*sample_time))) {
    return fail("sample_time", "sample_time must be positive and finite");
  }
  return true;
}

}  // namespace scaratune
