// CandidateTask (candidate.h): a run's study, read the fast way (only the
// tuned controllers read again, from documents reused across runs), against
// the whole candidate document read by ParseStudy, the definition.
#include "scaratune/evaluation/candidate.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/study/spec.h"

namespace scaratune {
namespace candidate_test {

using nlohmann::json;

Study TwoControllerStudy() {
  return ParseStudy(json::parse(R"({
    "version": 1, "name": "candidate_task",
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 1]}}],
    "controllers": [{"name": "fixed", "type": "backstepping", "k1": [10, 10], "k2": [100, 100]},
                    {"name": "tuned", "type": "hybrid", "beta": 0.01}],
    "tuning": {
      "parameters": [
        {"path": "/controllers/1/T_C", "lower": 0.005, "upper": 1.0},
        {"path": "/controllers/1/backstepping/k1/0", "lower": -10.0, "upper": 1e4},
        {"path": "/controllers/1/pch/a/1", "lower": -0.01, "upper": 0.01},
        {"path": "/controllers/1/beta", "lower": 0.001, "upper": 0.1}],
      "objective": [{"metric": "itae", "scenario": "step", "controller": "tuned", "joint": "max"}],
      "optimizer": {"algorithm": "LN_BOBYQA", "max_evaluations": 10}}})"),
                    "candidate_task.json");
}

void ExpectSameController(const ControllerParams<double>& a, const ControllerParams<double>& b) {
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.backstepping.k1, b.backstepping.k1);
  EXPECT_EQ(a.backstepping.k2, b.backstepping.k2);
  EXPECT_EQ(a.pch.KP, b.pch.KP);
  EXPECT_EQ(a.pch.KD, b.pch.KD);
  EXPECT_EQ(a.pch.a, b.pch.a);
  EXPECT_EQ(a.T_C, b.T_C);
  EXPECT_EQ(a.t1, b.t1);
  EXPECT_EQ(a.beta, b.beta);
}

// Candidates in turn, one rejected (k1 < 0) between accepted ones: every run
// study holds exactly the candidate's controllers, whatever the candidates
// before it wrote into the reused documents, and rejects what ParseStudy rejects.
TEST(CandidateTask, RunStudyReadsEachCandidateAsTheWholeDocumentDoes) {
  const Study study = TwoControllerStudy();
  const CandidateTask task(ResolvedJson(study), study.tuning->parameters, MetricSet::All(), study.file);
  const std::vector<std::vector<double>> candidates = {
      {0.2, 500.0, 0.001, 0.02}, {0.7, -5.0, -0.002, 0.05}, {0.05, 20.0, 0.0, 0.003}, {0.2, 500.0, 0.001, 0.02}};
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    SCOPED_TRACE("candidate " + std::to_string(i));
    std::optional<std::string> whole_error, run_error;
    Study whole, run;
    try {
      whole = task.CandidateStudy(candidates[i]);
    } catch (const SpecError& e) {
      whole_error = e.what();
    }
    try {
      run = task.RunStudy(candidates[i]);
    } catch (const SpecError& e) {
      run_error = e.what();
    }
    ASSERT_EQ(whole_error, run_error);
    if (whole_error) {
      EXPECT_NE(whole_error->find("/controllers/1/backstepping/k1/0"), std::string::npos) << *whole_error;
      continue;
    }
    ASSERT_EQ(run.controllers.size(), 2u);
    for (std::size_t c = 0; c < 2; ++c) {
      EXPECT_EQ(run.controllers[c].name, whole.controllers[c].name);
      ExpectSameController(run.controllers[c].params, whole.controllers[c].params);
    }
    EXPECT_EQ(run.controllers[1].params.T_C, candidates[i][0]);
    EXPECT_EQ(run.controllers[1].params.backstepping.k1(0), candidates[i][1]);
    EXPECT_EQ(run.controllers[1].params.pch.a(1), candidates[i][2]);
    EXPECT_EQ(run.controllers[1].params.beta, candidates[i][3]);
  }
}

// The same from two threads at once (the documents are shared between runs;
// a_1 within ±0.002 keeps a_0 a_2 > a_1², so every candidate is accepted).
TEST(CandidateTask, RunStudyFromTwoThreadsMatchesOneAtATime) {
  const Study study = TwoControllerStudy();
  const CandidateTask task(ResolvedJson(study), study.tuning->parameters, MetricSet::All(), study.file);
  std::vector<std::vector<double>> candidates;
  for (int i = 0; i < 200; ++i) candidates.push_back({0.01 + 0.004 * i, 1.0 + 7.0 * i, -0.002 + 2e-5 * i, 0.001 + 4e-4 * i});
  std::vector<double> t_c(candidates.size()), k1(candidates.size());
#pragma omp parallel for num_threads(2) schedule(dynamic, 1)
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) {
    const Study run = task.RunStudy(candidates[i]);
    t_c[i] = run.controllers[1].params.T_C;
    k1[i] = run.controllers[1].params.backstepping.k1(0);
  }
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    EXPECT_EQ(t_c[i], candidates[i][0]) << i;
    EXPECT_EQ(k1[i], candidates[i][1]) << i;
  }
}

}  // namespace candidate_test
}  // namespace scaratune
