#include "scaratune/outputs/report.h"

#include "scaratune/core/version.h"
#include "scaratune/evaluation/cost.h"
#include "scaratune/outputs/identification_log.h"
#include "scaratune/outputs/tuning_report.h"
#include "scaratune/search/tuner.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include <omp.h>

namespace scaratune {

using nlohmann::json;

namespace {

constexpr const char* kCsvFormat = "%.10g";  // CSV values and plot ranges

bool HaveGnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

}  // namespace

std::string FormatNumber(double value, const char* format) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), format, value);
  return buf;
}

std::string PadTo(const std::string& text, std::size_t width, bool right) {
  std::size_t columns = 0;
  for (unsigned char c : text) columns += (c & 0xC0) != 0x80;  // not a continuation byte
  if (columns >= width) return text;
  const std::string pad(width - columns, ' ');
  return right ? pad + text : text + pad;
}

std::string CsvName(const Study& study, const RunRecord& run) {
  return study.scenarios[run.scenario].name + "__" + study.controllers[run.controller].name + ".csv";
}

bool FiguresOff() {
  const char* figures = std::getenv("SCARATUNE_FIGURES");
  return figures && std::string(figures) == "off";
}

bool RenderPng(const std::string& plot_commands, const std::string& png_path, std::string* warnings, int width,
               int height) {
  if (FiguresOff()) return false;
  static const bool have_gnuplot = HaveGnuplot();
  if (!have_gnuplot) {
    *warnings += "gnuplot not found: " + Basename(png_path) + " skipped\n";
    return false;
  }
  const std::string dir = Dirname(png_path);
  const std::string tmp_png = dir + "/." + Basename(png_path) + ".tmp";
  const std::string script = "set terminal pngcairo size " + std::to_string(width) + "," + std::to_string(height) +
                             " font 'sans,10'\nset output '" + tmp_png + "'\n" +
                             plot_commands + "\nset output\n";
  const std::string script_path = dir + "/." + Basename(png_path) + ".gp";
  WriteFileAtomic(script_path, script);
  const std::string cmd = "gnuplot '" + script_path + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  std::remove(script_path.c_str());
  if (rc != 0 || std::rename(tmp_png.c_str(), png_path.c_str()) != 0) {
    std::remove(tmp_png.c_str());
    *warnings += "gnuplot failed for " + Basename(png_path) + "\n";
    return false;
  }
  FsyncFolder(dir);
  return true;
}

std::string VersionString() { return std::string(Version()) + " (git " + GitRevision() + ")"; }

json Provenance(const Study& study) {
  return json{{"scaratune_version", Version()},
              {"git_revision", GitRevision()},
              {"spec_file", study.file},
              {"spec", study.source}};
}

json SummaryJson(const Study& study, const std::vector<RunRecord>& runs) {
  json out;
  out["name"] = study.name;
  json list = json::array();
  for (const RunRecord& r : runs) {
    json j;
    j["scenario"] = study.scenarios[r.scenario].name;
    j["controller"] = study.controllers[r.controller].name;
    j["status"] = ToString(r.result.status);
    if (r.result.status != SolverStatus::kOk) {
      j["failure"] = {{"time", r.result.t_stop}, {"reason", r.result.message}};
    }
    j["metrics"] = r.metrics ? ToJson(*r.metrics) : json(nullptr);
    json solver = ToJson(r.result.stats);
    solver["integrator"] = ToString(study.simulation.integrator.type);
    solver["rtol"] = study.simulation.integrator.rtol;
    solver["atol"] = study.simulation.integrator.atol;
    if (study.simulation.integrator.type == IntegratorType::kRk4) solver["step"] = study.simulation.integrator.rk4_step;
    solver["t_end"] = r.result.t_stop;
    solver["wall_time_s"] = r.result.wall_time_s;
    j["solver"] = solver;
    json blend = json::array();
    for (double t : r.result.blend_starts) blend.push_back(t);
    if (study.controllers[r.controller].params.type == ControllerType::kHybrid) j["blend_starts"] = blend;
    j["csv"] = CsvName(study, r);
    if (study.log) j["log"] = LogName(study, r);
    list.push_back(j);
  }
  out["runs"] = list;
  if (study.tuning) {
    // The cost of the study's tuning block, by the code path `tune` uses.
    out["tuning_cost"] = ToJson(SpecCost(study, runs));
  }
  out["provenance"] = Provenance(study);
  return out;
}

RunTrajectory SampleTrajectory(const Study& study, const RunRecord& run) {
  const ScenarioOptions& scenario = study.scenarios[run.scenario];
  const ClosedLoop<double> loop(study.controller_model, study.controllers[run.controller].params, scenario);
  RunTrajectory out;
  const auto& sol = run.result.solution;
  if (sol.segments.empty()) return out;
  const double dt = study.simulation.output_step;
  const double t_last = sol.t_end();
  const long n = static_cast<long>(std::floor(t_last / dt + 1e-9));
  out.t.reserve(n + 2);
  out.x.reserve(n + 2);
  out.qd.reserve(n + 2);
  out.tau.reserve(n + 2);
  for (long k = 0; k <= n + 1; ++k) {
    double t = k * dt;
    if (k == n + 1) {
      if (t_last - n * dt <= 1e-12) break;
      t = t_last;
    }
    t = std::min(t, t_last);
    const std::size_t i = sol.Find(t);
    const Segment<double, 4>& seg = sol.segments[i];
    const Eigen::Vector4d x = seg.Evaluate(t);
    const ReferenceSample ref = EvaluateReference(scenario.reference, t);
    out.t.push_back(t);
    out.x.push_back(x);
    out.qd.push_back(ref.qd);
    out.tau.push_back(loop.AppliedTorque(t, x, run.result.modes[seg.mode]));
  }
  return out;
}

std::string RunCsv(const Study& study, const RunRecord& run) {
  const RunTrajectory trajectory = SampleTrajectory(study, run);
  std::ostringstream out;
  out << "t,q1,q2,dq1,dq2,q1d,q2d,tau1,tau2\n";
  for (std::size_t k = 0; k < trajectory.t.size(); ++k) {
    out << FormatNumber(trajectory.t[k], kCsvFormat);
    for (int c = 0; c < 4; ++c) out << ',' << FormatNumber(trajectory.x[k](c), kCsvFormat);
    for (int j = 0; j < 2; ++j) out << ',' << FormatNumber(trajectory.qd[k](j), kCsvFormat);
    for (int j = 0; j < 2; ++j) out << ',' << FormatNumber(trajectory.tau[k](j), kCsvFormat);
    out << '\n';
  }
  return out.str();
}

namespace {

std::string TimeAxis(const Study& study, bool step) {
  if (!step) return "set xlabel 't [s]'\n";
  return "set xlabel 't [s] (log scale: the backstepping transient lasts milliseconds)'\nset logscale x\nset xrange [" +
         FormatNumber(study.simulation.output_step, kCsvFormat) + ":" +
         FormatNumber(study.simulation.duration, kCsvFormat) + "]\n";
}

}  // namespace

// Figures of every scenario: for tracking references the errors first, then
// the angles against the reference (drawn first, wide and light, so it shows
// around the curves), then the applied torques with the limit.
std::vector<Figure> SimulationFigures(const Study& study, const std::vector<RunRecord>& runs, const std::string& dir) {
  std::vector<Figure> figures;
  for (std::size_t s = 0; s < study.scenarios.size(); ++s) {
    const ScenarioOptions& scenario = study.scenarios[s];
    const bool step = scenario.reference.type == ReferenceType::kStep;
    std::vector<const RunRecord*> shown;
    for (const RunRecord& r : runs) {
      if (r.scenario == s && !r.result.solution.segments.empty()) shown.push_back(&r);
    }
    if (shown.empty()) continue;
    std::vector<std::pair<char, int>> kinds;  // ('e' | 'q' | 't', joint)
    if (!step) kinds = {{'e', 1}, {'e', 2}};
    for (int j = 1; j <= 2; ++j) kinds.push_back({'q', j});
    for (int j = 1; j <= 2; ++j) kinds.push_back({'t', j});
    for (const auto& [kind, j] : kinds) {
      const std::string js = std::to_string(j);
      const std::string file = scenario.name + (kind == 'e' ? "_e" : kind == 'q' ? "_q" : "_tau") + js + ".png";
      std::ostringstream gp;
      gp << "set datafile separator ','\nset key below\nset grid\n" << TimeAxis(study, step) << "set title '"
         << study.name << ": " << scenario.name << ", joint " << j
         << (scenario.plant.robot ? " (" + scenario.plant.robot->chain.joints[j - 1].name + ")" : std::string())
         << "' noenhanced\n";
      std::string plots;
      if (kind == 'e') {
        gp << "set ylabel 'e" << js << " = q" << js << " - q" << js << "d [rad]'\n";
      } else if (kind == 'q') {
        gp << "set ylabel 'q" << js << " [rad]'\n";
        plots += "'" + dir + "/" + CsvName(study, *shown[0]) + "' using 1:" + std::to_string(5 + j) +
                 " with lines lw 7 lc rgb '#bbbbbb' title 'reference q" + js + "d', ";
      } else {
        gp << "set ylabel 'applied torque tau" << js << " [N m]'\n";
        gp << "set offsets graph 0, 0, 0.06, 0.06\n";  // the limit lines off the frame
      }
      for (const RunRecord* r : shown) {
        const std::string csv = "'" + dir + "/" + CsvName(study, *r) + "'";
        const std::string label = " title '" + study.controllers[r->controller].name + "' noenhanced, ";
        if (kind == 'e') {
          plots += csv + " using 1:($" + std::to_string(1 + j) + "-$" + std::to_string(5 + j) + ") with lines lw 1.5" + label;
        } else if (kind == 'q') {
          plots += csv + " using 1:" + std::to_string(1 + j) + " with lines lw 1.5" + label;
        } else {
          // The peak may lie between output rows or before the first one on a log axis.
          const std::string peak =
              r->metrics ? " (peak |tau| " + FormatNumber(r->metrics->joints[j - 1].peak_torque, "%.4g") + " N m)" : "";
          plots += csv + " using 1:" + std::to_string(7 + j) + " with lines lw 1.5 title '" +
                   study.controllers[r->controller].name + peak + "' noenhanced, ";
        }
      }
      if (kind == 't' && scenario.actuator.torque_limit) {
        const std::string limit = FormatNumber((*scenario.actuator.torque_limit)[j - 1], kCsvFormat);
        plots += limit + " with lines dt 2 lw 1.5 lc rgb '#d62728' title 'torque limit +-" + limit + " N m', -" + limit +
                 " with lines dt 2 lw 1.5 lc rgb '#d62728' notitle, ";
      }
      plots.resize(plots.size() - 2);
      gp << "plot " << plots << "\n";
      figures.push_back({file, gp.str()});
    }
  }
  return figures;
}

namespace {

std::vector<std::string> WriteFigures(const Study& study, const std::vector<RunRecord>& runs, const std::string& dir,
                                      std::string* warnings) {
  std::vector<std::string> written;
  for (const Figure& f : SimulationFigures(study, runs, dir)) {
    if (RenderPng(f.commands, dir + "/" + f.file, warnings)) written.push_back(dir + "/" + f.file);
  }
  return written;
}

}  // namespace

std::vector<std::string> WriteSimulationOutputs(const Study& study, const std::vector<RunRecord>& runs,
                                                const std::string& dir, std::string* warnings) {
  EnsureDirectory(dir);
  std::vector<std::string> written;
  for (const RunRecord& r : runs) {
    const std::string path = dir + "/" + CsvName(study, r);
    WriteFileAtomic(path, RunCsv(study, r));
    written.push_back(path);
    if (study.log) {
      const std::string log = dir + "/" + LogName(study, r);
      WriteFileAtomic(log, IdentificationLogCsv(SampleIdentificationLog(study, *study.log, r), study.log->dq));
      written.push_back(log);
    }
  }
  const std::string summary = dir + "/summary.json";
  WriteFileAtomic(summary, SummaryJson(study, runs).dump(2) + "\n");
  written.push_back(summary);
  for (const std::string& f : WriteFigures(study, runs, dir, warnings)) written.push_back(f);
  return written;
}

namespace {

std::string Opt(const std::optional<double>& v, const char* fmt = "%.4g") {
  return v ? FormatNumber(*v, fmt) : std::string("-");
}

struct Column {
  const char* header;
  std::function<std::string(const RunMetrics&, int joint)> value;  // joint 0-based
};

// The columns that apply to a scenario's reference (and disturbances).
std::vector<Column> ColumnsFor(const ScenarioOptions& scenario) {
  std::vector<Column> c;
  const auto joint = [](double JointMetrics::*field, const char* fmt) {
    return [field, fmt](const RunMetrics& m, int j) { return FormatNumber(m.joints[j].*field, fmt); };
  };
  const auto joint_opt = [](std::optional<double> JointMetrics::*field, const char* fmt) {
    return [field, fmt](const RunMetrics& m, int j) { return Opt(m.joints[j].*field, fmt); };
  };
  if (scenario.reference.type == ReferenceType::kStep) {
    c.push_back({"rise [s]", joint_opt(&JointMetrics::rise_time, "%.4g")});
    c.push_back({"settle [s]", joint_opt(&JointMetrics::settling_time, "%.4g")});
    c.push_back({"over [%]", joint_opt(&JointMetrics::overshoot, "%.3g")});
    c.push_back({"e(T) [rad]", joint(&JointMetrics::steady_state_error, "%.3g")});
    c.push_back({"IAE [rad s]", joint(&JointMetrics::iae, "%.4g")});
  } else {
    c.push_back({"max|e| [rad]", joint(&JointMetrics::max_abs_error, "%.3g")});
    c.push_back({"IAE [rad s]", joint(&JointMetrics::iae, "%.4g")});
    c.push_back({"ISE [rad2 s]", joint(&JointMetrics::ise, "%.4g")});
    c.push_back({"e(T) [rad]", joint(&JointMetrics::steady_state_error, "%.3g")});
  }
  if (!scenario.disturbances.empty()) {
    c.push_back({"peak dev [rad]", joint_opt(&JointMetrics::peak_deviation, "%.3g")});
    c.push_back({"recov [s]", joint_opt(&JointMetrics::recovery_time, "%.4g")});
  }
  c.push_back({"peak tau [N m]", joint(&JointMetrics::peak_torque, "%.4g")});
  if (scenario.actuator.torque_limit) {
    c.push_back({"at limit [%]", [](const RunMetrics& m, int j) {
                   return FormatNumber(100.0 * m.joints[j].saturation_fraction, "%.3g");
                 }});
  }
  c.push_back({"reversals [1/s]", joint(&JointMetrics::torque_reversals, "%.4g")});
  c.push_back({"energy [N2 m2 s]", [](const RunMetrics& m, int j) {
                 return j == 0 ? FormatNumber(m.control_energy, "%.4g") : std::string("");
               }});
  return c;
}

std::string Pad(const std::string& text, std::size_t width, bool left = false) { return PadTo(text, width, !left); }

}  // namespace

std::string DescribeReference(const ReferenceOptions& r) {
  const auto pair = [](const std::array<double, 2>& v) { return "[" + FormatNumber(v[0]) + ", " + FormatNumber(v[1]) + "]"; };
  if (r.type == ReferenceType::kStep) return "step to " + pair(r.target) + " rad";
  return "cosine qd = " + pair(r.offset) + " - " + pair(r.amplitude) + " cos(" + FormatNumber(r.omega) + " t) rad";
}

std::string DescribeScenario(const ScenarioOptions& sc) {
  std::string out = DescribeReference(sc.reference);
  if (sc.actuator.torque_limit) {
    out += ", torque limit [" + FormatNumber((*sc.actuator.torque_limit)[0]) + ", " +
           FormatNumber((*sc.actuator.torque_limit)[1]) + "] N m";
  }
  if (sc.actuator.sample_time) out += ", hold " + FormatNumber(*sc.actuator.sample_time) + " s";
  if (!sc.disturbances.empty()) out += ", " + std::to_string(sc.disturbances.size()) + " disturbance(s)";
  if (sc.plant.inertia_scale != 1.0) out += ", inertia x" + FormatNumber(sc.plant.inertia_scale);
  const auto nonzero = [](const std::array<double, 2>& v) { return v[0] != 0.0 || v[1] != 0.0; };
  if (nonzero(sc.plant.coulomb_friction)) {
    out += ", Coulomb friction [" + FormatNumber(sc.plant.coulomb_friction[0]) + ", " +
           FormatNumber(sc.plant.coulomb_friction[1]) + "] N m";
  }
  if (nonzero(sc.plant.viscous_friction)) {
    out += ", viscous friction [" + FormatNumber(sc.plant.viscous_friction[0]) + ", " +
           FormatNumber(sc.plant.viscous_friction[1]) + "] N m s/rad";
  }
  return out;
}

std::vector<std::string> JointLabels(const ScenarioOptions& scenario) {
  if (scenario.plant.robot) return scenario.plant.robot->chain.JointNames();
  return {"1", "2"};
}

std::string MetricsTable(const Study& study, const std::vector<RunRecord>& runs) {
  std::ostringstream out;
  for (std::size_t s = 0; s < study.scenarios.size(); ++s) {
    const ScenarioOptions& scenario = study.scenarios[s];
    const std::vector<Column> columns = ColumnsFor(scenario);
    // The joints by number, or a robot's by its URDF names.
    const std::vector<std::string> joints = JointLabels(scenario);
    std::size_t joint_width = 3;
    for (const std::string& name : joints) joint_width = std::max(joint_width, name.size());
    std::size_t name_width = 10;
    for (const RunRecord& r : runs) {
      if (r.scenario == s) name_width = std::max(name_width, study.controllers[r.controller].name.size());
    }
    out << "scenario " << scenario.name << ": " << DescribeScenario(scenario) << "\n";
    out << Pad("controller", name_width, true) << "  " << Pad("status", 9, true) << " "
        << Pad(scenario.plant.robot ? "joint" : "jnt", joint_width);
    for (const Column& c : columns) out << " " << Pad(c.header, std::max<std::size_t>(10, std::strlen(c.header)));
    out << " " << Pad("steps", 8) << "\n";
    for (const RunRecord& r : runs) {
      if (r.scenario != s) continue;
      for (int j = 0; j < 2; ++j) {
        out << Pad(j == 0 ? study.controllers[r.controller].name : "", name_width, true) << "  "
            << Pad(j == 0 ? ToString(r.result.status) : "", 9, true) << " " << Pad(joints[j], joint_width);
        for (const Column& c : columns) {
          out << " " << Pad(r.metrics ? c.value(*r.metrics, j) : std::string("-"),
                            std::max<std::size_t>(10, std::strlen(c.header)));
        }
        out << " " << Pad(j == 0 ? std::to_string(r.result.stats.accepted_steps) : "", 8) << "\n";
      }
    }
    if (s + 1 < study.scenarios.size()) out << "\n";
  }
  return out.str();
}

namespace {

// "paper", "consistent", or "robot arm.urdf" (with its payload's mass).
std::string ModelName(ModelType type, const UrdfRobot* robot) {
  if (!robot) return ToString(type);
  std::string name = "robot " + robot->file;
  if (robot->payload) name += " with a " + FormatNumber(robot->payload->mass) + " kg payload";
  return name;
}

}  // namespace

std::string StudySummary(const Study& study) {
  std::ostringstream out;
  const SimulationOptions& sim = study.simulation;
  out << "  name " << study.name << "; horizon " << FormatNumber(sim.duration) << " s, " << ToString(sim.integrator.type)
      << " integrator, rtol " << FormatNumber(sim.integrator.rtol) << ", atol " << FormatNumber(sim.integrator.atol)
      << "; plant model " << ModelName(study.plant.model, study.plant.robot.get()) << ", controller model "
      << ModelName(study.controller_model.type, study.controller_model.robot.get())
      << "\n";
  for (const ScenarioOptions& sc : study.scenarios) {
    out << "  scenario " << sc.name << ": " << DescribeScenario(sc) << "\n";
  }
  for (const ControllerSpec& c : study.controllers) out << "  controller " << c.name << ": " << ToString(c.params.type) << "\n";
  if (study.tuning) {
    const TuningOptions& t = *study.tuning;
    out << "  tuning: " << t.parameters.size() << " parameters, " << t.objective.size() << " objective terms, "
        << t.constraints.size() << " constraints; " << StrategyDescription(t) << "\n";
    for (const ParameterOptions& p : t.parameters) {
      out << "    parameter " << p.path << " in [" << FormatNumber(p.lower) << ", " << FormatNumber(p.upper) << "] "
          << ToString(p.scale) << ", from " << FormatNumber(p.initial) << "\n";
    }
    for (const MetricTerm& term : t.objective) {
      out << "    objective " << FormatNumber(term.weight / term.scale) << " x " << TermName(study, term) << "\n";
    }
    for (const MetricTerm& term : t.constraints) out << "    constraint " << TermName(study, term) << BoundText(term) << "\n";
  }
  if (study.pareto) {
    const ParetoOptions& p = *study.pareto;
    out << "  pareto: " << p.objectives.size() << " objectives, " << ToString(p.method) << ", " << p.points
        << " points per secondary objective\n";
    for (const MetricTerm& term : p.objectives) out << "    objective " << TermName(study, term) << "\n";
  }
  if (study.identification) {
    const IdentificationOptions& i = *study.identification;
    out << "  identification: " << ToString(i.method) << " of " << i.unknowns.size() << " parameters of " << i.robot
        << " from " << i.data << ", filter " << FormatNumber(i.cutoff_hz) << " Hz\n";
  }
  if (study.uncertainty) {
    const UncertaintyOptions& u = *study.uncertainty;
    out << "  uncertainty: " << u.parameters.size() << " parameters, " << u.samples << " samples, "
        << ToString(u.sampling) << ", seed " << u.seed << "\n";
    for (const UncertainParameter& p : u.parameters) {
      out << "    parameter " << p.path << " " << ToString(p.distribution);
      if (p.distribution == Distribution::kUniform) {
        out << " [" << FormatNumber(p.a) << ", " << FormatNumber(p.b) << "]";
      } else if (p.distribution == Distribution::kNormal) {
        out << " mean " << FormatNumber(p.a) << ", std " << FormatNumber(p.b);
      } else {
        out << " mu " << FormatNumber(p.a) << ", sigma " << FormatNumber(p.b) << " (of the log)";
      }
      if (p.lower || p.upper) {
        out << ", truncated to [" << (p.lower ? FormatNumber(*p.lower) : std::string("-inf")) << ", "
            << (p.upper ? FormatNumber(*p.upper) : std::string("inf")) << "]";
      }
      out << "; nominal " << FormatNumber(p.nominal) << "\n";
    }
  }
  return out.str();
}

std::string MainMetricsLine(const Study& study, std::size_t scenario, const RunMetrics& m) {
  const ScenarioOptions& sc = study.scenarios[scenario];
  const auto both = [&](const std::function<std::string(int)>& f) { return f(0) + " / " + f(1); };
  std::string line;
  if (sc.reference.type == ReferenceType::kStep) {
    line += "settling " + both([&](int j) { return Opt(m.joints[j].settling_time); }) + " s, overshoot " +
            both([&](int j) { return Opt(m.joints[j].overshoot, "%.3g"); }) + " %";
  } else {
    line += "max|e| " + both([&](int j) { return FormatNumber(m.joints[j].max_abs_error, "%.3g"); }) + " rad, IAE " +
            both([&](int j) { return FormatNumber(m.joints[j].iae, "%.3g"); }) + " rad s";
  }
  line += ", peak torque " + both([&](int j) { return FormatNumber(m.joints[j].peak_torque, "%.4g"); }) + " N m";
  if (sc.actuator.torque_limit) {
    line += ", at limit " + both([&](int j) { return FormatNumber(100.0 * m.joints[j].saturation_fraction, "%.3g"); }) +
            " %";
  }
  line += ", reversals " + both([&](int j) { return FormatNumber(m.joints[j].torque_reversals, "%.4g"); }) + " /s";
  line += ", energy " + FormatNumber(m.control_energy, "%.4g") + " N2 m2 s";
  return line;
}

std::string ActivityWarnings(const Study& study, std::size_t scenario, std::size_t controller, const RunMetrics& m,
                             const std::string& what) {
  std::string out;
  for (int j = 0; j < 2; ++j) {
    const JointMetrics& jm = m.joints[j];
    const std::string run = what + study.scenarios[scenario].name + " x " + study.controllers[controller].name +
                            ", joint " + std::to_string(j + 1) + ": ";
    if (jm.saturation_fraction > kSaturationWarning) {
      out += "warning: " + run + "torque at its limit " + FormatNumber(100.0 * jm.saturation_fraction, "%.3g") +
             " % of the time (saturation_fraction " + FormatNumber(jm.saturation_fraction, "%.3g") + ")\n";
    }
    if (jm.torque_reversals > kReversalWarning) {
      out += "warning: " + run + "torque changes sign " + FormatNumber(jm.torque_reversals, "%.4g") +
             " times per second (torque_reversals; chattering)\n";
    }
  }
  return out;
}

}  // namespace scaratune
