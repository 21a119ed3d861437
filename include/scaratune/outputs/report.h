// Result files: every file is written to a temporary name in the target
// folder, flushed and renamed into place, so a reader never sees half a file.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/core/files.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/study/spec.h"

namespace scaratune {

// The whole summary.json document.
nlohmann::json SummaryJson(const Study& study, const std::vector<RunRecord>& runs);

// A run's solution sampled on the output grid (every output_step from 0, and
// the end of the run if it is off the grid), read from the dense output.
struct RunTrajectory {
  std::vector<double> t;            // s
  std::vector<Eigen::Vector4d> x;   // q1, q2 (rad), dq1, dq2 (rad/s)
  std::vector<Eigen::Vector2d> qd;  // reference, rad
  std::vector<Eigen::Vector2d> tau;  // applied torque (after saturation and hold, without disturbances), N·m
};
RunTrajectory SampleTrajectory(const Study& study, const RunRecord& run);

// RunTrajectory as CSV: t,q1,q2,dq1,dq2,q1d,q2d,tau1,tau2.
std::string RunCsv(const Study& study, const RunRecord& run);

// "0.1.0 (git 672cea3)".
std::string VersionString();

// What `validate` prints below "ok": simulation, scenarios, controllers and
// the tuning and Pareto blocks in words.
std::string StudySummary(const Study& study);

// Provenance block: library version, git revision, resolved spec.
nlohmann::json Provenance(const Study& study);

// Writes summary.json, one CSV per run (and one identification log per run if
// the study has a log block, identification_log.h) and (if gnuplot is available) the
// figures into `dir`. Returns the list of files written.
std::vector<std::string> WriteSimulationOutputs(const Study& study, const std::vector<RunRecord>& runs,
                                                const std::string& dir, std::string* warnings);

// One figure: its file name in the output folder and the gnuplot commands
// that draw it (terminal and output are set by RenderPng).
struct Figure {
  std::string file;
  std::string commands;
};
// The figures of `simulate` per scenario: <scenario>_e1/_e2.png (tracking
// references only), _q1/_q2.png, _tau1/_tau2.png (the applied torque of every
// controller, the limit drawn when there is one), reading the run CSVs in `dir`.
std::vector<Figure> SimulationFigures(const Study& study, const std::vector<RunRecord>& runs, const std::string& dir);

// `text` padded with spaces to `width` display columns (UTF-8 code points, so
// "rad²·s" counts 6), left-aligned unless `right`.
std::string PadTo(const std::string& text, std::size_t width, bool right = false);

// printf-style formatting of one number, for tables and CSV.
std::string FormatNumber(double value, const char* format = "%.6g");

// File name of a run's CSV: <scenario>__<controller>.csv.
std::string CsvName(const Study& study, const RunRecord& run);

// Renders `plot_commands` (gnuplot, after terminal and output are set) into
// `png_path` atomically. Returns false (with a warning) if gnuplot is
// missing or fails, and false without one when the environment variable
// SCARATUNE_FIGURES is "off" (FiguresOff()).
// True when the environment sets SCARATUNE_FIGURES=off: every command then writes its
// files without the figures (about 0.1 s each with gnuplot), as for batch runs and
// the test suite.
bool FiguresOff();

bool RenderPng(const std::string& plot_commands, const std::string& png_path, std::string* warnings, int width = 900,
               int height = 540);

// The joints as tables name them: "1", "2", or a robot plant's URDF joint names.
std::vector<std::string> JointLabels(const ScenarioOptions& scenario);

// Plain-text tables of the main metrics, for the console: one per scenario,
// with the columns its reference type (and disturbances, torque limit) makes
// meaningful, units in the headers; a robot's joints by their URDF names.
std::string MetricsTable(const Study& study, const std::vector<RunRecord>& runs);

// "step to [1, 1] rad", "cosine qd = [1, 0.5] - [1, 0.5] cos(3.14159 t) rad".
std::string DescribeReference(const ReferenceOptions& reference);
// The reference and what else the scenario sets: torque limit, hold,
// disturbances, plant inertia and friction.
std::string DescribeScenario(const ScenarioOptions& scenario);

// One line of a run's main metrics, both joints ("settling 0.17 / 0.2 s, ...").
std::string MainMetricsLine(const Study& study, std::size_t scenario, const RunMetrics& metrics);

// Warning lines for a run that spends more than half its time at the torque
// limit or reverses its torque more than 100 times per second; "" if neither.
// `what` prefixes the run's name ("best point: ").
constexpr double kSaturationWarning = 0.5;  // saturation_fraction
constexpr double kReversalWarning = 100.0;  // torque_reversals, 1/s
std::string ActivityWarnings(const Study& study, std::size_t scenario, std::size_t controller,
                             const RunMetrics& metrics, const std::string& what = "");

}  // namespace scaratune
