// Pareto machinery against independent truths: dominance and hypervolume by
// brute force (inclusion–exclusion), the reference point by its formula, and a
// bi-objective tuning problem whose front is known in closed form (ε-constraint
// and weighted sums on it, 1 and 2 threads); the 3-objective ε grid.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "scaratune/evaluation/journal.h"
#include "scaratune/search/pareto.h"
#include "test_util.h"

namespace scaratune {
namespace pareto_test {

bool Dom(const std::vector<double>& a, const std::vector<double>& b) {
  bool strictly = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k] > b[k]) return false;
    strictly = strictly || a[k] < b[k];
  }
  return strictly;
}

std::vector<std::vector<double>> RandomPoints(std::mt19937& rng, int n, int m, bool on_grid) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> g(0, 4);
  std::vector<std::vector<double>> p(n, std::vector<double>(m));
  for (auto& x : p) {
    for (double& v : x) v = on_grid ? 0.25 * g(rng) : u(rng);  // grid: ties and duplicates
  }
  return p;
}

// Hypervolume by inclusion–exclusion over all subsets (exact, exponential).
double BruteHypervolume(const std::vector<std::vector<double>>& p, const std::vector<double>& r) {
  const std::size_t n = p.size(), m = r.size();
  double hv = 0.0;
  for (unsigned mask = 1; mask < (1u << n); ++mask) {
    double vol = 1.0;
    for (std::size_t k = 0; k < m; ++k) {
      double lo = -INFINITY;
      for (std::size_t i = 0; i < n; ++i) {
        if (mask & (1u << i)) lo = std::max(lo, p[i][k]);
      }
      vol *= std::max(0.0, r[k] - lo);
    }
    hv += (__builtin_popcount(mask) % 2 ? 1.0 : -1.0) * vol;
  }
  return hv;
}

TEST(ParetoFilter, NonDominatedMatchesBruteForce) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int m = 2 + trial % 2;
    const auto p = RandomPoints(rng, 1 + trial % 30, m, trial % 3 == 0);
    const std::vector<std::size_t> kept = NonDominated(p);
    for (std::size_t i = 0; i < p.size(); ++i) {
      bool dominated = false, duplicate_before = false;
      for (std::size_t j = 0; j < p.size(); ++j) {
        dominated = dominated || Dom(p[j], p[i]);
        duplicate_before = duplicate_before || (j < i && p[j] == p[i]);
      }
      const bool expected = !dominated && !duplicate_before;
      EXPECT_EQ(std::count(kept.begin(), kept.end(), i) == 1, expected) << "trial " << trial << " point " << i;
    }
  }
}

TEST(ParetoFilter, ArchiveKeepsTheNonDominatedSetOfAllInserted) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const auto p = RandomPoints(rng, 40, 2 + trial % 2, trial % 2 == 0);
    ParetoArchive archive;
    for (std::size_t i = 0; i < p.size(); ++i) {
      EvaluationRecord r;
      r.evaluation = static_cast<long>(i);
      r.result.objective_terms = p[i];
      archive.Insert(r);
    }
    const std::vector<std::size_t> kept = NonDominated(p);
    ASSERT_EQ(archive.front().size(), kept.size());
    for (const EvaluationRecord& r : archive.front()) EXPECT_EQ(p[r.evaluation], r.result.objective_terms);
  }
  // Infeasible and failed evaluations never enter.
  ParetoArchive archive;
  EvaluationRecord r;
  r.result.objective_terms = {0.0, 0.0};
  r.result.feasible = false;
  EXPECT_FALSE(archive.Insert(r));
  r.result.feasible = true;
  r.result.failed = true;
  EXPECT_FALSE(archive.Insert(r));
}

TEST(ParetoHypervolume, MatchesInclusionExclusion) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    const int m = 2 + trial % 2;
    const auto p = RandomPoints(rng, 1 + trial % 10, m, trial % 4 == 0);
    const std::vector<double> r(m, 1.1);
    // Both are sums of a few hundred box volumes of size ≤ 1: rounding only.
    EXPECT_NEAR(Hypervolume(p, r), BruteHypervolume(p, r), 1e-12) << "trial " << trial;
  }
  // Points outside the reference box contribute nothing.
  EXPECT_EQ(Hypervolume({{2.0, 0.5}}, {1.0, 1.0}), 0.0);
  EXPECT_DOUBLE_EQ(Hypervolume({{0.5, 0.5}}, {1.0, 1.0}), 0.25);
}

TEST(ParetoReference, DerivedPointFollowsItsFormula) {
  // m = max(baseline, front max) per objective, r = m + 0.1 (m − front min).
  const std::vector<std::vector<double>> front{{1.0, 4.0}, {2.0, 2.0}, {4.0, 1.0}};
  const std::vector<double> r = DerivedReferencePoint(front, {3.0, 5.0});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_DOUBLE_EQ(r[0], 4.0 + 0.1 * (4.0 - 1.0));
  EXPECT_DOUBLE_EQ(r[1], 5.0 + 0.1 * (5.0 - 1.0));
  // A zero range still leaves the point strictly inside: + 1e-12 max(1, |m|).
  const std::vector<double> flat = DerivedReferencePoint({{2.0, -3.0}}, {2.0, -3.0});
  EXPECT_DOUBLE_EQ(flat[0], 2.0 + 1e-12 * 2.0);
  EXPECT_DOUBLE_EQ(flat[1], -3.0 + 1e-12 * 3.0);
  EXPECT_GT(Hypervolume({{2.0, -3.0}}, flat), 0.0);
}

// summary.json's baseline fields against hand-computed values on the front
// (1, 4), (2, 2), (4, 1) with ranges (3, 3).
TEST(ParetoBaseline, ComparisonFollowsItsDefinitions) {
  const std::vector<std::vector<double>> front{{1.0, 4.0}, {2.0, 2.0}, {4.0, 1.0}};
  const std::vector<double> range{3.0, 3.0};
  // (3, 3): only (2, 2) dominates it; ε = min over points of max_k (f_k − b_k)/3
  // = min(1/3, −1/3, 1/3).
  BaselineComparison c = CompareWithFront(front, {3.0, 3.0}, range);
  EXPECT_TRUE(c.dominated);
  EXPECT_DOUBLE_EQ(c.epsilon, -1.0 / 3.0);
  EXPECT_EQ(c.dominating_point, 1);
  ASSERT_EQ(c.relative_improvement.size(), 2u);
  EXPECT_DOUBLE_EQ(c.relative_improvement[0], 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(c.relative_improvement[1], 1.0 / 3.0);
  // (5, 5): every point dominates; the smallest relative improvements are 0.2, 0.6
  // and 0.2, so (2, 2) with (0.6, 0.6); ε = min(−1/3, −1, −1/3).
  c = CompareWithFront(front, {5.0, 5.0}, range);
  EXPECT_TRUE(c.dominated);
  EXPECT_DOUBLE_EQ(c.epsilon, -1.0);
  EXPECT_EQ(c.dominating_point, 1);
  ASSERT_EQ(c.relative_improvement.size(), 2u);
  EXPECT_DOUBLE_EQ(c.relative_improvement[0], 0.6);
  EXPECT_DOUBLE_EQ(c.relative_improvement[1], 0.6);
  // (6, 1.5): (4, 1) improves it by (1/3, 1/3), (2, 2) and (1, 4) do not dominate
  // it; ε = min(5/6, 1/6, −1/6).
  c = CompareWithFront(front, {6.0, 1.5}, range);
  EXPECT_TRUE(c.dominated);
  EXPECT_EQ(c.dominating_point, 2);
  ASSERT_EQ(c.relative_improvement.size(), 2u);
  EXPECT_DOUBLE_EQ(c.relative_improvement[0], 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(c.relative_improvement[1], 0.5 / 1.5);
  EXPECT_DOUBLE_EQ(c.epsilon, -0.5 / 3.0);
  // (1.5, 3): no point dominates it; ε = min(1/3, 1/6, 5/6) > 0 is how far the
  // front stays from covering it.
  c = CompareWithFront(front, {1.5, 3.0}, range);
  EXPECT_FALSE(c.dominated);
  EXPECT_DOUBLE_EQ(c.epsilon, 0.5 / 3.0);
  EXPECT_EQ(c.dominating_point, -1);
  EXPECT_TRUE(c.relative_improvement.empty());
  // A front point itself is not dominated by it (ε = 0), and an objective that is
  // 0 at the baseline has relative improvement 0.
  c = CompareWithFront(front, {2.0, 2.0}, range);
  EXPECT_FALSE(c.dominated);
  EXPECT_DOUBLE_EQ(c.epsilon, 0.0);
  c = CompareWithFront({{-1.0, 1.0}}, {0.0, 2.0}, range);
  EXPECT_EQ(c.dominating_point, 0);
  ASSERT_EQ(c.relative_improvement.size(), 2u);
  EXPECT_EQ(c.relative_improvement[0], 0.0);
  EXPECT_DOUBLE_EQ(c.relative_improvement[1], 0.5);
  // An empty front: not dominated, ε = 0.
  c = CompareWithFront({}, {1.0, 1.0}, range);
  EXPECT_FALSE(c.dominated);
  EXPECT_EQ(c.epsilon, 0.0);
}

TEST(ParetoKnee, IsTheNormalisedClosestToIdeal) {
  // Normalised to [0, 1]: (0,1), (0.2,0.2), (1,0) → the middle point.
  EXPECT_EQ(KneeIndex({{0.0, 10.0}, {2.0, 2.0}, {10.0, 0.0}}), 1u);
  // Ranges 3 and 1000: normalised (0, 1), (1/3, 0.4), (1, 0), squared distances
  // 1, 0.271, 1; the raw distances (1000, 400, 3) would pick the last point.
  EXPECT_EQ(KneeIndex({{0.0, 1000.0}, {1.0, 400.0}, {3.0, 0.0}}), 1u);
  // Not symmetric: 1, 0.26, 0.3625, 1.
  EXPECT_EQ(KneeIndex({{0.0, 1.0}, {0.1, 0.5}, {0.6, 0.05}, {1.0, 0.0}}), 1u);
  // Three objectives: 1, 1, 1, 0.48.
  EXPECT_EQ(KneeIndex({{0.0, 0.0, 1.0}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.4, 0.4, 0.4}}), 3u);
  // An objective of zero range adds nothing: 1, 1, 0.18.
  EXPECT_EQ(KneeIndex({{0.0, 1.0, 5.0}, {1.0, 0.0, 5.0}, {0.3, 0.3, 5.0}}), 2u);
  // A tie keeps the first; one point, or none, gives index 0.
  EXPECT_EQ(KneeIndex({{1.0, 0.0}, {0.0, 1.0}}), 0u);
  EXPECT_EQ(KneeIndex({{2.0, 3.0}}), 0u);
  EXPECT_EQ(KneeIndex({}), 0u);
}

// Backstepping with an exact model, step on joint 2 only: e1' = −k1 e1 + e2,
// e2' = −k2 e2 with e1(0) = −S, e2(0) = −k1 S, so with c = k1/(k2 − k1)
//   ISE_2(k1) = S² [(1+c)²/(2k1) + c²/(2k2) − 2c(1+c)/(k1+k2)]
// and the joint-2 torque M22 (−(k1+k2) e2 + k1² e1) peaks at t = 0 at
// M22 k1 k2 S (k2 ≫ k1). Both objectives are monotone in k1, in opposite
// directions: every k1 in the bounds is Pareto-optimal and the front is the
// curve (ISE_2(k1), M22 k1 k2 S).
constexpr double kM22 = 0.02934;  // paper Eq. (1)
constexpr double kK2 = 2000.0;
constexpr double kS = 1.0;

double Ise(double k1) {
  const double c = k1 / (kK2 - k1);
  return kS * kS * ((1 + c) * (1 + c) / (2 * k1) + c * c / (2 * kK2) - 2 * c * (1 + c) / (k1 + kK2));
}

double Torque(double k1) { return kM22 * k1 * kK2 * kS; }

// The analytic study as a file in a fresh folder; `pareto` and `optimizer` replace the blocks.
class AnalyticStudy {
 public:
  AnalyticStudy(const std::string& pareto, const std::string& optimizer, int threads = 0)
      : dir_(::testing::TempDir() + "/pareto_test_" + std::to_string(::getpid()) + "_" + std::to_string(count_++)) {
    std::filesystem::create_directories(dir_);
    std::ofstream(dir_ + "/spec.json") << R"({"version": 1, "name": "analytic",
      "simulation": {"duration": 3.0, "output_step": 1e-2, "rtol": 1e-10, "atol": 1e-13},
      "scenarios": [{"name": "step", "reference": {"type": "step", "target": [0, 1]}}],
      "controllers": [{"name": "bs", "type": "backstepping", "k1": [20, 20], "k2": [2000, 2000]}],
      "tuning": {"parameters": [{"path": "/controllers/0/k1/1", "lower": 5, "upper": 200, "scale": "log"}],
                 "threads": )" << threads << R"(, "optimizer": )" << optimizer << R"(},
      "pareto": )" << pareto << "}";
  }
  ~AnalyticStudy() { std::filesystem::remove_all(dir_); }
  Study Load() const { return LoadStudy(dir_ + "/spec.json"); }

 private:
  static inline int count_ = 0;
  std::string dir_;
};

TEST(ParetoStudy, FrontLiesOnTheAnalyticCurve) {
  const std::string dir = ::testing::TempDir() + "/pareto_test_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string spec = dir + "/spec.json";
  std::ofstream(spec) << R"({"version": 1, "name": "analytic",
    "simulation": {"duration": 3.0, "output_step": 1e-2, "rtol": 1e-10, "atol": 1e-13},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [0, 1]}}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [20, 20], "k2": [2000, 2000]}],
    "tuning": {"parameters": [{"path": "/controllers/0/k1/1", "lower": 5, "upper": 200, "scale": "log"}],
               "optimizer": {"algorithm": "LN_BOBYQA", "max_evaluations": 40}},
    "pareto": {"objectives": [{"metric": "ise", "joint": 2}, {"metric": "peak_torque", "joint": 2}],
               "points": 6, "reference_point": [0.15, 15000.0]}})";
  const Study study = LoadStudy(spec);
  const ParetoResult result = RunPareto(study);
  std::filesystem::remove_all(dir);
  ASSERT_GE(result.front.size(), 8u);

  std::vector<std::vector<double>> f;
  for (const EvaluationRecord& e : result.front) {
    const double k1 = e.values[0];
    // The torque is an identity at t = 0; ISE is integrated on the dense
    // solution at rtol 1e-10: both far better than 1e-6 relative.
    EXPECT_NEAR(e.result.objective_terms[1], kM22 * k1 * kK2 * kS, 1e-6 * kM22 * k1 * kK2 * kS) << "k1 " << k1;
    EXPECT_NEAR(e.result.objective_terms[0], Ise(k1), 1e-6 * Ise(k1)) << "k1 " << k1;
    f.push_back(e.result.objective_terms);
  }
  // Exact hypervolume of the continuous front inside the reference box
  // (f1 = ISE decreasing in k1, f2 = torque increasing): ∫ (r1 − ISE(k1)) df2
  // over the k1 range where both are inside the box, by Simpson's rule on
  // 20000 intervals (error far below the tolerance below).
  const double r1 = 0.15, r2 = 15000.0;
  const double k_lo = 5.0, k_hi = 200.0;  // the bounds: ISE(5) ≈ 0.1 < r1, torque(200) ≈ 11736 < r2
  ASSERT_LT(Ise(k_lo), r1);
  ASSERT_LT(kM22 * k_hi * kK2 * kS, r2);
  const int n = 20000;
  double exact = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double k = k_lo + (k_hi - k_lo) * i / n;
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    exact += w * (r1 - Ise(k)) * kM22 * kK2 * kS;  // df2 = M22 k2 S dk1
  }
  exact *= (k_hi - k_lo) / n / 3.0;
  // Beyond the largest torque on the curve, the box is dominated by the k_hi point.
  const double f2_min = kM22 * k_lo * kK2 * kS, f2_max = kM22 * k_hi * kK2 * kS;
  exact += (r1 - Ise(k_hi)) * (r2 - f2_max);
  ASSERT_GT(exact, 0.0);
  // Discrete front: HV ≤ exact, and the gap is at most the staircase's
  // rectangles between neighbours plus the strips beyond the extreme points.
  std::sort(f.begin(), f.end(), [](const auto& a, const auto& b) { return a[1] < b[1]; });
  double gap_bound = 0.0;
  for (std::size_t i = 0; i + 1 < f.size(); ++i) gap_bound += (f[i][0] - f[i + 1][0]) * (f[i + 1][1] - f[i][1]);
  gap_bound += (r1 - f.front()[0]) * (f.front()[1] - f2_min);                    // left of the first point
  gap_bound += (f.back()[0] - Ise(k_hi)) * (r2 - f.back()[1]);                   // right of the last point
  RecordProperty("hypervolume", std::to_string(result.hypervolume) + " exact " + std::to_string(exact) + " gap_bound " + std::to_string(gap_bound) + " points " + std::to_string(f.size()));
  EXPECT_LE(result.hypervolume, exact * (1 + 1e-6));
  EXPECT_GE(result.hypervolume, exact - gap_bound - 1e-6 * exact);
  EXPECT_NEAR(result.hypervolume, Hypervolume(f, {r1, r2}), 1e-12 * exact);
}

// Weighted sums on the convex analytic front: each weight vector's minimum of
// Σ w_k f_k / range_k over k1 (golden section on the closed forms) is attained
// by a front point, the ranges being the front's (the anchors reach the bounds).
TEST(ParetoStudy, WeightedSumsReachEachWeightsAnalyticMinimum) {
  const AnalyticStudy spec(R"({"objectives": [{"metric": "ise", "joint": 2}, {"metric": "peak_torque", "joint": 2}],
                               "method": "weighted_sum", "points": 5})",
                           R"({"algorithm": "LN_BOBYQA", "max_evaluations": 40})");
  const ParetoResult result = RunPareto(spec.Load());
  ASSERT_EQ(result.sub_runs.size(), 2u + 5u);
  std::vector<double> lo(2, INFINITY), hi(2, -INFINITY);
  for (const EvaluationRecord& e : result.front) {
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], e.result.objective_terms[k]);
      hi[k] = std::max(hi[k], e.result.objective_terms[k]);
    }
  }
  // The anchors end at the bounds k1 = 200 (least ISE) and k1 = 5 (least torque).
  EXPECT_NEAR(lo[0], Ise(200.0), 1e-3 * Ise(200.0));
  EXPECT_NEAR(lo[1], Torque(5.0), 1e-3 * Torque(5.0));
  for (int i = 1; i < 4; ++i) {  // the interior weights; the end ones are the anchors again
    const double w0 = i / 4.0, w1 = 1.0 - w0;
    const auto scalar = [&](double f0, double f1) { return w0 * f0 / (hi[0] - lo[0]) + w1 * f1 / (hi[1] - lo[1]); };
    const double k_star = scaratune_test::GoldenMin([&](double k) { return scalar(Ise(k), Torque(k)); }, 5.0, 200.0);
    ASSERT_GT(k_star, 5.5);
    ASSERT_LT(k_star, 190.0);  // an interior minimum: the weight matters
    const double best_analytic = scalar(Ise(k_star), Torque(k_star));
    double best_front = INFINITY;
    for (const EvaluationRecord& e : result.front) {
      best_front = std::min(best_front, scalar(e.result.objective_terms[0], e.result.objective_terms[1]));
    }
    // BOBYQA within its 40 evaluations, and the metrics to 1e-6 (the test above).
    EXPECT_LE(best_front, best_analytic * (1 + 1e-3)) << "weights " << w0 << " " << w1 << ", k1* " << k_star;
    EXPECT_GE(best_front, best_analytic * (1 - 1e-5)) << "weights " << w0 << " " << w1;
  }
}

TEST(ParetoStudy, SameFrontOnOneAndTwoThreads) {
  const std::string pareto = R"({"objectives": [{"metric": "ise", "joint": 2}, {"metric": "peak_torque", "joint": 2}],
                                  "points": 3})";
  // Parallel restarts: the sub-runs' starts run side by side on two threads.
  const std::string optimizer = R"({"algorithm": "LN_COBYLA", "max_evaluations": 16, "restarts": 2})";
  const AnalyticStudy one(pareto, optimizer, 1), two(pareto, optimizer, 2);
  const ParetoResult a = RunPareto(one.Load()), b = RunPareto(two.Load());
  ASSERT_GT(a.front.size(), 3u);
  ASSERT_EQ(a.front.size(), b.front.size());
  for (std::size_t i = 0; i < a.front.size(); ++i) {
    EXPECT_EQ(a.front[i].values, b.front[i].values) << i;
    EXPECT_EQ(a.front[i].result.objective_terms, b.front[i].result.objective_terms) << i;
    EXPECT_EQ(a.front[i].evaluation, b.front[i].evaluation) << i;
  }
  EXPECT_EQ(a.hypervolume, b.hypervolume);
  EXPECT_EQ(a.reference_point, b.reference_point);
  EXPECT_EQ(a.knee, b.knee);
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_EQ(a.baseline_epsilon, b.baseline_epsilon);
}

// The sub-runs run side by side on two threads, each into its own records:
// the evaluations are still numbered in sub-run order (the journal key of
// every front point names its sub-run and its index there), and progress is
// never reported from two threads at once.
TEST(ParetoStudy, SideBySideSubRunsAreNumberedInSubRunOrder) {
  const std::string pareto = R"({"objectives": [{"metric": "ise", "joint": 2}, {"metric": "peak_torque", "joint": 2}],
                                  "points": 4})";
  const AnalyticStudy spec(pareto, R"({"algorithm": "LN_COBYLA", "max_evaluations": 12})", 2);
  const std::string path = ::testing::TempDir() + "/pareto_order_" + std::to_string(::getpid()) + ".jsonl";
  std::atomic<int> reporting{0};
  std::atomic<bool> overlapped{false};
  ParetoResult result;
  {
    std::string warnings;
    Journal journal(path, "pareto", "order", /*resume=*/false, &warnings);
    TuneControl control;
    control.journal = &journal;
    control.progress = [&](const TuneProgress&) {
      if (++reporting > 1) overlapped = true;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      --reporting;
    };
    result = RunPareto(spec.Load(), control);
  }
  EXPECT_FALSE(overlapped.load());
  ASSERT_EQ(result.sub_runs.size(), 2u + 4u);
  std::vector<long> block_end;  // last evaluation of each sub-run
  long total = 0;
  for (const nlohmann::json& run : result.sub_runs) block_end.push_back(total += run.at("evaluations").get<long>());
  std::string warnings;
  Journal stored(path, "pareto", "order", /*resume=*/true, &warnings);
  ASSERT_GT(result.front.size(), 4u);
  std::set<std::size_t> sub_runs_on_front;
  for (const EvaluationRecord& e : result.front) {
    const std::size_t j = std::lower_bound(block_end.begin(), block_end.end(), e.evaluation) - block_end.begin();
    ASSERT_LT(j, block_end.size()) << e.evaluation;
    const long first = j == 0 ? 1 : block_end[j - 1] + 1;
    const std::string key = "sub-run " + std::to_string(j + 1) + "/main/" + std::to_string(e.evaluation - first);
    EXPECT_TRUE(stored.Lookup(key, e.values).has_value()) << "evaluation " << e.evaluation << " as " << key;
    sub_runs_on_front.insert(j);
  }
  EXPECT_GT(sub_runs_on_front.size(), 2u);  // not just the anchors
  std::filesystem::remove(path);
}

// Three objectives: 3 anchors, then points × points ε levels of objectives 2
// and 3 at lo + (i + 1)/(points + 1)·(hi − lo), the anchors' range.
TEST(ParetoStudy, ThreeObjectivesTakeTheEpsilonGrid) {
  const std::string dir = ::testing::TempDir() + "/pareto_grid_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/spec.json") << R"({"version": 1, "name": "grid",
    "simulation": {"duration": 0.5, "output_step": 1e-2},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [0, 1]}}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [20, 20], "k2": [2000, 2000]}],
    "tuning": {"parameters": [{"path": "/controllers/0/k1/1", "lower": 5, "upper": 200, "scale": "log"},
                              {"path": "/controllers/0/k2/1", "lower": 200, "upper": 5000, "scale": "log"}],
               "optimizer": {"algorithm": "LN_COBYLA", "max_evaluations": 12}},
    "pareto": {"objectives": [{"metric": "ise", "joint": 2}, {"metric": "peak_torque", "joint": 2},
                              {"metric": "control_energy"}], "points": 2}})";
  const ParetoResult result = RunPareto(LoadStudy(dir + "/spec.json"));
  std::filesystem::remove_all(dir);
  ASSERT_EQ(result.sub_runs.size(), 3u + 4u);
  std::set<std::string> second, third;
  std::set<std::pair<std::string, std::string>> cells;
  for (std::size_t i = 3; i < result.sub_runs.size(); ++i) {
    std::istringstream label(result.sub_runs[i]["run"].get<std::string>());
    std::string word, e2, e3;
    label >> word >> e2 >> e3;
    EXPECT_EQ(word, "epsilon");
    second.insert(e2);
    third.insert(e3);
    cells.insert({e2, e3});
  }
  EXPECT_EQ(second.size(), 2u);
  EXPECT_EQ(third.size(), 2u);
  EXPECT_EQ(cells.size(), 4u);  // every pair of levels once
  ASSERT_FALSE(result.front.empty());
  for (const EvaluationRecord& a : result.front) {
    ASSERT_EQ(a.result.objective_terms.size(), 3u);
    for (const EvaluationRecord& b : result.front) EXPECT_FALSE(Dom(b.result.objective_terms, a.result.objective_terms));
  }
}

}  // namespace pareto_test
}  // namespace scaratune
