#include "scaratune/simulation/simulator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace scaratune {

std::vector<double> Breakpoints(const ScenarioOptions& scenario, const ControllerParams<double>& controller,
                                double duration) {
  std::vector<double> times{0.0, duration};
  const auto add = [&](double t) {
    if (t > 0.0 && t < duration) times.push_back(t);
  };
  if (controller.type == ControllerType::kHybrid) add(controller.t1);
  for (const Disturbance& d : scenario.disturbances) {
    add(d.start);
    if (d.end) add(*d.end);
  }
  if (scenario.actuator.sample_time) {
    const double ts = *scenario.actuator.sample_time;
    const long n = static_cast<long>(std::floor(duration / ts));
    for (long k = 1; k <= n; ++k) add(k * ts);
  }
  std::sort(times.begin(), times.end());
  std::vector<double> unique;
  for (double t : times) {
    if (unique.empty() || t - unique.back() > 1e-12 * std::max(1.0, t)) unique.push_back(t);
  }
  unique.back() = duration;
  return unique;
}

void CheckSimulationOptions(const ScenarioOptions& scenario, const SimulationOptions& options) {
  std::string error;
  if (!options.integrator.IsValid(&error)) throw std::invalid_argument("Simulate: integrator options: " + error);
  if (!scenario.plant.IsValid(&error)) throw std::invalid_argument("Simulate: plant options: " + error);
  if (!scenario.actuator.IsValid(&error)) throw std::invalid_argument("Simulate: actuator options: " + error);
  if (scenario.sensor && !scenario.sensor->IsValid(&error)) throw std::invalid_argument("Simulate: sensor options: " + error);
}

// The double instantiation is used everywhere; build it once here.
template SimulationResult<double> Simulate<double>(ModelType, const ControllerParams<double>&,
                                                   const ScenarioOptions&, const SimulationOptions&);

}  // namespace scaratune
