// Result files: every file is written to a temporary name in the target
// folder, flushed and renamed into place, so a reader never sees half a file.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/metrics.h"
#include "scaratune/spec.h"

namespace scaratune {

// Writes `content` to `path` atomically (temporary file, fsync, rename, fsync
// of the folder). Throws std::runtime_error on failure.
void WriteFileAtomic(const std::string& path, const std::string& content);

// Creates the folder (and parents) if missing. Throws on failure.
void EnsureDirectory(const std::string& path);

// One simulated run of a study: scenario × controller.
struct RunRecord {
  std::size_t scenario = 0;
  std::size_t controller = 0;
  SimulationResult<double> result;
  std::optional<RunMetrics> metrics;  // absent if the simulation failed
};

// Simulates every scenario × controller of the study (in parallel over runs).
std::vector<RunRecord> SimulateStudy(const Study& study, int threads = 0);

// The whole summary.json document.
nlohmann::json SummaryJson(const Study& study, const std::vector<RunRecord>& runs);

// Time series on the output grid: t,q1,q2,dq1,dq2,q1d,q2d,tau1,tau2.
std::string RunCsv(const Study& study, const RunRecord& run);

// Provenance block: library version, git revision, resolved spec.
nlohmann::json Provenance(const Study& study);

// Writes summary.json, one CSV per run and (if gnuplot is available) the
// figures into `dir`. Returns the list of files written.
std::vector<std::string> WriteSimulationOutputs(const Study& study, const std::vector<RunRecord>& runs,
                                                const std::string& dir, std::string* warnings);

// A plain-text table of the main metrics, for the console.
std::string MetricsTable(const Study& study, const std::vector<RunRecord>& runs);

}  // namespace scaratune
