#include "scaratune/model/sensor.h"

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

bool SensorOptions::IsValid(std::string* error, std::string* field) const {
  const auto fail = [&](const std::string& member, const std::string& why) {
    *error = member + " " + why;
    if (field) *field = member;
    return false;
  };
  for (int j = 0; j < 2; ++j) {
    const std::string joint = "/" + std::to_string(j);
    if (!(noise_std[j] >= 0.0) || !std::isfinite(noise_std[j])) return fail("noise_std" + joint, "must be finite and >= 0");
    if (!(velocity_noise_std[j] >= 0.0) || !std::isfinite(velocity_noise_std[j])) {
      return fail("velocity_noise_std" + joint, "must be finite and >= 0");
    }
    if (!(resolution[j] >= 0.0) || !std::isfinite(resolution[j])) return fail("resolution" + joint, "must be finite and >= 0");
  }
  if (delay < 0) return fail("delay", "must be >= 0 samples");
  return true;
}

}  // namespace scaratune
