// Result files: every file is written to a temporary name in the target
// folder, flushed and renamed into place, so a reader never sees half a file.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/runs.h"
#include "scaratune/spec.h"

namespace scaratune {

// Writes `content` to `path` atomically (temporary file, fsync, rename, fsync
// of the folder). Throws std::runtime_error on failure.
void WriteFileAtomic(const std::string& path, const std::string& content);

// Fsyncs the folder holding `path`, so that a file created or renamed in it
// survives a crash. Errors are ignored (best effort).
void FsyncFolderOf(const std::string& path);

// Creates the folder (and parents) if missing. Throws on failure.
void EnsureDirectory(const std::string& path);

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

// printf-style formatting of one number, for tables and CSV.
std::string FormatNumber(double value, const char* format = "%.6g");

// File name of a run's CSV: <scenario>__<controller>.csv.
std::string CsvName(const Study& study, const RunRecord& run);

// Renders `plot_commands` (gnuplot, after terminal and output are set) into
// `png_path` atomically. Returns false (with a warning) if gnuplot is
// missing or fails.
bool RenderPng(const std::string& plot_commands, const std::string& png_path, std::string* warnings, int width = 900,
               int height = 540);

// A plain-text table of the main metrics, for the console.
std::string MetricsTable(const Study& study, const std::vector<RunRecord>& runs);

}  // namespace scaratune
