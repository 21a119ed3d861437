// GradientEvaluator: the cost's values are the Evaluator's bit for bit, and
// its parts match 4th-order central differences of the Evaluator's cost in
// the unit cube (the chain rule of log-scale parameters included) at rtol
// 1e-10; the rule of which costs have a gradient.
#include "scaratune/search/gradient.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

namespace scaratune {
namespace gradient_test {

using nlohmann::json;

Study Parse(const std::string& text) { return ParseStudy(json::parse(text), "gradient.json"); }

// The hybrid tracking the cosine with the plant's inertia 1.3 times the
// model's and a torque pulse on joint 1: ISE of both joints, the control
// energy, the worst |e| (each of its own kind of gradient), the peak
// deviation after the pulse as a constraint; T_C and KD of joint 2 on log
// scales, k2 of joint 1 on a linear one. (The IAE's near-tangent zero
// crossings make its differences converge slowly: metrics_test checks it.)
const char* kTracking = R"({
  "name": "gradient_tracking",
  "simulation": {"duration": 1.0, "output_step": 0.01, "rtol": 1e-10, "atol": 1e-13},
  "scenarios": [{"name": "tracking", "reference": {"type": "cosine"}, "plant": {"inertia_scale": 1.3},
                 "disturbances": [{"joint": 1, "start": 0.5, "end": 0.55, "torque": 20}]}],
  "controllers": [{"name": "h", "type": "hybrid", "T_C": 0.05}],
  "tuning": {
    "parameters": [{"path": "/controllers/0/T_C", "lower": 0.005, "upper": 2, "scale": "log"},
                   {"path": "/controllers/0/backstepping/k2/0", "lower": 1e4, "upper": 1e6},
                   {"path": "/controllers/0/pch/KD/1", "lower": 0.1, "upper": 1e3, "scale": "log"}],
    "objective": [{"metric": "ise", "joint": "sum", "scale": 1e-6},
                  {"metric": "control_energy", "weight": 1e-8},
                  {"metric": "max_abs_error", "joint": "max", "scale": 1e-3}],
    "constraints": [{"metric": "peak_deviation", "joint": 1, "max": 1e-3}]}})";

// Backstepping on a step with the plant's inertia 1.6 times the model's (both
// joints overshoot): settling time and overshoot of the worse joint, the rise
// time of joint 2, the peak torque of joint 1, the overshoot of joint 1
// bounded below and above.
const char* kStep = R"({
  "name": "gradient_step",
  "simulation": {"duration": 0.6, "output_step": 0.01, "rtol": 1e-10, "atol": 1e-13},
  "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 0.5]}, "plant": {"inertia_scale": 1.6}}],
  "controllers": [{"name": "b", "type": "backstepping", "k1": [30, 20], "k2": [60, 40]}],
  "tuning": {
    "parameters": [{"path": "/controllers/0/k1/0", "lower": 5, "upper": 100},
                   {"path": "/controllers/0/k1/1", "lower": 5, "upper": 100, "scale": "log"},
                   {"path": "/controllers/0/k2/1", "lower": 10, "upper": 200}],
    "objective": [{"metric": "settling_time", "joint": "max"}, {"metric": "overshoot", "joint": "max", "scale": 10},
                  {"metric": "rise_time", "joint": 2, "weight": 0.5},
                  {"metric": "peak_torque", "joint": 1, "weight": 1e-3}],
    "constraints": [{"metric": "overshoot", "joint": 1, "min": 0.5, "max": 5}]}})";

// Every part of the gradient against 4th-order central differences (step h in u).
void ExpectGradientMatchesDifferences(const std::string& text, double h = 1e-3) {
  const Study study = Parse(text);
  const Evaluator evaluator(study);
  const GradientEvaluator gradient(evaluator);
  const ParameterSpace& space = evaluator.space();
  const std::vector<double> u0 = space.Units(space.InitialValues());
  const CostResult at = gradient.Evaluate(space.Values(u0));
  ASSERT_FALSE(at.failed) << at.failure;
  ASSERT_TRUE(at.gradient.has_value());
  ASSERT_EQ(at.gradient->not_differentiable, "");
  const auto cost_at = [&](std::size_t i, double step) {
    std::vector<double> u = u0;
    u[i] += step;
    const CostResult r = evaluator.Evaluate(space.Values(u));
    EXPECT_FALSE(r.failed) << r.failure;
    return r;
  };
  struct Part {
    std::string name;
    std::function<double(const CostResult&)> value;
    const std::vector<double>* parts;
  };
  std::vector<Part> parts{{"cost", [](const CostResult& r) { return r.cost; }, &at.gradient->cost}};
  for (std::size_t k = 0; k < at.objective_terms.size(); ++k) {
    parts.push_back({"objective term " + std::to_string(k), [k](const CostResult& r) { return r.objective_terms[k]; },
                     &at.gradient->objective_terms[k]});
  }
  for (std::size_t k = 0; k < at.constraint_values.size(); ++k) {
    parts.push_back({"constraint " + std::to_string(k), [k](const CostResult& r) { return r.constraint_values[k]; },
                     &at.gradient->constraint_values[k]});
  }
  for (std::size_t i = 0; i < space.size(); ++i) {
    const CostResult p2 = cost_at(i, 2 * h), p1 = cost_at(i, h), m1 = cost_at(i, -h), m2 = cost_at(i, -2 * h);
    for (const Part& part : parts) {
      SCOPED_TRACE(part.name + ", parameter " + std::to_string(i));
      const double fd =
          (-part.value(p2) + 8.0 * part.value(p1) - 8.0 * part.value(m1) + part.value(m2)) / (12.0 * h);
      // Relative to the part's size or to its value's (a unit change of u moves it by about that much).
      const double scale = std::max(std::abs(fd), std::abs(part.value(at)));
      EXPECT_NEAR((*part.parts)[i], fd, 1e-5 * scale) << "gradient " << (*part.parts)[i] << ", difference " << fd;
    }
  }
}

TEST(GradientEvaluator, TrackingCostMatchesDifferences) { ExpectGradientMatchesDifferences(kTracking); }

TEST(GradientEvaluator, StepCostWithCrossingsAndMaximaMatchesDifferences) { ExpectGradientMatchesDifferences(kStep); }

// The Jet runs' values are the double runs' bits: the result is the
// Evaluator's, field for field (the journal's exact text of both).
TEST(GradientEvaluator, ResultIsTheEvaluatorsBitForBit) {
  for (const char* text : {kTracking, kStep}) {
    const Study study = Parse(text);
    const Evaluator evaluator(study);
    const GradientEvaluator gradient(evaluator);
    for (const double u : {0.2, 0.5, 0.9}) {
      const std::vector<double> values = evaluator.space().Values(std::vector<double>(evaluator.space().size(), u));
      CostResult with = gradient.Evaluate(values);
      ASSERT_TRUE(with.gradient.has_value());
      with.gradient.reset();
      EXPECT_EQ(JournalText(with), JournalText(evaluator.Evaluate(values))) << study.name << " at u = " << u;
    }
  }
}

// A gradient evaluation's journal line reads back with its gradient, bit for bit.
TEST(GradientEvaluator, JournalTextHoldsTheGradient) {
  const Study study = Parse(kStep);
  const Evaluator evaluator(study);
  const CostResult r = GradientEvaluator(evaluator).Evaluate(evaluator.space().InitialValues());
  const std::string text = JournalText(r);
  EXPECT_EQ(text, JournalJson(r).dump());
  const CostResult back = CostResultFromJournal(json::parse(text));
  ASSERT_TRUE(back.gradient.has_value());
  EXPECT_EQ(back.gradient->cost, r.gradient->cost);
  EXPECT_EQ(back.gradient->constraint_values, r.gradient->constraint_values);
  EXPECT_EQ(JournalText(back), text);
}

// A candidate the rules reject, and one whose metric is null (it never
// settles), have no gradient there, and say so.
TEST(GradientEvaluator, NonDifferentiablePointsSaySo) {
  json doc = json::parse(kStep);
  doc["tuning"]["parameters"][0] = {{"path", "/controllers/0/k1/0"}, {"lower", -10}, {"upper", 100}};
  const Study study = ParseStudy(doc, "gradient.json");
  const Evaluator evaluator(study);
  const GradientEvaluator gradient(evaluator);
  const CostResult rejected = gradient.Evaluate({-5.0, 20.0, 40.0});
  EXPECT_TRUE(rejected.failed);
  ASSERT_TRUE(rejected.gradient.has_value());
  EXPECT_EQ(rejected.gradient->not_differentiable, "rejected candidate");
  EXPECT_EQ(rejected.gradient->cost, std::vector<double>(3, 0.0));
  CostResult plain = rejected;
  plain.gradient.reset();
  EXPECT_EQ(JournalText(plain), JournalText(evaluator.Evaluate({-5.0, 20.0, 40.0})));

  // k1 = 5 on joint 1 of 0.6 s: |e| = e^{-5t}-like decay is still above 2 % at the end.
  const CostResult slow = gradient.Evaluate({5.0, 20.0, 40.0});
  ASSERT_FALSE(slow.failed) << slow.failure;
  ASSERT_FALSE(slow.metrics.at({0, 0}).joints[0].settling_time.has_value());
  EXPECT_NE(slow.gradient->not_differentiable.find("null metric"), std::string::npos);
}

// A peak torque at the torque limit is a kink of the cost: no gradient there.
TEST(GradientEvaluator, PeakTorqueAtTheLimitIsAKink) {
  json doc = json::parse(kStep);
  doc["scenarios"][0]["torque_limit"] = 20;
  doc["tuning"]["objective"] = {{{"metric", "peak_torque"}, {"joint", "max"}}};  // 20: the limit is reached
  doc["tuning"].erase("constraints");
  const Study study = ParseStudy(doc, "gradient.json");
  const Evaluator evaluator(study);
  const CostResult r = GradientEvaluator(evaluator).Evaluate(evaluator.space().InitialValues());
  ASSERT_FALSE(r.failed) << r.failure;
  EXPECT_EQ(r.cost, 20.0);
  EXPECT_EQ(r.gradient->not_differentiable, "a peak torque is at the torque limit (a kink)");
  doc["scenarios"][0]["torque_limit"] = 1e6;  // never reached: the peak has its gradient
  const Study free = ParseStudy(doc, "gradient.json");
  const Evaluator free_evaluator(free);
  const CostResult below = GradientEvaluator(free_evaluator).Evaluate(free_evaluator.space().InitialValues());
  EXPECT_EQ(below.gradient->not_differentiable, "");
}

std::string WhyNot(const json& doc) {
  const Study study = ParseStudy(doc, "gradient.json");
  const auto why = WhyNotDifferentiable(study, *study.tuning);
  return why ? why->first + ": " + why->second : "";
}

TEST(WhyNotDifferentiable, NamesTheFieldWithoutAGradient) {
  EXPECT_EQ(WhyNot(json::parse(kTracking)), "");
  EXPECT_EQ(WhyNot(json::parse(kStep)), "");
  {
    json doc = json::parse(kTracking);
    doc["tuning"]["objective"][1]["metric"] = "torque_reversals";
    EXPECT_EQ(WhyNot(doc).rfind("/tuning/objective/1/metric: torque_reversals", 0), 0u) << WhyNot(doc);
  }
  {
    json doc = json::parse(kTracking);
    doc["tuning"]["constraints"][0] = {{"metric", "recovery_time"}, {"max", 0.5}};  // differentiable off a step too
    EXPECT_EQ(WhyNot(doc), "");
  }
  {
    json doc = json::parse(kStep);
    doc["tuning"]["parameters"][2] = {{"path", "/scenarios/0/plant/inertia_scale"}, {"lower", 1}, {"upper", 2}};
    EXPECT_EQ(WhyNot(doc).rfind("/tuning/parameters/2/path: a gradient is taken through controller gains only", 0), 0u)
        << WhyNot(doc);
  }
  {
    json doc = json::parse(kTracking);
    doc["controllers"].push_back({{"name", "h2"}, {"type", "hybrid"}});
    doc["tuning"]["parameters"] = json::array();
    for (const char* c : {"/controllers/0", "/controllers/1"}) {
      for (const char* gain : {"/backstepping/k1/0", "/backstepping/k1/1", "/backstepping/k2/0", "/backstepping/k2/1",
                               "/pch/KP/0", "/pch/KP/1", "/pch/KD/0"}) {
        doc["tuning"]["parameters"].push_back(
            {{"path", std::string(c) + gain}, {"lower", 1}, {"upper", 1e7}, {"scale", "log"}});
      }
    }
    EXPECT_EQ(WhyNot(doc).rfind("/tuning/parameters: a gradient takes at most 12 parameters, got 14", 0), 0u)
        << WhyNot(doc);
  }
  {
    json doc = json::parse(kStep);
    doc["tuning"]["objective"][0]["metric"] = "saturation_fraction";
    EXPECT_NE(WhyNot(doc).find("/tuning/objective/0/metric"), std::string::npos) << WhyNot(doc);
    EXPECT_THROW(
        {
          const Study study = ParseStudy(doc, "gradient.json");
          const Evaluator evaluator(study);
          GradientEvaluator g(evaluator);
        },
        std::invalid_argument);
  }
}

}  // namespace gradient_test
}  // namespace scaratune
