// Terms over the uncertainty set (cost.h, "over": "uncertainty"): each
// statistic on sample values whose statistic is known by hand, the rule for
// failed samples, nominal and sampled runs side by side, the input errors;
// and through the Evaluator, a metric that is a known function of an
// uncertain load and of the tuned gain, equal to the robustness report's
// statistic of the same samples, on one and two threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/robustness.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/outputs/robustness_report.h"
#include "scaratune/search/pareto.h"
#include "scaratune/study/spec.h"
#include "scaratune/uncertainty/statistics.h"
#include "settled_error.h"

namespace robust_cost_test {

using nlohmann::json;
using namespace scaratune;

// Five samples of an inertia; the runs are made by hand, so the values drawn do not matter.
const char* kStudy = R"({
  "name": "robust_cost",
  "simulation": {"duration": 0.5, "output_step": 0.01},
  "scenarios": [{"name": "s0", "reference": {"type": "step", "target": [1, 1]}},
                {"name": "s1", "reference": {"type": "step", "target": [0.5, 0.5]}}],
  "controllers": [{"name": "h", "type": "hybrid"}],
  "uncertainty": {"samples": 5, "parameters": [
    {"path": "/plant/inertia_scale", "distribution": "uniform", "min": 0.8, "max": 1.2}]},
  "tuning": {
    "parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1, "scale": "log"}],
    "objective": [{"metric": "iae", "scenario": "s0", "joint": 1}]
  }
})";

Study StudyWith(const json& objective, const json& constraints = json()) {
  json doc = json::parse(kStudy);
  doc["tuning"]["objective"] = objective;
  if (!constraints.is_null()) doc["tuning"]["constraints"] = constraints;
  return ParseStudy(doc, "robust_cost.json");
}

RunRecord MakeRun(std::size_t scenario, long sample, double iae1) {
  RunRecord r;
  r.scenario = scenario;
  r.sample = sample;
  r.result.status = SolverStatus::kOk;
  RunMetrics m;
  m.joints[0].iae = iae1;
  r.metrics = m;
  return r;
}

// Sample i of scenario s0 has iae[i] on joint 1.
std::vector<RunRecord> SampleRuns(const std::vector<double>& iae) {
  std::vector<RunRecord> runs;
  for (std::size_t i = 0; i < iae.size(); ++i) runs.push_back(MakeRun(0, static_cast<long>(i), iae[i]));
  return runs;
}

json Over(const char* statistic, double q = -1.0) {
  json t = {{"metric", "iae"}, {"scenario", "s0"}, {"joint", 1}, {"over", "uncertainty"}, {"statistic", statistic}};
  if (q >= 0.0) t["q"] = q;
  return t;
}

const json kFailureRate = {{"scenario", "s0"}, {"over", "uncertainty"}, {"statistic", "failure_rate"}, {"max", 0.2}};

TEST(RobustCost, EachStatisticOfKnownSampleValues) {
  // Sorted: 1 1 3 4 5. Type-7 quantiles: Q(0.5) = x(2) = 3, Q(0.9) = x(3.6) = 4.6.
  // CVaR(0.6) of five equally likely values is the mean of the top 40 %, (4 + 5)/2.
  const std::vector<RunRecord> runs = SampleRuns({3, 1, 4, 1, 5});
  const std::vector<std::pair<json, double>> cases{{Over("mean"), 2.8},           {Over("worst"), 5.0},
                                                   {Over("quantile", 0.5), 3.0},  {Over("quantile", 0.9), 4.6},
                                                   {Over("quantile", 0.0), 1.0},  {Over("quantile", 1.0), 5.0},
                                                   {Over("cvar", 0.6), 4.5},      {Over("cvar", 0.0), 2.8}};
  for (const auto& [term, expected] : cases) {
    const Study study = StudyWith(json::array({term}));
    const CostResult c = CostFromRuns(study, *study.tuning, runs);
    ASSERT_FALSE(c.failed) << term.dump() << ": " << c.failure;
    EXPECT_NEAR(c.cost, expected, 1e-12) << term.dump();
    ASSERT_EQ(c.uncertain_values.size(), 1u);
    EXPECT_NEAR(*c.uncertain_values[0], expected, 1e-12);
    EXPECT_EQ(c.failed_samples, 0);
  }
}

TEST(RobustCost, StatisticOfTheScenarioAggregateOfEachSample) {
  // Per sample the term is first the mean over s0 and s1, then the worst over samples.
  std::vector<RunRecord> runs = SampleRuns({1, 2, 3, 4, 5});
  for (long i = 0; i < 5; ++i) runs.push_back(MakeRun(1, i, 10.0 - static_cast<double>(i)));  // 10 9 8 7 6
  json term = Over("worst");
  term["scenario"] = {"s0", "s1"};
  const Study study = StudyWith(json::array({term}));
  const CostResult c = CostFromRuns(study, *study.tuning, runs);
  ASSERT_FALSE(c.failed) << c.failure;
  EXPECT_DOUBLE_EQ(c.cost, 5.5);  // every sample's mean is 5.5; a max over all runs would give 10
}

TEST(RobustCost, NominalAndSampledRunsOfOnePairDoNotMix) {
  std::vector<RunRecord> runs = SampleRuns({3, 1, 4, 1, 5});
  runs.push_back(MakeRun(0, -1, 100.0));  // the nominal run of the same (scenario, controller)
  json nominal = {{"metric", "iae"}, {"scenario", "s0"}, {"joint", 1}, {"weight", 0.01}};
  const Study study = StudyWith(json::array({nominal, Over("mean")}));
  const CostResult c = CostFromRuns(study, *study.tuning, runs);
  ASSERT_FALSE(c.failed) << c.failure;
  ASSERT_EQ(c.objective_terms.size(), 2u);
  EXPECT_DOUBLE_EQ(c.objective_terms[0], 1.0);
  EXPECT_DOUBLE_EQ(c.objective_terms[1], 2.8);
  ASSERT_EQ(c.metrics.size(), 1u);  // only the nominal run's metrics are kept
  EXPECT_EQ(c.metrics.begin()->second.joints[0].iae, 100.0);
  EXPECT_FALSE(c.uncertain_values[0].has_value());
}

TEST(RobustCost, OneFailedSampleFailsTheCandidateUnlessTheStudyHasAFailureRateTerm) {
  std::vector<RunRecord> runs = SampleRuns({3, 1, 4, 1, 5});
  runs[2].result.status = SolverStatus::kMaxSteps;
  runs[2].metrics.reset();
  {
    const Study study = StudyWith(json::array({Over("mean")}));
    const CostResult c = CostFromRuns(study, *study.tuning, runs);
    EXPECT_TRUE(c.failed);
    EXPECT_EQ(c.failure_kind, "max_steps");
    EXPECT_EQ(c.cost, study.tuning->failure_cost);
    EXPECT_NE(c.failure.find("sample 2"), std::string::npos) << c.failure;
  }
  {
    // With a failure_rate constraint the failed sample is counted there and left out of the mean.
    const Study study = StudyWith(json::array({Over("mean")}), json::array({kFailureRate}));
    const CostResult c = CostFromRuns(study, *study.tuning, runs);
    ASSERT_FALSE(c.failed) << c.failure;
    EXPECT_DOUBLE_EQ(c.cost, (3.0 + 1.0 + 1.0 + 5.0) / 4.0);
    EXPECT_DOUBLE_EQ(*c.uncertain_values[1], 0.2);
    EXPECT_DOUBLE_EQ(c.constraint_values[0], 0.0);  // 1/5 at the bound 0.2: feasible
    EXPECT_TRUE(c.feasible);
    EXPECT_EQ(c.failed_samples, 1);
  }
  runs[4].result.status = SolverStatus::kNonFiniteState;  // two of five: 0.4 > 0.2
  runs[4].metrics.reset();
  const Study study = StudyWith(json::array({Over("mean")}), json::array({kFailureRate}));
  const CostResult c = CostFromRuns(study, *study.tuning, runs);
  ASSERT_FALSE(c.failed) << c.failure;
  EXPECT_DOUBLE_EQ(*c.uncertain_values[1], 0.4);
  EXPECT_FALSE(c.feasible);
  EXPECT_EQ(c.failed_samples, 2);
}

TEST(RobustCost, RejectedSamplesAndNonFiniteValuesAreFailedSamplesARejectedCandidateIsRejected) {
  std::vector<RunRecord> runs = SampleRuns({3, 1, 4, 1, 5});
  runs[0].metrics.reset();
  runs[0].rejection = "inertia_scale must be positive";
  runs[0].sample_rejected = true;
  runs[1].metrics->joints[0].iae = std::nan("");
  const Study study = StudyWith(json::array({Over("worst")}), json::array({kFailureRate}));
  CostResult c = CostFromRuns(study, *study.tuning, runs);
  ASSERT_FALSE(c.failed) << c.failure;
  EXPECT_DOUBLE_EQ(*c.uncertain_values[1], 0.4);
  EXPECT_DOUBLE_EQ(c.cost, 5.0);
  const Study strict = StudyWith(json::array({Over("worst")}));
  c = CostFromRuns(strict, *strict.tuning, runs);
  EXPECT_TRUE(c.failed);
  EXPECT_EQ(c.failure_kind, "rejected");
  runs[0].sample_rejected = false;  // the candidate's own values rejected
  c = CostFromRuns(study, *study.tuning, runs);
  EXPECT_TRUE(c.failed);
  EXPECT_EQ(c.failure_kind, "rejected");
  EXPECT_NE(c.failure.find("rejected candidate"), std::string::npos) << c.failure;
}

TEST(RobustCost, EveryBadFieldNamesItsPointer) {
  struct Case {
    json objective;
    json constraints;
    std::string pointer;
  };
  json no_uncertainty = Over("mean");
  const std::vector<Case> cases{
      {json::array({{{"metric", "iae"}, {"scenario", "s0"}, {"over", "plants"}}}), nullptr, "/tuning/objective/0/over"},
      {json::array({{{"metric", "iae"}, {"scenario", "s0"}, {"statistic", "mean"}}}), nullptr,
       "/tuning/objective/0/statistic"},
      {json::array({Over("median")}), nullptr, "/tuning/objective/0/statistic"},
      {json::array({Over("mean", 0.5)}), nullptr, "/tuning/objective/0/q"},
      {json::array({Over("quantile", 1.5)}), nullptr, "/tuning/objective/0/q"},
      {json::array({Over("cvar", 1.0)}), nullptr, "/tuning/objective/0/q"},
      {json::array({Over("mean")}), json::array({{{"metric", "iae"}, {"scenario", "s0"}, {"over", "uncertainty"},
                                                  {"statistic", "failure_rate"}, {"max", 0.1}}}),
       "/tuning/constraints/0/metric"},
      {json::array({Over("mean")}), json::array({{{"scenario", "s0"}, {"over", "uncertainty"}, {"max", 0.1}}}),
       "/tuning/constraints/0/metric"},
  };
  for (const Case& c : cases) {
    json doc = json::parse(kStudy);
    doc["tuning"]["objective"] = c.objective;
    if (!c.constraints.is_null()) doc["tuning"]["constraints"] = c.constraints;
    try {
      ParseStudy(doc, "robust_cost.json");
      ADD_FAILURE() << "accepted: " << c.objective.dump() << " " << c.constraints.dump();
    } catch (const SpecError& e) {
      EXPECT_NE(std::string(e.what()).find("robust_cost.json: " + c.pointer + ":"), std::string::npos)
          << c.pointer << " not in: " << e.what();
    }
  }
  const auto expect_error = [](const json& doc, const std::string& pointer) {
    try {
      ParseStudy(doc, "robust_cost.json");
      ADD_FAILURE() << "accepted: " << doc.dump();
    } catch (const SpecError& e) {
      EXPECT_NE(std::string(e.what()).find(pointer + ":"), std::string::npos) << pointer << " not in: " << e.what();
    }
  };
  json doc = json::parse(kStudy);
  doc.erase("uncertainty");
  doc["tuning"]["objective"] = json::array({Over("mean")});
  expect_error(doc, "/tuning/objective/0/over");
  doc = json::parse(kStudy);
  doc["tuning"]["objective"] = json::array({Over("mean")});
  doc["tuning"]["optimizer"] = {{"library", "ceres"}};
  doc["tuning"]["parameters"][0]["path"] = "/controllers/0/T_C";
  expect_error(doc, "/tuning/objective/0/over");
  doc = json::parse(kStudy);
  doc["tuning"]["parameters"][0] = {{"path", "/plant/inertia_scale"}, {"lower", 0.5}, {"upper", 2}};
  expect_error(doc, "/tuning/parameters/0/path");
}

// CVaR_q (statistics.h's definition) written out here: the type-7 quantile
// Q = x_(⌊h⌋) + (h − ⌊h⌋)(x_(⌊h⌋+1) − x_(⌊h⌋)), h = (n − 1) q, plus the mean excess
// over it, Σ max(0, x − Q)/((1 − q) n).
double HandCvar(std::vector<double> x, double q) {
  std::sort(x.begin(), x.end());
  const double h = (static_cast<double>(x.size()) - 1.0) * q;
  const std::size_t k = static_cast<std::size_t>(h);
  const double quantile = k + 1 < x.size() ? x[k] + (h - k) * (x[k + 1] - x[k]) : x.back();
  double excess = 0.0;
  for (double v : x) excess += v > quantile ? v - quantile : 0.0;
  return quantile + excess / ((1.0 - q) * static_cast<double>(x.size()));
}

// Joint 1's settled error at q_d = (1, 1) (settled_error.h).
double SettledError1(double d, double k1k2) {
  return std::abs(scaratune_test::SettledError(d, k1k2, Eigen::Vector2d(1.0, 1.0))(0));
}

json LoadStudy(const char* statistic) {
  json doc = json::parse(R"({
    "name": "robust_load",
    "simulation": {"duration": 0.5, "rtol": 1e-10, "atol": 1e-13},
    "scenarios": [{"name": "load", "reference": {"type": "step", "target": [1, 1]},
                   "disturbances": [{"joint": 1, "start": 0, "torque": 1.0}]}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [100, 100], "k2": [1000, 1000]}],
    "uncertainty": {"samples": 50, "seed": 3, "parameters": [
      {"path": "/scenarios/0/disturbances/0/torque", "distribution": "uniform", "min": 0.5, "max": 1.5}]},
    "tuning": {"parameters": [{"path": "/controllers/0/k1/0", "lower": 10, "upper": 1000, "scale": "log"}],
               "objective": [{"metric": "steady_state_error", "joint": 1, "over": "uncertainty", "q": 0.95}]}})");
  doc["tuning"]["objective"][0]["statistic"] = statistic;
  if (std::string(statistic) != "quantile") doc["tuning"]["objective"][0].erase("q");
  return doc;
}

TEST(RobustCostEvaluator, QuantileOfAnErrorAffineInTheLoadAndInverseInTheGain) {
  const Study study = ParseStudy(LoadStudy("quantile"), "robust_load.json");
  const Evaluator evaluator(study);
  const double n = 50.0;
  // e rises with d = 0.5 + u, u the unit value; LHS puts the k-th smallest u in
  // [k/N, (k+1)/N), so the type-7 Q(0.95) (h = 49·0.95 = 46.55) has u in
  // [h/N, (h+1)/N) = [0.931, 0.951), d in [1.431, 1.451), and the worst value
  // has d in [1.48, 1.5): apart, so a quantile that returns the worst fails.
  const double h = (n - 1.0) * 0.95;
  const double lo = SettledError1(0.5 + h / n, 1e5), hi = SettledError1(0.5 + (h + 1.0) / n, 1e5);
  ASSERT_LT(hi, SettledError1(1.48, 1e5));
  const CostResult at100 = evaluator.Evaluate({100.0});
  ASSERT_FALSE(at100.failed) << at100.failure;
  EXPECT_GE(at100.cost, lo * (1 - 1e-9));  // the solver's share: rtol 1e-10
  EXPECT_LE(at100.cost, hi * (1 + 1e-9));
  // The tuned gain reaches every sample's run: k1 = 400 divides the error by 4.
  const CostResult at400 = evaluator.Evaluate({400.0});
  ASSERT_FALSE(at400.failed) << at400.failure;
  EXPECT_NEAR(at400.cost / at100.cost, 0.25, 1e-4);
  // The same samples through the robustness report give the same p95, to the last bit.
  const SampleSet samples(study);
  const json report = RobustnessJson(study, samples, RunRobustness(study, samples, RobustnessOptions{}));
  EXPECT_EQ(at100.cost, report["runs"][0]["statistics"]["steady_state_error"][0]["p95"].get<double>());
}

TEST(RobustCostEvaluator, MeanAndWorstOfTheSameSamples) {
  const double slope = SettledError1(1.5, 1e5) - SettledError1(0.5, 1e5);
  const Study mean_study = ParseStudy(LoadStudy("mean"), "robust_load.json");
  const CostResult mean = Evaluator(mean_study).Evaluate({100.0});
  ASSERT_FALSE(mean.failed) << mean.failure;
  // Near-affine in d: the LHS mean of e is e at the mean load to O(N^-3/2).
  EXPECT_NEAR(mean.cost, SettledError1(1.0, 1e5), 1e-3 * slope);
  const Study worst_study = ParseStudy(LoadStudy("worst"), "robust_load.json");
  const CostResult worst = Evaluator(worst_study).Evaluate({100.0});
  ASSERT_FALSE(worst.failed) << worst.failure;
  EXPECT_NEAR(worst.cost, SettledError1(1.5, 1e5), slope / 50.0 + 1e-12);
  EXPECT_LT(worst.cost, SettledError1(1.5, 1e5));
}

TEST(RobustCostEvaluator, SameCostsOnOneAndTwoThreadsWithSensorNoise) {
  json doc = json::parse(R"({
    "name": "robust_noise",
    "simulation": {"duration": 0.3},
    "scenarios": [{"name": "s", "reference": {"type": "step"}, "sample_time": 0.001, "torque_limit": 20,
                   "sensor": {"noise_std": [2e-5, 2e-5], "resolution": [4.8e-5, 4.8e-5], "velocity": "difference",
                              "seed": 5}}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [20, 20], "k2": [50, 50]}],
    "uncertainty": {"samples": 6, "sampling": "sobol", "seed": 9, "parameters": [
      {"path": "/plant/inertia_scale", "distribution": "normal", "mean": 1.0, "std": 0.1, "lower": 0.8, "upper": 1.2}]},
    "tuning": {"parameters": [{"path": "/controllers/0/k1/0", "lower": 10, "upper": 100, "scale": "log"}],
               "objective": [{"metric": "iae", "joint": "sum", "over": "uncertainty", "statistic": "cvar", "q": 0.5},
                             {"metric": "iae", "joint": "sum", "weight": 0.5}]}})");
  const Study study = ParseStudy(doc, "robust_noise.json");
  const std::vector<std::vector<double>> batch{{20.0}, {35.0}, {60.0}};
  const std::vector<CostResult> one = Evaluator(study, std::make_shared<ThreadExecutor>(1)).EvaluateBatch(batch);
  const std::vector<CostResult> two = Evaluator(study, std::make_shared<ThreadExecutor>(2)).EvaluateBatch(batch);
  ASSERT_EQ(one.size(), 3u);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    ASSERT_FALSE(one[i].failed) << one[i].failure;
    EXPECT_EQ(one[i].cost, two[i].cost);
    EXPECT_EQ(one[i].objective_terms, two[i].objective_terms);
  }
  EXPECT_NE(one[0].cost, one[1].cost);
}

// The noise is keyed by the sample: the uncertain inertia is a second scenario's,
// so one candidate's runs of the noisy scenario differ only in their sample
// index, and still their IAE differ: the worst over the samples exceeds the mean.
TEST(RobustCostEvaluator, NoiseKeyedByTheSampleSpreadsOneCandidatesValues) {
  json doc = json::parse(R"({
    "name": "robust_keyed",
    "simulation": {"duration": 0.3},
    "scenarios": [{"name": "s", "reference": {"type": "step"}, "sample_time": 0.001, "torque_limit": 20,
                   "sensor": {"noise_std": [2e-5, 2e-5], "resolution": [4.8e-5, 4.8e-5], "velocity": "difference",
                              "seed": 5}},
                  {"name": "quiet", "reference": {"type": "step"}}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [20, 20], "k2": [50, 50]}],
    "uncertainty": {"samples": 4, "seed": 9, "parameters": [
      {"path": "/scenarios/1/plant/inertia_scale", "distribution": "uniform", "min": 0.8, "max": 1.2}]},
    "tuning": {"parameters": [{"path": "/controllers/0/k1/0", "lower": 10, "upper": 100, "scale": "log"}],
               "objective": [{"metric": "iae", "joint": "sum", "scenario": "s", "over": "uncertainty",
                              "statistic": "worst"}]}})");
  const CostResult worst = Evaluator(ParseStudy(doc, "robust_keyed.json")).Evaluate({20.0});
  doc["tuning"]["objective"][0]["statistic"] = "mean";
  const CostResult mean = Evaluator(ParseStudy(doc, "robust_keyed.json")).Evaluate({20.0});
  ASSERT_FALSE(worst.failed || mean.failed) << worst.failure << mean.failure;
  EXPECT_GT(worst.cost, mean.cost * (1 + 1e-9));
}

// Pareto objectives over the uncertainty set: the baseline's worst peak torque
// over the samples is robustness.json's maximum for the same samples, and
// every front point's objectives are its statistics.
TEST(RobustCostPareto, ObjectivesAreTheStatisticsOverTheSamples) {
  const json spec = json::parse(R"({
    "name": "robust_pareto",
    "simulation": {"duration": 0.5, "output_step": 0.01, "rtol": 1e-8, "atol": 1e-11},
    "scenarios": [{"name": "a", "reference": {"type": "step", "target": [0, 1]}}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [20, 20], "k2": [2000, 2000]}],
    "uncertainty": {"samples": 8, "seed": 5, "parameters": [
      {"path": "/plant/inertia_scale", "distribution": "uniform", "min": 0.8, "max": 1.2}]},
    "tuning": {"parameters": [{"path": "/controllers/0/k1/1", "lower": 5, "upper": 200, "scale": "log"}],
               "optimizer": {"algorithm": "LN_COBYLA", "max_evaluations": 10, "seed": 7}},
    "pareto": {"objectives": [{"metric": "ise", "joint": 2, "over": "uncertainty", "statistic": "cvar", "q": 0.75},
                              {"metric": "peak_torque", "joint": 2, "over": "uncertainty", "statistic": "worst"}],
               "points": 2}})");
  const Study study = ParseStudy(spec, "robust_pareto.json");
  const ParetoResult result = RunPareto(study);
  ASSERT_FALSE(result.baseline.result.failed) << result.baseline.result.failure;
  const SampleSet samples(study);
  const RobustnessResult robustness = RunRobustness(study, samples, RobustnessOptions{});
  const json report = RobustnessJson(study, samples, robustness);
  EXPECT_EQ(result.baseline.result.objective_terms[1],
            report["runs"][0]["statistics"]["peak_torque"][1]["max"].get<double>());
  // The ISE of joint 2 depends on the sampled inertia: CVaR_0.75 of the eight values,
  // by hand (HandCvar), and the worst peak is their maximum.
  const auto per_sample = [](const RobustnessResult& rr, bool peak) {
    std::vector<double> v;
    for (const SampleOutcome& o : rr.runs[0].samples) v.push_back(peak ? o.metrics->joints[1].peak_torque : o.metrics->joints[1].ise);
    return v;
  };
  const std::vector<double> ise = per_sample(robustness, false);
  EXPECT_NEAR(result.baseline.result.objective_terms[0], HandCvar(ise, 0.75), 1e-12 * HandCvar(ise, 0.75));
  EXPECT_NE(ise.front(), ise.back());
  ASSERT_GT(result.front.size(), 2u);
  // A front point's objectives, from the robustness runs of its own gains.
  const EvaluationRecord& point = result.front[result.front.size() / 2];
  json doc = spec;
  doc["controllers"][0]["k1"][1] = point.values[0];
  const Study at_point = ParseStudy(doc, "robust_pareto.json");
  const RobustnessResult there = RunRobustness(at_point, SampleSet(at_point), RobustnessOptions{});
  const std::vector<double> ise_there = per_sample(there, false), peak_there = per_sample(there, true);
  EXPECT_NEAR(point.result.objective_terms[0], HandCvar(ise_there, 0.75), 1e-12 * HandCvar(ise_there, 0.75));
  EXPECT_EQ(point.result.objective_terms[1], *std::max_element(peak_there.begin(), peak_there.end()));
}

}  // namespace robust_cost_test
