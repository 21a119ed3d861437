// Running the scenario x controller pairs of a study: simulation plus
// metrics, in parallel over runs, never throwing.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "scaratune/metrics/metrics.h"
#include "scaratune/study/spec.h"

namespace scaratune {

// One simulated run of a study: scenario × controller.
struct RunRecord {
  std::size_t scenario = 0;
  std::size_t controller = 0;
  SimulationResult<double> result;
  std::optional<RunMetrics> metrics;  // absent if the simulation failed
  long sample = -1;       // uncertainty sample index; -1: the nominal study
  std::string rejection;  // why the spec rules reject the candidate ("": simulated)
  bool sample_rejected = false;  // the rejection is of the sample's values, not of the candidate
  bool cancelled = false;  // not run: its executor was stopped (never journaled)
};

// Simulates run->scenario × run->controller of the study and computes the
// `wanted` metrics (none if the simulation failed). Never throws.
void SimulateRun(const Study& study, RunRecord* run, const MetricSet& wanted = MetricSet::All());

// Simulates every scenario × controller of the study (in parallel over runs).
std::vector<RunRecord> SimulateStudy(const Study& study, int threads = 0);

}  // namespace scaratune
