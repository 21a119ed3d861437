#include "scaratune/report.h"

#include "scaratune/cost.h"
#include "scaratune/tuning_report.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include <omp.h>

namespace scaratune {

using nlohmann::json;

namespace {

constexpr const char* kCsvFormat = "%.10g";  // CSV values and plot ranges

std::string Dirname(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
}

std::string Basename(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

void FsyncDirectory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void FsyncFolderOf(const std::string& path) { FsyncDirectory(Dirname(path)); }

namespace {

bool HaveGnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

}  // namespace

std::string FormatNumber(double value, const char* format) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), format, value);
  return buf;
}

std::string CsvName(const Study& study, const RunRecord& run) {
  return study.scenarios[run.scenario].name + "__" + study.controllers[run.controller].name + ".csv";
}

bool RenderPng(const std::string& plot_commands, const std::string& png_path, std::string* warnings, int width,
               int height) {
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
  FsyncDirectory(dir);
  return true;
}

void EnsureDirectory(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw std::runtime_error("cannot create folder " + path + ": " + ec.message());
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  const std::string dir = Dirname(path);
  std::string tmp = dir + "/." + Basename(path) + ".tmp.XXXXXX";
  std::vector<char> name(tmp.begin(), tmp.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) throw std::runtime_error("cannot create a temporary file in " + dir + ": " + std::strerror(errno));
  tmp = name.data();
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write " + path + ": " + err);
    }
    written += static_cast<std::size_t>(n);
  }
  ::fchmod(fd, 0644);
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot rename into " + path + ": " + err);
  }
  FsyncDirectory(dir);
}

json Provenance(const Study& study) {
  return json{{"scaratune_version", SCARATUNE_VERSION},
              {"git_revision", SCARATUNE_GIT_REVISION},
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
    list.push_back(j);
  }
  out["runs"] = list;
  if (study.tuning) {
    // The cost of the study's tuning block, by the code path `tune` uses.
    out["tuning_cost"] = ToJson(CostFromRuns(study, *study.tuning, runs));
  }
  out["provenance"] = Provenance(study);
  return out;
}

std::string RunCsv(const Study& study, const RunRecord& run) {
  const ScenarioOptions& scenario = study.scenarios[run.scenario];
  const ClosedLoop<double> loop(study.controller_model, study.controllers[run.controller].params, scenario);
  std::ostringstream out;
  out << "t,q1,q2,dq1,dq2,q1d,q2d,tau1,tau2\n";
  const auto& sol = run.result.solution;
  if (sol.segments.empty()) return out.str();
  const double dt = study.simulation.output_step;
  const double t_last = sol.t_end();
  const long n = static_cast<long>(std::floor(t_last / dt + 1e-9));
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
    const Eigen::Vector2d tau = loop.AppliedTorque(t, x, run.result.modes[seg.mode]);
    out << FormatNumber(t, kCsvFormat);
    for (int c = 0; c < 4; ++c) out << ',' << FormatNumber(x(c), kCsvFormat);
    out << ',' << FormatNumber(ref.qd(0), kCsvFormat) << ',' << FormatNumber(ref.qd(1), kCsvFormat) << ',' << FormatNumber(tau(0), kCsvFormat) << ',' << FormatNumber(tau(1), kCsvFormat)
        << '\n';
  }
  return out.str();
}

namespace {

// One PNG per scenario and joint: the angle of every controller against the
// reference; for time-varying references also the tracking error.
std::vector<std::string> WriteFigures(const Study& study, const std::vector<RunRecord>& runs, const std::string& dir,
                                      std::string* warnings) {
  std::vector<std::string> written;
  for (std::size_t s = 0; s < study.scenarios.size(); ++s) {
    const ScenarioOptions& scenario = study.scenarios[s];
    const bool tracking = scenario.reference.type != ReferenceType::kStep;
    for (int j = 1; j <= 2; ++j) {
      for (int kind = 0; kind < (tracking ? 2 : 1); ++kind) {
        const std::string png = scenario.name + (kind == 0 ? "_q" : "_e") + std::to_string(j) + ".png";
        std::ostringstream gp;
        gp << "set datafile separator ','\nset key top right\nset grid\n"
           << (tracking ? "set xlabel 't [s]'\n"
                        : "set xlabel 't [s] (log scale: the backstepping transient lasts milliseconds)'\n"
                          "set logscale x\nset xrange [" + FormatNumber(study.simulation.output_step, kCsvFormat) + ":" +
                              FormatNumber(study.simulation.duration, kCsvFormat) + "]\n")
           << "set title '" << study.name << ": " << scenario.name << ", joint " << j << "' noenhanced\n";
        gp << (kind == 0 ? "set ylabel 'q" + std::to_string(j) + " [rad]'\n"
                         : "set ylabel 'e" + std::to_string(j) + " = q" + std::to_string(j) + " - q" +
                               std::to_string(j) + "d [rad]'\n");
        std::string plots;
        bool first = true;
        for (const RunRecord& r : runs) {
          if (r.scenario != s || r.result.solution.segments.empty()) continue;
          const std::string csv = dir + "/" + CsvName(study, r);
          const std::string label = study.controllers[r.controller].name;
          if (kind == 0) {
            if (first) plots += "'" + csv + "' using 1:" + std::to_string(5 + j) + " with lines dt 2 lc 'black' title 'reference', ";
            plots += "'" + csv + "' using 1:" + std::to_string(1 + j) + " with lines lw 1.5 title '" + label + "' noenhanced, ";
          } else {
            plots += "'" + csv + "' using 1:($" + std::to_string(1 + j) + "-$" + std::to_string(5 + j) +
                     ") with lines lw 1.5 title '" + label + "' noenhanced, ";
          }
          first = false;
        }
        if (plots.empty()) continue;
        plots.resize(plots.size() - 2);
        gp << "plot " << plots << "\n";
        if (RenderPng(gp.str(), dir + "/" + png, warnings)) written.push_back(dir + "/" + png);
      }
    }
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
  }
  const std::string summary = dir + "/summary.json";
  WriteFileAtomic(summary, SummaryJson(study, runs).dump(2) + "\n");
  written.push_back(summary);
  for (const std::string& f : WriteFigures(study, runs, dir, warnings)) written.push_back(f);
  return written;
}

std::string MetricsTable(const Study& study, const std::vector<RunRecord>& runs) {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line), "%-12s %-14s %-9s %4s %10s %10s %9s %10s %10s %10s %10s %8s\n", "scenario",
                "controller", "status", "jnt", "rise[s]", "settle[s]", "over[%]", "sse[rad]", "iae", "peak_tau",
                "recov[s]", "steps");
  out << line;
  const auto opt = [](const std::optional<double>& v, const char* fmt) {
    char b[32];
    if (!v) return std::string("-");
    std::snprintf(b, sizeof(b), fmt, *v);
    return std::string(b);
  };
  for (const RunRecord& r : runs) {
    for (int j = 0; j < 2; ++j) {
      const JointMetrics* m = r.metrics ? &r.metrics->joints[j] : nullptr;
      std::snprintf(line, sizeof(line), "%-12s %-14s %-9s %4d %10s %10s %9s %10s %10s %10s %10s %8ld\n",
                    study.scenarios[r.scenario].name.c_str(), study.controllers[r.controller].name.c_str(),
                    ToString(r.result.status), j + 1, m ? opt(m->rise_time, "%.4g").c_str() : "-",
                    m ? opt(m->settling_time, "%.4g").c_str() : "-", m ? opt(m->overshoot, "%.3g").c_str() : "-",
                    m ? opt(m->steady_state_error, "%.3g").c_str() : "-", m ? opt(m->iae, "%.4g").c_str() : "-",
                    m ? opt(m->peak_torque, "%.4g").c_str() : "-", m ? opt(m->recovery_time, "%.4g").c_str() : "-",
                    r.result.stats.accepted_steps);
      out << line;
    }
  }
  return out.str();
}

}  // namespace scaratune
