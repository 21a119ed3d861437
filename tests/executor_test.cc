// Where runs execute (executor.h) and the Evaluator on top of it (cost.h):
// records come back in request order whatever ran first, exceptions become
// records, independent jobs run side by side, a batch is one call to the executor, and the Evaluator's fast
// candidate path gives the bits of the full spec path.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/executor.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/study/spec.h"

namespace executor_test {

using nlohmann::json;
using namespace scaratune;

// Marks each record with its request; early requests take longest, so on
// several threads they finish last.
class MarkingTask : public RunTask {
 public:
  explicit MarkingTask(long throw_at = -1) : throw_at_(throw_at) {}
  void Run(const std::vector<double>& values, const RunRequest& request, RunRecord* out) const override {
    const long i = static_cast<long>(request.candidate * 10 + request.scenario);
    if (i == throw_at_) throw std::runtime_error("planted");
    std::this_thread::sleep_for(std::chrono::microseconds(200 * (20 - i % 20)));
    out->result.status = SolverStatus::kOk;
    out->result.t_stop = values[0] * 1000.0 + static_cast<double>(i);
    ++calls;
  }
  mutable std::atomic<int> calls{0};

 private:
  long throw_at_;
};

std::vector<RunRequest> Requests(std::size_t candidates, std::size_t scenarios) {
  std::vector<RunRequest> out;
  for (std::size_t c = 0; c < candidates; ++c) {
    for (std::size_t s = 0; s < scenarios; ++s) out.push_back({c, s, 0, -1});
  }
  return out;
}

TEST(Executor, RecordsComeBackInRequestOrder) {
  const std::vector<std::vector<double>> candidates = {{1.0}, {2.0}, {3.0}, {4.0}};
  const std::vector<RunRequest> requests = Requests(4, 3);
  std::vector<std::unique_ptr<RunExecutor>> executors;
  executors.push_back(std::make_unique<SerialExecutor>());
  executors.push_back(std::make_unique<ThreadExecutor>(2));
  for (const auto& executor : executors) {
    MarkingTask task;
    std::vector<RunRecord> records;
    executor->Execute(task, candidates, requests, &records);
    ASSERT_EQ(records.size(), requests.size()) << executor->Name();
    EXPECT_EQ(task.calls.load(), 12);
    for (std::size_t i = 0; i < requests.size(); ++i) {
      const RunRequest& r = requests[i];
      EXPECT_EQ(records[i].scenario, r.scenario);
      EXPECT_EQ(records[i].result.t_stop, candidates[r.candidate][0] * 1000.0 + static_cast<double>(r.candidate * 10 + r.scenario))
          << executor->Name() << " record " << i;
    }
  }
}

TEST(Executor, AnExceptionBecomesAnInternalErrorRecord) {
  const std::vector<std::vector<double>> candidates = {{1.0}, {2.0}};
  const std::vector<RunRequest> requests = Requests(2, 2);
  const ThreadExecutor executor(2);
  MarkingTask task(/*throw_at=*/11);  // candidate 1, scenario 1
  std::vector<RunRecord> records;
  EXPECT_NO_THROW(executor.Execute(task, candidates, requests, &records));
  ASSERT_EQ(records.size(), 4u);
  EXPECT_NE(records[3].result.message.find("internal error: planted"), std::string::npos);
  EXPECT_FALSE(records[3].metrics.has_value());
  EXPECT_EQ(records[3].result.status, SolverStatus::kInternalError);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(records[i].result.status, SolverStatus::kOk);
}

// RunJobs: every job once, side by side on the workers; each job then sees
// a serial executor (its runs stay on its thread); one job sees the executor.
TEST(Executor, JobsRunOnceEachSideBySideWithSerialRuns) {
  const ThreadExecutor executor(2);
  std::vector<std::atomic<int>> runs(5);
  std::atomic<int> running{0}, most{0}, serial_views{0};
  executor.RunJobs(5, [&](int j, const RunExecutor& each) {
    const int now = ++running;
    for (int seen = most.load(); now > seen && !most.compare_exchange_weak(seen, now);) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (each.Name() == "serial") ++serial_views;
    ++runs[j];
    --running;
  });
  for (int j = 0; j < 5; ++j) EXPECT_EQ(runs[j].load(), 1) << j;
  EXPECT_EQ(most.load(), 2);
  EXPECT_EQ(serial_views.load(), 5);
  const RunExecutor* seen = nullptr;
  executor.RunJobs(1, [&](int, const RunExecutor& each) { seen = &each; });
  EXPECT_EQ(seen, &executor);
}

TEST(Executor, AJobsExceptionComesBackAfterEveryJobEnded) {
  const ThreadExecutor executor(2);
  std::atomic<int> ended{0};
  EXPECT_THROW(executor.RunJobs(4,
                                [&](int j, const RunExecutor&) {
                                  if (j == 1) throw std::runtime_error("planted");
                                  std::this_thread::sleep_for(std::chrono::milliseconds(10));
                                  ++ended;
                                }),
               std::runtime_error);
  EXPECT_EQ(ended.load(), 3);
}

// Counts calls and requests, then runs them serially.
class CountingExecutor : public RunExecutor {
 public:
  std::string Name() const override { return "counting"; }
  int Workers() const override { return 1; }
  void Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
               const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const override {
    ++calls;
    total_requests += static_cast<long>(requests.size());
    SerialExecutor().Execute(task, candidates, requests, records);
  }
  mutable int calls = 0;
  mutable long total_requests = 0;
};

// Two scenarios, two controllers; the objective needs three of the four runs.
const char* kStudy = R"({
  "name": "executor_study",
  "simulation": {"duration": 0.3, "output_step": 0.01},
  "scenarios": [
    {"name": "s0", "reference": {"type": "step", "target": [1, 1]}},
    {"name": "s1", "reference": {"type": "step", "target": [0.5, -0.5]},
     "disturbances": [{"joint": 2, "start": 0.1, "torque": 0.5}]}],
  "controllers": [{"name": "h", "type": "hybrid"}, {"name": "b", "type": "backstepping"}],
  "tuning": {
    "parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1, "scale": "log"},
                   {"path": "/controllers/0/pch/a/1", "lower": -0.01, "upper": 0.01},
                   {"path": "/controllers/1/k1/0", "lower": 10, "upper": 1e4, "scale": "log"}],
    "objective": [{"metric": "itae", "scenario": ["s0", "s1"], "controller": "h"},
                  {"metric": "recovery_time", "scenario": "s1", "controller": "b", "joint": 2}],
    "constraints": [{"metric": "overshoot", "scenario": "s0", "controller": "h", "max": 50}],
    "threads": 2}})";

void ExpectSameBits(double a, double b, const std::string& what) {
  EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << what << ": " << a << " vs " << b;
}

TEST(Evaluator, ABatchIsOneExecutorCallAndEqualsOneByOne) {
  const Study study = ParseStudy(json::parse(kStudy), "executor_study.json");
  auto counting = std::make_shared<CountingExecutor>();
  const Evaluator batched(study, counting);
  const Evaluator threaded(study);
  const std::vector<std::vector<double>> batch = {{0.3, 1e-4, 1000}, {0.05, -0.001, 100}, {0.8, 0.0, 5000}};
  const std::vector<CostResult> costs = batched.EvaluateBatch(batch);
  EXPECT_EQ(counting->calls, 1);
  EXPECT_EQ(counting->total_requests, 3 * 3);  // (s0, h), (s1, h), (s1, b) per candidate
  ASSERT_EQ(costs.size(), batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const CostResult one = threaded.Evaluate(batch[i]);
    ASSERT_FALSE(one.failed) << one.failure;
    ExpectSameBits(costs[i].cost, one.cost, "cost " + std::to_string(i));
    ASSERT_EQ(costs[i].constraint_values.size(), 1u);
    ExpectSameBits(costs[i].constraint_values[0], one.constraint_values[0], "constraint");
    EXPECT_EQ(costs[i].metrics.size(), 3u);
  }
}

// The Evaluator re-reads only the tuned controllers; the runs must be those
// of the full path (the candidate document parsed as a whole study).
TEST(Evaluator, FastCandidatePathGivesTheBitsOfTheFullSpecPath) {
  const Study study = ParseStudy(json::parse(kStudy), "executor_study.json");
  const Evaluator evaluator(study);
  const std::vector<double> values = {0.07, 0.001, 250.0};
  const CostResult fast = evaluator.Evaluate(values);
  ASSERT_FALSE(fast.failed) << fast.failure;

  const Study full = evaluator.CandidateStudy(values);
  std::vector<RunRecord> runs;
  for (const auto& [s, c] : std::vector<std::pair<std::size_t, std::size_t>>{{0, 0}, {1, 0}, {1, 1}}) {
    RunRecord r;
    r.scenario = s;
    r.controller = c;
    SimulateRun(full, &r);
    runs.push_back(r);
  }
  const CostResult slow = CostFromRuns(study, *study.tuning, runs);
  ExpectSameBits(fast.cost, slow.cost, "cost");
  ExpectSameBits(fast.constraint_values[0], slow.constraint_values[0], "constraint");
  for (const auto& [key, m] : fast.metrics) {
    ExpectSameBits(m.joints[0].itae, slow.metrics.at(key).joints[0].itae, "itae");
  }
}

TEST(Evaluator, FastPathRejectsWhatTheSpecRulesReject) {
  json doc = json::parse(kStudy);
  doc["tuning"]["parameters"][1] = {{"path", "/controllers/0/pch/a/1"}, {"lower", -1.0}, {"upper", 1.0}};
  const Study study = ParseStudy(doc, "executor_study.json");
  const Evaluator evaluator(study);
  const CostResult r = evaluator.Evaluate({0.3, 0.5, 1000.0});  // a2² > a1·a3 with the default a
  EXPECT_TRUE(r.failed);
  EXPECT_EQ(r.failure_kind, "rejected");
  EXPECT_NE(r.failure.find("/controllers/0/pch/a"), std::string::npos) << r.failure;
  EXPECT_NE(r.failure.find("not positive definite"), std::string::npos) << r.failure;
  EXPECT_EQ(r.cost, study.tuning->failure_cost);
}

TEST(Evaluator, ComputesOnlyTheMetricsOfItsTerms) {
  const Study study = ParseStudy(json::parse(kStudy), "executor_study.json");
  const Evaluator evaluator(study);
  EXPECT_TRUE(evaluator.needed_metrics().Has("itae"));
  EXPECT_TRUE(evaluator.needed_metrics().Has("recovery_time"));
  EXPECT_TRUE(evaluator.needed_metrics().Has("overshoot"));
  EXPECT_FALSE(evaluator.needed_metrics().Has("iae"));
  const CostResult r = evaluator.Evaluate({0.3, 1e-4, 1000.0});
  ASSERT_FALSE(r.failed) << r.failure;
  const RunMetrics& m = r.metrics.at({0, 0});
  EXPECT_TRUE(MetricValue(m, "itae", 0).has_value());
  EXPECT_FALSE(MetricValue(m, "iae", 0).has_value());
  EXPECT_FALSE(MetricValue(m, "control_energy", 0).has_value());
  const json j = ToJson(m);
  EXPECT_TRUE(j["joints"][0].contains("itae"));
  EXPECT_FALSE(j["joints"][0].contains("iae"));
  EXPECT_FALSE(j.contains("control_energy"));
}

}  // namespace executor_test
