// The benchmark's cases and its accuracy measure, shared by the benchmark
// programs: the paper's hybrid, PCH and BS unit steps, the hybrid tracking of
// the cosine reference, and a saturated + zero-order-hold hybrid step.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "scaratune/metrics/metrics.h"
#include "scaratune/simulation/simulator.h"

namespace scaratune::bench {

// The hybrid unit step as a tuning study: one scenario, rtol 1e-6, the 12
// gains and T_C on log scales (a/1 linear), objective ITAE of the slower joint.
inline constexpr const char* kHybridUnitStepTuning = R"({
  "version": 1, "name": "bench_hybrid_unit_step",
  "simulation": {"duration": 2.0, "rtol": 1e-6, "atol": 1e-9},
  "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 1]}}],
  "controllers": [{"name": "hybrid", "type": "hybrid"}],
  "tuning": {
    "parameters": [
      {"path": "/controllers/0/T_C", "lower": 0.005, "upper": 1.0, "scale": "log"},
      {"path": "/controllers/0/backstepping/k1/0", "lower": 1.0, "upper": 1e4, "scale": "log"},
      {"path": "/controllers/0/backstepping/k1/1", "lower": 1.0, "upper": 1e4, "scale": "log"},
      {"path": "/controllers/0/backstepping/k2/0", "lower": 1.0, "upper": 1e6, "scale": "log"},
      {"path": "/controllers/0/backstepping/k2/1", "lower": 1.0, "upper": 1e6, "scale": "log"},
      {"path": "/controllers/0/pch/KP/0", "lower": 10.0, "upper": 1e7, "scale": "log"},
      {"path": "/controllers/0/pch/KP/1", "lower": 10.0, "upper": 1e7, "scale": "log"},
      {"path": "/controllers/0/pch/KD/0", "lower": 0.01, "upper": 1e5, "scale": "log"},
      {"path": "/controllers/0/pch/KD/1", "lower": 0.01, "upper": 1e5, "scale": "log"},
      {"path": "/controllers/0/pch/a/0", "lower": 1e-4, "upper": 1.0, "scale": "log"},
      {"path": "/controllers/0/pch/a/1", "lower": -0.01, "upper": 0.01},
      {"path": "/controllers/0/pch/a/2", "lower": 1e-5, "upper": 1.0, "scale": "log"}],
    "objective": [{"metric": "itae", "scenario": "step", "joint": "max"}],
    "optimizer": {"algorithm": "LN_BOBYQA", "max_evaluations": 100},
    "threads": 1}})";

struct Case {
  std::string name;
  ControllerParams<double> controller;
  ScenarioOptions scenario;
  double duration = 2.0;
};

inline std::vector<Case> Cases() {
  std::vector<Case> cases;
  Case c;
  c.name = "hybrid_step";  // paper gains, T_C = 0.3 s, t1 = 1e-4 s, qd = (1, 1) from rest
  cases.push_back(c);
  c.name = "pch_step";
  c.controller.type = ControllerType::kPch;
  cases.push_back(c);
  c.name = "bs_step";
  c.controller.type = ControllerType::kBackstepping;
  cases.push_back(c);
  c = Case();
  c.name = "hybrid_tracking";  // q1d = 1 − cos(πt), q2d = 0.5 − 0.5 cos(πt)
  c.scenario.reference.type = ReferenceType::kCosine;
  cases.push_back(c);
  c = Case();
  // Gains a 1 ms hold can carry (BS poles −20, −50; PCH with Md ≈ M), a 2 N·m
  // limit that is active during the first 0.1 s, and a 1 ms zero-order hold.
  c.name = "hybrid_sat_zoh";
  c.controller.backstepping.k1 << 20.0, 20.0;
  c.controller.backstepping.k2 << 50.0, 50.0;
  c.controller.pch.KP << 2.0, 2.0;
  c.controller.pch.KD << 0.5, 0.5;
  c.controller.pch.a << 0.07, 0.03, 0.03;
  c.controller.t1 = 0.0105;
  c.scenario.actuator.torque_limit = std::array<double, 2>{2.0, 2.0};
  c.scenario.actuator.sample_time = 1e-3;
  cases.push_back(c);
  return cases;
}

inline const Case& FindCase(const std::string& name) {
  static const std::vector<Case> cases = Cases();
  for (const Case& c : cases) {
    if (c.name == name) return c;
  }
  return cases.front();
}

inline SimulationOptions Options(const Case& c, double rtol, double atol) {
  SimulationOptions o;
  o.duration = c.duration;
  o.integrator.rtol = rtol;
  o.integrator.atol = atol;
  return o;
}

// Times at which two runs are compared: a uniform grid, a log grid through the
// initial transient and the step ends and midpoints of `run`.
inline std::vector<double> ComparisonTimes(const SimulationResult<double>& run, double duration) {
  std::vector<double> times;
  for (int i = 0; i <= 4000; ++i) times.push_back(duration * i / 4000.0);
  for (double t = 1e-7; t < 2e-2; t *= 1.05) times.push_back(t);
  for (const auto& seg : run.solution.segments) {
    times.push_back(seg.t_end);
    times.push_back(0.5 * (seg.t0 + seg.t_end));
  }
  return times;
}

struct Accuracy {
  double q_error = 0.0;       // max_t max_j |q_j − q_j,ref|, rad
  // max over every metric of |m − m_ref| / (1e-6 |m_ref| + floor_m): ≤ 1 means
  // each metric is within 1e-6 relative of the reference, or within its floor
  // where the true value is ~0 (the step's steady-state error is 1e-13 rad).
  double metric_error = 0.0;
  std::string worst_metric;
  double max_relative = 0.0;  // max |m − m_ref| / |m_ref| over metrics with |m_ref| ≥ 1e3 floor_m
  int null_mismatches = 0;    // metrics null in one run and not in the other
};

// The metric's resolution floor: what an error of 1e-9 rad (the default atol)
// amounts to in its unit, so that a metric whose true value is ~0 (the
// steady-state error of the step, 1e-13 rad; an overshoot of 1e-9 %) is judged
// absolutely.
inline double MetricFloor(const std::string& name, double duration) {
  const double e = 1e-9;
  if (name == "iae" || name == "iae_after") return e * duration;
  if (name == "ise") return e * e * duration;
  if (name == "itae") return e * duration * duration;
  if (name == "overshoot") return 100.0 * e;  // percent of a 1 rad step
  if (name == "rise_time" || name == "settling_time" || name == "recovery_time") return 1e-9;  // s
  if (name == "peak_torque" || name == "control_energy") return 1e-9;
  return e;  // rad
}

inline Accuracy Compare(const Case& c, const SimulationResult<double>& run, const SimulationResult<double>& ref) {
  Accuracy acc;
  for (double t : ComparisonTimes(run, c.duration)) {
    const Vec4<double> a = run.solution.Evaluate(t), b = ref.solution.Evaluate(t);
    acc.q_error = std::max(acc.q_error, (a.head<2>() - b.head<2>()).cwiseAbs().maxCoeff());
  }
  const ClosedLoop<double> loop(ModelType::kPaper, c.controller, c.scenario);
  const RunMetrics m = ComputeMetrics(loop, run, MetricsOptions());
  const RunMetrics r = ComputeMetrics(loop, ref, MetricsOptions());
  std::vector<std::pair<std::string, int>> names;
  for (const char* n : JointMetricNames()) {
    // A count of sign changes: one change more or less of a settled torque's
    // rounding noise is not an accuracy difference at 1e-6.
    if (std::string(n) == "torque_reversals") continue;
    names.emplace_back(n, 0);
    names.emplace_back(n, 1);
  }
  names.emplace_back("control_energy", 0);
  for (const auto& [name, joint] : names) {
    const std::optional<double> a = MetricValue(m, name, joint), b = MetricValue(r, name, joint);
    if (a.has_value() != b.has_value()) {
      ++acc.null_mismatches;
      continue;
    }
    if (!a) continue;
    const double floor = MetricFloor(name, c.duration);
    const double err = std::abs(*a - *b) / (1e-6 * std::abs(*b) + floor);
    if (std::abs(*b) >= 1e3 * floor) acc.max_relative = std::max(acc.max_relative, std::abs(*a - *b) / std::abs(*b));
    if (err > acc.metric_error) {
      acc.metric_error = err;
      acc.worst_metric = name + (name == "control_energy" ? "" : "[" + std::to_string(joint + 1) + "]");
    }
  }
  return acc;
}

// The tight reference of a case: Radau IIA at rtol 1e-12, atol 1e-14.
inline SimulationResult<double> Reference(const Case& c) {
  return Simulate<double>(ModelType::kPaper, c.controller, c.scenario, Options(c, 1e-12, 1e-14));
}

}  // namespace scaratune::bench
