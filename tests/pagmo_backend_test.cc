// The pagmo backend (pagmo_backend.h) against optima known in closed form.
//
// Backstepping (paper Eq. (21)) on a plant equal to its model, a unit step
// on joint 2 only: e1' = −k1 e1 + e2, e2' = −k2 e2 with e1(0) = −S,
// e2(0) = −k1 S, so with c = k1/(k2 − k1), over an infinite horizon
//   ISE_2(k1) = S² [(1+c)²/(2k1) + c²/(2k2) − 2c(1+c)/(k1+k2)],
// and the joint-2 torque M22 (−(k1+k2) e2 + k1² e1) peaks at t = 0 at
// M22 k1 k2 S (k2 > 2 k1; see tuner_test.cc). ISE_2 falls and the peak
// torque rises with k1.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "scaratune/search/pagmo_backend.h"
#include "scaratune/search/pareto.h"
#include "scaratune/search/tuner.h"
#include "scaratune/study/spec.h"
#include "test_util.h"

namespace scaratune {
namespace pagmo_backend_test {

using scaratune_test::GoldenMin;

using nlohmann::json;

constexpr double kM22 = 0.02934;  // paper Eq. (1)
constexpr double kK2 = 2000.0;    // 1/s
// s: the infinite-horizon ISE is used below; the slowest mode leaves e^{−2·5·T}
// of it out (3e-7 relative at k1 = 5, 1.5 s; e^{−60} near the tuned optima).
constexpr double kDuration = 1.5;

double Ise(double k1) {
  const double c = k1 / (kK2 - k1);
  return (1 + c) * (1 + c) / (2 * k1) + c * c / (2 * kK2) - 2 * c * (1 + c) / (k1 + kK2);
}
double PeakTorque(double k1) { return kM22 * k1 * kK2; }

json Study1(double k1_initial, double upper, const json& tuning) {
  json d = {{"name", "pagmo_exact"},
            {"simulation", {{"duration", kDuration}, {"output_step", 0.01}, {"rtol", 1e-10}, {"atol", 1e-13}}},
            {"scenarios", json::array({{{"name", "step"}, {"reference", {{"type", "step"}, {"target", {0, 1}}}}}})},
            {"controllers", json::array({{{"name", "bs"},
                                          {"type", "backstepping"},
                                          {"k1", {k1_initial, k1_initial}},
                                          {"k2", {kK2, kK2}}}})},
            {"tuning", tuning}};
  d["tuning"]["parameters"] =
      json::array({{{"path", "/controllers/0/k1/1"}, {"lower", 5}, {"upper", upper}, {"scale", "log"}}});
  return d;
}

Study Parse(const json& doc) { return ParseStudy(doc, "pagmo_backend_test.json"); }

constexpr double kPeakWeight = 2e-5;  // ISE + w·peak torque has its minimum near k1 = 20

// Simulated cost = closed form to ~1e-10 relative (rtol 1e-10), so the
// search alone decides how close it gets; 2e-3 relative in k1 is J − J* ≈
// ½J''(Δk)² ≈ 1e-7 relative in cost.
TEST(PagmoTune, SingleObjectiveAlgorithmsFindTheClosedFormOptimum) {
  const auto J = [](double k1) { return Ise(k1) + kPeakWeight * PeakTorque(k1); };
  const double k_star = GoldenMin(J, 5.0, 100.0);
  for (const char* algorithm : {"pso_gen", "sade", "cmaes"}) {
    SCOPED_TRACE(algorithm);
    json tuning = {{"objective", json::array({{{"metric", "ise"}, {"joint", 2}},
                                              {{"metric", "peak_torque"}, {"joint", 2}, {"weight", kPeakWeight}}})},
                   {"optimizer",
                    {{"library", "pagmo"}, {"algorithm", algorithm}, {"population", 8}, {"generations", 15}, {"seed", 3}}}};
    const TuningResult r = Tune(Parse(Study1(60.0, 100.0, tuning)));
    EXPECT_EQ(r.summary.library, "pagmo");
    EXPECT_EQ(r.summary.termination_reason, "generations_done") << r.summary.message;
    EXPECT_EQ(r.summary.evaluations, 8 * 16) << "population · (generations + 1)";
    ASSERT_EQ(r.best.values.size(), 1u);
    EXPECT_NEAR(r.best.values[0], k_star, 2e-3 * k_star) << "k1* = " << k_star;
    EXPECT_NEAR(r.best.result.cost, J(r.best.values[0]), 1e-8 * J(r.best.values[0]));
    EXPECT_EQ(r.summary.details["batch_evaluation"], std::string(algorithm) == "pso_gen");
    EXPECT_EQ(r.summary.details["generations"].size(), 16u);
    // The first candidate of generation 0 is the spec's point.
    EXPECT_EQ(r.history[0].values, r.baseline.values);
    std::printf("  %s: k1 = %.8g (k1* = %.8g), %ld evaluations\n", algorithm, r.best.values[0], k_star,
                r.summary.evaluations);
  }
}

// ISE alone falls with k1 (optimum at the upper bound 100, infeasible); the
// constraint peak torque ≤ M22 k2 · 30 makes k1 = 30 the constrained optimum.
TEST(PagmoTune, ConstrainedOptimumIsFeasibleAndOnTheBoundary) {
  const double k_bound = 30.0;
  for (const char* algorithm : {"pso_gen", "gaco"}) {  // the feasibility rule; gaco's own constraint handling
    SCOPED_TRACE(algorithm);
    json tuning = {{"objective", json::array({{{"metric", "ise"}, {"joint", 2}}})},
                   {"constraints", json::array({{{"metric", "peak_torque"}, {"joint", 2}, {"max", PeakTorque(k_bound)}}})},
                   {"optimizer",
                    {{"library", "pagmo"}, {"algorithm", algorithm}, {"population", 10}, {"generations", 20}, {"seed", 5}}}};
    const TuningResult r = Tune(Parse(Study1(10.0, 100.0, tuning)));
    ASSERT_TRUE(r.best.result.feasible);
    EXPECT_FALSE(r.best.result.failed);
    const double k = r.best.values[0];
    EXPECT_LE(k, k_bound * (1 + 1e-12));  // feasible up to the rounding of the peak torque
    EXPECT_GT(k, k_bound * (1 - 5e-3)) << r.summary.message;
    // Infeasible candidates were met, so the rule had something to do.
    long infeasible = 0;
    for (const EvaluationRecord& e : r.history) infeasible += e.result.feasible ? 0 : 1;
    EXPECT_GT(infeasible, 0);
    EXPECT_EQ(r.summary.details["constraints"], std::string(algorithm) == "gaco" ? "native" : "feasibility rule");
    std::printf("  %s: k1 = %.10g, %ld evaluations, %ld infeasible\n", algorithm, k, r.summary.evaluations, infeasible);
  }
}

// Every k1 in [5, 200] is Pareto-optimal: the front is the curve
// (ISE_2(k1), M22 k1 k2).
TEST(PagmoPareto, FrontsLieOnTheAnalyticCurve) {
  for (const char* method : {"nsga2", "moead", "nspso"}) {
    SCOPED_TRACE(method);
    json doc = Study1(20.0, 200.0,
                      {{"optimizer", {{"library", "pagmo"}, {"population", 12}, {"generations", 7}, {"seed", 2}}}});
    doc["pareto"] = {{"objectives", json::array({{{"metric", "ise"}, {"joint", 2}}, {{"metric", "peak_torque"}, {"joint", 2}}})},
                     {"method", method},
                     {"reference_point", {0.15, 15000.0}}};
    const ParetoResult r = RunPareto(Parse(doc));
    EXPECT_EQ(r.evaluations, 12 * 8);
    ASSERT_GE(r.front.size(), 8u);
    for (const EvaluationRecord& e : r.front) {
      const double k1 = e.values[0];
      EXPECT_NEAR(e.result.objective_terms[0], Ise(k1), 1e-6 * Ise(k1)) << "k1 " << k1;
      EXPECT_NEAR(e.result.objective_terms[1], PeakTorque(k1), 1e-9 * PeakTorque(k1)) << "k1 " << k1;
    }
    // The exact hypervolume of the continuous front in the box (pareto_test.cc):
    // ∫ (r1 − ISE(k1)) M22 k2 dk1 over [5, 200] plus the box beyond k1 = 200.
    const double r1 = 0.15, r2 = 15000.0;
    const int n = 20000;
    double exact = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double k = 5.0 + 195.0 * i / n;
      exact += (i == 0 || i == n ? 1.0 : i % 2 ? 4.0 : 2.0) * (r1 - Ise(k)) * kM22 * kK2;
    }
    exact = exact * 195.0 / n / 3.0 + (r1 - Ise(200.0)) * (r2 - PeakTorque(200.0));
    EXPECT_LE(r.hypervolume, exact * (1 + 1e-6));
    EXPECT_GE(r.hypervolume, 0.97 * exact) << "front of " << r.front.size() << " points";
    // Hypervolume per generation: never falls, ends at the front's.
    const json& generations = r.sub_runs.at(0).at("details").at("generations");
    ASSERT_EQ(generations.size(), 8u);
    for (std::size_t g = 1; g < generations.size(); ++g) {
      EXPECT_GE(generations[g]["hypervolume"].get<double>(), generations[g - 1]["hypervolume"].get<double>());
    }
    EXPECT_DOUBLE_EQ(generations.back()["hypervolume"].get<double>(), r.hypervolume);
    std::printf("  %s: %zu front points, hypervolume %.6g of %.6g\n", method, r.front.size(), r.hypervolume, exact);
  }
}

TEST(PagmoTune, SameSeedSameSearchOtherSeedOtherSearch) {
  const auto run = [](int seed, int threads) {
    json tuning = {{"objective", json::array({{{"metric", "ise"}, {"joint", 2}},
                                              {{"metric", "peak_torque"}, {"joint", 2}, {"weight", kPeakWeight}}})},
                   {"optimizer",
                    {{"library", "pagmo"}, {"algorithm", "pso_gen"}, {"population", 6}, {"generations", 3}, {"seed", seed}}},
                   {"threads", threads}};
    return Tune(Parse(Study1(60.0, 100.0, tuning)));
  };
  const TuningResult a = run(7, 1), b = run(7, 2), c = run(8, 2);
  ASSERT_EQ(a.history.size(), b.history.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.history.size(); ++i) {
    EXPECT_EQ(a.history[i].values, b.history[i].values) << i;
    EXPECT_EQ(a.history[i].result.cost, b.history[i].result.cost) << i;
    differs = differs || a.history[i].values != c.history[i].values;
  }
  EXPECT_TRUE(differs) << "seeds 7 and 8 gave the same search";
}

TEST(PagmoCheck, RejectsWhatPagmoRejects) {
  PagmoOptions o;
  o.algorithm = PagmoAlgorithm::kSade;
  o.population = 20;
  EXPECT_EQ(PagmoCheck(o, 3, 1, 0), "");
  o.algorithm = PagmoAlgorithm::kNsga2;
  EXPECT_EQ(PagmoCheck(o, 3, 2, 0), "");
  EXPECT_NE(PagmoCheck(o, 3, 1, 0), "") << "nsga2 on one objective";
  o.population = 10;
  EXPECT_NE(PagmoCheck(o, 3, 2, 0), "") << "nsga2 with 10 individuals";
  o.algorithm = PagmoAlgorithm::kSade;
  EXPECT_NE(PagmoCheck(o, 3, 2, 0), "") << "sade on two objectives";
}

}  // namespace pagmo_backend_test
}  // namespace scaratune
