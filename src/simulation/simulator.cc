#include "scaratune/simulation/simulator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/options_check.h"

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

bool Disturbance::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (joint != 0 && joint != 1) return check.ExpectedInteger("joint", 1, 2, static_cast<long long>(joint) + 1);
  if (!(start >= 0.0) || !std::isfinite(start)) return check.Expected("start", "a non-negative number", start);
  if (end && (!(*end > start) || !std::isfinite(*end))) {
    return check.Expected("end", "an end time after start " + ShownNumber(start), *end);
  }
  if (!std::isfinite(torque)) return check.Expected("torque", "a finite number", torque);
  return true;
}

bool ScenarioOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!check.Nested("reference", reference)) return false;
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(initial_state[i])) {
      return check.Expected("initial_state/" + std::to_string(i), "a finite number", initial_state[i]);
    }
  }
  for (std::size_t i = 0; i < disturbances.size(); ++i) {
    if (!check.Nested("disturbances/" + std::to_string(i), disturbances[i])) return false;
  }
  if (!check.Nested("", actuator)) return false;
  if (sensor) {
    if (!check.Nested("sensor", *sensor)) return false;
    if (!actuator.sample_time) {
      return check.Fail("sensor", "a sensor belongs to a sampled controller: the scenario needs a \"sample_time\"");
    }
  }
  return check.Nested("plant", plant);
}

bool SimulationOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!(duration > 0.0) || !std::isfinite(duration)) return check.Expected("duration", "a positive number", duration);
  if (!(output_step > 0.0) || !std::isfinite(output_step)) {
    return check.Expected("output_step", "a positive number", output_step);
  }
  if (output_step > duration) {
    return check.Fail("output_step",
                      "output_step " + ShownNumber(output_step) + " exceeds the duration " + ShownNumber(duration));
  }
  std::string rule, member;
  if (integrator.IsValid(&rule, &member)) return true;
  // The study file's name of the rk4 step.
  return check.Fail(member == "rk4_step" ? "step" : member, OptionsRule(rule, member));
}

void CheckSimulationOptions(const ScenarioOptions& scenario, const SimulationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("Simulate: simulation options: " + error);
  if (!scenario.IsValid(&error)) throw std::invalid_argument("Simulate: scenario options: " + error);
}

// The double instantiation is used everywhere; build it once here.
template SimulationResult<double> Simulate<double>(const ControllerModel&, const ControllerParams<double>&,
                                                   const ScenarioOptions&, const SimulationOptions&);

}  // namespace scaratune
