// scaratune command line: argument parsing and exit codes only.
//   0 success, 1 runtime failure (a file could not be written), 2 bad input.
#include <unistd.h>

#include <atomic>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "scaratune/journal.h"
#include "scaratune/report.h"
#include "scaratune/pareto_report.h"
#include "scaratune/regress.h"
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
    "  scaratune tune SPEC.json --out DIR [--resume]\n"
    "                                           run the study's tuning block; every evaluation\n"
    "                                           goes to DIR/journal.jsonl, --resume continues it\n"
    "  scaratune compare SPEC_A.json SPEC_B.json [--out DIR]\n"
    "                                           simulate both, metrics side by side\n"
    "  scaratune pareto SPEC.json --out DIR [--resume]\n"
    "                                           trade-off front of the study's \"pareto\" block\n"
    "  scaratune regress FILE.json              re-simulate and check stored metric values (exit 1 on a miss)\n"
    "  scaratune regress --record SPEC.json --out FILE.json [--rtol R] [--atol A]\n"
    "                                           write such a file from a spec\n"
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

// Positional arguments, "--out DIR" and (where `resume` is given) "--resume".
bool SplitArgs(const std::vector<std::string>& args, std::vector<std::string>* positional, std::string* out,
               std::string* error, bool* resume = nullptr) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (resume && args[i] == "--resume") {
      *resume = true;
    } else if (args[i] == "--out") {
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

// DIR/journal.jsonl of a tune or pareto study, fresh or resumed.
std::unique_ptr<scaratune::Journal> OpenJournal(const std::string& command, const scaratune::Study& study,
                                                const std::string& out, bool resume) {
  const std::string path = out + "/journal.jsonl";
  if (!resume) {
    scaratune::EnsureDirectory(out);
    if (::access(path.c_str(), F_OK) == 0) {
      std::cerr << "note: starting a new journal; the previous one in " << out << " is replaced (--resume continues it)\n";
    }
  }
  std::string warnings;
  auto journal = std::make_unique<scaratune::Journal>(path, command,
                                                      scaratune::StudyFingerprint(command, study), resume, &warnings);
  std::cerr << warnings;
  if (resume) {
    std::cerr << "resuming from " << journal->path() << " (" << journal->entries_read() << " evaluations)\n";
  }
  return journal;
}

// After the study: what the journal replayed and whether it is whole. False
// if a journal line could not be written.
bool ReportJournal(scaratune::Journal& journal, bool resume) {
  journal.Sync();
  if (resume) {
    std::cerr << "journal: " << journal.replayed() << " evaluations replayed, " << journal.appended() << " new\n";
  }
  if (journal.mismatches() > 0) {
    std::cerr << "warning: " << journal.mismatches()
              << " journal entries did not match the re-run (same key, other parameters) and were re-evaluated\n";
  }
  if (!journal.error().empty()) {
    std::cerr << "error: " << journal.error() << " (the results are complete, the journal is not)\n";
    return false;
  }
  return true;
}

std::string ResumeHint(const std::string& command, const std::string& spec, const std::string& out) {
  return "resume with: scaratune " + command + " " + spec + " --out " + out + " --resume";
}

int Tune(const std::vector<std::string>& args) {
  std::vector<std::string> positional;
  std::string out, error;
  bool resume = false;
  if (!SplitArgs(args, &positional, &out, &error, &resume)) return Usage(error);
  if (positional.size() != 1) return Usage("tune takes one SPEC.json");
  if (out.empty()) return Usage("tune needs --out DIR");
  const scaratune::Study study = scaratune::LoadStudy(positional[0]);
  if (!study.tuning) {
    throw scaratune::SpecError(positional[0], "/tuning", "missing; tune needs a \"tuning\" block");
  }
  if (study.tuning->objective.empty()) {
    throw scaratune::SpecError(positional[0], "/tuning/objective", "missing; tune needs objective terms");
  }
  const std::unique_ptr<scaratune::Journal> journal = OpenJournal("tune", study, out, resume);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  scaratune::TuneControl control;
  control.stop = &g_stop;
  control.journal = journal.get();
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
  const bool journal_whole = ReportJournal(*journal, resume);
  if (interrupted) {
    std::cerr << "interrupted after " << result.summary.evaluations << " evaluations; partial results in " << out
              << "\n" << ResumeHint("tune", positional[0], out) << "\n";
    return g_signal.load() == SIGTERM ? 143 : 130;
  }
  return journal_whole ? kExitOk : kExitFailure;
}

int Pareto(const std::vector<std::string>& args) {
  std::vector<std::string> positional;
  std::string out, error;
  bool resume = false;
  if (!SplitArgs(args, &positional, &out, &error, &resume)) return Usage(error);
  if (positional.size() != 1) return Usage("pareto takes one SPEC.json");
  if (out.empty()) return Usage("pareto needs --out DIR");
  const scaratune::Study study = scaratune::LoadStudy(positional[0]);
  if (!study.pareto) throw scaratune::SpecError(positional[0], "/pareto", "missing; pareto needs a \"pareto\" block");
  const std::unique_ptr<scaratune::Journal> journal = OpenJournal("pareto", study, out, resume);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  scaratune::TuneControl control;
  control.stop = &g_stop;
  control.journal = journal.get();
  const scaratune::ParetoResult result = scaratune::RunPareto(study, control);
  std::string warnings;
  scaratune::WriteParetoOutputs(study, result, out, &warnings);
  std::cerr << warnings;
  std::cout << study.name << "\n" << scaratune::ParetoTable(study, result) << "results: " << out << "/pareto.json\n";
  const bool journal_whole = ReportJournal(*journal, resume);
  if (g_stop.load()) {
    std::cerr << "interrupted after " << result.evaluations << " evaluations in " << result.sub_runs.size()
              << " sub-runs; partial results in " << out << "\n" << ResumeHint("pareto", positional[0], out) << "\n";
    return g_signal.load() == SIGTERM ? 143 : 130;
  }
  return journal_whole ? kExitOk : kExitFailure;
}

int Regress(const std::vector<std::string>& args) {
  std::vector<std::string> rest;
  bool record = false;
  double rtol = 1e-6, atol = 1e-9;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--record") {
      record = true;
    } else if ((args[i] == "--rtol" || args[i] == "--atol") && i + 1 < args.size()) {
      char* end = nullptr;
      const double v = std::strtod(args[i + 1].c_str(), &end);
      if (end == args[i + 1].c_str() || *end != '\0' || !std::isfinite(v) || !(v >= 0.0)) {
        return Usage(args[i] + " needs a finite non-negative number, got \"" + args[i + 1] + "\"");
      }
      (args[i] == "--rtol" ? rtol : atol) = v;
      ++i;
    } else {
      rest.push_back(args[i]);
    }
  }
  std::vector<std::string> positional;
  std::string out, error;
  if (!SplitArgs(rest, &positional, &out, &error)) return Usage(error);
  if (positional.size() != 1) return Usage(record ? "regress --record takes one SPEC.json" : "regress takes one FILE.json");
  if (record) {
    if (out.empty()) return Usage("regress --record needs --out FILE.json");
    const scaratune::Study study = scaratune::LoadStudy(positional[0]);
    const std::vector<scaratune::RunRecord> runs = scaratune::SimulateStudy(study);
    // The spec path as seen from the regression file's folder.
    std::string spec = positional[0];
    const std::size_t slash = out.find_last_of('/');
    const std::string out_dir = slash == std::string::npos ? "." : out.substr(0, slash);
    char* real_spec = ::realpath(spec.c_str(), nullptr);
    char* real_dir = ::realpath(out_dir.c_str(), nullptr);
    if (real_spec && real_dir) {
      std::string a = real_spec, d = std::string(real_dir) + "/";
      std::string up;
      while (a.compare(0, d.size(), d) != 0) {
        d = d.substr(0, d.find_last_of('/', d.size() - 2) + 1);
        up += "../";
      }
      spec = up + a.substr(d.size());
    }
    std::free(real_spec);
    std::free(real_dir);
    char tolerances[64];
    std::snprintf(tolerances, sizeof(tolerances), " --rtol %g --atol %g", rtol, atol);
    const std::string command = "build/scaratune regress --record " + positional[0] + " --out " + out + tolerances;
    scaratune::WriteFileAtomic(out, scaratune::RecordRegression(study, runs, spec, rtol, atol, command).dump(2) + "\n");
    std::cout << "recorded " << runs.size() << " runs of " << positional[0] << " into " << out << "\n";
    return kExitOk;
  }
  const scaratune::RegressionFile file = scaratune::LoadRegressionFile(positional[0]);
  const std::vector<scaratune::RegressionRow> rows = scaratune::RunRegression(file);
  std::cout << scaratune::RegressionTable(rows);
  long misses = 0;
  for (const auto& r : rows) misses += r.pass ? 0 : 1;
  std::cout << positional[0] << ": " << rows.size() - misses << " passed, " << misses << " failed\n";
  return misses == 0 ? kExitOk : kExitFailure;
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
    if (command == "pareto") return Pareto(args);
    if (command == "regress") return Regress(args);
    return Usage("unknown command \"" + command + "\"");
  } catch (const scaratune::SpecError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const scaratune::JournalError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitFailure;
  }
}
