// Pareto machinery against independent truths: dominance and hypervolume by
// brute force (inclusion–exclusion), and a bi-objective tuning problem whose
// front is known in closed form.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "scaratune/pareto.h"

namespace scaratune {
namespace {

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

TEST(ParetoKnee, IsTheNormalisedClosestToIdeal) {
  // Normalised to [0, 1]: (0,1), (0.2,0.2), (1,0) → the middle point.
  EXPECT_EQ(KneeIndex({{0.0, 10.0}, {2.0, 2.0}, {10.0, 0.0}}), 1u);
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

}  // namespace
}  // namespace scaratune
