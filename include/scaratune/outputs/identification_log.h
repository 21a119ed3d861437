// The identification log of a run: what a logger on the robot would record,
// in the format `identify` reads (docs/reference/output-files.md): a CSV with
// the columns t, q1..qn, tau1..taun and, if the log block asks, dq1..dqn.
//
// Sampled on a uniform grid from the run's dense solution (nothing is
// integrated again):
//   q, dq  as the scenario's sensor reads them (noise and quantisation, the
//          same draws the controller got at those instants), without the
//          sensor's delay: the time stamp is the instant of measurement. With
//          no sensor, the true state.
//   tau    the torque the actuator applies (after saturation and hold, without
//          disturbances: a logger sees the motor command, not the load).
// With a sensor the grid is every m-th sample instant, m = 1/(rate·sample_time)
// (a whole number, the study reader's rule); without, t_i = i/rate. The last
// sample is the last grid point within the run.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "scaratune/evaluation/runs.h"
#include "scaratune/study/spec.h"

namespace scaratune {

struct IdentificationLog {
  std::vector<double> t;              // s
  std::vector<Eigen::Vector2d> q;     // rad, as measured
  std::vector<Eigen::Vector2d> dq;    // rad/s, as measured
  std::vector<Eigen::Vector2d> tau;   // N·m, as applied
};

// The log of `run` at the rate of `log`; empty if the run has no solution.
IdentificationLog SampleIdentificationLog(const Study& study, const LogOptions& log, const RunRecord& run);

// The log as CSV text, every number in its shortest round-trip decimal form
// (as the JSON outputs print it); dq columns only if `dq`.
std::string IdentificationLogCsv(const IdentificationLog& log, bool dq);

// File name of a run's log: log__<scenario>__<controller>.csv (names hold no
// "__", so no run CSV has this name).
std::string LogName(const Study& study, const RunRecord& run);

}  // namespace scaratune
