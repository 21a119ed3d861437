#include "scaratune/model/model.h"

#include <cmath>
#include <string>

#include "core/options_check.h"

#include "scaratune/model/actuator.h"
#include "scaratune/model/controllers.h"
#include "scaratune/model/reference.h"
#include "scaratune/model/urdf_robot.h"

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

bool ReferenceOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  const auto finite = [&](const char* name, const std::array<double, 2>& v) {
    for (int j = 0; j < 2; ++j) {
      if (!std::isfinite(v[j])) return check.Expected(name + ("/" + std::to_string(j)), "a finite number", v[j]);
    }
    return true;
  };
  if (type == ReferenceType::kStep) return finite("target", target);
  if (!finite("offset", offset) || !finite("amplitude", amplitude)) return false;
  if (!(omega > 0.0) || !std::isfinite(omega)) return check.Expected("omega", "a positive number", omega);
  return true;
}

bool PlantOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!(inertia_scale > 0.0) || !std::isfinite(inertia_scale)) {
    return check.Fail("inertia_scale", "inertia_scale must be a positive finite number", inertia_scale);
  }
  for (int j = 0; j < 2; ++j) {
    if (!(viscous_friction[j] >= 0.0) || !std::isfinite(viscous_friction[j])) {
      return check.Fail("viscous_friction/" + std::to_string(j), "friction coefficients must be non-negative and finite",
                        viscous_friction[j]);
    }
    if (!(coulomb_friction[j] >= 0.0) || !std::isfinite(coulomb_friction[j])) {
      return check.Fail("coulomb_friction/" + std::to_string(j), "friction coefficients must be non-negative and finite",
                        coulomb_friction[j]);
    }
  }
  if (!(coulomb_velocity > 0.0) || !std::isfinite(coulomb_velocity)) {
    return check.Fail("coulomb_velocity", "coulomb_velocity must be a positive finite number", coulomb_velocity);
  }
  if (robot) {
    std::string why;
    if (!robot->chain.IsValid(&why)) return check.Fail("robot", why);
    if (robot->chain.dof() != 2) {
      return check.Fail("robot", "the robot has " + std::to_string(robot->chain.dof()) +
                                     " moving joints; studies take 2 (n-joint studies are not yet supported)");
    }
    if (!robot->gravity.allFinite()) return check.Fail("robot", "gravity must be finite");
  }
  return true;
}

bool ActuatorOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (torque_limit) {
    for (int j = 0; j < 2; ++j) {
      const double limit = (*torque_limit)[j];
      if (!(limit > 0.0) || !std::isfinite(limit)) {
        return check.Fail("torque_limit/" + std::to_string(j), "torque_limit must be positive and finite", limit);
      }
    }
  }
  if (sample_time && (!(*sample_time > 0.0) || !std::isfinite(*sample_time))) {
    return check.Fail("sample_time", "sample_time must be positive and finite", *sample_time);
  }
  return true;
}

}  // namespace scaratune
