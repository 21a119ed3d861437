#include "scaratune/model/sensor.h"

#include <cmath>

#include "core/options_check.h"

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
  const OptionsCheck check(error, field);
  const auto rule = [&](const char* name, int j, double v) {
    if (v >= 0.0 && std::isfinite(v)) return true;
    const std::string member = name + ("/" + std::to_string(j));
    return check.Fail(member, member + " must be finite and >= 0", v);
  };
  for (int j = 0; j < 2; ++j) {
    if (!rule("noise_std", j, noise_std[j]) || !rule("velocity_noise_std", j, velocity_noise_std[j]) ||
        !rule("resolution", j, resolution[j])) {
      return false;
    }
  }
  if (delay < 0) return check.FailInteger("delay", "delay must be >= 0 samples", delay);
  if (!kSensorDelayRange.Contains(delay)) {
    return check.ExpectedInteger("delay", kSensorDelayRange.lo, kSensorDelayRange.hi, delay);
  }
  if (seed > static_cast<std::uint64_t>(kSeedRange.hi)) {
    return check.ExpectedInteger("seed", kSeedRange.lo, kSeedRange.hi, static_cast<long long>(seed));
  }
  return true;
}

}  // namespace scaratune
