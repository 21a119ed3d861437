// scaratune command line: argument parsing and exit codes only.
//   0 success, 1 runtime failure (a file could not be written), 2 bad input,
//   3 a tune or pareto study found no feasible point.
#include <unistd.h>

#include <algorithm>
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

#include "scaratune/evaluation/cluster.h"
#include "scaratune/evaluation/journal.h"
#include "scaratune/outputs/output_lock.h"
#include "scaratune/outputs/pareto_report.h"
#include "scaratune/evaluation/regress.h"
#include "scaratune/identification/identify.h"
#include "scaratune/outputs/identification_report.h"
#include "scaratune/outputs/report.h"
#include "scaratune/outputs/robustness_report.h"
#include "scaratune/outputs/tuning_report.h"
#include "scaratune/search/pagmo_backend.h"
#include "scaratune/search/study_check.h"
#include "scaratune/search/tuner.h"
#include "scaratune/study/spec.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr int kExitNoFeasible = 3;
// regress --drift: the reference runs use the study's rtol and atol divided by this.
constexpr double kDriftTightening = 100.0;

// `scaratune --help`: every command in one line each, the exit statuses, an example.
const char* kUsage =
    "scaratune: tune the controllers of a 2-DOF SCARA robot by optimisation\n"
    "\n"
    "usage: scaratune COMMAND ARGS... [OPTIONS]\n"
    "       scaratune COMMAND --help       usage, options with defaults, exit statuses, an example\n"
    "       scaratune --version | --help\n"
    "\n"
    "commands:\n"
    "  simulate SPEC.json --out DIR        simulate every scenario x controller: metrics, CSV, figures\n"
    "  validate SPEC.json                  check a study file and summarise it; simulates nothing\n"
    "  resolve SPEC.json                   print the study with every default filled in (JSON);\n"
    "                                      tuning pointers address this document\n"
    "  tune SPEC.json --out DIR            run the study's \"tuning\" block (journal, --resume)\n"
    "  pareto SPEC.json --out DIR          the trade-off front of the study's \"pareto\" block\n"
    "  robustness SPEC.json --out DIR      every run over the study's \"uncertainty\" samples\n"
    "  compare A.json B.json [--out DIR]   two studies, or two robustness.json results, side by side\n"
    "  identify SPEC.json --out DIR        fit the robot's base parameters to a logged motion\n"
    "  regress FILE.json                   re-simulate and check stored metric values\n"
    "  regress --record SPEC.json --out FILE.json\n"
    "                                      write such a file from a study\n"
    "\n"
    "exit statuses:\n"
    "  0         success\n"
    "  1         runtime failure: an output file could not be written; regress: a stored value missed\n"
    "  2         bad input: one line names the file, the JSON pointer of the field, the value found\n"
    "            and what was expected; nothing is written\n"
    "  3         tune or pareto found no feasible point (every file is still written)\n"
    "  130, 143  tune or pareto interrupted by SIGINT or SIGTERM: partial results are written,\n"
    "            --resume continues\n"
    "\n"
    "example:\n"
    "  scaratune tune studies/tuning/hybrid_step_torque_limit.json --out results/first\n";

// `scaratune COMMAND --help`, one text per command (docs/reference/cli.md is made from these).
struct CommandHelp {
  const char* command;
  const char* text;
};
const CommandHelp kCommandHelp[] = {
    {"simulate",
     "usage: scaratune simulate SPEC.json --out DIR [--threads N]\n"
     "\n"
     "Simulates every scenario x controller of the study and prints one metrics table per scenario\n"
     "(units in the headers). A run that is more than 50 % of the time at its torque limit, or whose\n"
     "torque changes sign more than 100 times per second, gets a warning on stderr. A run that fails\n"
     "(blow-up, step budget spent) is not an error: its status says why and its metrics are null.\n"
     "\n"
     "writes into DIR:\n"
     "  summary.json                         every run: status, metrics, solver counters, provenance\n"
     "  <scenario>__<controller>.csv         t,q1,q2,dq1,dq2,q1d,q2d,tau1,tau2 on the output_step grid\n"
     "  log__<scenario>__<controller>.csv    with a \"log\" block: t,q1,q2,tau1,tau2[,dq1,dq2] at log.rate,\n"
     "                                       q and dq as the sensor reads them (the identification log)\n"
     "  <scenario>_q1.png, _q2.png, _tau1.png, _tau2.png (and _e1.png, _e2.png for tracking)\n"
     "\n"
     "options:\n"
     "  --out DIR      output folder, created with its parents (required)\n"
     "  --threads N    threads, 0 = all cores, at most 256 (default 0); results do not depend on it\n"
     "\n"
     "exit statuses:\n"
     "  0  success, also when a run failed (see its status)\n"
     "  1  an output file could not be written\n"
     "  2  bad input (the study file, an option); nothing is written\n"
     "\n"
     "example:\n"
     "  scaratune simulate studies/paper/methods_step.json --out results/methods_step\n"},
    {"validate",
     "usage: scaratune validate SPEC.json\n"
     "\n"
     "Reads the study with every rule of the reader and prints a summary of it (scenarios,\n"
     "controllers, and the tuning, pareto and uncertainty blocks it has). Simulates nothing.\n"
     "\n"
     "options: none\n"
     "\n"
     "exit statuses:\n"
     "  0  the study is valid\n"
     "  2  it is not: one line names the file, the JSON pointer of the field, the value found and\n"
     "     what was expected\n"
     "\n"
     "example:\n"
     "  scaratune validate studies/tuning/hybrid_step_torque_limit.json\n"},
    {"resolve",
     "usage: scaratune resolve SPEC.json\n"
     "\n"
     "Prints the study as JSON with every default filled in (the plant, simulation, metrics,\n"
     "scenarios and controllers; the tuning, pareto and uncertainty blocks as given). Tuning and\n"
     "uncertainty pointers address this document: \"/controllers/0/backstepping/k1/0\" exists for a\n"
     "hybrid even where the file says only {\"type\": \"hybrid\"}.\n"
     "\n"
     "options: none\n"
     "\n"
     "exit statuses:\n"
     "  0  success\n"
     "  2  the study is not valid\n"
     "\n"
     "example:\n"
     "  scaratune resolve studies/paper/methods_step.json\n"},
    {"tune",
     "usage: scaratune tune SPEC.json --out DIR [--resume] [--max-evaluations N] [--threads N]\n"
     "\n"
     "Runs the study's \"tuning\" block: the optimizer it names evaluates candidate parameter values,\n"
     "the first being the study's own (the baseline). Prints the strategy, every objective term and\n"
     "constraint at the baseline and the best point, the parameters with their bounds, and the best\n"
     "point's metrics; progress goes to stderr. Every evaluation is appended to DIR/journal.jsonl.\n"
     "Under mpirun the evaluations are spread over the ranks (same results).\n"
     "\n"
     "writes into DIR:\n"
     "  result.json     status, termination, baseline and best point, history, failed evaluations\n"
     "  best_spec.json  the study with the best values written in (runs with simulate; its robot\n"
     "                  and data paths rewritten relative to DIR)\n"
     "  best_gains.csv  pointer,value,lower,upper,scale,at_bound\n"
     "  history.csv, history.png, journal.jsonl\n"
     "\n"
     "options:\n"
     "  --out DIR              output folder, created with its parents (required)\n"
     "  --resume               continue from DIR/journal.jsonl: evaluations found there are replayed,\n"
     "                         the results equal an uninterrupted run's (default: off; a new journal\n"
     "                         replaces an old one)\n"
     "  --max-evaluations N    cap every optimizer phase at N >= 1 evaluations (default: the study's\n"
     "                         budgets); a quick look, not a result. pagmo: a population of N and at\n"
     "                         least one generation after it, so about 2N evaluations\n"
     "  --threads N            threads, 0 = all cores, at most 256 (default: the study's\n"
     "                         tuning.threads); results do not depend on it\n"
     "\n"
     "exit statuses:\n"
     "  0         success: a feasible best point\n"
     "  1         an output file or the journal could not be written\n"
     "  2         bad input (the study, an option, a journal of another study, DIR in use)\n"
     "  3         no evaluation was feasible: every file is written, \"feasible_found\": false\n"
     "  130, 143  interrupted by SIGINT or SIGTERM: partial results written, resume with --resume\n"
     "\n"
     "example:\n"
     "  scaratune tune studies/tuning/hybrid_step_torque_limit.json --out results/hybrid_step_torque_limit\n"},
    {"pareto",
     "usage: scaratune pareto SPEC.json --out DIR [--resume] [--max-evaluations N] [--threads N]\n"
     "\n"
     "Computes the trade-off front of the study's \"pareto\" block (2 or 3 objectives) with the\n"
     "parameters, constraints and optimizer of its \"tuning\" block, and places the study's own\n"
     "point relative to the front. Every evaluation is appended to DIR/journal.jsonl.\n"
     "\n"
     "writes into DIR:\n"
     "  pareto.json      front, knee, hypervolume and reference point, baseline, sub-runs\n"
     "  front.csv, front.png, front/<i>.json (a runnable study per front point), journal.jsonl\n"
     "\n"
     "options:\n"
     "  --out DIR              output folder, created with its parents (required)\n"
     "  --resume               continue from DIR/journal.jsonl (default: off)\n"
     "  --max-evaluations N    cap every phase of every sub-run at N >= 1 evaluations (default: the\n"
     "                         study's budgets); a quick look, not a result. pagmo: a population of\n"
     "                         N and at least one generation after it, so about 2N evaluations\n"
     "  --threads N            threads, 0 = all cores, at most 256 (default: the study's\n"
     "                         tuning.threads)\n"
     "\n"
     "exit statuses:\n"
     "  0         success: a non-empty front\n"
     "  1         an output file or the journal could not be written\n"
     "  2         bad input (the study, an option, a journal of another study, DIR in use)\n"
     "  3         the front is empty: no evaluation was feasible\n"
     "  130, 143  interrupted by SIGINT or SIGTERM: partial results written, resume with --resume\n"
     "\n"
     "example:\n"
     "  scaratune pareto studies/pareto/settling_vs_peak_torque.json --out results/settling_vs_peak_torque\n"},
    {"robustness",
     "usage: scaratune robustness SPEC.json --out DIR [--threads N] [--max-samples N]\n"
     "\n"
     "Simulates every controller on every scenario for every sample of the study's \"uncertainty\"\n"
     "block and prints, per run, the failure rate and the p50 and p95 of its metrics.\n"
     "\n"
     "writes into DIR:\n"
     "  robustness.json  per run: failures, statistics of every metric, sensitivities, yield\n"
     "  samples.csv      one row per sample and run: the sampled values and every metric\n"
     "  dist_<metric>.png, tornado_<scenario>__<controller>.png\n"
     "\n"
     "options:\n"
     "  --out DIR          output folder, created with its parents (required)\n"
     "  --threads N        threads, 0 = all cores, at most 256 (default 0)\n"
     "  --max-samples N    at most N samples, 1 <= N <= 1000000, same sampling and seed (default:\n"
     "                     the block's samples); a quick look\n"
     "\n"
     "exit statuses:\n"
     "  0  success, also when samples failed (see failure_rate)\n"
     "  1  an output file could not be written\n"
     "  2  bad input (the study has no uncertainty block, an option, DIR in use)\n"
     "\n"
     "example:\n"
     "  scaratune robustness studies/uncertainty/paper_sampled_encoder.json --out results/encoder --max-samples 20\n"},
    {"compare",
     "usage: scaratune compare A.json B.json [--out DIR] [--label A=TEXT] [--label B=TEXT]\n"
     "       scaratune compare A/robustness.json B/robustness.json [--out DIR]\n"
     "\n"
     "Two study files: simulates both, pairs their runs (same scenario name, then the same\n"
     "controller name or position) and prints every metric with its unit for A, B, B - A and\n"
     "(B - A)/|A|, and each side's tuning cost where it has a tuning block.\n"
     "Two robustness.json results: p50, p95 and the failure rate of each run side by side.\n"
     "\n"
     "writes into DIR (with --out):\n"
     "  compare.json; for studies also a__<scenario>__<controller>.csv, b__...csv and overlay\n"
     "  figures <scenario>__<controller>_q1.png, _q2.png, _tau1.png, _tau2.png (_e1, _e2 for tracking)\n"
     "\n"
     "options:\n"
     "  --out DIR         output folder (default: print only)\n"
     "  --label A=TEXT    name of side A (default: the file name, or the shortest distinct end of\n"
     "                    the paths when both files have the same name); likewise --label B=TEXT\n"
     "\n"
     "exit statuses:\n"
     "  0  success\n"
     "  1  an output file could not be written\n"
     "  2  bad input (a study file, one study and one robustness.json, equal labels)\n"
     "\n"
     "example:\n"
     "  scaratune compare studies/tuning/hybrid_step_torque_limit.json results/first/best_spec.json --label A=paper --label B=tuned\n"},
    {"identify",
     "usage: scaratune identify SPEC.json --out DIR\n"
     "\n"
     "Fits the dynamic parameters of the robot of the study's \"identification\" block to its log\n"
     "(columns t, q1..qn, tau1..taun, optional dq1..dqn) by inverse dynamics: q-dot and q-ddot\n"
     "from a zero-phase low-pass of the stated cut-off, the base parameters (the combinations\n"
     "the torques determine) by QR with column pivoting, weighted least squares with standard\n"
     "errors. Prints every base parameter with its estimate, standard error and combination; a\n"
     "warning on stderr names each requested parameter the log cannot identify alone.\n"
     "\n"
     "writes into DIR:\n"
     "  identification.json  base parameters (estimate, standard error, combination), correlation,\n"
     "                       condition number, residual RMS per joint, warnings, provenance\n"
     "\n"
     "options:\n"
     "  --out DIR    output folder, created with its parents (required)\n"
     "\n"
     "exit statuses:\n"
     "  0  success (also with warnings)\n"
     "  1  an output file could not be written\n"
     "  2  bad input: the study, the robot, or the log (one line names the file and the line: a\n"
     "     missing column, another joint count than the robot's, a NaN, a time that does not\n"
     "     increase, fewer samples than unknowns); nothing is written\n"
     "\n"
     "example:\n"
     "  scaratune identify studies/identification/scara_identify.json --out results/scara_identify\n"},
    {"regress",
     "usage: scaratune regress FILE.json\n"
     "       scaratune regress --record SPEC.json --out FILE.json [--rtol R] [--atol A] [--drift F]\n"
     "\n"
     "Re-simulates the studies a regression file names and checks every stored metric value: a\n"
     "value passes if |got - value| <= atol + rtol*|value| (the entry's own atol where it has one);\n"
     "a null must stay null. Prints expected, got and difference per value.\n"
     "With --record: writes every metric of every run of SPEC.json into FILE.json, with the\n"
     "tolerances given and the command line.\n"
     "\n"
     "options (with --record):\n"
     "  --out FILE.json    the regression file to write (required)\n"
     "  --rtol R           relative tolerance of every entry, R >= 0 (default 1e-6)\n"
     "  --atol A           absolute tolerance of every entry, A >= 0 (default 1e-9)\n"
     "  --drift F          also run at 100x tighter integrator tolerances; each entry gets \"drift\"\n"
     "                     (its change) and atol = max(A, F x drift) (default 0: off)\n"
     "\n"
     "exit statuses:\n"
     "  0  every value passed (or the file was recorded)\n"
     "  1  a value missed, or the file could not be written\n"
     "  2  bad input (the regression file, a study it names, an option)\n"
     "\n"
     "example:\n"
     "  scaratune regress data/regression/paper_methods_step.json\n"},
};

// The help text of `command`, or null if there is no such command.
const char* HelpOf(const std::string& command) {
  for (const CommandHelp& h : kCommandHelp) {
    if (command == h.command) return h.text;
  }
  return nullptr;
}

bool AsksForHelp(const std::vector<std::string>& args) {
  return std::any_of(args.begin(), args.end(), [](const std::string& a) { return a == "--help" || a == "-h"; });
}

int Usage(const std::string& message) {
  std::cerr << "scaratune: " << message << "\n"
            << "(scaratune --help lists the commands; scaratune COMMAND --help gives one's options)\n";
  return kExitUsage;
}

// Removes "NAME N" from args; N a whole number in [lo, hi]; *value stays as it was if absent.
bool TakeInteger(std::vector<std::string>* args, const std::string& name, long lo, long hi, long* value,
                 std::string* error) {
  for (std::size_t i = 0; i < args->size(); ++i) {
    if ((*args)[i] != name) continue;
    char* end = nullptr;
    const std::string given = i + 1 < args->size() ? (*args)[i + 1] : "";
    const long v = std::strtol(given.c_str(), &end, 10);
    if (given.empty() || *end != '\0' || v < lo || v > hi) {
      *error = name + " needs a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got \"" +
               given + "\"";
      return false;
    }
    *value = v;
    args->erase(args->begin() + static_cast<long>(i), args->begin() + static_cast<long>(i) + 2);
    --i;
  }
  return true;
}

// Removes "--threads N" from args; N in [0, 256] (0 = all cores), -1 if absent.
bool TakeThreads(std::vector<std::string>* args, int* threads, std::string* error) {
  long v = -1;
  if (!TakeInteger(args, "--threads", 0, 256, &v, error)) return false;
  *threads = static_cast<int>(v);
  return true;
}

int Validate(const std::vector<std::string>& args) {
  if (args.size() != 1) return Usage("validate takes exactly one SPEC.json");
  const scaratune::Study study = scaratune::LoadSearchableStudy(args[0]);
  std::cout << args[0] << ": ok (" << study.scenarios.size() << " scenarios x " << study.controllers.size()
            << " controllers)\n" << scaratune::StudySummary(study);
  return kExitOk;
}

int Resolve(const std::vector<std::string>& args) {
  if (args.size() != 1) return Usage("resolve takes exactly one SPEC.json");
  const scaratune::Study study = scaratune::LoadSearchableStudy(args[0]);
  std::cout << scaratune::ResolvedDocument(study).dump(2) << "\n";
  return kExitOk;
}

int Simulate(std::vector<std::string> args) {
  std::string spec, out, threads_error;
  int threads = -1;
  if (!TakeThreads(&args, &threads, &threads_error)) return Usage(threads_error);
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
  const scaratune::Study study = scaratune::LoadSearchableStudy(spec);
  const std::vector<scaratune::RunRecord> runs = scaratune::SimulateStudy(study, std::max(threads, 0));
  std::string warnings;
  scaratune::WriteSimulationOutputs(study, runs, out, &warnings);
  std::cout << study.name << "\n" << scaratune::MetricsTable(study, runs);
  for (const auto& r : runs) {
    if (r.metrics) std::cerr << scaratune::ActivityWarnings(study, r.scenario, r.controller, *r.metrics);
  }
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

std::string g_command_line;  // as run, for files that record it

// argv joined by spaces, an argument quoted where the shell would need it.
std::string CommandLineOf(int argc, char** argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    const bool plain = !a.empty() && a.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                         "0123456789_-./=+,:@%") == std::string::npos;
    if (!plain) {
      std::string q = "'";
      for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      a = q + "'";
    }
    line += (i ? " " : "") + a;
  }
  return line;
}

std::string CommandLine() { return g_command_line; }

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};

// The MPI job this process is part of (cluster.h); null without mpirun/srun.
std::unique_ptr<scaratune::Cluster> g_cluster;

bool IsWorker() { return g_cluster && !g_cluster->coordinator(); }

// LoadStudy, and under MPI the same study on every rank: each rank's
// fingerprint (or load error) is compared on rank 0 before anything runs.
scaratune::Study LoadAgreed(const std::string& command, const std::string& path) {
  if (!g_cluster) return scaratune::LoadSearchableStudy(path);
  scaratune::Study study;
  std::exception_ptr failure;
  std::string fingerprint;
  try {
    study = scaratune::LoadSearchableStudy(path);
    fingerprint = scaratune::StudyFingerprint(command, study);
  } catch (const std::exception& e) {
    failure = std::current_exception();
    fingerprint = std::string("error: ") + e.what();
  }
  const std::string verdict = g_cluster->Agree(fingerprint);
  if (!verdict.empty()) throw scaratune::ClusterError(verdict);
  if (failure) std::rethrow_exception(failure);
  return study;
}

// The executor of a study's runs: every rank under MPI, else the threads of tuning.threads.
std::shared_ptr<const scaratune::RunExecutor> StudyExecutor(const scaratune::Study& study) {
  if (!g_cluster) return nullptr;
  return g_cluster->Executor(study.tuning->threads, &g_stop);
}

// After a stopped study under MPI: which ranks died, and what the ranks cost.
void ReportCluster(bool stopped) {
  if (!g_cluster) return;
  if (stopped) {
    for (const std::string& lost : g_cluster->LostWorkers()) {
      std::cerr << "error: " << lost << " died; the MPI job ends (every finished evaluation is in the journal)\n";
    }
  }
  const scaratune::ClusterStats& s = g_cluster->stats();
  std::cerr << "mpi: " << g_cluster->size() << " ranks, " << s.batches << " batches, " << s.requests << " runs in "
            << s.chunks_sent << " chunks sent; " << s.bytes_sent << " bytes sent, " << s.bytes_received
            << " received; " << s.mpi_time_s << " s of " << s.wall_time_s << " s in MPI calls, " << s.message_time_s
            << " s on messages, " << s.coordinator_idle_s << " s waiting; rank 0 ran "
            << s.coordinator_runs << " runs; at most " << s.most_batches_at_once << " batches at once\n";
}

extern "C" void OnSignal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
}

// Positional arguments, "--out DIR", (where `resume` is given) "--resume" and
// (where `max_evaluations` is given) "--max-evaluations N".
bool SplitArgs(const std::vector<std::string>& args, std::vector<std::string>* positional, std::string* out,
               std::string* error, bool* resume = nullptr, long* max_evaluations = nullptr) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (resume && args[i] == "--resume") {
      *resume = true;
    } else if (max_evaluations && args[i] == "--max-evaluations") {
      char* end = nullptr;
      const long v = i + 1 < args.size() ? std::strtol(args[i + 1].c_str(), &end, 10) : 0;
      if (i + 1 >= args.size() || end == args[i + 1].c_str() || *end != '\0' || v < 1) {
        *error = "--max-evaluations needs a positive integer";
        return false;
      }
      *max_evaluations = v;
      ++i;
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
bool ReportJournal(scaratune::Journal& journal, bool resume, long evaluations) {
  journal.Sync();
  if (resume) {
    std::cerr << "journal: " << journal.replayed() << " replayed + " << journal.appended() << " new = "
              << journal.replayed() + journal.appended() << " evaluations (the spec's point and the " << evaluations
              << " of the results)\n";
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

// The progress line of tune and pareto on stderr: evaluations done of the
// budget, the phase, the best feasible cost, the elapsed time. On a terminal
// one line rewritten at most every 200 ms; otherwise one line per 10 % of the
// budget.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(std::string command)
      : command_(std::move(command)), tty_(::isatty(STDERR_FILENO) == 1), start_(std::chrono::steady_clock::now()),
        last_(start_) {}

  void operator()(const scaratune::TuneProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    if (tty_) {
      if (now - last_ < std::chrono::milliseconds(200) && p.done != p.budget) return;
    } else {
      const long step = std::max<long>(1, p.budget / 10);
      if (p.budget <= 0 || p.done / step <= last_tenth_) return;
      last_tenth_ = p.done / step;
    }
    last_ = now;
    shown_ = true;
    const std::string best =
        p.best_feasible_cost ? scaratune::FormatNumber(*p.best_feasible_cost) : std::string("none feasible yet");
    std::fprintf(stderr, "%s[%s] %ld/%ld evaluations, %s, best feasible cost %s, %.1f s%s", tty_ ? "\r" : "",
                 command_.c_str(), p.done, p.budget, p.phase.c_str(), best.c_str(),
                 std::chrono::duration<double>(now - start_).count(), tty_ ? "\033[K" : "\n");
  }
  // Ends the terminal line.
  void Finish() const {
    if (tty_ && shown_) std::fprintf(stderr, "\n");
  }

 private:
  std::string command_;
  bool tty_;
  std::chrono::steady_clock::time_point start_, last_;
  long last_tenth_ = 0;
  bool shown_ = false;
};

// --max-evaluations N: every phase's budget (main, local polish, Ceres
// iterations) at most N, for quick runs of a study (scripts/study's checks).
void CapEvaluations(long cap, scaratune::Study* study) {
  if (cap <= 0 || !study->tuning) return;
  scaratune::OptimizerOptions& o = study->tuning->optimizer;
  o.max_evaluations = std::min(o.max_evaluations, cap);
  if (o.local) o.local->max_evaluations = std::min(o.local->max_evaluations, cap);
  o.max_iterations = std::min(o.max_iterations, cap);
  scaratune::CapPagmoEvaluations(cap, &o.pagmo);
}

// Warnings for the best point's runs (saturation, chattering) and, when no
// evaluation was feasible, the message. True if a feasible point was found.
bool ReportTuningOutcome(const scaratune::Study& study, const scaratune::TuningResult& result) {
  for (const auto& [key, metrics] : result.best_all_metrics) {
    std::cerr << scaratune::ActivityWarnings(study, key.first, key.second, metrics, "best point: ");
  }
  const std::string none = scaratune::NoFeasibleMessage(study, result);
  if (!none.empty()) std::cerr << "error: " << none << "\n";
  return none.empty();
}

std::string ResumeHint(const std::string& command, const std::string& spec, const std::string& out) {
  return "resume with: scaratune " + command + " " + spec + " --out " + out + " --resume";
}

int Tune(std::vector<std::string> args) {
  std::vector<std::string> positional;
  std::string out, error;
  bool resume = false;
  long cap = 0;
  int threads = -1;
  if (!TakeThreads(&args, &threads, &error)) return Usage(error);
  if (!SplitArgs(args, &positional, &out, &error, &resume, &cap)) return Usage(error);
  if (positional.size() != 1) return Usage("tune takes one SPEC.json");
  if (out.empty()) return Usage("tune needs --out DIR");
  scaratune::Study study = LoadAgreed("tune", positional[0]);
  CapEvaluations(cap, &study);
  scaratune::CheckTunable(study);
  if (threads >= 0) study.tuning->threads = threads;
  if (g_cluster) {
    if (const std::optional<int> status = g_cluster->Serve(study.tuning->threads)) return *status;
  }
  const scaratune::OutputLock lock(out, "tune", /*create=*/!resume);
  const std::unique_ptr<scaratune::Journal> journal = OpenJournal("tune", study, out, resume);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  scaratune::TuneControl control;
  control.stop = &g_stop;
  control.journal = journal.get();
  control.executor = StudyExecutor(study);
  ProgressPrinter progress("tune");
  control.progress = [&](const scaratune::TuneProgress& p) { progress(p); };
  const scaratune::TuningResult result = scaratune::Tune(study, control);
  progress.Finish();
  const bool interrupted = g_stop.load();
  ReportCluster(interrupted);
  std::string warnings;
  scaratune::WriteTuningOutputs(study, result, interrupted ? "interrupted" : "complete", out, &warnings);
  std::cerr << warnings;
  std::cout << study.name << ": " << result.summary.BriefReport() << "\n"
            << scaratune::TuningTable(study, result) << "results: " << out << "/result.json, " << out
            << "/best_spec.json\n";
  const bool journal_whole = ReportJournal(*journal, resume, result.summary.evaluations);
  if (interrupted) {
    std::cerr << "interrupted after " << result.summary.evaluations << " evaluations; partial results in " << out
              << "\n" << ResumeHint("tune", positional[0], out) << "\n";
    return g_signal.load() == SIGTERM ? 143 : 130;
  }
  const bool feasible = ReportTuningOutcome(study, result);
  if (!journal_whole) return kExitFailure;
  return feasible ? kExitOk : kExitNoFeasible;
}

int Pareto(std::vector<std::string> args) {
  std::vector<std::string> positional;
  std::string out, error;
  bool resume = false;
  long cap = 0;
  int threads = -1;
  if (!TakeThreads(&args, &threads, &error)) return Usage(error);
  if (!SplitArgs(args, &positional, &out, &error, &resume, &cap)) return Usage(error);
  if (positional.size() != 1) return Usage("pareto takes one SPEC.json");
  if (out.empty()) return Usage("pareto needs --out DIR");
  scaratune::Study study = LoadAgreed("pareto", positional[0]);
  CapEvaluations(cap, &study);
  scaratune::CheckParetoStudy(study);
  if (threads >= 0) study.tuning->threads = threads;
  if (g_cluster) {
    if (const std::optional<int> status = g_cluster->Serve(study.tuning->threads)) return *status;
  }
  const scaratune::OutputLock lock(out, "pareto", /*create=*/!resume);
  const std::unique_ptr<scaratune::Journal> journal = OpenJournal("pareto", study, out, resume);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  scaratune::TuneControl control;
  control.stop = &g_stop;
  control.journal = journal.get();
  control.executor = StudyExecutor(study);
  ProgressPrinter progress("pareto");
  control.progress = [&](const scaratune::TuneProgress& p) { progress(p); };
  const scaratune::ParetoResult result = scaratune::RunPareto(study, control);
  progress.Finish();
  ReportCluster(g_stop.load());
  std::string warnings;
  scaratune::WriteParetoOutputs(study, result, out, &warnings);
  std::cerr << warnings;
  std::cout << study.name << "\n" << scaratune::ParetoTable(study, result) << "results: " << out << "/pareto.json\n";
  const bool journal_whole = ReportJournal(*journal, resume, result.evaluations);
  if (g_stop.load()) {
    std::cerr << "interrupted after " << result.evaluations << " evaluations in " << result.sub_runs.size()
              << " sub-runs; partial results in " << out << "\n" << ResumeHint("pareto", positional[0], out) << "\n";
    return g_signal.load() == SIGTERM ? 143 : 130;
  }
  if (!journal_whole) return kExitFailure;
  if (result.front.empty()) {
    std::cerr << "error: no feasible point in " << result.evaluations + 1
              << " evaluations (the spec's own point included): the front is empty\n"
              << scaratune::FailureLine(result.failures, study.tuning->failure_cost);
    return kExitNoFeasible;
  }
  return kExitOk;
}

int Regress(const std::vector<std::string>& args) {
  std::vector<std::string> rest;
  bool record = false;
  double rtol = 1e-6, atol = 1e-9, drift = 0.0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--record") {
      record = true;
    } else if ((args[i] == "--rtol" || args[i] == "--atol" || args[i] == "--drift") && i + 1 < args.size()) {
      char* end = nullptr;
      const double v = std::strtod(args[i + 1].c_str(), &end);
      if (end == args[i + 1].c_str() || *end != '\0' || !std::isfinite(v) || !(v >= 0.0)) {
        return Usage(args[i] + " needs a finite non-negative number, got \"" + args[i + 1] + "\"");
      }
      (args[i] == "--rtol" ? rtol : args[i] == "--atol" ? atol : drift) = v;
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
    const scaratune::Study study = scaratune::LoadSearchableStudy(positional[0]);
    const std::vector<scaratune::RunRecord> runs = scaratune::SimulateStudy(study);
    // The spec path as seen from the regression file's folder (created like every --out).
    std::string spec = positional[0];
    const std::size_t slash = out.find_last_of('/');
    const std::string out_dir = slash == std::string::npos ? "." : out.substr(0, slash);
    scaratune::EnsureDirectory(out_dir);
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
    const std::string command = CommandLine();
    std::vector<scaratune::RunRecord> tight_runs;
    if (drift > 0.0) tight_runs = scaratune::SimulateStudy(scaratune::TightenedStudy(study, kDriftTightening));
    scaratune::WriteFileAtomic(out, scaratune::RecordRegression(study, runs, spec, rtol, atol, command,
                                                                drift > 0.0 ? &tight_runs : nullptr, drift)
                                            .dump(2) +
                                        "\n");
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

int Identify(const std::vector<std::string>& args) {
  std::vector<std::string> positional;
  std::string out, error;
  if (!SplitArgs(args, &positional, &out, &error)) return Usage(error);
  if (positional.size() != 1) return Usage("identify takes one SPEC.json");
  if (out.empty()) return Usage("identify needs --out DIR");
  const scaratune::Study study = scaratune::LoadStudy(positional[0]);
  // Every check before the folder is made: nothing is written on an error.
  const scaratune::IdentificationResult result = scaratune::IdentifyStudy(study);
  const std::string written = scaratune::WriteIdentificationOutputs(study, result, out);
  std::cout << study.name << "\n" << scaratune::IdentificationTable(result);
  for (const std::string& w : result.fit.warnings) std::cerr << "warning: " << w << "\n";
  std::cout << "results: " << written << "\n";
  return kExitOk;
}

int CompareRobustness(const nlohmann::json& a, const nlohmann::json& b, const std::string& out) {
  const nlohmann::json comparison = scaratune::CompareRobustness(a, b);
  std::cout << scaratune::CompareRobustnessTable(comparison);
  if (!out.empty()) {
    scaratune::EnsureDirectory(out);
    scaratune::WriteFileAtomic(out + "/compare.json", comparison.dump(2) + "\n");
    std::cout << "comparison: " << out << "/compare.json\n";
  }
  return kExitOk;
}

int Robustness(std::vector<std::string> args) {
  std::vector<std::string> positional;
  std::string out, error;
  int threads = -1;
  long max_samples = 0;
  if (!TakeThreads(&args, &threads, &error)) return Usage(error);
  if (!TakeInteger(&args, "--max-samples", 1, 1000000, &max_samples, &error)) return Usage(error);
  if (!SplitArgs(args, &positional, &out, &error)) return Usage(error);
  if (positional.size() != 1) return Usage("robustness takes one SPEC.json");
  if (out.empty()) return Usage("robustness needs --out DIR");
  scaratune::Study study = LoadAgreed("robustness", positional[0]);
  if (!study.uncertainty) {
    throw scaratune::SpecError(positional[0], "/uncertainty", "missing; robustness needs an \"uncertainty\" block");
  }
  // A smaller plan of the same kind and seed, for a quick look.
  if (max_samples > 0) study.uncertainty->samples = std::min(study.uncertainty->samples, max_samples);
  if (g_cluster) {
    if (const std::optional<int> status = g_cluster->Serve(std::max(threads, 0))) return *status;
  }
  const scaratune::OutputLock lock(out, "robustness", /*create=*/true);
  const scaratune::SampleSet samples(study);
  scaratune::RobustnessOptions options;
  options.threads = std::max(threads, 0);
  if (g_cluster) options.executor = g_cluster->Executor(options.threads, &g_stop);
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  if (tty) {
    options.progress = [&](long done, long total) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last < std::chrono::milliseconds(200) && done < total) return;
      last = now;
      std::fprintf(stderr, "\r[robustness] %ld / %ld simulations, %.1f s   ", done, total,
                   std::chrono::duration<double>(now - start).count());
    };
  }
  const scaratune::RobustnessResult result = scaratune::RunRobustness(study, samples, options);
  if (tty) std::fprintf(stderr, "\n");
  ReportCluster(/*stopped=*/false);
  std::string warnings;
  scaratune::WriteRobustnessOutputs(study, samples, result, out, &warnings, options.threads);
  std::cerr << warnings;
  const nlohmann::json doc = scaratune::RobustnessJson(study, samples, result);
  std::cout << study.name << ": " << result.simulations << " simulations in "
            << scaratune::FormatNumber(result.wall_time_s, "%.3g") << " s\n"
            << scaratune::RobustnessTable(doc) << "results: " << out << "/robustness.json, " << out << "/samples.csv\n";
  return kExitOk;
}

// "--label A=TEXT" / "--label B=TEXT" out of the arguments of compare.
bool TakeLabels(std::vector<std::string>* args, std::string* label_a, std::string* label_b, std::string* error) {
  std::vector<std::string> rest;
  for (std::size_t i = 0; i < args->size(); ++i) {
    if ((*args)[i] != "--label") {
      rest.push_back((*args)[i]);
      continue;
    }
    const std::string v = i + 1 < args->size() ? (*args)[i + 1] : "";
    if (v.size() < 3 || (v.compare(0, 2, "A=") != 0 && v.compare(0, 2, "B=") != 0)) {
      *error = "--label needs A=TEXT or B=TEXT, got \"" + v + "\"";
      return false;
    }
    (v[0] == 'A' ? *label_a : *label_b) = v.substr(2);
    ++i;
  }
  *args = rest;
  return true;
}

int Compare(const std::vector<std::string>& given) {
  std::vector<std::string> args = given, positional;
  std::string out, error, label_a, label_b;
  if (!TakeLabels(&args, &label_a, &label_b, &error)) return Usage(error);
  if (!SplitArgs(args, &positional, &out, &error)) return Usage(error);
  if (positional.size() != 2) return Usage("compare takes two study files");
  nlohmann::json robust_a, robust_b;
  const bool robust = scaratune::ReadRobustnessResult(positional[0], &robust_a);
  if (scaratune::ReadRobustnessResult(positional[1], &robust_b) != robust) {
    return Usage("compare takes two study files or two robustness.json results, not one of each");
  }
  if (robust) return CompareRobustness(robust_a, robust_b, out);
  const scaratune::Study a = scaratune::LoadSearchableStudy(positional[0]);
  const scaratune::Study b = scaratune::LoadSearchableStudy(positional[1]);
  scaratune::DefaultCompareLabels(positional[0], positional[1], &label_a, &label_b);
  if (label_a == label_b) return Usage("the two --label texts must differ, both are \"" + label_a + "\"");
  const scaratune::ComparedRuns runs = scaratune::CompareRuns(a, b);
  const nlohmann::json comparison = scaratune::CompareStudies(a, b, runs, label_a, label_b);
  std::cout << scaratune::CompareTable(comparison);
  if (!out.empty()) {
    std::string warnings;
    scaratune::WriteComparison(a, b, runs, comparison, out, &warnings);
    std::cerr << warnings;
    std::cout << "comparison: " << out << "/compare.json\n";
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    g_cluster = scaratune::Cluster::Join(&argc, &argv);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  }
  if (IsWorker()) {  // rank 0 speaks for the job
    std::cout.setstate(std::ios::badbit);
    std::cerr.setstate(std::ios::badbit);
  }
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return Usage("no command given");
  const std::string command = args[0];
  args.erase(args.begin());
  // Only these commands spread over ranks; the others run on rank 0 alone.
  if (IsWorker() && command != "tune" && command != "pareto" && command != "robustness") return kExitOk;
  try {
    if (command == "--help" || command == "-h" || command == "help") {
      // `scaratune help COMMAND` is `scaratune COMMAND --help`.
      if (command == "help" && !args.empty()) {
        if (const char* text = HelpOf(args[0])) {
          std::cout << text;
          return kExitOk;
        }
        return Usage("unknown command \"" + args[0] + "\"");
      }
      std::cout << kUsage;
      return kExitOk;
    }
    if (AsksForHelp(args)) {
      if (const char* text = HelpOf(command)) {
        std::cout << text;
        return kExitOk;
      }
    }
    if (command == "--version") {
      std::cout << "scaratune " << scaratune::VersionString() << "\n";
      return kExitOk;
    }
    g_command_line = CommandLineOf(argc, argv);
    if (command == "resolve") return Resolve(args);
    if (command == "simulate") return Simulate(args);
    if (command == "validate") return Validate(args);
    if (command == "tune") return Tune(args);
    if (command == "compare") return Compare(args);
    if (command == "pareto") return Pareto(args);
    if (command == "regress") return Regress(args);
    if (command == "identify") return Identify(args);
    if (command == "robustness") return Robustness(args);
    return Usage("unknown command \"" + command + "\"");
  } catch (const scaratune::SpecError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const scaratune::LogError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const scaratune::JournalError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const scaratune::OutputBusyError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const scaratune::ClusterError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitFailure;
  }
}
