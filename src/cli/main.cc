// scaratune command line: argument parsing and exit codes only.
//   0 success, 1 runtime failure (a file could not be written), 2 bad input.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "scaratune/report.h"
#include "scaratune/spec.h"
#include "scaratune/tuner.h"
#include "scaratune/tuning_report.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

const char* kUsage =
    "usage:\n"
    "  scaratune simulate SPEC.json --out DIR   simulate every scenario x controller\n"
    "  scaratune validate SPEC.json             check a study file, simulate nothing\n"
    "  scaratune tune SPEC.json --out DIR       run the study's tuning block\n"
    "  scaratune compare SPEC_A.json SPEC_B.json [--out DIR]\n"
    "                                           simulate both, metrics side by side\n"
    "  scaratune --help\n";

int Usage(const std::string& message) {
  std::cerr << "scaratune: " << message << "\n" << kUsage;
  return kExitUsage;
}

int Validate(const std::vector<std::string>& args) {
  if (args.size() != 1) return Usage("validate takes exactly one SPEC.json");
  const scaratune::Study study = scaratune::LoadStudy(args[0]);
  std::cout << args[0] << ": ok (" << study.scenarios.size() << " scenarios x " << study.controllers.size()
            << " controllers)\n";
  return kExitOk;
}

int Simulate(const std::vector<std::string>& args) {
  std::string spec, out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--out") {
      if (i + 1 >= args.size()) return Usage("--out needs a folder");
      out = args[++i];
    } else if (!args[i].empty() && args[i][0] == '-') {
      return Usage("unknown option " + args[i]);
    } else if (spec.empty()) {
      spec = args[i];
    } else {
      return Usage("simulate takes one SPEC.json");
    }
  }
  if (spec.empty()) return Usage("simulate needs a SPEC.json");
  if (out.empty()) return Usage("simulate needs --out DIR");
  const scaratune::Study study = scaratune::LoadStudy(spec);
  const std::vector<scaratune::RunRecord> runs = scaratune::SimulateStudy(study);
  std::string warnings;
  scaratune::WriteSimulationOutputs(study, runs, out, &warnings);
  std::cout << study.name << "\n" << scaratune::MetricsTable(study, runs);
  for (const auto& r : runs) {
    if (r.result.status != scaratune::SolverStatus::kOk) {
      std::cerr << "warning: " << study.scenarios[r.scenario].name << " x " << study.controllers[r.controller].name
                << ": " << scaratune::ToString(r.result.status) << " at t = " << r.result.t_stop << " s: "
                << r.result.message << "\n";
    }
  }
  std::cerr << warnings;
  std::cout << "results: " << out << "/summary.json (CSV and PNG figures beside it)\n";
  return kExitOk;
}

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};

extern "C" void OnSignal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
}

// Positional arguments and "--out DIR".
bool SplitArgs(const std::vector<std::string>& args, std::vector<std::string>* positional, std::string* out,
               std::string* error) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--out") {
      if (i + 1 >= args.size()) {
        *error = "--out needs a folder";
        return false;
      }
      *out = args[++i];
    } else if (!args[i].empty() && args[i][0] == '-') {
      *error = "unknown option " + args[i];
      return false;
    } else {
      positional->push_back(args[i]);
    }
  }
  return true;
}

int Tune(const std::vector<std::string>& args) {
  std::vector<std::string> positional;
  std::string out, error;
  if (!SplitArgs(args, &positional, &out, &error)) return Usage(error);
  if (positional.size() != 1) return Usage("tune takes one SPEC.json");
  if (out.empty()) return Usage("tune needs --out DIR");
  const scaratune::Study study = scaratune::LoadStudy(positional[0]);
  if (!study.tuning) {
    throw scaratune::SpecError(positional[0], "/tuning", "missing; tune needs a \"tuning\" block");
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  scaratune::TuneControl control;
  control.stop = &g_stop;
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  if (tty) {
    control.progress = [&](long evaluations, double best) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last < std::chrono::milliseconds(200)) return;
      last = now;
      std::fprintf(stderr, "\r[tune] %ld evaluations, best cost %.6g, %.1f s   ", evaluations, best,
                   std::chrono::duration<double>(now - start).count());
    };
  }
  const scaratune::TuningResult result = scaratune::Tune(study, control);
  if (tty) std::fprintf(stderr, "\n");
  const bool interrupted = g_stop.load();
  std::string warnings;
  scaratune::WriteTuningOutputs(study, result, interrupted ? "interrupted" : "complete", out, &warnings);
  std::cerr << warnings;
  std::cout << study.name << ": " << result.summary.BriefReport() << "\n"
            << scaratune::TuningTable(study, result) << "results: " << out << "/result.json, " << out
            << "/best_spec.json\n";
  if (interrupted) {
    std::cerr << "interrupted after " << result.summary.evaluations << " evaluations; partial results in " << out
              << "\n";
    return g_signal.load() == SIGTERM ? 143 : 130;
  }
  return kExitOk;
}

int Compare(const std::vector<std::string>& args) {
  std::vector<std::string> positional;
  std::string out, error;
  if (!SplitArgs(args, &positional, &out, &error)) return Usage(error);
  if (positional.size() != 2) return Usage("compare takes two study files");
  const scaratune::Study a = scaratune::LoadStudy(positional[0]);
  const scaratune::Study b = scaratune::LoadStudy(positional[1]);
  std::vector<scaratune::RunRecord> runs_a, runs_b;
  const nlohmann::json comparison = scaratune::CompareStudies(a, b, &runs_a, &runs_b);
  std::cout << scaratune::CompareTable(comparison);
  if (!out.empty()) {
    std::string warnings;
    scaratune::WriteComparison(a, b, runs_a, runs_b, comparison, out, &warnings);
    std::cerr << warnings;
    std::cout << "comparison: " << out << "/compare.json\n";
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return Usage("no command given");
  const std::string command = args[0];
  args.erase(args.begin());
  try {
    if (command == "--help" || command == "-h" || command == "help") {
      std::cout << kUsage;
      return kExitOk;
    }
    if (command == "simulate") return Simulate(args);
    if (command == "validate") return Validate(args);
    if (command == "tune") return Tune(args);
    if (command == "compare") return Compare(args);
    return Usage("unknown command \"" + command + "\"");
  } catch (const scaratune::SpecError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitFailure;
  }
}
