// The runs `scaratune compare` sets side by side: both studies simulated, their
// runs matched by scenario and controller name, else by scenario name and
// controller position, and each side's own tuning cost where it has a tuning
// block (the cost tune computes). outputs/tuning_report.h writes them.
#pragma once

#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/study/spec.h"

namespace scaratune {

struct ComparedRuns {
  std::vector<RunRecord> a, b;                            // SimulateStudy of each side
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  // (index in a, index in b), in a's order
  std::optional<CostResult> cost_a, cost_b;               // SpecCost, for a side with a tuning block
};

// Throws SpecError (at b's /scenarios) if the studies share no scenario name,
// before simulating anything.
ComparedRuns CompareRuns(const Study& a, const Study& b);

}  // namespace scaratune
