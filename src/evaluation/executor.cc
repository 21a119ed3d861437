#include "scaratune/evaluation/executor.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

#include <omp.h>

namespace scaratune {

namespace {
std::atomic<std::uint64_t> next_task_id{1};
}  // namespace

RunTask::RunTask() : id_(next_task_id++) {}
RunTask::RunTask(const RunTask&) : id_(next_task_id++) {}

namespace {

// Built on first use, so that registrations from any file's static
// initialisation find it constructed.
std::map<std::string, RunTaskFactory>& RunTaskKinds() {
  static std::map<std::string, RunTaskFactory> kinds;
  return kinds;
}

}  // namespace

RunTaskKind::RunTaskKind(const char* kind, RunTaskFactory factory) { RunTaskKinds()[kind] = factory; }

std::unique_ptr<RunTask> RebuildRunTask(const nlohmann::json& description) {
  const std::string kind = description.at("kind").get<std::string>();
  const auto found = RunTaskKinds().find(kind);
  if (found == RunTaskKinds().end()) throw std::invalid_argument("unknown run task kind \"" + kind + "\"");
  return found->second(description);
}

void StampRequest(const RunRequest& request, RunRecord* out) {
  out->scenario = request.scenario;
  out->controller = request.controller;
  out->sample = request.sample;
}

RunRecord CancelledRecord(const RunRequest& request) {
  RunRecord r;
  StampRequest(request, &r);
  r.cancelled = true;
  return r;
}

void RunChecked(const RunTask& task, const std::vector<double>& values, const RunRequest& request, RunRecord* out) {
  StampRequest(request, out);
  try {
    task.Run(values, request, out);
  } catch (const std::exception& e) {  // never let an exception leave an executor
    out->result.status = SolverStatus::kInternalError;
    out->result.message = std::string("internal error: ") + e.what();
    out->metrics.reset();
  }
}

void SerialExecutor::Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
                             const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const {
  records->assign(requests.size(), RunRecord());
  for (std::size_t i = 0; i < requests.size(); ++i) {
    RunChecked(task, candidates[requests[i].candidate], requests[i], &(*records)[i]);
  }
}

ThreadExecutor::ThreadExecutor(int threads) : threads_(threads > 0 ? threads : omp_get_max_threads()) {}

void ThreadExecutor::Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
                             const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const {
  records->assign(requests.size(), RunRecord());
  const int n = static_cast<int>(requests.size());
  const int threads = omp_get_active_level() == 0 ? threads_ : 1;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1 && n > 1)
  for (int i = 0; i < n; ++i) RunChecked(task, candidates[requests[i].candidate], requests[i], &(*records)[i]);
}

void RunExecutor::RunJobs(int jobs, const std::function<void(int, const RunExecutor&)>& body) const {
  if (jobs <= 0) return;
  if (jobs == 1) return body(0, *this);
  const int threads = omp_get_active_level() == 0 ? std::min(Workers(), jobs) : 1;
  const SerialExecutor serial;
  const RunExecutor& each = threads > 1 ? static_cast<const RunExecutor&>(serial) : *this;
  std::exception_ptr error;
  std::mutex error_mutex;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1)
  for (int j = 0; j < jobs; ++j) {
    try {
      body(j, each);
    } catch (...) {  // an exception must not leave a parallel region
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace scaratune
