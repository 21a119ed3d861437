#include "study/spec_blocks.h"

namespace scaratune {

using nlohmann::json;

void ReadSensor(const JsonReader& r, const json& j, const std::string& p, SensorOptions* s) {
  r.CheckObject(j, p, {"noise_std", "velocity_noise_std", "resolution", "velocity", "delay", "seed"});
  // That a sensor needs the scenario's sample_time is ScenarioOptions::IsValid's.
  // Finite numbers here; their range is SensorOptions::IsValid's, reported below.
  if (JsonReader::Has(j, "noise_std")) s->noise_std = NumberPair(r, j["noise_std"], p + "/noise_std");
  if (JsonReader::Has(j, "velocity_noise_std"))
    s->velocity_noise_std = NumberPair(r, j["velocity_noise_std"], p + "/velocity_noise_std");
  if (JsonReader::Has(j, "resolution")) s->resolution = NumberPair(r, j["resolution"], p + "/resolution");
  if (JsonReader::Has(j, "velocity"))
    s->velocity = r.Choice<VelocitySource>(j["velocity"], p + "/velocity", "\"measured\", \"difference\"");
  if (JsonReader::Has(j, "delay")) s->delay = static_cast<int>(r.Integer(j["delay"], p + "/delay", kSensorDelayRange));
  if (JsonReader::Has(j, "seed")) s->seed = static_cast<std::uint64_t>(r.Integer(j["seed"], p + "/seed", kSeedRange));
  CheckOptions(r, *s, j, p);
}

json SensorJson(const SensorOptions& s) {
  return json{{"noise_std", s.noise_std},
              {"velocity_noise_std", s.velocity_noise_std},
              {"resolution", s.resolution},
              {"velocity", ToString(s.velocity)},
              {"delay", s.delay},
              {"seed", s.seed}};
}

}  // namespace scaratune
