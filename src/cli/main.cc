// scaratune command line: argument parsing and exit codes only.
//   0 success, 1 runtime failure (a file could not be written), 2 bad input.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "scaratune/report.h"
#include "scaratune/spec.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

const char* kUsage =
    "usage:\n"
    "  scaratune simulate SPEC.json --out DIR   simulate every scenario x controller\n"
    "  scaratune validate SPEC.json             check a study file, simulate nothing\n"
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
    return Usage("unknown command \"" + command + "\"");
  } catch (const scaratune::SpecError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitFailure;
  }
}
