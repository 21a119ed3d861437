// Where the simulations of a batch execute: the seam between what the
// optimizers ask for (candidates × runs) and the hardware that runs them
// (threads today; MPI ranks plug in here and nowhere else). Modelled on
// pagmo's bfe (include/pagmo/bfe.hpp): a small interface around one call.
//
// A request names one simulation: which candidate of the batch, which
// scenario and controller, which uncertainty sample. An executor runs a list
// of requests through a RunTask and returns one record per request, in
// request order, whatever order they ran in; it never throws (a task's
// exception becomes an internal-error record). A RunTask must be a pure
// function of (values, request): every process can rebuild it from the
// study, so requests may travel as plain numbers.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/runs.h"

namespace scaratune {

struct RunRequest {
  std::size_t candidate = 0;  // index into the batch's candidate values
  std::size_t scenario = 0;   // index into Study::scenarios
  std::size_t controller = 0;  // index into Study::controllers
  long sample = -1;           // uncertainty sample index; -1: the nominal study
};

class RunTask {
 public:
  RunTask();
  RunTask(const RunTask&);  // a copy is another task: a new id
  RunTask& operator=(const RunTask&) = delete;
  virtual ~RunTask() = default;
  // Fills `out` (scenario and controller set, result, metrics or rejection).
  virtual void Run(const std::vector<double>& values, const RunRequest& request, RunRecord* out) const = 0;
  // Everything another process needs to rebuild this task ({"kind": ...,
  // ...}, RebuildRunTask below); null if it cannot be rebuilt elsewhere.
  virtual nlohmann::json Describe() const { return nullptr; }
  // Unique within the process, so an executor can tell tasks apart.
  std::uint64_t id() const { return id_; }

 private:
  std::uint64_t id_;
};

// Task kinds another process can rebuild from Describe(): the module that
// defines a kind registers its factory once, at static initialisation (a
// RunTaskKind object beside the task), so the executors rebuild tasks without
// knowing their types. Every rank runs the same program, so a kind the
// coordinator can describe is registered on every worker.
using RunTaskFactory = std::unique_ptr<RunTask> (*)(const nlohmann::json& description);
struct RunTaskKind {
  RunTaskKind(const char* kind, RunTaskFactory factory);
};
// The task `description` (RunTask::Describe()) describes. Throws
// std::invalid_argument for a kind nobody registered.
std::unique_ptr<RunTask> RebuildRunTask(const nlohmann::json& description);

class RunExecutor {
 public:
  virtual ~RunExecutor() = default;
  virtual std::string Name() const = 0;
  // Runs that can simulate at once (threads, or ranks x threads).
  virtual int Workers() const = 0;
  // records->size() == requests.size() on return; (*records)[i] is the
  // outcome of requests[i]. Never throws.
  virtual void Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
                       const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const = 0;
  // Runs `jobs` independent searches side by side (NLopt restarts,
  // ε-constraint levels): body(j, executor) sends job j's batches to
  // `executor`. A job's records do not depend on where its runs ran, so
  // neither does its result. This default runs the jobs on Workers() OpenMP
  // threads, each job's runs serial on its thread (a single job runs on this
  // executor). The first exception of a body is rethrown after every job ended.
  virtual void RunJobs(int jobs, const std::function<void(int job, const RunExecutor& executor)>& body) const;
};

// One request after the other on the calling thread.
class SerialExecutor : public RunExecutor {
 public:
  std::string Name() const override { return "serial"; }
  int Workers() const override { return 1; }
  void Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
               const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const override;
};

// OpenMP threads, dynamic schedule one request at a time (runs differ in
// cost by 100×: a chattering saturated loop against a settled step). Inside
// an active parallel region it runs serially.
class ThreadExecutor : public RunExecutor {
 public:
  explicit ThreadExecutor(int threads = 0);  // 0: all cores
  std::string Name() const override { return "threads"; }
  int Workers() const override { return threads_; }
  void Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
               const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const override;

 private:
  int threads_;
};

// The request's identity on its record: scenario, controller, sample.
void StampRequest(const RunRequest& request, RunRecord* out);
// The record of a request its executor was stopped before running.
RunRecord CancelledRecord(const RunRequest& request);

// Runs one request, turning any exception into an internal-error record.
void RunChecked(const RunTask& task, const std::vector<double>& values, const RunRequest& request, RunRecord* out);

}  // namespace scaratune
