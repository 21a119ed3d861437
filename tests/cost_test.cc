// Cost of a tuning candidate (cost.h): reduction of metrics over joints and
// scenarios, weights and scales, penalties, failures, constraints; and the
// input errors of the "tuning" block (spec.h, ReadTuning).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/search/study_check.h"
#include "scaratune/study/spec.h"

namespace cost_test {

using nlohmann::json;
using namespace scaratune;

// Three step scenarios (one disturbed) and two controllers; the tuning block
// is replaced by each test.
const char* kStudy = R"({
  "name": "cost_study",
  "simulation": {"duration": 0.5, "output_step": 0.01},
  "scenarios": [
    {"name": "s0", "reference": {"type": "step", "target": [1, 1]}},
    {"name": "s1", "reference": {"type": "step", "target": [0.5, 0.5]}},
    {"name": "s2", "reference": {"type": "step", "target": [1, 1]},
     "disturbances": [{"joint": 1, "start": 0.2, "torque": 0.1}]}
  ],
  "controllers": [{"name": "h", "type": "hybrid"}, {"name": "b", "type": "backstepping"}],
  "tuning": {
    "parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1, "scale": "log"}],
    "objective": [{"metric": "ise", "scenario": "s0"}]
  }
})";

Study StudyWith(const json& objective, const json& constraints = json()) {
  json doc = json::parse(kStudy);
  doc["tuning"]["objective"] = objective;
  if (!constraints.is_null()) doc["tuning"]["constraints"] = constraints;
  return ParseStudy(doc, "cost_study.json");
}

JointMetrics Joint(double iae) {
  JointMetrics j;
  j.iae = iae;
  return j;
}

// A successful run whose joints have the given iae (other metrics zero).
RunRecord MakeRun(std::size_t scenario, std::size_t controller, double iae1, double iae2, double energy = 0.0) {
  RunRecord r;
  r.scenario = scenario;
  r.controller = controller;
  r.result.status = SolverStatus::kOk;
  RunMetrics m;
  m.joints = {Joint(iae1), Joint(iae2)};
  m.control_energy = energy;
  r.metrics = m;
  return r;
}

double CostOf(const json& objective, const std::vector<RunRecord>& runs) {
  const Study study = StudyWith(objective);
  const CostResult c = CostFromRuns(study, *study.tuning, runs);
  EXPECT_FALSE(c.failed) << c.failure;
  return c.cost;
}

// ---------------------------------------------------------------------------
// Reduction rules

TEST(CostReduction, JointSelectors) {
  const std::vector<RunRecord> runs = {MakeRun(0, 0, 3.0, 5.0), MakeRun(1, 0, 7.0, 2.0)};
  const auto cost = [&](const json& joint, const char* scenario) {
    return CostOf(json::array({{{"metric", "iae"}, {"scenario", scenario}, {"joint", joint}}}), runs);
  };
  EXPECT_EQ(cost(1, "s0"), 3.0);
  EXPECT_EQ(cost(2, "s0"), 5.0);
  EXPECT_EQ(cost("max", "s0"), 5.0);
  EXPECT_EQ(cost("max", "s1"), 7.0);  // the larger joint whichever it is
  EXPECT_EQ(cost("sum", "s0"), 8.0);
  // Default joint is "max".
  EXPECT_EQ(CostOf(json::array({{{"metric", "iae"}, {"scenario", "s1"}}}), runs), 7.0);
}

// control_energy = ∫ tauᵀtau dt is already a sum over the joints: no joint
// selector may double it.
TEST(CostReduction, ControlEnergyIsOneValuePerRun) {
  const std::vector<RunRecord> runs = {MakeRun(0, 0, 3.0, 5.0, 11.0)};
  for (const json& joint : {json(1), json(2), json("max"), json("sum")}) {
    SCOPED_TRACE(joint.dump());
    EXPECT_EQ(CostOf(json::array({{{"metric", "control_energy"}, {"scenario", "s0"}, {"joint", joint}}}), runs), 11.0);
  }
}

TEST(CostReduction, MeanAndWorstOverScenarios) {
  const std::vector<RunRecord> runs = {MakeRun(0, 0, 6.0, 0.0), MakeRun(1, 0, 2.0, 0.0), MakeRun(2, 0, 4.0, 0.0)};
  const auto cost = [&](const json& scenarios, const char* aggregate) {
    return CostOf(
        json::array({{{"metric", "iae"}, {"scenario", scenarios}, {"joint", 1}, {"aggregate", aggregate}}}), runs);
  };
  EXPECT_DOUBLE_EQ(cost("all", "mean"), 4.0);  // (6 + 2 + 4)/3, rounding of the division
  EXPECT_EQ(cost("all", "worst"), 6.0);        // the first scenario is the worst
  EXPECT_EQ(cost(json::array({"s1", "s2"}), "worst"), 4.0);  // the last one is the worst
  EXPECT_EQ(cost(json::array({"s1", "s2"}), "mean"), 3.0);
  EXPECT_EQ(cost("s1", "worst"), 2.0);
  // "mean" is the default.
  EXPECT_DOUBLE_EQ(CostOf(json::array({{{"metric", "iae"}, {"scenario", "all"}, {"joint", 1}}}), runs), 4.0);
}

TEST(CostReduction, WeightsScalesAndSumOfTerms) {
  const std::vector<RunRecord> runs = {MakeRun(0, 0, 4.0, 1.0), MakeRun(0, 1, 10.0, 30.0)};
  const Study study = StudyWith(json::array(
      {{{"metric", "iae"}, {"scenario", "s0"}, {"joint", 1}, {"weight", 3.0}, {"scale", 2.0}},
       {{"metric", "iae"}, {"scenario", "s0"}, {"controller", "b"}, {"joint", 2}, {"weight", 0.5}},
       {{"metric", "iae"}, {"scenario", "s0"}, {"joint", 2}, {"weight", 0.0}}}));
  const CostResult c = CostFromRuns(study, *study.tuning, runs);
  ASSERT_FALSE(c.failed) << c.failure;
  EXPECT_EQ(c.objective_terms, (std::vector<double>{6.0, 15.0, 0.0}));  // 3·4/2, 0.5·30, 0
  EXPECT_EQ(c.cost, 21.0);
  EXPECT_TRUE(c.feasible);
  EXPECT_TRUE(c.constraint_values.empty());
}

// A null metric takes the term's penalty: 2 × duration for time metrics by
// default (here 2 × 0.5 s), 0 otherwise unless given.
TEST(CostReduction, NullMetricsTakeThePenalty) {
  const Study study = StudyWith(json::array({{{"metric", "settling_time"}, {"scenario", "s0"}},
                                             {{"metric", "rise_time"}, {"scenario", "s0"}, {"joint", 1}},
                                             {{"metric", "recovery_time"}, {"scenario", "s2"}, {"joint", 2}},
                                             {{"metric", "settling_time"}, {"scenario", "s0"}, {"joint", 2},
                                              {"penalty", 7.0}},
                                             {{"metric", "overshoot"}, {"scenario", "s0"}, {"joint", 1}},
                                             {{"metric", "peak_deviation"}, {"scenario", "s2"}, {"joint", 1}}}));
  const std::vector<MetricTerm>& terms = study.tuning->objective;
  EXPECT_EQ(terms[0].penalty, 1.0);
  EXPECT_EQ(terms[1].penalty, 1.0);
  EXPECT_EQ(terms[2].penalty, 1.0);
  EXPECT_EQ(terms[3].penalty, 7.0);
  EXPECT_EQ(terms[4].penalty, 0.0);
  EXPECT_EQ(terms[5].penalty, 0.0);

  RunRecord s0 = MakeRun(0, 0, 0.0, 0.0);
  s0.metrics->joints[0].settling_time = 0.3;  // joint 2 never settles: null
  s0.metrics->joints[1].rise_time = 0.1;      // joint 1 never rises: null
  s0.metrics->joints[0].overshoot = std::nullopt;
  RunRecord s2 = MakeRun(2, 0, 0.0, 0.0);
  s2.metrics->has_disturbance = true;
  s2.metrics->joints[0].recovery_time = 0.05;  // joint 2 never recovers: null
  s2.metrics->joints[0].peak_deviation = std::nullopt;
  const CostResult c = CostFromRuns(study, *study.tuning, {s0, s2});
  ASSERT_FALSE(c.failed) << c.failure;
  // max(0.3, penalty 1) = 1; rise_time joint 1 null → 1; recovery_time joint 2 null → 1;
  // settling joint 2 with penalty 7 → 7; overshoot null → 0; peak_deviation null → 0.
  EXPECT_EQ(c.objective_terms, (std::vector<double>{1.0, 1.0, 1.0, 7.0, 0.0, 0.0}));
  EXPECT_EQ(c.cost, 10.0);
  EXPECT_TRUE(c.feasible);
}

TEST(CostReduction, PenaltyDefaultFollowsTheDuration) {
  json doc = json::parse(kStudy);
  doc["simulation"]["duration"] = 1.75;
  doc["tuning"]["objective"] = json::array({{{"metric", "settling_time"}, {"scenario", "s0"}}});
  const Study study = ParseStudy(doc, "duration.json");
  EXPECT_EQ(study.tuning->objective[0].penalty, 3.5);
}

// A NaN or ±inf metric from a run that reports success fails the candidate as
// non_finite (failure_cost, infeasible) whenever a term reads it: through every
// joint selector, both aggregates, as an objective and as a constraint. A
// std::max in a reduction would drop a NaN (std::max(3.0, NaN) is 3) or a −inf.
TEST(CostReduction, NonFiniteMetricFailsTheCandidate) {
  const double kInf = std::numeric_limits<double>::infinity();
  const double kNan = std::numeric_limits<double>::quiet_NaN();
  const struct {
    json joint;
    bool reads1, reads2;
  } selectors[] = {{1, true, false}, {2, false, true}, {"max", true, true}, {"sum", true, true}};
  for (double bad : {kNan, kInf, -kInf}) {
    for (const auto& sel : selectors) {
      for (const char* aggregate : {"mean", "worst"}) {
        for (int bad_joint : {0, 1}) {
          for (std::size_t bad_scenario : {0u, 1u}) {
            for (const char* role : {"objective", "max", "min"}) {
              SCOPED_TRACE(testing::Message() << "value " << bad << ", joint " << sel.joint.dump() << ", "
                                              << aggregate << ", bad joint " << bad_joint + 1 << " of s"
                                              << bad_scenario << ", as " << role);
              const json term = {{"metric", "iae"}, {"scenario", json::array({"s0", "s1"})},
                                 {"joint", sel.joint}, {"aggregate", aggregate}};
              json doc = json::parse(kStudy);
              doc["tuning"]["failure_cost"] = 321.0;
              if (std::string(role) == "objective") {
                doc["tuning"]["objective"] = json::array({term});
              } else {
                json constraint = term;
                constraint[role] = 5.0;  // every finite value here satisfies it
                doc["tuning"]["constraints"] = json::array({constraint});
              }
              const Study study = ParseStudy(doc, "nonfinite.json");
              std::vector<RunRecord> runs = {MakeRun(0, 0, 5.0, 5.0), MakeRun(1, 0, 5.0, 5.0)};
              runs[bad_scenario].metrics->joints[bad_joint].iae = bad;
              const CostResult c = CostFromRuns(study, *study.tuning, runs);
              const bool read = bad_joint == 0 ? sel.reads1 : sel.reads2;
              if (!read) {
                EXPECT_FALSE(c.failed) << c.failure;
                EXPECT_TRUE(std::isfinite(c.cost));
                continue;
              }
              EXPECT_TRUE(c.failed);
              EXPECT_EQ(c.failure_kind, "non_finite");
              EXPECT_EQ(c.cost, 321.0);
              EXPECT_FALSE(c.feasible);
              for (double g : c.constraint_values) EXPECT_GT(g, 0.0);
            }
          }
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Failures

TEST(CostFailures, FailedOrMissingRunCostsFailureCost) {
  json doc = json::parse(kStudy);
  doc["tuning"]["objective"] = json::array({{{"metric", "iae"}, {"scenario", "all"}}, {{"metric", "iae"}, {"scenario", "s0"}}});
  doc["tuning"]["constraints"] = json::array({{{"metric", "iae"}, {"scenario", "s0"}, {"max", 100.0}}});
  doc["tuning"]["failure_cost"] = 4321.0;
  const Study study = ParseStudy(doc, "failure.json");
  const TuningOptions& t = *study.tuning;

  RunRecord diverged = MakeRun(1, 0, 1.0, 1.0);
  diverged.result.status = SolverStatus::kBoundExceeded;
  diverged.result.t_stop = 0.125;
  diverged.result.message = "state magnitude exceeded";
  diverged.metrics.reset();
  RunRecord no_metrics = MakeRun(1, 0, 1.0, 1.0);
  no_metrics.metrics.reset();
  RunRecord max_steps = MakeRun(1, 0, 1.0, 1.0);
  max_steps.result.status = SolverStatus::kMaxSteps;

  for (const std::vector<RunRecord>& runs : {std::vector<RunRecord>{MakeRun(0, 0, 1, 1), diverged, MakeRun(2, 0, 1, 1)},
                                             std::vector<RunRecord>{MakeRun(0, 0, 1, 1), no_metrics, MakeRun(2, 0, 1, 1)},
                                             std::vector<RunRecord>{MakeRun(0, 0, 1, 1), max_steps, MakeRun(2, 0, 1, 1)},
                                             std::vector<RunRecord>{MakeRun(0, 0, 1, 1), MakeRun(2, 0, 1, 1)}}) {
    const CostResult c = CostFromRuns(study, t, runs);
    EXPECT_TRUE(c.failed);
    EXPECT_FALSE(c.feasible);
    EXPECT_EQ(c.cost, 4321.0);
    EXPECT_EQ(c.objective_terms.size(), 2u);
    ASSERT_EQ(c.constraint_values.size(), 1u);
    EXPECT_GT(c.constraint_values[0], 0.0);  // reported infeasible to constraint-taking optimizers too
    EXPECT_NE(c.failure.find("s1"), std::string::npos) << c.failure;  // names the run
  }
  const CostResult d = CostFromRuns(study, t, {MakeRun(0, 0, 1, 1), diverged, MakeRun(2, 0, 1, 1)});
  EXPECT_NE(d.failure.find("bound_exceeded"), std::string::npos) << d.failure;
  EXPECT_EQ(d.failure_kind, "diverged");
  EXPECT_NE(d.failure.find("state magnitude exceeded"), std::string::npos) << d.failure;
}

// Md = [[a1, a2], [a2, a3]] with a1 = 0.05, a3 = 1e-4 is positive definite
// iff |a2| < sqrt(5e-6) ≈ 2.236e-3. A candidate outside is infeasible, not a crash.
TEST(CostFailures, CandidateWithMdNotPositiveDefiniteIsInfeasible) {
  json doc = json::parse(kStudy);
  doc["simulation"]["duration"] = 0.05;
  doc["scenarios"] = json::array({doc["scenarios"][0]});
  doc["controllers"] = json::array({{{"name", "h"}, {"type", "hybrid"}, {"T_C", 0.02},
                                     {"backstepping", {{"k1", {20, 20}}, {"k2", {400, 400}}}}}});
  doc["tuning"] = {{"parameters", json::array({{{"path", "/controllers/0/pch/a/1"}, {"lower", -0.01}, {"upper", 0.01}}})},
                   {"objective", json::array({{{"metric", "ise"}, {"joint", "sum"}}})},
                   {"failure_cost", 99.0}};
  const Study study = ParseStudy(doc, "md.json");
  const Evaluator evaluator(study);
  for (double a2 : {0.0023, -0.005, 0.01}) {
    SCOPED_TRACE(a2);
    CostResult c;
    ASSERT_NO_THROW(c = evaluator.Evaluate({a2}));
    EXPECT_TRUE(c.failed);
    EXPECT_FALSE(c.feasible);
    EXPECT_EQ(c.cost, 99.0);
    EXPECT_NE(c.failure.find("positive definite"), std::string::npos) << c.failure;
    try {
      evaluator.CandidateStudy({a2});
      ADD_FAILURE() << "CandidateStudy accepted Md with a2 = " << a2;
    } catch (const SpecError& e) {
      EXPECT_EQ(e.pointer(), "/controllers/0/pch/a");
    }
  }
  for (double a2 : {0.0022, -0.001, 0.0}) {
    SCOPED_TRACE(a2);
    const CostResult c = evaluator.Evaluate({a2});
    EXPECT_FALSE(c.failed) << c.failure;
    EXPECT_TRUE(c.feasible);
    EXPECT_LT(c.cost, 99.0);
  }
}

// ---------------------------------------------------------------------------
// Constraints

TEST(CostConstraints, ValuesAndFeasibility) {
  const std::vector<RunRecord> runs = {MakeRun(0, 0, 4.0, 1.0)};
  const json iae1 = {{"metric", "iae"}, {"scenario", "s0"}, {"joint", 1}};
  const auto constraint = [&](const json& bounds) {
    json c = iae1;
    c.update(bounds);
    return c;
  };
  const json objective = json::array({iae1});
  const auto evaluate = [&](const json& constraints) {
    const Study study = StudyWith(objective, constraints);
    return CostFromRuns(study, *study.tuning, runs);
  };
  {
    const CostResult c = evaluate(json::array({constraint({{"max", 5.0}, {"scale", 2.0}}),   // (4 − 5)/2
                                               constraint({{"min", 3.0}}),                   // 3 − 4
                                               constraint({{"min", 1.0}, {"max", 6.0}})}));  // max(1 − 4, 4 − 6)
    EXPECT_EQ(c.constraint_values, (std::vector<double>{-0.5, -1.0, -2.0}));
    EXPECT_TRUE(c.feasible);
    EXPECT_FALSE(c.failed);
    EXPECT_EQ(c.cost, 4.0);
  }
  {  // on the boundary is feasible
    const CostResult c = evaluate(json::array({constraint({{"max", 4.0}}), constraint({{"min", 4.0}})}));
    EXPECT_EQ(c.constraint_values, (std::vector<double>{0.0, 0.0}));
    EXPECT_TRUE(c.feasible);
  }
  {  // one violated constraint makes the candidate infeasible; the cost is unchanged
    const CostResult c = evaluate(json::array({constraint({{"max", 5.0}}), constraint({{"max", 3.0}, {"scale", 4.0}}),
                                               constraint({{"min", 4.5}, {"max", 10.0}})}));
    EXPECT_EQ(c.constraint_values, (std::vector<double>{-1.0, 0.25, 0.5}));
    EXPECT_FALSE(c.feasible);
    EXPECT_FALSE(c.failed);
    EXPECT_EQ(c.cost, 4.0);
  }
}

// ---------------------------------------------------------------------------
// Evaluator

// The Evaluator writes the candidate at its pointer: for a backstepping
// controller on an exact model, a unit step on joint 2 has the closed-form
// ISE S²[(1+c)²/(2k1) + c²/(2k2) − 2c(1+c)/(k1+k2)], c = k1/(k2 − k1)
// (see tuner_test.cc; the horizon here makes the tail e^{−2 k1 T} < 1e-17).
TEST(CostEvaluator, CandidateValuesReachTheSimulation) {
  const json doc = json::parse(R"({
    "name": "exact",
    "simulation": {"duration": 2.0, "output_step": 0.01, "rtol": 1e-10, "atol": 1e-13},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [0, 1]}},
                  {"name": "half", "reference": {"type": "step", "target": [0, 0.5]}}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [10, 10], "k2": [400, 400]}],
    "tuning": {"parameters": [{"path": "/controllers/0/k1/1", "lower": 5, "upper": 100, "scale": "log"},
                              {"path": "/controllers/0/k2/1", "lower": 100, "upper": 1e4, "scale": "log"}],
               "objective": [{"metric": "ise", "scenario": "all", "joint": 2, "aggregate": "worst"},
                             {"metric": "ise", "scenario": "half", "joint": 2, "weight": 2.0}]}})");
  const Study study = ParseStudy(doc, "exact.json");
  const Evaluator evaluator(study);
  const auto ise = [](double k1, double k2, double S) {
    const double c = k1 / (k2 - k1);
    return S * S * ((1 + c) * (1 + c) / (2 * k1) + c * c / (2 * k2) - 2 * c * (1 + c) / (k1 + k2));
  };
  for (const auto& [k1, k2] : {std::pair<double, double>{20.0, 1000.0}, {12.5, 300.0}}) {
    SCOPED_TRACE(k1);
    const CostResult c = evaluator.Evaluate({k1, k2});
    ASSERT_FALSE(c.failed) << c.failure;
    ASSERT_EQ(c.objective_terms.size(), 2u);
    // rtol 1e-10: the ISE is accurate to ~1e-10 relative.
    EXPECT_NEAR(c.objective_terms[0], ise(k1, k2, 1.0), 1e-10 * ise(k1, k2, 1.0));  // worst = the unit step
    EXPECT_NEAR(c.objective_terms[1], 2.0 * ise(k1, k2, 0.5), 1e-10 * ise(k1, k2, 0.5));
    // Runs in parallel or not, in a batch or alone: the same numbers.
    const CostResult serial = evaluator.Evaluate({k1, k2}, false);
    EXPECT_EQ(serial.cost, c.cost);
    EXPECT_EQ(serial.objective_terms, c.objective_terms);
    ASSERT_EQ(c.metrics.size(), 2u);  // both scenarios simulated once
  }
  const std::vector<CostResult> batch = evaluator.EvaluateBatch({{20.0, 1000.0}, {12.5, 300.0}, {20.0, 1000.0}});
  ASSERT_EQ(batch.size(), 3u);
  EXPECT_EQ(batch[0].cost, evaluator.Evaluate({20.0, 1000.0}).cost);
  EXPECT_EQ(batch[1].cost, evaluator.Evaluate({12.5, 300.0}).cost);
  EXPECT_EQ(batch[2].cost, batch[0].cost);
}

// ---------------------------------------------------------------------------
// Input errors of the tuning block: a SpecError naming the JSON pointer.

const char* kSpecBase = R"({
  "name": "spec_errors",
  "simulation": {"duration": 0.1, "output_step": 0.01},
  "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 1]}}],
  "controllers": [{"name": "h", "type": "hybrid"}, {"name": "b", "type": "backstepping"}],
  "tuning": {
    "parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1, "scale": "log"}],
    "objective": [{"metric": "ise", "joint": "sum"}],
    "optimizer": {"algorithm": "LN_BOBYQA", "max_evaluations": 10}
  }
})";

struct SpecCase {
  std::string name;
  json patch;           // JSON patch (RFC 6902) applied to kSpecBase
  std::string pointer;  // the pointer the error must name
};

json Op(const std::string& op, const std::string& path, const json& value = json()) {
  json o = {{"op", op}, {"path", path}};
  if (op != "remove") o["value"] = value;
  return o;
}

std::vector<SpecCase> TuningErrorCases() {
  const std::string p0 = "/tuning/parameters/0";
  const json ceres = {{"library", "ceres"}, {"max_iterations", 5}};
  return {
      {"pointer to a string", json::array({Op("replace", p0 + "/path", "/controllers/0/name")}), p0 + "/path"},
      {"pointer to nothing", json::array({Op("replace", p0 + "/path", "/nope")}), p0 + "/path"},
      {"pointer past an array", json::array({Op("replace", p0 + "/path", "/controllers/0/pch/KP/2")}), p0 + "/path"},
      {"pointer to an object", json::array({Op("replace", p0 + "/path", "/controllers/0/pch")}), p0 + "/path"},
      {"pointer without a slash", json::array({Op("replace", p0 + "/path", "controllers/0/T_C")}), p0 + "/path"},
      {"empty pointer", json::array({Op("replace", p0 + "/path", "")}), p0 + "/path"},
      {"pointer into tuning", json::array({Op("replace", p0 + "/path", "/tuning/failure_cost")}), p0 + "/path"},
      {"path not a string", json::array({Op("replace", p0 + "/path", 3)}), p0 + "/path"},
      {"duplicate path", json::array({Op("add", "/tuning/parameters/-", json::object({{"path", "/controllers/0/T_C"}, {"lower", 0.1}, {"upper", 1}}))}),
       "/tuning/parameters/1/path"},
      {"empty bounds", json::array({Op("replace", p0 + "/lower", 0.5), Op("replace", p0 + "/upper", 0.5)}), p0 + "/upper"},
      {"inverted bounds", json::array({Op("replace", p0 + "/lower", 1.0), Op("replace", p0 + "/upper", 0.01)}), p0 + "/upper"},
      {"missing lower", json::array({Op("remove", p0 + "/lower")}), p0 + "/lower"},
      {"bound not a number", json::array({Op("replace", p0 + "/upper", "1")}), p0 + "/upper"},
      {"initial value outside the bounds", json::array({Op("replace", p0 + "/lower", 0.5)}), p0 + "/path"},
      {"log scale with lower 0", json::array({Op("replace", p0 + "/lower", 0.0)}), p0 + "/lower"},
      {"log scale with lower < 0", json::array({Op("replace", p0 + "/lower", -1.0)}), p0 + "/lower"},
      {"unknown scale", json::array({Op("replace", p0 + "/scale", "logarithmic")}), p0 + "/scale"},
      {"unknown key in tuning", json::array({Op("add", "/tuning/budget", 5)}), "/tuning/budget"},
      {"unknown key in a parameter", json::array({Op("add", p0 + "/step", 0.1)}), p0 + "/step"},
      {"unknown key in an objective term", json::array({Op("add", "/tuning/objective/0/wieght", 2)}), "/tuning/objective/0/wieght"},
      {"weight in a constraint", json::array({Op("add", "/tuning/constraints", json::array({{{"metric", "ise"}, {"max", 1}, {"weight", 1}}}))}),
       "/tuning/constraints/0/weight"},
      {"unknown key in the optimizer", json::array({Op("add", "/tuning/optimizer/population", 10)}), "/tuning/optimizer/population"},
      {"Ceres key for NLopt", json::array({Op("add", "/tuning/optimizer/sample_step", 0.01)}), "/tuning/optimizer/sample_step"},
      {"NLopt key for Ceres", json::array({Op("replace", "/tuning/optimizer", ceres), Op("add", "/tuning/optimizer/algorithm", "LN_BOBYQA")}),
       "/tuning/optimizer/algorithm"},
      {"negative Ceres function tolerance",
       json::array({Op("replace", "/tuning/optimizer", ceres), Op("add", "/tuning/optimizer/function_tolerance", -1e-6)}),
       "/tuning/optimizer/function_tolerance"},
      {"Ceres gradient tolerance not a number",
       json::array({Op("replace", "/tuning/optimizer", ceres), Op("add", "/tuning/optimizer/gradient_tolerance", "1e-6")}),
       "/tuning/optimizer/gradient_tolerance"},
      {"Ceres tolerance for NLopt", json::array({Op("add", "/tuning/optimizer/parameter_tolerance", 1e-8)}),
       "/tuning/optimizer/parameter_tolerance"},
      {"unknown Ceres residuals",
       json::array({Op("replace", "/tuning/optimizer", ceres), Op("add", "/tuning/optimizer/residuals", "nodes")}),
       "/tuning/optimizer/residuals"},
      {"unknown key in local", json::array({Op("add", "/tuning/optimizer/local", json::object({{"algorithm", "LN_BOBYQA"}, {"xtol", 1e-6}}))}),
       "/tuning/optimizer/local/xtol"},
      {"unknown algorithm", json::array({Op("replace", "/tuning/optimizer/algorithm", "LN_BOBYQUA")}), "/tuning/optimizer/algorithm"},
      {"algorithm with NLOPT_ prefix", json::array({Op("replace", "/tuning/optimizer/algorithm", "NLOPT_LN_BOBYQA")}),
       "/tuning/optimizer/algorithm"},
      {"gradient algorithm on a metric without one",
       json::array({Op("replace", "/tuning/optimizer/algorithm", "LD_MMA"),
                    Op("add", "/tuning/objective/-", json::object({{"metric", "torque_reversals"}}))}),
       "/tuning/objective/1/metric"},
      {"gradient-based global algorithm", json::array({Op("replace", "/tuning/optimizer/algorithm", "GD_STOGO")}), "/tuning/optimizer/algorithm"},
      {"gradient algorithm not taken", json::array({Op("replace", "/tuning/optimizer/algorithm", "LD_VAR2")}),
       "/tuning/optimizer/algorithm"},
      {"global local polish", json::array({Op("add", "/tuning/optimizer/local", json::object({{"algorithm", "GN_DIRECT_L"}}))}),
       "/tuning/optimizer/local/algorithm"},
      {"max_evaluations a string", json::array({Op("replace", "/tuning/optimizer/max_evaluations", "100")}), "/tuning/optimizer/max_evaluations"},
      {"max_evaluations fractional", json::array({Op("replace", "/tuning/optimizer/max_evaluations", 10.5)}), "/tuning/optimizer/max_evaluations"},
      {"max_evaluations negative", json::array({Op("replace", "/tuning/optimizer/max_evaluations", -1)}), "/tuning/optimizer/max_evaluations"},
      {"max_evaluations zero", json::array({Op("replace", "/tuning/optimizer/max_evaluations", 0)}), "/tuning/optimizer/max_evaluations"},
      {"max_evaluations boolean", json::array({Op("replace", "/tuning/optimizer/max_evaluations", true)}), "/tuning/optimizer/max_evaluations"},
      {"local max_evaluations fractional", json::array({Op("add", "/tuning/optimizer/local", json::object({{"max_evaluations", 2.5}}))}),
       "/tuning/optimizer/local/max_evaluations"},
      {"restarts zero", json::array({Op("add", "/tuning/optimizer/restarts", 0)}), "/tuning/optimizer/restarts"},
      {"unknown library", json::array({Op("add", "/tuning/optimizer/library", "scipy")}), "/tuning/optimizer/library"},
      {"Ceres pointer outside the residual controller",
       json::array({Op("replace", "/tuning/optimizer", ceres), Op("add", "/tuning/optimizer/controller", "b")}), p0 + "/path"},
      {"Ceres pointer outside the controllers",
       json::array({Op("replace", "/tuning/optimizer", ceres),
                    Op("replace", p0, json::object({{"path", "/simulation/duration"}, {"lower", 0.05}, {"upper", 1}}))}),
       p0 + "/path"},
      {"Ceres pointer to a gain of another controller",
       json::array({Op("replace", "/tuning/optimizer", ceres),
                    Op("add", "/tuning/parameters/-", json::object({{"path", "/controllers/1/k1/0"}, {"lower", 1}, {"upper", 1e4}}))}),
       "/tuning/parameters/1/path"},
      {"Ceres with constraints",
       json::array({Op("replace", "/tuning/optimizer", ceres),
                    Op("add", "/tuning/constraints", json::array({{{"metric", "ise"}, {"max", 1}}}))}),
       "/tuning/constraints"},
      {"Ceres unknown residual controller",
       json::array({Op("replace", "/tuning/optimizer", ceres), Op("add", "/tuning/optimizer/controller", "zz")}),
       "/tuning/optimizer/controller"},
      {"unknown metric", json::array({Op("replace", "/tuning/objective/0/metric", "ISE")}), "/tuning/objective/0/metric"},
      {"unknown scenario", json::array({Op("add", "/tuning/objective/0/scenario", "ramp")}), "/tuning/objective/0/scenario"},
      {"unknown controller", json::array({Op("add", "/tuning/objective/0/controller", "pid")}), "/tuning/objective/0/controller"},
      {"joint 3", json::array({Op("replace", "/tuning/objective/0/joint", 3)}), "/tuning/objective/0/joint"},
      {"negative weight", json::array({Op("add", "/tuning/objective/0/weight", -1)}), "/tuning/objective/0/weight"},
      {"zero scale", json::array({Op("add", "/tuning/objective/0/scale", 0)}), "/tuning/objective/0/scale"},
      {"constraint without bound", json::array({Op("add", "/tuning/constraints", json::array({{{"metric", "ise"}}}))}),
       "/tuning/constraints/0"},
      {"empty objective", json::array({Op("replace", "/tuning/objective", json::array())}), "/tuning/objective"},
      {"empty parameters", json::array({Op("replace", "/tuning/parameters", json::array())}), "/tuning/parameters"},
      {"threads negative", json::array({Op("add", "/tuning/threads", -1)}), "/tuning/threads"},
      {"failure_cost zero", json::array({Op("add", "/tuning/failure_cost", 0)}), "/tuning/failure_cost"},
  };
}

TEST(TuningSpec, BaseStudyIsValid) {
  const Study study = ParseStudy(json::parse(kSpecBase), "spec_errors.json");
  ASSERT_TRUE(study.tuning.has_value());
  EXPECT_EQ(study.tuning->parameters[0].initial, 0.3);
  EXPECT_EQ(study.tuning->optimizer.max_evaluations, 10);
}

TEST(TuningSpec, EveryInputErrorNamesItsPointer) {
  for (const SpecCase& c : TuningErrorCases()) {
    SCOPED_TRACE(c.name);
    const json doc = json::parse(kSpecBase).patch(c.patch);
    try {
      ParseSearchableStudy(doc, "spec_errors.json");
      ADD_FAILURE() << "accepted: " << doc["tuning"].dump();
    } catch (const SpecError& e) {
      EXPECT_EQ(e.pointer(), c.pointer) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.pointer), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("spec_errors.json"), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a SpecError: " << e.what();
    }
  }
}

// Ceres differentiates the gains through ceres::Jet (residuals.h); t1 and β
// are plain doubles of the controller, so a Ceres study cannot tune them.
TEST(TuningSpec, CeresRejectsPointersToNonDifferentiableFields) {
  for (const char* field : {"t1", "beta"}) {
    SCOPED_TRACE(field);
    json doc = json::parse(kSpecBase);
    doc["controllers"][0]["beta"] = 0.05;
    doc["tuning"]["optimizer"] = {{"library", "ceres"}, {"max_iterations", 5}};
    doc["tuning"]["parameters"][0] = {{"path", std::string("/controllers/0/") + field}, {"lower", 1e-5}, {"upper", 0.5}};
    try {
      const Study study = ParseStudy(doc, "spec_errors.json");
      ADD_FAILURE() << "accepted a Ceres parameter at /controllers/0/" << field;
    } catch (const SpecError& e) {
      EXPECT_EQ(e.pointer(), "/tuning/parameters/0/path") << e.what();
    }
  }
}

}  // namespace cost_test
