// The pagmo backend (pagmo_backend.h) against optima known in closed form, and
// each algorithm against random search of its own budget (below).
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
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "scaratune/search/pagmo_backend.h"
#include "scaratune/search/pareto.h"
#include "scaratune/search/tuner.h"
#include "scaratune/study/spec.h"
#include "test_util.h"

namespace scaratune {
namespace pagmo_backend_test {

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

// ISE alone falls with k1 (optimum at the upper bound 100, infeasible); the
// constraint peak torque ≤ M22 k2 · 30 makes k1 = 30 the constrained optimum.
// gaco takes the constraint itself (acc 0: see the single-objective cases
// below). The margin: k1 within 5e-5 of the bound, which random search of the
// same 210 log-uniform points in [5, 100] meets with probability
// 1 − (1 − ln(1/(1 − 5e-5))/ln 20)^210 = 0.35 % (computed below).
TEST(PagmoTune, GacoConstrainedOptimumIsFeasibleAndOnTheBoundary) {
  const double k_bound = 30.0, margin = 5e-5;
  const long budget = 10 * 21;
  const double random_meets = 1.0 - std::pow(1.0 - std::log(1.0 / (1.0 - margin)) / std::log(100.0 / 5.0), budget);
  ASSERT_LT(random_meets, 0.005);
  json tuning = {{"objective", json::array({{{"metric", "ise"}, {"joint", 2}}})},
                 {"constraints", json::array({{{"metric", "peak_torque"}, {"joint", 2}, {"max", PeakTorque(k_bound)}}})},
                 {"optimizer",
                  {{"library", "pagmo"}, {"algorithm", "gaco"}, {"population", 10}, {"generations", 20}, {"seed", 5},
                   {"acc", 0}}}};
  const TuningResult r = Tune(Parse(Study1(10.0, 100.0, tuning)));
  EXPECT_EQ(r.summary.evaluations, budget);
  ASSERT_TRUE(r.best.result.feasible);
  EXPECT_FALSE(r.best.result.failed);
  const double k = r.best.values[0];
  EXPECT_LE(k, k_bound * (1 + 1e-12));  // feasible up to the rounding of the peak torque
  EXPECT_GT(k, k_bound * (1 - margin)) << r.summary.message;
  // Infeasible candidates were met, so the constraint had something to do.
  long infeasible = 0;
  for (const EvaluationRecord& e : r.history) infeasible += e.result.feasible ? 0 : 1;
  EXPECT_GT(infeasible, 0);
  EXPECT_EQ(r.summary.details["constraints"], "native");
  std::printf("  gaco: k1 = %.10g (1 - k1/30 = %.2g; random search meets %.2g in %.2g %% of seeds), %ld infeasible\n", k,
              1 - k / k_bound, margin, 100 * random_meets, infeasible);
}

// Searches that random search of the same budget fails. Both gains of joint 2
// are tuned, k1 and k2 on log scales, so the same plant gives (S = 1)
//   e1(t) = −(k2 e^{−k1 t} − k1 e^{−k2 t})/(k2 − k1),
//   ISE_2 = ∫ e1² dt = (k1² + 3 k1 k2 + k2²)/(2 k1 k2 (k1 + k2))   (infinite horizon),
// symmetric in k1 ↔ k2, and the joint-2 torque M22 (k1² e1 + (k1 + k2) k1 e^{−k2 t})
// peaks at t = 0 at M22 k1 k2 (checked on every evaluation below). With p = k1 k2
// and s = k1 + k2, ISE_2 = s/(2p) + 1/(2s) rises with s at fixed p (s² ≥ 4p > p),
// so at any peak torque the least ISE is on the diagonal k1 = k2 = k, where
// ISE_2 = 5/(4k):
//  - ISE_2 + w·peak has its minimum at k*³ = 5/(8 w M22), one point in a box of
//    four decades a side;
//  - the Pareto set of (ISE_2, peak) is the diagonal, a line in the square
//    (front: ISE_2 = (5/4)·sqrt(M22/P)); the rest of the box is dominated.
// The random baseline is drawn inside each test: kBaselineSearches random searches
// (log-uniform points in the box, as the parameter space maps its unit cube) of
// the method's budget, on these closed forms; the method must do better than
// their 0.5 % quantile, which random search itself reaches in 0.5 % of seeds
// (scripts/random_search_margins.py draws the same stream, reproduces the
// thresholds, and measures that fraction on 100000 other seeds).
constexpr double kLow = 5.0;
// The error's slowest mode decays as e^{−5t}: the horizon leaves e^{−20} of ISE_2 out.
constexpr double kSearchDuration = 2.0;
constexpr int kBaselineSearches = 4000;
constexpr int kBaselineRank = kBaselineSearches / 200;  // the 0.5 % quantile

double IseOfGains(double k1, double k2) { return (k1 * k1 + 3 * k1 * k2 + k2 * k2) / (2 * k1 * k2 * (k1 + k2)); }

// The baseline's uniform stream: SplitMix64 (Steele, Lea, Flood 2014) written out
// here, so that scripts/random_search_margins.py draws the same points.
class Uniform01 {
 public:
  explicit Uniform01(std::uint64_t seed) : state_(seed) {}
  double Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;
  }

 private:
  std::uint64_t state_;
};

// A log-uniform gain in [kLow, high], as ParameterSpace maps a unit value on a log scale.
double LogUniform(Uniform01& u, double high) { return kLow * std::exp(u.Next() * std::log(high / kLow)); }

json SearchStudy(double high, const json& optimizer) {
  json d = {{"name", "pagmo_against_random"},
            {"simulation", {{"duration", kSearchDuration}, {"output_step", 0.01}, {"rtol", 1e-6}, {"atol", 1e-9}}},
            {"scenarios", json::array({{{"name", "step"}, {"reference", {{"type", "step"}, {"target", {0, 1}}}}}})},
            // The start (k1, k2) = (10, 400) of joint 2: far from the diagonal.
            {"controllers", json::array({{{"name", "bs"}, {"type", "backstepping"}, {"k1", {50, 10}}, {"k2", {50, 400}}}})},
            {"tuning", {{"optimizer", optimizer}}}};
  d["tuning"]["parameters"] =
      json::array({{{"path", "/controllers/0/k1/1"}, {"lower", kLow}, {"upper", high}, {"scale", "log"}},
                   {{"path", "/controllers/0/k2/1"}, {"lower", kLow}, {"upper", high}, {"scale", "log"}}});
  return d;
}

// The simulated objective terms (ISE_2, peak torque of joint 2) of an evaluation
// against the closed forms, each with its weight.
void ExpectClosedForms(const EvaluationRecord& e, double peak_weight) {
  const double k1 = e.values[0], k2 = e.values[1];
  ASSERT_EQ(e.result.objective_terms.size(), 2u);
  EXPECT_NEAR(e.result.objective_terms[0], IseOfGains(k1, k2), 1e-6 * IseOfGains(k1, k2)) << "k " << k1 << ", " << k2;
  const double peak = peak_weight * kM22 * k1 * k2;
  EXPECT_NEAR(e.result.objective_terms[1], peak, 1e-9 * peak) << "k " << k1 << ", " << k2;
}

struct SearchCase {
  const char* algorithm;
  long population, generations;
  json options;  // the algorithm's own, beside population, generations and seed
};

std::string CaseName(const ::testing::TestParamInfo<SearchCase>& info) { return info.param.algorithm; }
// gtest prints the parameter into ctest's test names: the algorithm, not the struct's bytes.
void PrintTo(const SearchCase& c, std::ostream* out) { *out << c.algorithm; }

json Optimizer(const SearchCase& c, bool multi_objective) {
  json o = {{"library", "pagmo"}, {"population", c.population}, {"generations", c.generations}, {"seed", 1}};
  if (!multi_objective) o["algorithm"] = c.algorithm;
  for (const auto& [key, value] : c.options.items()) o[key] = value;
  return o;
}

// ISE_2 + w·peak torque over k1, k2 in [5, 5e4]: J* = 5/(4k*) + w M22 k*²; the
// quantity compared is the closed-form J at the method's best point minus J*.
constexpr double kValleyHigh = 5e4;
constexpr double kValleyWeight = 7e-5;  // k* = 67.26

double ValleyCost(double k1, double k2) { return IseOfGains(k1, k2) + kValleyWeight * kM22 * k1 * k2; }

class PagmoBeatsRandomSearch : public ::testing::TestWithParam<SearchCase> {};

TEST_P(PagmoBeatsRandomSearch, GapBelowTheHalfPercentQuantileOfRandomSearch) {
  const SearchCase& c = GetParam();
  json doc = SearchStudy(kValleyHigh, Optimizer(c, false));
  doc["tuning"]["objective"] = json::array(
      {{{"metric", "ise"}, {"joint", 2}}, {{"metric", "peak_torque"}, {"joint", 2}, {"weight", kValleyWeight}}});
  const TuningResult r = Tune(Parse(doc));
  const long budget = c.population * (c.generations + 1);
  PagmoAlgorithm algorithm;
  ASSERT_TRUE(FromString(c.algorithm, &algorithm));
  EXPECT_EQ(r.summary.termination_reason, "generations_done") << r.summary.message;
  ASSERT_EQ(r.summary.evaluations, budget) << "population · (generations + 1)";
  EXPECT_EQ(r.summary.details["batch_evaluation"], TakesBatches(algorithm));
  EXPECT_EQ(r.summary.details["generations"].size(), static_cast<std::size_t>(c.generations + 1));
  EXPECT_EQ(r.history[0].values, r.baseline.values) << "the first candidate of generation 0 is the spec's point";
  for (const EvaluationRecord& e : r.history) ExpectClosedForms(e, kValleyWeight);

  const double k_star = std::cbrt(5.0 / (8.0 * kValleyWeight * kM22));
  const double j_star = ValleyCost(k_star, k_star);
  const double gap = ValleyCost(r.best.values[0], r.best.values[1]) - j_star;
  Uniform01 u(0x5eed0001);
  std::vector<double> random_gaps;
  for (int s = 0; s < kBaselineSearches; ++s) {
    double best = std::numeric_limits<double>::infinity();
    for (long i = 0; i < budget; ++i) {
      const double k1 = LogUniform(u, kValleyHigh);
      best = std::min(best, ValleyCost(k1, LogUniform(u, kValleyHigh)));
    }
    random_gaps.push_back(best - j_star);
  }
  std::nth_element(random_gaps.begin(), random_gaps.begin() + (kBaselineRank - 1), random_gaps.end());
  const double threshold = random_gaps[kBaselineRank - 1];
  std::nth_element(random_gaps.begin(), random_gaps.begin() + kBaselineSearches / 2, random_gaps.end());
  const double median = random_gaps[kBaselineSearches / 2];
  EXPECT_LT(gap, threshold) << c.algorithm << ": J − J* = " << gap / j_star << "·J* at k = (" << r.best.values[0]
                            << ", " << r.best.values[1] << "); random search of " << budget << ": 0.5 % quantile "
                            << threshold / j_star << "·J*, median " << median / j_star << "·J*";
  std::printf("  %s: (J - J*)/J* = %.3g; random search of %ld: 0.5 %% quantile %.3g, median %.3g\n", c.algorithm,
              gap / j_star, budget, threshold / j_star, median / j_star);
}

// One case per algorithm, pagmo's defaults but for gaco's acc, a floor on its
// kernels' spread (pagmo's 0.01 of the unit cube stops it near J − J* = 1e-4·J*,
// random search's 1 % quantile here).
INSTANTIATE_TEST_SUITE_P(SingleObjective, PagmoBeatsRandomSearch,
                         ::testing::Values(SearchCase{"sade", 8, 40, json::object()},
                                           SearchCase{"de1220", 8, 40, json::object()},
                                           SearchCase{"pso_gen", 8, 80, json::object()},
                                           SearchCase{"gaco", 8, 40, {{"acc", 0}}},
                                           SearchCase{"cmaes", 8, 40, json::object()},
                                           SearchCase{"xnes", 8, 40, json::object()}),
                         CaseName);

// The Pareto methods on (ISE_2, peak torque) over k1, k2 in [5, 500]: the
// quantity compared is the number of front points within 0.1 % of the exact
// front's ISE_2 at their own peak torque P, (5/4)·sqrt(M22/P).
constexpr double kFrontHigh = 500.0;
constexpr double kNearFront = 1e-3;

bool NearFront(double ise, double peak) { return ise <= (1.0 + kNearFront) * 1.25 * std::sqrt(kM22 / peak); }

// How many of the non-dominated (ISE_2, peak) pairs lie near the front.
long NearFrontCount(std::vector<std::pair<double, double>> points) {
  std::sort(points.begin(), points.end());
  long count = 0;
  double least_peak = std::numeric_limits<double>::infinity();
  for (const auto& [ise, peak] : points) {
    if (!(peak < least_peak)) continue;
    least_peak = peak;
    count += NearFront(ise, peak) ? 1 : 0;
  }
  return count;
}

class PagmoParetoBeatsRandomSearch : public ::testing::TestWithParam<SearchCase> {};

TEST_P(PagmoParetoBeatsRandomSearch, MorePointsNearTheFrontThanTheHalfPercentQuantileOfRandomSearch) {
  const SearchCase& c = GetParam();
  json doc = SearchStudy(kFrontHigh, Optimizer(c, true));
  const double r1 = 0.3, r2 = 8000.0;  // beyond the box's worst ISE_2 (0.25) and peak (M22·500² = 7335)
  doc["pareto"] = {{"objectives", json::array({{{"metric", "ise"}, {"joint", 2}}, {{"metric", "peak_torque"}, {"joint", 2}}})},
                   {"method", c.algorithm},
                   {"reference_point", {r1, r2}}};
  const ParetoResult r = RunPareto(Parse(doc));
  const long budget = c.population * (c.generations + 1);
  ASSERT_EQ(r.evaluations, budget) << "population · (generations + 1)";
  std::vector<std::pair<double, double>> front;
  double least_near = std::numeric_limits<double>::infinity(), most_near = 0.0;
  for (const EvaluationRecord& e : r.front) {
    ExpectClosedForms(e, 1.0);
    const double k1 = e.values[0], k2 = e.values[1];
    front.emplace_back(IseOfGains(k1, k2), kM22 * k1 * k2);
    if (NearFront(front.back().first, front.back().second)) {
      least_near = std::min(least_near, k1);
      most_near = std::max(most_near, k1);
    }
  }
  const long near = NearFrontCount(front);
  Uniform01 u(0x5eed0002);
  std::vector<long> random_near;
  std::vector<std::pair<double, double>> points(static_cast<std::size_t>(budget));
  for (int s = 0; s < kBaselineSearches; ++s) {
    for (auto& p : points) {
      const double k1 = LogUniform(u, kFrontHigh), k2 = LogUniform(u, kFrontHigh);
      p = {IseOfGains(k1, k2), kM22 * k1 * k2};
    }
    random_near.push_back(NearFrontCount(points));
  }
  std::nth_element(random_near.begin(), random_near.end() - kBaselineRank, random_near.end());
  const long threshold = *(random_near.end() - kBaselineRank);
  std::nth_element(random_near.begin(), random_near.begin() + kBaselineSearches / 2, random_near.end());
  const long median = random_near[kBaselineSearches / 2];
  EXPECT_GT(near, threshold) << c.algorithm << ": " << near << " of " << r.front.size()
                             << " front points within 0.1 % of the front; random search of " << budget
                             << ": 99.5 % quantile " << threshold << ", median " << median;
  // Along the front (k from below 20 to above 200), not in one spot of it.
  EXPECT_LT(least_near, 20.0);
  EXPECT_GT(most_near, 200.0);
  // The exact hypervolume in the box: ∫ (r1 − (5/4)·sqrt(M22/P)) dP from P = 25 M22
  // (k = 5) to M22·500², then the box beyond the corner (500, 500).
  const double p_lo = kM22 * kLow * kLow, p_hi = kM22 * kFrontHigh * kFrontHigh;
  const auto integral = [&](double p) { return r1 * p - 2.5 * std::sqrt(kM22 * p); };
  const double exact = integral(p_hi) - integral(p_lo) + (r1 - 1.25 / kFrontHigh) * (r2 - p_hi);
  EXPECT_LE(r.hypervolume, exact * (1 + 1e-6));
  EXPECT_GE(r.hypervolume, 0.99 * exact);
  // Hypervolume per generation: never falls, ends at the front's.
  const json& generations = r.sub_runs.at(0).at("details").at("generations");
  ASSERT_EQ(generations.size(), static_cast<std::size_t>(c.generations + 1));
  for (std::size_t g = 1; g < generations.size(); ++g) {
    EXPECT_GE(generations[g]["hypervolume"].get<double>(), generations[g - 1]["hypervolume"].get<double>());
  }
  EXPECT_DOUBLE_EQ(generations.back()["hypervolume"].get<double>(), r.hypervolume);
  std::printf("  %s: %ld of %zu front points within 0.1 %% of the front (k %.3g to %.3g); random search of %ld: "
              "99.5 %% quantile %ld, median %ld; hypervolume %.6g of %.6g\n",
              c.algorithm, near, r.front.size(), least_near, most_near, budget, threshold, median, r.hypervolume,
              exact);
}

// nsga2 with a mutation on every gene (m = 0.5 of two) and a wider one
// (eta_m = 20): with pagmo's m = 0.01 it does no better than random search here.
INSTANTIATE_TEST_SUITE_P(Pareto, PagmoParetoBeatsRandomSearch,
                         ::testing::Values(SearchCase{"nsga2", 16, 48, {{"m", 0.5}, {"eta_m", 20}}},
                                           SearchCase{"moead", 16, 24, json::object()},
                                           SearchCase{"nspso", 16, 36, json::object()}),
                         CaseName);

// The feasibility rule (every algorithm but gaco) on a constraint: least ISE_2 over
// k1, k2 in [5, 500] with peak torque M22 k1 k2 ≤ M22·60², whose optimum is the
// diagonal's point k1 = k2 = 60 on the constraint (ISE_2 falls along every ray,
// and on k1 k2 = p it is least at k1 = k2; see above), ISE_2* = 5/(4·60). The
// quantity compared is ISE_2 of the best feasible point minus ISE_2*; random
// search's gap falls only as N^(−2/3) here (first order across the boundary).
TEST(PagmoTune, FeasibilityRuleReachesTheConstrainedOptimumBeyondRandomSearch) {
  const double k_star = 60.0, p_max = kM22 * k_star * k_star, ise_star = 1.25 / k_star;
  const long population = 8, generations = 40, budget = population * (generations + 1);
  json doc = SearchStudy(kFrontHigh, {{"library", "pagmo"}, {"algorithm", "cmaes"}, {"population", population},
                                      {"generations", generations}, {"seed", 1}});
  doc["tuning"]["objective"] = json::array({{{"metric", "ise"}, {"joint", 2}}});
  doc["tuning"]["constraints"] = json::array({{{"metric", "peak_torque"}, {"joint", 2}, {"max", p_max}}});
  const TuningResult r = Tune(Parse(doc));
  ASSERT_EQ(r.summary.evaluations, budget);
  EXPECT_EQ(r.summary.details["constraints"], "feasibility rule");
  ASSERT_TRUE(r.best.result.feasible);
  long infeasible = 0;
  for (const EvaluationRecord& e : r.history) infeasible += e.result.feasible ? 0 : 1;
  EXPECT_GT(infeasible, 0) << "the rule had something to do";
  const double k1 = r.best.values[0], k2 = r.best.values[1];
  EXPECT_LE(kM22 * k1 * k2, p_max * (1 + 1e-9));
  const double gap = IseOfGains(k1, k2) - ise_star;
  Uniform01 u(0x5eed0003);
  std::vector<double> random_gaps;
  for (int s = 0; s < kBaselineSearches; ++s) {
    double best = std::numeric_limits<double>::infinity();
    for (long i = 0; i < budget; ++i) {
      const double a = LogUniform(u, kFrontHigh), b = LogUniform(u, kFrontHigh);
      if (kM22 * a * b <= p_max) best = std::min(best, IseOfGains(a, b));
    }
    random_gaps.push_back(best - ise_star);
  }
  std::nth_element(random_gaps.begin(), random_gaps.begin() + (kBaselineRank - 1), random_gaps.end());
  const double threshold = random_gaps[kBaselineRank - 1];
  EXPECT_LT(gap, threshold) << "cmaes: ISE − ISE* = " << gap / ise_star << "·ISE* at k = (" << k1 << ", " << k2
                            << "); random search's 0.5 % quantile " << threshold / ise_star << "·ISE*";
  std::printf("  cmaes: (ISE - ISE*)/ISE* = %.3g, %ld infeasible; random search of %ld: 0.5 %% quantile %.3g\n",
              gap / ise_star, infeasible, budget, threshold / ise_star);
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
