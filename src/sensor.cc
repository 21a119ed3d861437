#include "scaratune/sensor.h"

namespace scaratune {

const char* ToString(VelocitySource source) {
  return source == VelocitySource::kDifference ? "difference" : "measured";
}

bool FromString(const std::string& name, VelocitySource* source) {
  if (name == "measured") {
    *source = VelocitySource::kMeasured;
  } else if (name == "difference") {
    *source = VelocitySource::kDifference;
  } else {
    return false;
  }
  return true;
}

bool SensorOptions::IsValid(std::string* error) const {
  for (int j = 0; j < 2; ++j) {
    const std::string joint = "[" + std::to_string(j) + "]";
    if (!(noise_std[j] >= 0.0) || !std::isfinite(noise_std[j])) {
      *error = "noise_std" + joint + " must be finite and >= 0";
      return false;
    }
    if (!(velocity_noise_std[j] >= 0.0) || !std::isfinite(velocity_noise_std[j])) {
      *error = "velocity_noise_std" + joint + " must be finite and >= 0";
      return false;
    }
    if (!(resolution[j] >= 0.0) || !std::isfinite(resolution[j])) {
      *error = "resolution" + joint + " must be finite and >= 0";
      return false;
    }
  }
  if (delay < 0) {
    *error = "delay must be >= 0 samples";
    return false;
  }
  return true;
}

}  // namespace scaratune
