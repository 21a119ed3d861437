// Running the scenario x controller pairs of a study: simulation plus
// metrics, in parallel over runs, never throwing.
#pragma once

#include <optional>
#include <vector>

#include "scaratune/metrics.h"
#include "scaratune/spec.h"

namespace scaratune {

// One simulated run of a study: scenario × controller.
struct RunRecord {
  std::size_t scenario = 0;
  std::size_t controller = 0;
  SimulationResult<double> result;
  std::optional<RunMetrics> metrics;  // absent if the simulation failed
};

// Simulates run->scenario × run->controller of the study and computes its
// metrics (none if the simulation failed). Never throws.
void SimulateRun(const Study& study, RunRecord* run);

// Simulates every scenario × controller of the study (in parallel over runs).
std::vector<RunRecord> SimulateStudy(const Study& study, int threads = 0);

}  // namespace scaratune
