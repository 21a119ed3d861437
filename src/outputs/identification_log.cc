#include "scaratune/outputs/identification_log.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "scaratune/model/sensor.h"
#include "scaratune/simulation/simulator.h"

namespace scaratune {

namespace {

// One grid point: the state and applied torque from the dense solution at t,
// q and dq replaced by the sensor's reading `measured` (the state if none).
void Append(const ClosedLoop<double>& loop, const RunRecord& run, double t, const Vec4<double>* measured,
            IdentificationLog* out) {
  const auto& sol = run.result.solution;
  const Segment<double, 4>& seg = sol.segments[sol.Find(t)];
  const Vec4<double> x = seg.Evaluate(t);
  const Vec4<double>& m = measured ? *measured : x;
  out->t.push_back(t);
  out->q.push_back(m.head<2>());
  out->dq.push_back(m.tail<2>());
  out->tau.push_back(loop.AppliedTorque(t, x, run.result.modes[seg.mode]));
}

// The tolerance of "within the run" for a grid time (a breakpoint's).
bool WithinRun(double t, double t_end) { return t <= t_end + 1e-12 * std::max(1.0, t_end); }

}  // namespace

IdentificationLog SampleIdentificationLog(const Study& study, const LogOptions& log, const RunRecord& run) {
  IdentificationLog out;
  const auto& sol = run.result.solution;
  if (sol.segments.empty()) return out;
  const ScenarioOptions& scenario = study.scenarios[run.scenario];
  const ClosedLoop<double> loop(study.controller_model, study.controllers[run.controller].params, scenario);
  const double t_end = sol.t_end();
  if (scenario.sensor && scenario.actuator.sample_time) {
    // Every sample instant through the sensor, in order (a "difference"
    // velocity needs the previous reading), at the instants the simulator
    // reads it (k·Ts, as Breakpoints computes them); every m-th is logged.
    const double ts = *scenario.actuator.sample_time;
    const long m = std::max(1L, std::lround(1.0 / (log.rate * ts)));
    SensorOptions undelayed = *scenario.sensor;
    undelayed.delay = 0;
    Sensor<double> sensor(undelayed, ts);
    for (long k = 0; WithinRun(k * ts, t_end); ++k) {
      const double t = std::min(k * ts, t_end);
      const Vec4<double> reading = sensor.Measure(k, sol.segments[sol.Find(t)].Evaluate(t));
      if (k % m == 0) Append(loop, run, t, &reading, &out);
    }
    return out;
  }
  for (long i = 0; WithinRun(i / log.rate, t_end); ++i) Append(loop, run, std::min(i / log.rate, t_end), nullptr, &out);
  return out;
}

std::string IdentificationLogCsv(const IdentificationLog& log, bool dq) {
  // nlohmann's shortest round-trip form; a non-finite value as "nan" (identify rejects it).
  const auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v).dump() : std::string("nan"); };
  std::ostringstream out;
  out << "t,q1,q2,tau1,tau2" << (dq ? ",dq1,dq2" : "") << '\n';
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    out << number(log.t[k]);
    for (int j = 0; j < 2; ++j) out << ',' << number(log.q[k](j));
    for (int j = 0; j < 2; ++j) out << ',' << number(log.tau[k](j));
    for (int j = 0; dq && j < 2; ++j) out << ',' << number(log.dq[k](j));
    out << '\n';
  }
  return out.str();
}

std::string LogName(const Study& study, const RunRecord& run) {
  return "log__" + study.scenarios[run.scenario].name + "__" + study.controllers[run.controller].name + ".csv";
}

}  // namespace scaratune
